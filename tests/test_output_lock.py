"""One writer per output (issue 24, 2): a lock next to the output, a second live run
refused at its start, and a file that appears during a run is never replaced."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest
import xarray as xr

from experiments.files import LockBusy, acquire
from experiments.files import lock_path, output_lock
from experiments.runs.run import run_scene
from gel_errors import ParameterError


def cli(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "experiments.cli", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def test_a_second_live_run_on_one_output_is_refused_naming_the_first(tmp_path):
    out = tmp_path / "x.nc"
    first = cli("run", "--t-end", "1e5", "--set", "run.record_every=100", "--out", str(out),
                "--quiet")
    try:
        deadline = time.monotonic() + 120
        while not lock_path(out).exists():
            assert first.poll() is None, first.communicate()
            assert time.monotonic() < deadline, "the first run never took its lock"
            time.sleep(0.1)
        second = cli("run", "--t-end", "1", "--out", str(out))
        _, err = second.communicate(timeout=120)
        assert second.returncode == 2
        assert err.count("\n") == 1 and "'--out'" in err
        assert f"pid {first.pid} " in err and "no other live run" in err
        assert first.poll() is None  # the first run goes on
    finally:
        first.send_signal(signal.SIGTERM)
        _, err = first.communicate(timeout=120)
    assert first.returncode == 143, err
    with xr.open_dataset(out) as ds:  # the first run's (partial) result, intact
        assert ds.attrs["stop_reason"].startswith("interrupted (SIGTERM)")
    assert not lock_path(out).exists()


def test_a_file_that_appears_during_the_run_is_kept_and_the_result_goes_beside_it(
        tmp_path, capsys):
    out = tmp_path / "x.nc"

    def meanwhile(t, t_end):  # another writer, one that took no lock
        if t > 0 and not out.exists():
            out.write_text("someone else's result\n")

    ds, path = run_scene(None, t_end=2.0, out=out, observer=meanwhile)
    assert out.read_text() == "someone else's result\n"
    assert path == tmp_path / "x-2.nc"
    with xr.open_dataset(path) as written:
        assert written.attrs["stop_reason"] == "t_end reached"
    err = capsys.readouterr().err
    assert f"{out} appeared while this run computed" in err and str(path) in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x-2.nc", "x.nc"]


def test_the_lock_names_its_holder_and_is_gone_after_release(tmp_path):
    path = tmp_path / "x.nc.lock"
    with acquire(path, remove=True):
        with pytest.raises(LockBusy) as busy:
            acquire(path, remove=True)
        assert busy.value.holder.startswith(f"pid {os.getpid()} on ")
    assert not path.exists()
    path.write_text("pid 1 on a-host-that-died since 2020-01-01T00:00:00Z\n")  # left by kill -9
    with acquire(path, remove=True):
        assert path.read_text().startswith(f"pid {os.getpid()} ")


def test_a_refused_run_leaves_no_folder_and_no_lock(tmp_path):
    out = tmp_path / "new" / "deeper" / "x.nc"
    with output_lock(out):
        with pytest.raises(ParameterError) as err:
            run_scene(None, t_end=1.0, out=out)
        assert err.value.name == "--out" and "is writing it" in err.value.allowed
    assert not (tmp_path / "new").exists()
