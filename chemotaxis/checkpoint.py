"""Checkpoints: the full state of a run, saved so that it can be continued exactly.

A checkpoint pickles the world (gels, chemistries, solution grid, occupancy,
budget, clock) together with the recorder (everything recorded so far) and a
small dictionary of run metadata.  Every quantity the stepping reads is in that
state (the power iteration of the mechanical limit uses a fixed seed; limits are
re-estimated on a step-count schedule), so a run continued from a checkpoint is
bit-identical to one that never stopped; the tests check it.  Files are written
to a temporary name and renamed, like the run output.  Pickles are for this
package version only: they are working files, not an archive format.
"""

from __future__ import annotations

import pickle
from pathlib import Path

from chemotaxis.output import atomic_target

FORMAT = 2
"""Raised whenever a pickled class changes its attributes (2: the solution grid's per-face
wall loss became a property), so an older checkpoint is refused with a clear error."""


def checkpoint_path(out) -> Path:
    out = Path(out)
    return out.with_name(out.name + ".checkpoint")


def save_checkpoint(path, world, recorder, meta) -> Path:
    with atomic_target(path) as tmp, open(tmp, "wb") as fh:
        pickle.dump({"format": FORMAT, "world": world, "recorder": recorder, "meta": meta},
                    fh, protocol=pickle.HIGHEST_PROTOCOL)
    return Path(path)


def load_checkpoint(path):
    with open(path, "rb") as fh:
        state = pickle.load(fh)
    if state.get("format") != FORMAT:
        raise ValueError(f"checkpoint {path} has format {state.get('format')}, expected {FORMAT}")
    return state["world"], state["recorder"], state["meta"]
