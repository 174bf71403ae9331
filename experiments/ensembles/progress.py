"""The ensemble runner's progress: one line over replicas, and the tally of states and
outcomes it and the command line print."""

from __future__ import annotations

import sys
import time as _time
from collections import Counter

from experiments.runs.progress import Heartbeat
from experiments.ensembles.status import running_text, work_done


def tally_line(counts: Counter, outcomes: Counter, total: int) -> str:
    line = (f"{counts.get('done', 0)}/{total} done, {counts.get('failed', 0)} failed, "
            f"{counts.get('running', 0)} running")
    if outcomes:
        line += " | " + ", ".join(f"{k} {v}" for k, v in sorted(outcomes.items()))
    return line


class ProgressLine:
    """One line over replicas on stderr, naming each running replica's simulated time.

    On a terminal the line is redrawn in place at every call (each finished replica and
    each poll of the status files).  Elsewhere a line is printed for each finished
    replica, and between them only each time another ``heartbeat_percent`` of the total
    simulated work (finished replicas plus the running ones' ``t / t_end``) is done.
    """

    def __init__(self, total, enabled, *, heartbeat_percent=5.0, stream=None):
        self.total = total
        self.enabled = enabled
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.start = _time.perf_counter()
        self.heartbeat = Heartbeat(heartbeat_percent)

    def __call__(self, counts: Counter, outcomes: Counter, event: str = "",
                 running: dict | None = None):
        if not self.enabled:
            return
        running = running or {}
        finished = counts.get("done", 0) + counts.get("failed", 0)
        frac = min((finished + work_done(running)) / self.total, 1.0) if self.total else 1.0
        bar = "#" * int(20 * frac)
        elapsed = _time.perf_counter() - self.start
        text = f"  [{bar:<20s}] {tally_line(counts, outcomes, self.total)}, {elapsed:.0f} s"
        if running:
            text += f" | {running_text(running)}"
        if self.tty:
            self.stream.write("\r" + text + " \x1b[K")
        elif self.heartbeat.due(frac) or event:
            self.stream.write(text + (f" ({event})" if event else "") + "\n")
        else:
            return
        self.stream.flush()

    def close(self):
        if self.enabled and self.tty:
            self.stream.write("\n")
            self.stream.flush()
