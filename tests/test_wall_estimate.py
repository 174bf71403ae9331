"""Long runs say what they will cost (issue 24, 6): the wall time estimated from the
first steps, printed as soon as it is known, and one line for a run of more than a day."""

from __future__ import annotations

import io
import signal
import subprocess
import sys
import threading
import time
from types import SimpleNamespace

from experiments.runs.wall_estimate import MAX_STEPS, WallEstimate, duration_text


def feed(estimate, seconds_per_step, steps):
    """Call ``estimate`` after each of ``steps`` steps of a model on a fake clock."""
    clock = {"t": 0.0}
    estimate.clock = lambda: clock["t"]
    model = SimpleNamespace(step_count=0)
    for _ in range(steps):
        model.step_count += 1
        clock["t"] += seconds_per_step * (100 if model.step_count == 1 else 1)  # compile
        estimate(model)


def test_the_estimate_comes_once_from_the_steps_after_the_first():
    stream = io.StringIO()
    estimate = WallEstimate(10_000, announce=True, stream=stream)
    feed(estimate, 0.01, 1000)
    assert abs(estimate.seconds - 0.01 * 9_999) < 1.0  # the compiling first step left out
    assert stream.getvalue() == "  estimated wall time: 100 s (from the first 50 steps)\n"


def test_a_run_of_more_than_a_day_says_so_in_one_line_even_when_quiet():
    stream = io.StringIO()
    feed(WallEstimate(10 ** 9, announce=False, stream=stream), 0.001, MAX_STEPS + 10)
    lines = stream.getvalue().splitlines()
    assert len(lines) == 1 and "more than a day" in lines[0] and "11.6 days" in lines[0]
    assert "it runs anyway" in lines[0]


def test_a_quiet_short_run_prints_nothing():
    stream = io.StringIO()
    feed(WallEstimate(1000, announce=False, stream=stream), 0.001, 1000)
    assert stream.getvalue() == ""
    assert duration_text(30) == "30 s" and duration_text(3 * 3600) == "3 h"
    assert duration_text(3e9) == "95.1 years"


def test_a_huge_t_end_warns_at_the_start_and_still_runs(tmp_path):
    out = tmp_path / "x.nc"
    run = subprocess.Popen([sys.executable, "-m", "experiments.cli", "run", "--t-end", "1e9",
                            "--set", "run.record_every=1e5", "--out", str(out)],
                           stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
    watchdog = threading.Timer(180, run.kill)
    watchdog.start()
    try:
        first = run.stderr.readline()
        started = time.monotonic()
        assert first.startswith("chemotaxis: warning:") and "more than a day" in first, first
        time.sleep(1.0)
        assert run.poll() is None  # it runs on after the warning
        run.send_signal(signal.SIGTERM)
        rest = run.stderr.read()
        run.wait()
    finally:
        watchdog.cancel()
    assert time.monotonic() - started < 60
    assert run.returncode == 143, rest
    assert out.exists()
