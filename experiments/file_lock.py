"""An exclusive lock on a file, held by one process and released by the operating system.

:func:`acquire` takes a non-blocking ``flock`` on ``path`` (created when missing) and
writes the holder (pid, host, start time) into it; a held lock raises :class:`LockBusy`
carrying that text.  The operating system releases the lock when the process ends,
however it ends, so a killed holder leaves no stale lock.  With ``remove=True`` the
file is deleted on release, while still locked; a process that opened the file just
before that notices, after locking, that the path no longer names its file and
starts over, so two holders can never coexist.  (``flock`` holds between processes of
one machine and on most cluster file systems; NFS without lock support gives no
protection.)
"""

from __future__ import annotations

import datetime as _dt
import fcntl
import os
import socket
from pathlib import Path


class LockBusy(Exception):
    """The lock is held by another process; ``holder`` says which."""

    def __init__(self, path, holder: str):
        self.path = Path(path)
        self.holder = holder
        super().__init__(f"{path} is locked by {holder}")


class Lock:
    """A held lock; :meth:`release` once (also as a context manager)."""

    def __init__(self, path: Path, fd: int, remove: bool):
        self.path, self.fd, self.remove = path, fd, remove

    def release(self) -> None:
        if self.fd is None:
            return
        if self.remove:
            try:
                os.unlink(self.path)
            except FileNotFoundError:
                pass
        os.close(self.fd)  # releases the lock
        self.fd = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()
        return False


def _names_file(fd: int, path: Path) -> bool:
    try:
        mine, now = os.fstat(fd), os.stat(path)
    except FileNotFoundError:
        return False
    return (mine.st_dev, mine.st_ino) == (now.st_dev, now.st_ino)


def acquire(path, *, remove: bool = False) -> Lock:
    """Lock ``path`` for this process or raise :class:`LockBusy` naming the holder."""
    path = Path(path)
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 4096, 0).decode("utf-8", "replace").strip()
            os.close(fd)
            raise LockBusy(path, holder or "another process") from None
        if not remove or _names_file(fd, path):
            break
        os.close(fd)  # the holder removed the file between our open and lock: again
    now = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    os.ftruncate(fd, 0)
    os.pwrite(fd, f"pid {os.getpid()} on {socket.gethostname()} since {now}\n".encode(), 0)
    return Lock(path, fd, remove)
