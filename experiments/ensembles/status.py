"""Where each running ensemble replica is: a tiny status file per replica.

A replica's result file is written only when it ends, so for a long replica the runner
would know nothing but "running".  While it runs, each replica keeps
``DIR/.status/seedNNNN.json`` (written by :class:`StatusWriter` on the run's record
schedule, at most once per ``MIN_INTERVAL_S`` of wall time, atomically: temporary file,
then rename) holding its simulated time, its end time, the wall time so far, its pid and
host.  The replica removes the file when it ends, done or failed; the runner removes the
file of a replica whose worker died, and clears the whole folder when it starts (it holds
the folder lock, so every file there is stale) and when it ends.  :func:`read_statuses`
reads them for the runner's progress line (:func:`running_text`).

Status files are informative only: a write that fails is skipped, a file that cannot be
read is ignored; nothing here can fail a replica or the runner.
"""

from __future__ import annotations

import json
import os
import time as _time
from pathlib import Path

from chemotaxis.output import atomic_target

STATUS_DIR = ".status"
MIN_INTERVAL_S = 1.0
"""At most one status write per this much wall time (the first and last are always written)."""
SHOWN = 6
"""Running replicas named on the progress line; the rest are counted."""


def status_dir(out_dir) -> Path:
    return Path(out_dir) / STATUS_DIR


def status_path(out_dir, seed: int) -> Path:
    return status_dir(out_dir) / f"seed{int(seed):04d}.json"


class StatusWriter:
    """Call with ``(t, t_end)`` as the run records; a context manager removing the file."""

    def __init__(self, path, seed: int, *, min_interval=MIN_INTERVAL_S, clock=_time.monotonic):
        self.path = Path(path)
        self.seed = int(seed)
        self.min_interval = float(min_interval)
        self.clock = clock
        self.start = clock()
        self.last = None

    def __call__(self, t, t_end) -> None:
        now = self.clock()
        if self.last is not None and now - self.last < self.min_interval:
            return
        self.last = now
        self.write(t, t_end, now)

    def write(self, t, t_end, now=None) -> None:
        now = self.clock() if now is None else now
        status = {"seed": self.seed, "t": float(t), "t_end": float(t_end),
                  "wall_s": round(now - self.start, 3), "pid": os.getpid(),
                  "host": os.uname().nodename, "updated": _time.time()}
        try:
            with atomic_target(self.path) as tmp, open(tmp, "w") as fh:
                json.dump(status, fh)
        except OSError:
            pass  # informative only: a full or read-only disk must not fail the replica

    def remove(self) -> None:
        remove_status(self.path)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.remove()
        return False


def remove_status(path) -> None:
    try:
        Path(path).unlink()
    except OSError:
        pass


def read_statuses(out_dir, seeds=None) -> dict[int, dict]:
    """The readable status files of ``out_dir`` by seed (only ``seeds`` if given)."""
    wanted = None if seeds is None else {int(s) for s in seeds}
    found = {}
    for path in sorted(status_dir(out_dir).glob("seed*.json")):  # never the .*.tmp files
        try:
            status = json.loads(path.read_text())
            seed, t, t_end = int(status["seed"]), float(status["t"]), float(status["t_end"])
        except (OSError, ValueError, KeyError, TypeError):
            continue  # vanished between listing and reading, or not ours
        if wanted is None or seed in wanted:
            found[seed] = dict(status, seed=seed, t=t, t_end=t_end)
    return found


def clear_statuses(out_dir) -> None:
    """Remove every status file (and temporary) and the status folder itself."""
    folder = status_dir(out_dir)
    if not folder.is_dir():
        return
    for path in folder.iterdir():
        remove_status(path)
    try:
        folder.rmdir()
    except OSError:
        pass  # a replica elsewhere (an external scheduler) is still writing


def work_done(statuses: dict[int, dict]) -> float:
    """Replicas' worth of simulated time done by the running replicas (sum of t / t_end)."""
    return sum(min(max(s["t"] / s["t_end"], 0.0), 1.0) for s in statuses.values()
               if s["t_end"] > 0)


def _time_text(t: float, t_end: float) -> str:
    digits = 0 if t_end >= 100 else 1 if t_end >= 10 else 2
    return f"t={t:.{digits}f}/{t_end:g}"


def running_text(statuses: dict[int, dict], shown: int = SHOWN) -> str:
    """``seed 3 t=2400/10000, seed 4 t=2310/10000, +5 more`` (sorted by seed)."""
    parts = [f"seed {seed} {_time_text(s['t'], s['t_end'])}"
             for seed, s in sorted(statuses.items())[:shown]]
    if len(statuses) > shown:
        parts.append(f"+{len(statuses) - shown} more")
    return ", ".join(parts)
