"""One ensemble runner per folder: an exclusive lock on ``DIR/.lock``.

Two runners on one folder would both run every replica and overwrite each other's
manifest, so :func:`folder_lock` holds the folder's lock file
(:mod:`experiments.file_lock`) for the whole run.  The operating system releases it
when the process ends, however it ends.  A second runner is refused as bad input
naming the holder (pid, host, start time).
"""

from __future__ import annotations

import contextlib
from pathlib import Path

from experiments.file_lock import LockBusy, acquire
from gel_errors import ParameterError

LOCK_NAME = ".lock"


@contextlib.contextmanager
def folder_lock(folder):
    path = Path(folder) / LOCK_NAME
    try:
        lock = acquire(path)
    except LockBusy as busy:
        raise ParameterError("--out", str(folder), f"a folder no other ensemble runner is "
                             f"using; it is locked by {busy.holder}") from None
    with lock:
        yield path
