"""The size of a run's output, estimated before the first step, against the free space.

A run that computes for ten hours and then finds the disk full loses the ten hours, so
:func:`check_room` refuses, as bad input, a run whose estimated output exceeds the free
space of the output's file system.  The estimate records the model once into a scratch
recorder (one record, one snapshot, one movie frame, as the run's recorder would take
them), measures the bytes of each, and multiplies by the counts the run's schedule
gives; the netCDF layout adds a fixed overhead per file and group.  Measured on
shipped scenes the files come out at 0.9-1 times the estimate (a file of a few tens
of kB, mostly overhead, at half of it).  It counts the output file
only (a checkpoint, with ``--checkpoint-every``, needs room of its own).
"""

from __future__ import annotations

import math
import shutil

from experiments.output_path import nearest_existing
from gel_errors import ParameterError

OVERHEAD_BYTES = 40_000
"""netCDF/HDF5 headers and attributes of a file (20-35 kB measured), rounded up."""
GROUP_OVERHEAD_BYTES = 20_000
"""The same for each netCDF group (snapshots, frames: about 10 kB measured), rounded up."""


def _bytes_by_dimension(datasets, dimension: str) -> tuple[float, float]:
    """(bytes per entry along ``dimension``, bytes of everything without it)."""
    per_entry, fixed = 0.0, 0.0
    for ds in datasets:
        for var in list(ds.data_vars.values()) + list(ds.coords.values()):
            if dimension in var.dims:
                per_entry += var.nbytes / max(var.sizes[dimension], 1)
            elif not any(d in var.dims for d in ("time", "snap_time", "frame_time")):
                fixed += var.nbytes
    return per_entry, fixed


def record_counts(run: dict, dt: float, t_end: float, record_steps: int) -> dict:
    """How many records, snapshots and frames a run from t = 0 to ``t_end`` keeps."""
    steps = int(round(t_end / dt))
    records = steps // record_steps + 1 + (steps % record_steps != 0)
    counts = {"time": records}
    if run.get("snapshot_every"):
        counts["snap_time"] = min(records, math.floor(t_end / run["snapshot_every"]) + 1)
    if run.get("frame_every"):
        counts["frame_time"] = min(records, math.floor(t_end / run["frame_every"]) + 1)
    return counts


def estimate_bytes(model, make_recorder, counts: dict) -> int:
    """Estimated size of the output of ``model``; ``make_recorder()`` builds a recorder
    like the run's (it records the model once and is thrown away)."""
    model.ensure_geometry()
    scratch = make_recorder()
    scratch(model)
    root, groups = scratch.datasets({})
    datasets = [root] + list(groups.values())
    total = OVERHEAD_BYTES + GROUP_OVERHEAD_BYTES * len(groups)
    for dimension, count in counts.items():
        per_entry, _ = _bytes_by_dimension(datasets, dimension)
        total += per_entry * count
    return int(total + _bytes_by_dimension(datasets, "none")[1])


def free_bytes(out) -> int:
    """Free bytes for this process on the file system that will hold ``out``."""
    return shutil.disk_usage(nearest_existing(out.parent)).free


def check_room(out, estimate: int) -> None:
    """Refuse (``--out``) an output whose estimate exceeds the free space."""
    free = free_bytes(out)
    if estimate > free:
        raise ParameterError("--out", str(out), f"a file system with room for the output: "
                             f"about {estimate / 1e6:.3g} MB estimated, {free / 1e6:.3g} MB "
                             f"free (fewer records: run.record_every, run.snapshot_every, "
                             f"run.frame_every; or pass --no-space-check to skip the check)")
