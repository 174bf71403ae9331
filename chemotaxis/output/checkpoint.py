"""Checkpoints: the full state of a run, saved so that it can be continued exactly.

A checkpoint pickles the world (gels, chemistries, solution grid, occupancy,
budget, clock) together with the recorder (everything recorded so far) and a
small dictionary of run metadata.  Every quantity the stepping reads is in that
state (the power iteration of the mechanical limit uses a fixed seed; limits are
re-estimated on a step-count schedule), so a run continued from a checkpoint is
bit-identical to one that never stopped; the tests check it.  Files are written
to a temporary name and renamed, like the run output.

Loading a pickle can run any code, so checkpoints are trusted working files of this
package version, not an archive format.  Each file starts with a text header (a
magic line, the format number, the payload's length and SHA-256), and
:func:`load_checkpoint` refuses a file whose header, format, length or checksum does
not match (:class:`CheckpointError`, a bad input) before it unpickles anything.
"""

from __future__ import annotations

import hashlib
import io
import pickle
from pathlib import Path

from chemotaxis.output.writer import atomic_target
from gel_errors import ParameterError, WriteError

FORMAT = 3
"""Raised whenever a pickled class changes its attributes or the file layout changes (2:
the solution grid's per-face wall loss became a property; 3: the header and checksum),
so an older checkpoint is refused with a clear error."""

MAGIC = b"chemotaxis-gels checkpoint\n"

#: ``(module, class)`` a checkpoint may name -> where that class is now, for a class that
#: moved to another package (issue 41; a module that moved within :mod:`chemotaxis` still
#: imports under its old name, :data:`chemotaxis.MOVED`)
MOVED_CLASSES = {("gels.threads", "ThreadChooser"): ("chemotaxis.batch.threads", "ThreadChooser")}


class _Unpickler(pickle.Unpickler):
    """Finds a class of :data:`MOVED_CLASSES` where it is now."""

    def find_class(self, module, name):
        return super().find_class(*MOVED_CLASSES.get((module, name), (module, name)))


class CheckpointError(ParameterError):
    """A file given as a checkpoint is not one this version wrote, or is damaged."""

    def __init__(self, path, problem: str):
        super().__init__("checkpoint", str(path),
                         f"a complete checkpoint written by this version (format {FORMAT}); "
                         f"this file {problem}")


def checkpoint_path(out) -> Path:
    """Where a run writing ``out`` keeps its checkpoint while it runs."""
    out = Path(out)
    return out.with_name(out.name + ".checkpoint")


def final_state_path(out) -> Path:
    """Where a finished run keeps its final state, when asked to (a checkpoint at its
    end time, from which a larger end time extends the run)."""
    out = Path(out)
    return out.with_name(out.name + ".final.checkpoint")


def save_checkpoint(path, world, recorder, meta) -> Path:
    payload = pickle.dumps({"format": FORMAT, "world": world, "recorder": recorder,
                            "meta": meta}, protocol=pickle.HIGHEST_PROTOCOL)
    header = f"format {FORMAT} bytes {len(payload)} sha256 {hashlib.sha256(payload).hexdigest()}\n"
    try:
        with atomic_target(path) as tmp, open(tmp, "wb") as fh:
            fh.write(MAGIC + header.encode("ascii") + payload)
    except OSError as err:  # disk full, quota: the temporary file is gone, the old one stays
        raise WriteError(path, f"{err.strerror or err}") from err
    return Path(path)


def _payload(path, data: bytes) -> bytes:
    """The pickle inside ``data``, once its header, format, length and checksum agree."""
    if not data.startswith(MAGIC):
        raise CheckpointError(path, "is empty" if not data else
                              "does not start with the checkpoint header")
    line, sep, payload = data[len(MAGIC):].partition(b"\n")
    fields = line.decode("ascii", "replace").split()
    if not sep or len(fields) != 6 or fields[0::2] != ["format", "bytes", "sha256"]:
        raise CheckpointError(path, "has a damaged header")
    if fields[1] != str(FORMAT):
        raise CheckpointError(path, f"has format {fields[1]}, expected {FORMAT}")
    if str(len(payload)) != fields[3]:
        raise CheckpointError(path, f"holds {len(payload)} of {fields[3]} bytes (truncated)")
    if hashlib.sha256(payload).hexdigest() != fields[5]:
        raise CheckpointError(path, "fails its checksum (damaged)")
    return payload


def load_checkpoint(path):
    """``(world, recorder, meta)`` from a checkpoint; :class:`CheckpointError` for a file
    that is not a complete checkpoint of this format."""
    with open(path, "rb") as fh:
        state = _Unpickler(io.BytesIO(_payload(path, fh.read()))).load()
    return state["world"], state["recorder"], state["meta"]
