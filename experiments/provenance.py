"""Which code made each part of a run: its segments, each with a version and a commit.

A run that is resumed (from a checkpoint after a kill, or from its final state when an
ensemble is extended) is made by more than one process, possibly by more than one
version of the code: a faster step may land in the middle of a campaign.  Each such part
is a *segment*, ``{"t_start", "t_end", "version", "commit", "host", "started"}``:

* ``version``: the installed package's version (:func:`chemotaxis.output.package_version`);
* ``commit``: ``git rev-parse HEAD`` of the source tree the code was imported from, when
  that tree is the top of a git checkout, with ``+dirty`` appended when ``git status
  --porcelain`` shows changes to tracked files; None otherwise (an installed wheel, no
  git).  Read once per process: the code a process runs is the code it imported.

The segments travel with the run's state: each checkpoint stores the segments so far,
the last one ending at the checkpoint's time, and a resumed run appends its own
(:func:`continued`).  A segment whose process died after its last checkpoint ends at that
checkpoint: the part after it was computed again by the next segment.  The run's file
carries them as the JSON attribute ``segments`` (:func:`from_attributes`), and an
ensemble's manifest copies them into each replica's entry.
"""

from __future__ import annotations

import datetime as _dt
import functools
import json
import os
import subprocess
from pathlib import Path

def _source_root() -> Path:
    """The folder holding this module's top-level package (``experiments/``), however
    deep in it this module sits."""
    import importlib

    top = importlib.import_module(__name__.split(".")[0])
    return Path(top.__file__).resolve().parent.parent


SOURCE_ROOT = _source_root()
"""The source tree this code was imported from (the folder holding ``experiments/``)."""

GIT_TIMEOUT_S = 10.0


def _git(root: Path, *args) -> str | None:
    try:
        done = subprocess.run(["git", "-C", str(root), *args], capture_output=True,
                              text=True, timeout=GIT_TIMEOUT_S, check=False)
    except (OSError, subprocess.SubprocessError):  # no git, or it hangs
        return None
    return done.stdout if done.returncode == 0 else None


def source_commit(root=None) -> str | None:
    """``HEAD`` of the git checkout whose top is ``root`` (default: this source tree),
    with ``+dirty`` when tracked files differ from it; None when ``root`` is not the top
    of a git checkout (e.g. an installed package inside some other repository)."""
    root = Path(SOURCE_ROOT if root is None else root).resolve()
    top = _git(root, "rev-parse", "--show-toplevel")
    if top is None or Path(top.strip()).resolve() != root:
        return None
    head = _git(root, "rev-parse", "HEAD")
    if head is None:
        return None
    status = _git(root, "status", "--porcelain", "--untracked-files=no")
    dirty = status is None or bool(status.strip())
    return head.strip() + ("+dirty" if dirty else "")


@functools.lru_cache(maxsize=1)
def code_identity() -> dict:
    """``{"version", "commit"}`` of the code this process imported (computed once)."""
    from chemotaxis.output import package_version

    return {"version": package_version(), "commit": source_commit()}


def segment(t_start: float, t_end: float, started: str | None = None) -> dict:
    """One segment made by this process, from ``t_start`` to ``t_end`` (T0)."""
    return {"t_start": float(t_start), "t_end": float(t_end), **code_identity(),
            "host": os.uname().nodename, "started": started or now()}


def now() -> str:
    """The wall-clock time in UTC, to the second (``2026-12-21T02:30:00Z``)."""
    return _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


def continued(previous, t_start: float, t_now: float, started: str) -> list[dict]:
    """The segments of a run at ``t_now``: those stored with the state it started from
    (``previous``, None for a fresh run or a state saved before segments were kept: then
    one segment of unknown code covers ``[0, t_start]``), and this process's own."""
    done = [dict(s) for s in previous] if previous else []
    if not done and t_start > 0:
        done = [{"t_start": 0.0, "t_end": float(t_start), "version": None, "commit": None,
                 "host": None, "started": None}]
    return done + [segment(t_start, t_now, started)]


def to_attribute(segments) -> str:
    return json.dumps(list(segments))


def from_attributes(attrs) -> list[dict] | None:
    """The segments a run's file records (its ``segments`` attribute), or None."""
    text = attrs.get("segments")
    if not text:
        return None
    try:
        value = json.loads(text)
    except (TypeError, ValueError):
        return None
    return value if isinstance(value, list) else None
