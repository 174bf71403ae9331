"""One writer per output file: a run holds ``<out>.lock`` from its start to its end.

Two runs aimed at one output (a shell loop or a job array with a fixed name) would
both compute and the second file would silently replace the first, so
:func:`output_lock` takes the exclusive lock of :mod:`experiments.file_lock` next to the
output before the run builds anything.  A second live run on the same output is refused
as bad input naming the holder's pid, host and start time.  The lock file is removed
when the run ends; after a ``kill -9`` it stays, unlocked, and the next run takes it.
Folders made for the lock are removed again on release when the run left them empty
(a refused run leaves nothing).
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path

from experiments.file_lock import LockBusy, acquire
from gel_errors import ParameterError


def lock_path(out) -> Path:
    out = Path(out)
    return out.with_name(out.name + ".lock")


def _make_folders(folder: Path) -> list[Path]:
    """Make ``folder`` and its missing parents; return those made, deepest first."""
    made = []
    folder = Path(os.path.abspath(folder))
    while not folder.exists():
        made.append(folder)
        folder = folder.parent
    for path in reversed(made):
        path.mkdir(exist_ok=True)
    return made


@contextlib.contextmanager
def output_lock(out, name: str = "--out"):
    """Hold the lock of ``out`` for the block; a live holder is refused as bad input."""
    path = lock_path(out)
    made = _make_folders(path.parent)
    try:
        try:
            lock = acquire(path, remove=True)
        except LockBusy as busy:
            raise ParameterError(name, str(out), f"an output no other live run is writing; "
                                 f"{busy.holder} is writing it (its lock: {path})") from None
        with lock:
            yield path
    finally:
        for folder in made:
            with contextlib.suppress(OSError):  # not empty: the run wrote there
                folder.rmdir()
