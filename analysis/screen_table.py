"""The regime map of a screen of four-gel ensembles: one row per point (issue 26, item 3).

Each point is an ensemble folder (its replicas as netCDF files).  Per replica, from the
recorded centroids and surface gaps:

* ``R``: the mean distance of the gels' centroids to their common centre (xy), at the start
  and over the last 500 T0;
* the gathering speed ``dR/dt``, fitted over the first 1000 T0 and over the whole run;
* the ring's state in the last window (:func:`analysis.ring_timeline.ring_state`: ``P``
  touching and turning, ``S`` touching and still, ``r`` turning apart, ``.`` neither);
* a closed contact assembly: every neighbour pair of the ring closer than 0.5 L0 in at
  least half of the records of the last window (the rule of issue 26, kept beside the next);
* the assembly rule for breathing gels (issue 29, :mod:`analysis.assembly`, its own windows:
  cycles of the last 1000 T0, the turn over the last 2000 T0): ``P`` pinwheel, ``S`` still,
  ``u`` assembled but unsteady, ``n`` not assembled; with the worst neighbour pair's fraction
  of cycles touched and its closest approach per cycle (mean over the cycles);
* the cost: wall seconds per 1000 T0 of one replica (the run's ``wall_time_s``).

:func:`table` makes the Markdown table (means over the point's replicas, states and
assemblies counted) from per-point summaries (the rows of :func:`point_rows`), and
:func:`plot` draws R against time, one panel per point.  A point is an ensemble folder:
its replicas are the files its ``manifest.json`` marks done (a failed replica's partial
file is no result), or every ``*.nc`` file of a folder without a manifest (a compacted
copy).  Reads datasets only; ``chemotaxis table screen`` and ``chemotaxis screen``
print and draw these.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import xarray as xr

from analysis.assembly import classify_assembly
from analysis.ring import ring_neighbours
from analysis.ring_timeline import ring_state

CLOSED_GAP = 0.5       # L0: a pair this close touches in a closed assembly
CLOSED_FRACTION = 0.5  # of the last window's records


def radius(ds):
    c = np.asarray(ds["centroid"].transpose("time", "gel", "axis").values[:, :, :2], dtype=float)
    return np.linalg.norm(c - c.mean(axis=1, keepdims=True), axis=2).mean(axis=1)


def closed_assembly(ds, window):
    """True when every neighbour pair is within CLOSED_GAP in CLOSED_FRACTION of the last
    ``window`` T0's records."""
    t = ds["time"].values
    late = t >= t[-1] - window
    gap = np.asarray(ds["surface_gap"].transpose("time", "gel", "gel_other").values[late],
                     dtype=float)
    for i, j in ring_neighbours(ds):
        pair = np.fmin(gap[:, i, j], gap[:, j, i])
        if np.mean(pair < CLOSED_GAP) < CLOSED_FRACTION:
            return False
    return True


def replica_row(ds, window):
    t = ds["time"].values.astype(float)
    r = radius(ds)
    early = t <= t[0] + 1000.0
    last = t >= t[-1] - 500.0
    wall = float(ds.attrs.get("wall_time_s", np.nan))
    rule = classify_assembly(ds)
    return {"rule": rule.letter, "cycle_touch": rule.cycle_touch,
            "worst_approach": rule.worst_approach, "n_cycles": rule.n_cycles,
            "R0": float(r[0]), "R_end": float(r[last].mean()),
            "speed_early": float(np.polyfit(t[early], r[early], 1)[0]),
            "speed_all": float(np.polyfit(t, r, 1)[0]),
            "state": ring_state(ds.sel(time=slice(t[-1] - window, None))),
            "closed": closed_assembly(ds, window),
            "wall_per_1000": 1000.0 * wall / float(t[-1] - t[0]),
            "t_end": float(t[-1])}


def replica_files(folder) -> list[Path]:
    """The replica files of an ensemble folder: those its manifest marks done, in seed
    order; every ``*.nc`` file (sorted) of a folder without a manifest."""
    folder = Path(folder)
    manifest = folder / "manifest.json"
    if not manifest.is_file():
        return sorted(folder.glob("*.nc"))
    seeds = json.loads(manifest.read_text()).get("seeds", {})
    files = [folder / seeds[k]["file"] for k in sorted(seeds, key=int)
             if seeds[k].get("state") == "done"]
    return [f for f in files if f.is_file()]


def _files(point) -> list[Path]:
    """A folder's replica files, or the given list of files."""
    if isinstance(point, (str, Path)):
        return replica_files(point)
    return [Path(f) for f in point]


def point_rows(point, window):
    """One :func:`replica_row` per replica of ``point`` (a folder, or a list of files)."""
    rows = []
    for f in _files(point):
        with xr.open_dataset(f) as ds:
            rows.append(replica_row(ds.load(), window))
    return rows


def table(points, window=None):
    """The Markdown table of ``points``, a list of ``(name, rows)`` with the rows of
    :func:`point_rows` (``window`` is the rows' own; kept for the callers)."""
    lines = ["| point | replicas | T0 | R start -> last 500 T0 [L0] | dR/dt first 1000 T0 | "
             "dR/dt whole run [L0/T0] | last-window states | closed assemblies | "
             "breathing rule (issue 29) | pairs touching, share of cycles (worst pair) | "
             "worst pair's closest approach per cycle [L0] | wall s per 1000 T0 per replica |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, rows in points:
        if not rows:
            lines.append(f"| {name} | 0 | | | | | | | | | | |")
            continue

        def mean(key):
            return float(np.mean([r[key] for r in rows]))
        states = "".join(r["state"] for r in rows)
        rules = "".join(r["rule"] for r in rows)
        touched = " ".join(f"{r['cycle_touch']:.2f}" for r in rows)
        approach = " ".join(f"{r['worst_approach']:.2f}" for r in rows)
        lines.append(f"| {name} | {len(rows)} | {min(r['t_end'] for r in rows):.0f} | "
                     f"{mean('R0'):.2f} -> {mean('R_end'):.2f} | {mean('speed_early'):+.1e} | "
                     f"{mean('speed_all'):+.1e} | {states} | "
                     f"{sum(r['closed'] for r in rows)} | {rules} | {touched} | {approach} | "
                     f"{mean('wall_per_1000'):.0f} |")
    return "\n".join(lines)


def plot(points, path):
    """R against time, one panel per point: ``points`` is a list of folders, or of
    ``(title, folder or list of files)``."""
    from matplotlib.figure import Figure
    points = [(Path(p).name, p) if isinstance(p, (str, Path)) else p for p in points]
    fig = Figure(figsize=(2.6 * len(points), 2.6))
    axes = fig.subplots(1, len(points), squeeze=False)[0]
    for ax, (title, point) in zip(axes, points):
        for f in _files(point):
            with xr.open_dataset(f) as ds:
                ax.plot(ds["time"].values, radius(ds.load()), lw=0.8)
        ax.set_title(title, fontsize=8)
        ax.set_xlabel("t [T0]", fontsize=8)
    axes[0].set_ylabel("R [L0]", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
