"""Figures of runs and ensembles, drawn with matplotlib's object API on the Agg canvas.

Every function returns a :class:`matplotlib.figure.Figure` and, given ``path``, also
saves it there (PNG, or any format matplotlib infers from the suffix).  pyplot is not
used, so nothing here changes the global backend or leaks open figures; in a Jupyter
notebook the returned figure displays as usual.

* :func:`plot_trajectories`: centroid paths on the floor (x-y), start and end marked.
* :func:`plot_rotation_angle`: Theta(t) of the assembly.
* :func:`plot_v`: v(t) (or another per-gel variable) of each gel over the last
  ``LAST_PERIODS`` = 5 periods at the measured frequency (the whole run of a long
  trace is a solid block).
* :func:`plot_frequency_time`, :func:`plot_phase_time`: each gel's frequency, and its
  phase behind gel 0, against time in sliding windows (:mod:`analysis.sliding`).
* :func:`plot_outcomes`: outcome fractions with Wilson error bars.
* :func:`plot_frequency_histogram`: replica frequencies, pinwheels against
  non-rotating assemblies.
* :func:`plot_floor_snapshot`: u near the floor with gel outlines, if the dataset (or
  a group of the file) holds ``snapshot_u_floor(snap_time, x, y)``; None otherwise.
* :func:`plot_top_view`: a lone gel's top layer coloured by phi (or another field).
* :func:`plot_homeostat`: tip height against T and both against time (thermal gel).

Knows nothing about simulations: reads datasets only.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from analysis.dataset import require_replica, times, xy_positions
from analysis.outcomes import OUTCOMES
from analysis.rotation import rotation_angle
from analysis.sliding import LAST_PERIODS, last_periods, sliding_oscillation

SNAPSHOT_VARIABLE = "snapshot_u_floor"


def _figure(figsize=(6.0, 4.5)) -> tuple[Figure, object]:
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.add_subplot()


def _finish(fig: Figure, path) -> Figure:
    if path is not None:
        save_figure(fig, path, dpi=120)
    return fig


def save_figure(fig, path, dpi: int = 110) -> Path:
    """Write ``fig`` to ``path``, making its folder; return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    return path


def plot_trajectories(ds: xr.Dataset, path=None, title: str | None = None) -> Figure:
    """Paths of the gels' centroids on the floor (L0), circle at start, square at end."""
    ds = require_replica(ds)
    xy = xy_positions(ds)
    fig, ax = _figure()
    for j, gel in enumerate(ds["gel"].values):
        line, = ax.plot(xy[:, j, 0], xy[:, j, 1], lw=1.2, label=f"gel {gel}")
        ax.plot(xy[0, j, 0], xy[0, j, 1], "o", color=line.get_color(), ms=5)
        ax.plot(xy[-1, j, 0], xy[-1, j, 1], "s", color=line.get_color(), ms=6)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [L0]")
    ax.set_ylabel("y [L0]")
    ax.set_title(title or "trajectories on the floor (o start, \u25a0 end)")
    if xy.shape[1] <= 16:
        ax.legend(fontsize="small", ncols=2)
    return _finish(fig, path)


def plot_rotation_angle(ds: xr.Dataset, path=None, gels=None, title: str | None = None) -> Figure:
    """Theta(t) of the assembly (rad, + counter-clockwise)."""
    theta = rotation_angle(ds, gels)
    fig, ax = _figure()
    ax.plot(theta["time"].values, theta.values, lw=1.4)
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("time [T0]")
    ax.set_ylabel("\u0398 [rad]")
    ax.set_title(title or "rotation angle of the assembly")
    return _finish(fig, path)


def plot_v(ds: xr.Dataset, path=None, variable: str = "mean_v", title: str | None = None,
           periods: float | None = LAST_PERIODS) -> Figure:
    """``variable`` (default mean v) of each gel against time, over the last ``periods``
    periods at the measured frequency (the whole run if ``periods`` is None or the gels
    do not oscillate)."""
    ds = require_replica(ds, ("centroid", variable))
    time = times(ds)
    shown = np.ones(time.size, dtype=bool)
    label = f"{variable} per gel"
    if periods is not None:
        t_from, freq = last_periods(ds, periods, variable)
        shown = time >= t_from
        if np.isfinite(freq) and t_from > time[0]:
            label = f"{variable} per gel, last {periods:g} periods (f = {freq:.4g} / T0)"
    values = ds[variable].transpose("time", "gel").values[shown]
    fig, ax = _figure((7.0, 4.0))
    for j, gel in enumerate(ds["gel"].values):
        ax.plot(time[shown], values[:, j], lw=1.0, label=f"gel {gel}")
    ax.set_xlabel("time [T0]")
    ax.set_ylabel(variable)
    ax.set_title(title or label)
    if values.shape[1] <= 16:
        ax.legend(fontsize="small", ncols=2)
    return _finish(fig, path)


def _sliding_figure(sliding: xr.Dataset, name: str, ylabel: str, title: str, style):
    fig, ax = _figure((7.0, 4.0))
    t = sliding["window_time"].values
    values = sliding[name].transpose("window_time", "gel").values
    for j, gel in enumerate(sliding["gel"].values):
        ax.plot(t, values[:, j], style, ms=3, lw=1.0, label=f"gel {gel}")
    ax.set_xlabel("time [T0] (window centre)")
    ax.set_ylabel(ylabel)
    ax.set_title(f"{title} (windows of {sliding.attrs['window']:.4g} T0)")
    if values.shape[1] <= 16:
        ax.legend(fontsize="small", ncols=2)
    return fig, ax


def plot_frequency_time(ds: xr.Dataset, path=None, sliding: xr.Dataset | None = None,
                        title: str | None = None) -> Figure:
    """Each gel's frequency (1/T0) against time in sliding windows."""
    sliding = sliding_oscillation(ds) if sliding is None else sliding
    fig, _ = _sliding_figure(sliding, "frequency", "frequency [1/T0]",
                             title or "frequency per gel", ".-")
    return _finish(fig, path)


def plot_phase_time(ds: xr.Dataset, path=None, sliding: xr.Dataset | None = None,
                    title: str | None = None) -> Figure:
    """Each gel's phase behind the reference gel (rad, + fires later) against time."""
    sliding = sliding_oscillation(ds) if sliding is None else sliding
    ref = sliding["phase"].attrs.get("reference_gel", 0)
    fig, ax = _sliding_figure(sliding, "phase", f"phase behind gel {ref} [rad]",
                              title or f"phase difference against gel {ref}", ".")
    ax.set_ylim(-np.pi, np.pi)
    ax.set_yticks([-np.pi, -np.pi / 2, 0, np.pi / 2, np.pi],
                  ["-\u03c0", "-\u03c0/2", "0", "\u03c0/2", "\u03c0"])
    return _finish(fig, path)


def plot_outcomes(table: xr.Dataset, path=None, title: str | None = None) -> Figure:
    """Bars of outcome fractions with Wilson intervals from :func:`analysis.statistics.outcome_table`."""
    names = [str(n) for n in table["outcome"].values]
    fraction = np.nan_to_num(table["fraction"].values.astype(float))
    low = np.nan_to_num(table["ci_low"].values.astype(float))
    high = np.nan_to_num(table["ci_high"].values.astype(float))
    fig, ax = _figure()
    x = np.arange(len(names))
    ax.bar(x, fraction, color="#4c72b0")
    ax.errorbar(x, fraction, yerr=[np.clip(fraction - low, 0, None), np.clip(high - fraction, 0, None)],
                fmt="none", ecolor="k", capsize=4)
    counts = [int(c) for c in table["count"].values]
    ax.set_xticks(x, [f"{n.replace('_', chr(10))}\n({c})" for n, c in zip(names, counts)])
    ax.set_ylim(0, 1)
    ax.set_ylabel("fraction of replicas")
    level = int(round(100 * float(table.attrs.get("confidence", 0.95))))
    ax.set_title(title or f"outcomes of {table.attrs.get('n_replicas', '?')} replicas "
                          f"(Wilson {level} %)")
    return _finish(fig, path)


def plot_frequency_histogram(outcomes, path=None, bins: int | None = None,
                             title: str | None = None) -> Figure:
    """Histogram of replica mean frequencies (1/T0), one colour per outcome."""
    fig, ax = _figure()
    groups = {name: [o.frequency for o in outcomes
                     if o.outcome == name and np.isfinite(o.frequency)] for name in OUTCOMES}
    everything = [f for v in groups.values() for f in v]
    if everything:
        edges = np.histogram_bin_edges(everything, bins=bins or max(5, min(30, len(everything))))
        if edges[0] == edges[-1]:
            edges = np.array([edges[0] * 0.99, edges[0] * 1.01]) if edges[0] else np.array([-1, 1])
        for name, values in groups.items():
            if values:
                ax.hist(values, bins=edges, alpha=0.6, label=f"{name} (n={len(values)})")
        ax.legend(fontsize="small")
    else:
        ax.text(0.5, 0.5, "no oscillating replicas", ha="center", va="center", transform=ax.transAxes)
    ax.set_xlabel("mean oscillation frequency [1/T0]")
    ax.set_ylabel("replicas")
    ax.set_title(title or "oscillation frequency")
    return _finish(fig, path)


def _find_snapshot(source) -> xr.Dataset | None:
    """The dataset (root or a netCDF group) holding ``snapshot_u_floor``, or None."""
    if isinstance(source, xr.Dataset):
        if SNAPSHOT_VARIABLE in source.variables:
            return source
        path = source.encoding.get("source")
        if path is None:
            return None
        source = path
    path = Path(source)
    if not path.is_file():
        return None
    try:
        import netCDF4  # noqa: PLC0415 - only to list the groups of a file
        with netCDF4.Dataset(path) as nc:
            stack = [nc]
            found = None
            while stack and found is None:
                group = stack.pop()
                if SNAPSHOT_VARIABLE in group.variables:
                    found = group.path
                stack.extend(group.groups.values())
    except OSError:
        return None
    if found is None:
        return None
    return xr.open_dataset(path, group=None if found == "/" else found).load()


def plot_floor_snapshot(source, path=None, snap_index: int = -1, run: xr.Dataset | None = None,
                        gel_size=None, title: str | None = None) -> Figure | None:
    """u near the floor at one snapshot, with each gel's outline (a square of its
    half-width turned by its orientation, at the record nearest the snapshot time).

    ``source`` is a dataset or a path; ``run`` the dataset with centroids when
    ``source`` is only the snapshot group.  Returns None (draws nothing) if no
    ``snapshot_u_floor`` is found.
    """
    snap = _find_snapshot(source)
    if snap is None:
        return None
    if run is None:
        run = source if isinstance(source, xr.Dataset) else None
        if run is None or "centroid" not in run.variables:
            try:
                run = xr.open_dataset(source).load()
            except (OSError, ValueError, TypeError):
                run = None
    field = snap[SNAPSHOT_VARIABLE]
    time_dim = field.dims[0]
    frame = field.isel({time_dim: snap_index})
    dims = list(frame.dims)
    xs = frame[dims[0]].values if dims[0] in frame.coords else np.arange(frame.shape[0])
    ys = frame[dims[1]].values if dims[1] in frame.coords else np.arange(frame.shape[1])
    fig, ax = _figure()
    mesh = ax.pcolormesh(xs, ys, np.asarray(frame.values, dtype=float).T, shading="auto", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label="u near the floor")
    snap_time = float(frame[time_dim].values) if time_dim in frame.coords else None
    if run is not None and "centroid" in run.variables and "seed" not in run.dims:
        run = require_replica(run)
        t = times(run)
        k = int(np.argmin(np.abs(t - snap_time))) if snap_time is not None else len(t) - 1
        xy = xy_positions(run)[k]
        if gel_size is not None:
            half = np.broadcast_to(np.asarray(gel_size, dtype=float), (xy.shape[0],))
        elif "volume" in run.variables:
            half = 0.5 * np.cbrt(run["volume"].transpose("time", "gel").values[k])
        else:
            half = np.full(xy.shape[0], np.nan)
        angle = (run["orientation"].transpose("time", "gel").values[k]
                 if "orientation" in run.variables else np.zeros(xy.shape[0]))
        square = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float)
        for j in range(xy.shape[0]):
            if not np.isfinite(half[j]):
                continue
            c, s = np.cos(angle[j]), np.sin(angle[j])
            corners = xy[j] + half[j] * square @ np.array([[c, s], [-s, c]])
            ax.add_patch(Polygon(corners, closed=True, fill=False, ec="w", lw=1.5))
    ax.set_aspect("equal")
    ax.set_xlabel("x [L0]")
    ax.set_ylabel("y [L0]")
    label = f" at t = {snap_time:.4g} T0" if snap_time is not None else ""
    ax.set_title(title or f"u near the floor{label}")
    return _finish(fig, path)


#: Local nodes of the top (z+) face of a hexahedral element, counter-clockwise from above.
_TOP_FACE = (4, 5, 7, 6)


def plot_top_view(source, path=None, snap_index: int = -1, variable: str = "element_phi",
                  title: str | None = None, gel: int = 0) -> Figure:
    """Coloured top view of one gel (the review's Figs. 2-3 for a lone gel): the top faces
    of the uppermost element layer, coloured by ``variable`` (phi by default).

    ``source`` is a run file or its ``snapshots`` group (needs ``node_positions``,
    ``element_nodes``, ``element_centroid_lattice`` and the variable); ``gel`` picks
    the gel of a run of several.
    """
    from matplotlib.collections import PolyCollection
    snap = xr.open_dataset(source, group="snapshots") if isinstance(source, (str, Path)) else source
    for name in ("node_positions", "element_nodes", "element_centroid_lattice", variable):
        if name not in snap:
            raise ValueError(f"snapshots have no {name!r}: run with run.snapshot_every set")
    if "gel" in snap.dims:
        snap = snap.isel(gel=gel)
    pos = snap["node_positions"].values[snap_index]
    nodes = snap["element_nodes"].values.astype(int)
    lattice = snap["element_centroid_lattice"].values.astype(int)
    top = (lattice[:, 2] == lattice[:, 2].max()) & (nodes[:, 0] >= 0)  # -1: padding
    polys = pos[nodes[top][:, list(_TOP_FACE)], :2]
    values = snap[variable].values[snap_index][top]
    fig, ax = _figure((6.0, 5.0))
    coll = PolyCollection(polys, array=values, cmap="viridis", edgecolors="none")
    ax.add_collection(coll)
    ax.autoscale_view()
    ax.set_aspect("equal")
    ax.set_xlabel("x [L0]")
    ax.set_ylabel("y [L0]")
    fig.colorbar(coll, ax=ax, label=variable.replace("element_", ""))
    t = float(snap["snap_time"].values[snap_index])
    ax.set_title(title or f"top view at t = {t:g} T0")
    return _finish(fig, path)


def plot_homeostat(ds: xr.Dataset, path=None, title: str | None = None) -> Figure:
    """The homeostat's cycle (the review's Fig. 4b-d) from a thermal-gel run.

    Left: tip height against T, heating (T rising) and cooling records in two
    colours, the interface plane as a line and the start marked.  Right: tip height
    and T against time on twin axes, with the plane.
    """
    from analysis.homeostat import interface_height, series
    t, temp, z = series(ds)
    level = interface_height(ds)
    fig = Figure(figsize=(11.0, 4.2), layout="constrained")
    FigureCanvasAgg(fig)
    ax, bx = fig.subplots(1, 2)
    heating = np.r_[np.diff(temp) > 0, False]
    ax.plot(temp, z, color="0.8", lw=0.8)
    ax.plot(np.where(heating, temp, np.nan), np.where(heating, z, np.nan), ".", ms=2,
            color="tab:red", label="T rising (tips heat)")
    ax.plot(np.where(~heating, temp, np.nan), np.where(~heating, z, np.nan), ".", ms=2,
            color="tab:blue", label="T falling")
    ax.plot(temp[0], z[0], "ko", ms=5, label="start")
    ax.axhline(level, color="tab:green", lw=1.0, label="interface")
    ax.set_xlabel("T [K]")
    ax.set_ylabel("tip height [L0]")
    ax.legend(fontsize="small")
    ax.set_title("tip height against temperature")
    bx.plot(t, z, color="k", lw=1.0, label="tip height")
    bx.axhline(level, color="tab:green", lw=1.0)
    bx.set_xlabel("time [T0]")
    bx.set_ylabel("tip height [L0]")
    cx = bx.twinx()
    cx.plot(t, temp, color="tab:red", lw=1.0, label="T")
    cx.set_ylabel("T [K]", color="tab:red")
    bx.set_title("tip height (black) and T (red) against time")
    if title:
        fig.suptitle(title)
    return _finish(fig, path)
