"""Progress off a terminal: one heartbeat line per 5 % of the run, nothing in between."""

import io

from experiments.runs.progress import Progress


def test_off_a_terminal_a_heartbeat_line_every_five_percent():
    stream = io.StringIO()
    progress = Progress(100.0, True, stream=stream)
    for t in range(0, 101):
        progress(t * 1.0)
    progress.close()
    lines = stream.getvalue().splitlines()
    assert len(lines) == 20
    assert "t =      5.00 / 100 T0 (  5 %)" in lines[0] and "(100 %)" in lines[-1]
    assert "\r" not in stream.getvalue()


def test_quiet_prints_nothing():
    stream = io.StringIO()
    progress = Progress(10.0, False, stream=stream)
    progress(5.0)
    progress.close()
    assert stream.getvalue() == ""


def test_an_observer_sees_every_call_even_when_quiet():
    seen = []
    progress = Progress(10.0, False, stream=io.StringIO(),
                        observer=lambda t, t_end: seen.append((t, t_end)))
    progress(0.0)
    progress(5.0)
    assert seen == [(0.0, 10.0), (5.0, 10.0)]
