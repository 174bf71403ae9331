"""What a run will cost: its wall time, estimated from its first steps.

:class:`WallEstimate` is a callback on every step.  It skips the first step (numba may
compile there), then times steps until it has seen :data:`MIN_STEPS` of them and at
least :data:`MIN_SECONDS`, or :data:`MAX_STEPS`, and prints once the estimate for the
whole run: steps left times the time per step.  The estimate is rough (the mechanics
sub-cycles and the limits are re-estimated as the state changes).  A run estimated to
take more than a day says so in one line even when quiet; it still runs.
"""

from __future__ import annotations

import sys
import time as _time

MIN_STEPS = 5
MAX_STEPS = 50
MIN_SECONDS = 0.5
DAY_S = 86400.0


def duration_text(seconds: float) -> str:
    for unit, size in (("years", 365.25 * DAY_S), ("days", DAY_S), ("h", 3600.0),
                       ("min", 60.0)):
        if seconds >= 2 * size:
            return f"{seconds / size:.3g} {unit}"
    return f"{seconds:.3g} s"


class WallEstimate:
    """Call with the model after every step (``Simulation.add(.., every=1)``)."""

    def __init__(self, stop_step: int, *, announce: bool, stream=None, clock=_time.perf_counter):
        self.stop_step = int(stop_step)
        self.announce = announce
        self.stream = stream or sys.stderr
        self.clock = clock
        self.first = None  # (step, clock) after the skipped first step
        self.seconds = None  # the estimate, once made

    def __call__(self, model) -> None:
        if self.seconds is not None:
            return
        now, step = self.clock(), model.step_count
        if self.first is None:
            self.first = (step, now)
            return
        steps, elapsed = step - self.first[0], now - self.first[1]
        if steps < MAX_STEPS and (steps < MIN_STEPS or elapsed < MIN_SECONDS):
            return
        self.seconds = (self.stop_step - step) * elapsed / steps + elapsed
        self.report(steps)

    def report(self, steps: int) -> None:
        text = duration_text(self.seconds)
        if self.seconds > DAY_S:
            self.stream.write(f"chemotaxis: warning: this run is estimated to take {text} of "
                              f"wall time (more than a day, from its first {steps} steps); "
                              f"it runs anyway (Ctrl-C stops it and keeps what it recorded)\n")
        elif self.announce:
            self.stream.write(f"  estimated wall time: {text} (from the first {steps} steps)\n")
        self.stream.flush()
