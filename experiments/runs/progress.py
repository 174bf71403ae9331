"""Progress of one run on stderr: a bar on a terminal, heartbeat lines elsewhere.

On a terminal one line is redrawn in place at most five times a second.  Off a
terminal (a batch job's log, a pipe) a line is printed each time another
``heartbeat_percent`` of the run is done, so a long run shows it is alive without
filling the log.  An ``observer`` is called with ``(t, t_end)`` at every call, enabled
or not (an ensemble replica's status file, :mod:`experiments.ensembles.status`).
"""

from __future__ import annotations

import sys
import time as _time


class Heartbeat:
    """Off a terminal, one line each time another ``percent`` of the work is done."""

    def __init__(self, percent: float):
        self.step = percent / 100.0
        self.next_fraction = self.step

    def due(self, fraction: float) -> bool:
        """True when ``fraction`` of the work has passed the next mark (which then moves on)."""
        if fraction < self.next_fraction - 1e-12:
            return False
        while self.next_fraction <= fraction + 1e-12:
            self.next_fraction += self.step
        return True


class Progress:
    """Call with the simulated time; :meth:`close` at the end."""

    def __init__(self, t_end, enabled, *, start_time=0.0, heartbeat_percent=5.0, stream=None,
                 observer=None):
        self.t_end = float(t_end)
        self.stream = stream or sys.stderr
        self.enabled = bool(enabled)
        self.tty = self.stream.isatty()
        self.start = _time.perf_counter()
        self.t_start = float(start_time)
        self.heartbeat = Heartbeat(heartbeat_percent)
        self.last = 0.0
        self.observer = observer

    def _text(self, t, frac):
        elapsed = _time.perf_counter() - self.start
        done = (t - self.t_start) / (self.t_end - self.t_start) if self.t_end > self.t_start else 1.0
        left = elapsed * (1 - done) / done if done > 0 else float("nan")
        return (f"t = {t:9.2f} / {self.t_end:g} T0 ({100 * frac:3.0f} %), "
                f"{elapsed:6.1f} s elapsed, ~{left:6.1f} s left")

    def __call__(self, t):
        if self.observer is not None:
            self.observer(t, self.t_end)
        if not self.enabled:
            return
        frac = min(t / self.t_end, 1.0) if self.t_end > 0 else 1.0
        if self.tty:
            now = _time.perf_counter()
            if now - self.last < 0.2 and t < self.t_end:
                return
            self.last = now
            self.stream.write(f"\r  [{'#' * int(30 * frac):<30s}] {self._text(t, frac)} ")
        elif self.heartbeat.due(frac):
            self.stream.write(f"  {self._text(t, frac)}\n")
        else:
            return
        self.stream.flush()

    def close(self):
        if self.enabled and self.tty:
            self.stream.write("\n")
            self.stream.flush()
