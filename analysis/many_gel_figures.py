"""Figures of rows and colonies that a reader sets beside the review's: the cluster sizes of
every replica against time in one figure, and top views of one replica's gels over the
floor's u at early, middle and late times.

* :func:`plot_cluster_timeline` draws, from the N-gel rule's windows
  (:func:`analysis.many_gels.classify_clusters`), the largest cluster and the number of
  clusters of two or more gels against the window's end: one thin line per replica, their
  mean in black.  The review's row ends in one cluster of eight; its colony in clusters of
  four.
* :func:`plot_top_views` draws, from a replica's ``snapshots`` group (``run.snapshot_every``),
  u in the grid's lowest cell layer and every gel's top faces coloured by v (the oxidised
  catalyst, as the review's top views are), at the snapshot times nearest the first, the
  middle and the last (or the times asked for).

Reads datasets only.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from analysis.plots import save_figure
from gel_errors import ParameterError

#: local nodes of an element's top (z+) face, counter-clockwise from above
TOP_FACE = (4, 5, 7, 6)
#: the variable the gels' faces are coloured by
FACE_VARIABLE = "element_v"


def _finish(fig, path):
    if path is not None:
        save_figure(fig, path, dpi=120)
    return fig


def _new_figure(size):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def timeline_arrays(results):
    """(window ends, largest[replica, end], clusters[replica, end]) of N-gel results, NaN
    where a replica has no window ending there."""
    ends = sorted({round(w.t_end, 6) for r in results for w in r.windows})
    largest = np.full((len(results), len(ends)), np.nan)
    count = np.full_like(largest, np.nan)
    column = {e: j for j, e in enumerate(ends)}
    for i, r in enumerate(results):
        for w in r.windows:
            j = column[round(w.t_end, 6)]
            largest[i, j] = w.largest
            count[i, j] = w.n_clusters
    return np.asarray(ends), largest, count


def plot_cluster_timeline(results, path=None, title: str | None = None):
    """The largest cluster and the number of clusters (two or more gels) of every replica
    against time, with their mean over the replicas that reach each window."""
    results = list(results)
    if not results:
        raise ParameterError("results", "[]", "at least one replica read by the N-gel rule")
    ends, largest, count = timeline_arrays(results)
    fig = _new_figure((9.0, 3.8))
    axes = fig.subplots(1, 2)
    for ax, values, label in ((axes[0], largest, "largest cluster (gels)"),
                              (axes[1], count, "clusters of >= 2 gels")):
        for i, r in enumerate(results):
            # a small offset per replica keeps equal integer lines apart
            jitter = 0.06 * (i - 0.5 * (len(results) - 1)) / max(1, len(results))
            ax.plot(ends, values[i] + jitter, lw=0.9, alpha=0.6, label=r.label)
        with np.errstate(invalid="ignore"):
            counted = np.isfinite(values).sum(axis=0)
            mean = np.where(counted > 0, np.nansum(values, axis=0) / np.maximum(counted, 1), np.nan)
        ax.plot(ends, mean, color="k", lw=2.2, label="mean")
        ax.set_xlabel("window end t [T0]")
        ax.set_ylabel(label)
    n = results[0].n_gels
    axes[0].set_ylim(-0.3, n + 0.5)
    axes[1].set_ylim(-0.3, n // 2 + 0.5)
    axes[0].axhline(results[0].n_gels, color="0.6", ls=":", lw=1)
    if len(results) <= 16:
        axes[1].legend(fontsize=6, ncol=2, loc="upper right")
    fig.suptitle(title or f"clusters against time, {len(results)} replica(s) of "
                 f"{results[0].n_gels} gels")
    return _finish(fig, path)


#: the dimensions of the node positions of one replica of several gels
NODE_DIMS = ("snap_time", "gel", "node", "axis")
#: what the snapshots must hold for a top view
TOP_VIEW_VARIABLES = ("node_positions", "element_nodes", "element_centroid_lattice", FACE_VARIABLE,
                      "solution_u", "snap_time")


def has_gel_snapshots(source) -> bool:
    """Whether ``source`` (a replica file; a dataset of one seed is never) has snapshots with
    everything :func:`plot_top_views` draws."""
    if isinstance(source, xr.Dataset):
        return (all(name in source.variables for name in TOP_VIEW_VARIABLES)
                and source["node_positions"].dims == NODE_DIMS)
    try:
        import netCDF4  # noqa: PLC0415 - only to look inside the group
        with netCDF4.Dataset(Path(source)) as nc:
            group = nc.groups.get("snapshots")
            return (group is not None
                    and all(name in group.variables for name in TOP_VIEW_VARIABLES)
                    and group.variables["node_positions"].dimensions == NODE_DIMS)
    except OSError:
        return False


def _open_snapshots(source, h=None) -> tuple[xr.Dataset, float]:
    """The snapshots group and the grid's cell side (the run's ``grid_h``, else ``h``, else 1)."""
    if isinstance(source, xr.Dataset):
        return source, float(h or source.attrs.get("grid_h", 1.0))
    try:
        snap = xr.open_dataset(Path(source), group="snapshots").load()
        with xr.open_dataset(Path(source)) as run:
            side = run.attrs.get("grid_h", 1.0)
    except (OSError, KeyError, ValueError) as error:
        raise ParameterError("source", str(source),
                             "a replica file with a 'snapshots' group (run.snapshot_every)") from error
    return snap, float(h or side)


def snapshot_indices(snap_times, times=None) -> list[int]:
    """Indices of the snapshots nearest ``times`` (default: the first, the middle and the
    last snapshot), without repeats."""
    snap_times = np.asarray(snap_times, dtype=float)
    if snap_times.size == 0:
        raise ParameterError("snapshots", "none", "at least one snapshot")
    if times is None:
        picks = [0, snap_times.size // 2, snap_times.size - 1]
    else:
        picks = [int(np.argmin(np.abs(snap_times - float(t)))) for t in times]
    return list(dict.fromkeys(picks))


def top_faces(snap: xr.Dataset, k: int):
    """(polygons[n, 4, 2], values[n]) of every gel's top faces at snapshot ``k``: the z+
    faces of each gel's uppermost element layer, and their elements' v."""
    polys, values = [], []
    nodes_all = snap["element_nodes"].values.astype(int)
    lattice_all = snap["element_centroid_lattice"].values.astype(int)
    pos_all = snap["node_positions"].values[k]
    v_all = snap[FACE_VARIABLE].values[k]
    for g in range(pos_all.shape[0]):
        nodes, lattice = nodes_all[g], lattice_all[g]
        valid = nodes[:, 0] >= 0                      # -1 pads gels of fewer elements
        top = valid & (lattice[:, 2] == lattice[valid, 2].max())
        polys.append(pos_all[g][nodes[top][:, list(TOP_FACE)], :2])
        values.append(v_all[g][top])
    return np.concatenate(polys), np.concatenate(values)


def plot_top_views(source, path=None, times=None, title: str | None = None, h=None):
    """Top views of all gels over u in the lowest cell layer at three snapshot times (or
    ``times``), one panel each, sharing the colour scales; ``h`` the cell side when the
    source does not record it."""
    from matplotlib.collections import PolyCollection
    snap, h = _open_snapshots(source, h)
    for name in TOP_VIEW_VARIABLES:
        if name not in snap.variables:
            raise ParameterError("source", str(name),
                                 "snapshots with node positions, elements, v and the grid's u "
                                 "(run.snapshot_every with a world scene)")
    if snap["node_positions"].dims != NODE_DIMS:
        raise ParameterError("source", str(snap["node_positions"].dims),
                             f"node positions of one replica of several gels, dims {NODE_DIMS}")
    t_snap = snap["snap_time"].values
    picks = snapshot_indices(t_snap, times)
    floor = snap["solution_u"].isel(z=0).values[picks]
    faces = [top_faces(snap, k) for k in picks]
    u_max = float(np.nanmax(floor)) or 1.0
    v_max = max(float(np.nanmax(v)) for _, v in faces) or 1.0
    nx, ny = floor.shape[1:]
    extent = (0.0, nx * h, 0.0, ny * h)
    fig = _new_figure((4.2 * len(picks) + 1.2, 4.4))
    axes = np.atleast_1d(fig.subplots(1, len(picks)))
    for ax, k, u, (polys, v) in zip(axes, picks, floor, faces):
        image = ax.imshow(u.T, origin="lower", extent=extent, cmap="Blues", vmin=0.0, vmax=u_max)
        coll = PolyCollection(polys, array=v, cmap="inferno", edgecolors="none")
        coll.set_clim(0.0, v_max)
        ax.add_collection(coll)
        ax.set_xlim(extent[0], extent[1])
        ax.set_ylim(extent[2], extent[3])
        ax.set_aspect("equal")
        ax.set_title(f"t = {float(t_snap[k]):g} T0")
        ax.set_xlabel("x [L0]")
    axes[0].set_ylabel("y [L0]")
    fig.colorbar(image, ax=list(axes), label="u near the floor", fraction=0.025, pad=0.01)
    fig.colorbar(coll, ax=list(axes), label="v in the gels' top faces", fraction=0.025, pad=0.04)
    if title:
        fig.suptitle(title)
    return _finish(fig, path)
