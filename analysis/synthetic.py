"""Synthetic run datasets with the documented layout, for tests, notebooks and demos.

Builds what a run records (``centroid``, ``orientation``, ``mean_u``, ``mean_v``,
``mean_phi``, ``volume`` over ``time`` and ``gel``; ``time_scale_s`` and
``length_scale_m``) from prescribed motions and oscillations, so the analysis can be
checked against known answers: a rigid rotation at a set rate, oscillations at a set
frequency and phase lag, a set layout of clusters, a still assembly.  Nothing here is
a simulation.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

#: a 10 x 10 x 10 element gel: width 10 L0
GEL_WIDTH = 10.0
#: gap between neighbouring gels of a synthetic assembly (L0)
GAP = 0.5


def bz_like_wave(phase):
    """A periodic, relaxation-shaped v(phase) between about 0.05 and 0.3 (period 2 pi)."""
    phase = np.asarray(phase, dtype=float)
    return 0.17 + 0.1 * np.sin(phase) + 0.035 * np.sin(2 * phase) + 0.012 * np.sin(3 * phase)


def cube_gaps(centroid, gel_width: float = GEL_WIDTH) -> np.ndarray:
    """``surface_gap(time, gel, gel_other)`` of axis-aligned cubes of ``gel_width`` centred
    at ``centroid`` (time, gel, 2 or 3): the distance between their boxes, NaN on the diagonal."""
    c = np.asarray(centroid, dtype=float)[..., :2]
    excess = np.maximum(0.0, np.abs(c[:, :, None, :] - c[:, None, :, :]) - gel_width)
    gaps = np.linalg.norm(excess, axis=-1)
    n = c.shape[1]
    gaps[:, np.arange(n), np.arange(n)] = np.nan
    return gaps


def run_dataset(time, centroid, *, orientation=None, mean_v=None, mean_u=None, mean_phi=None,
                volume=None, gel_width: float = GEL_WIDTH, time_scale_s: float = 1.0,
                length_scale_m: float = 40e-6, title: str = "synthetic run",
                surface_gap=None) -> xr.Dataset:
    """A run dataset from arrays: ``centroid`` (time, gel, 3) or (time, gel, 2) (z = width / 2).

    ``surface_gap`` (time, gel, gel_other), or "cubes" for :func:`cube_gaps`, adds the
    recorded gaps the contact rule reads; by default there are none (an older dataset)."""
    time = np.asarray(time, dtype=float)
    centroid = np.asarray(centroid, dtype=float)
    n_time, n_gel = centroid.shape[:2]
    if centroid.shape[2] == 2:
        centroid = np.concatenate([centroid, np.full((n_time, n_gel, 1), 0.5 * gel_width)], axis=2)
    shape = (n_time, n_gel)
    orientation = np.zeros(shape) if orientation is None else np.broadcast_to(orientation, shape)
    mean_v = np.full(shape, 0.17) if mean_v is None else np.broadcast_to(mean_v, shape)
    mean_u = 0.5 * np.asarray(mean_v) if mean_u is None else np.broadcast_to(mean_u, shape)
    mean_phi = np.full(shape, 0.139) if mean_phi is None else np.broadcast_to(mean_phi, shape)
    volume = np.full(shape, gel_width ** 3) if volume is None else np.broadcast_to(volume, shape)
    dims = ("time", "gel")
    ds = xr.Dataset(
        {"centroid": (("time", "gel", "axis"), centroid, {"units": "L0"}),
         "orientation": (dims, np.array(orientation, dtype=float), {"units": "rad"}),
         "mean_u": (dims, np.array(mean_u, dtype=float)),
         "mean_v": (dims, np.array(mean_v, dtype=float)),
         "mean_phi": (dims, np.array(mean_phi, dtype=float)),
         "volume": (dims, np.array(volume, dtype=float), {"units": "L0^3"})},
        coords={"time": ("time", time, {"units": "T0"}), "gel": np.arange(n_gel),
                "axis": ["x", "y", "z"]},
        attrs={"title": title, "time_scale_s": float(time_scale_s),
               "length_scale_m": float(length_scale_m)})
    if surface_gap is not None:
        gaps = cube_gaps(centroid, gel_width) if isinstance(surface_gap, str) else surface_gap
        ds["surface_gap"] = (("time", "gel", "gel_other"), np.asarray(gaps, dtype=float),
                             {"units": "L0"})
    return ds


def square_layout(n_side: int = 2, spacing: float = GEL_WIDTH + GAP, centre=(0.0, 0.0)) -> np.ndarray:
    """Positions (n_side**2, 2) of gels in a square, row by row."""
    k = (np.arange(n_side) - (n_side - 1) / 2.0) * spacing
    xx, yy = np.meshgrid(k, k)
    return np.column_stack([xx.ravel(), yy.ravel()]) + np.asarray(centre, dtype=float)


def rotating_assembly(omega: float = 0.0, *, positions=None, t_end: float = 2000.0,
                      dt: float = 0.5, centre_velocity=(0.0, 0.0), spin: float | None = None,
                      frequency: float = 0.05, phase_lags=None, wrap_orientation: bool = True,
                      **kwargs) -> xr.Dataset:
    """Gels at ``positions`` (default a 2 x 2 square) turning rigidly at ``omega`` (rad/T0)
    about their centre, which moves at ``centre_velocity``; each gel spins at ``spin``
    (default omega, as in a rigid body) and v oscillates at ``frequency`` (1/T0) with
    ``phase_lags`` (rad, gel fires later for positive lag)."""
    positions = square_layout() if positions is None else np.asarray(positions, dtype=float)
    time = np.arange(0.0, t_end + 0.5 * dt, dt)
    centre0 = positions.mean(axis=0)
    offset = positions - centre0
    angle = omega * time[:, None]
    c, s = np.cos(angle), np.sin(angle)
    centre = centre0 + time[:, None] * np.asarray(centre_velocity, dtype=float)
    xy = np.stack([c * offset[:, 0] - s * offset[:, 1], s * offset[:, 0] + c * offset[:, 1]], axis=-1)
    xy = xy + centre[:, None, :]
    spin = omega if spin is None else spin
    orientation = np.broadcast_to(spin * time[:, None], xy.shape[:2]).copy()
    if wrap_orientation:
        orientation = np.mod(orientation + np.pi, 2 * np.pi) - np.pi
    lags = np.zeros(len(positions)) if phase_lags is None else np.asarray(phase_lags, dtype=float)
    mean_v = bz_like_wave(2 * np.pi * frequency * time[:, None] - lags[None, :])
    return run_dataset(time, xy, orientation=orientation, mean_v=mean_v, **kwargs)


def stack_seeds(datasets, seeds=None) -> xr.Dataset:
    """An ensemble dataset: replicas concatenated along a leading ``seed`` dimension."""
    datasets = list(datasets)
    seeds = np.arange(len(datasets)) if seeds is None else np.asarray(seeds)
    combined = xr.concat(datasets, dim=xr.DataArray(seeds, dims="seed", name="seed"),
                         join="outer", combine_attrs="drop_conflicts")
    return combined.transpose("seed", ...)


def square_gaps(centroid, half_width, orientation=None) -> np.ndarray:
    """``surface_gap(time, gel, gel_other)`` of squares (cubes seen from above) of
    ``half_width`` (time, gel) centred at ``centroid`` (time, gel, 2 or 3) and turned by
    ``orientation`` (time, gel; rad, default 0).  Each pair is measured in the frame of its
    mean orientation, where two squares of one orientation are exact: the set of offsets at
    which they overlap is a square of half-width ``h_i + h_j``, so the gap is the distance
    of the centre offset from it.  Diagonal neighbours of a packed square come out
    ``sqrt 2`` times the side gap apart, corner to corner, as cubes do.  NaN on the diagonal."""
    c = np.asarray(centroid, dtype=float)[..., :2]
    h = np.broadcast_to(np.asarray(half_width, dtype=float), c.shape[:2])
    angle = (np.zeros(c.shape[:2]) if orientation is None
             else np.broadcast_to(np.asarray(orientation, dtype=float), c.shape[:2]))
    d = c[:, None, :, :] - c[:, :, None, :]
    mean = 0.5 * (angle[:, :, None] + angle[:, None, :])
    cos, sin = np.cos(mean), np.sin(mean)
    local = np.stack([cos * d[..., 0] + sin * d[..., 1], -sin * d[..., 0] + cos * d[..., 1]], axis=-1)
    reach = (h[:, :, None] + h[:, None, :])[..., None]
    gaps = np.linalg.norm(np.maximum(0.0, np.abs(local) - reach), axis=-1)
    n = c.shape[1]
    gaps[:, np.arange(n), np.arange(n)] = np.nan
    return gaps


def breathing_gels(time, xy, *, half_width: float = 5.0, swell: float = 0.08,
                   period: float = 40.0, lags=None, orientation=None, box=None,
                   **kwargs) -> xr.Dataset:
    """Gels moved along ``xy`` (time, gel, 2) that breathe: each one's half-width is
    ``half_width * (1 + swell * cos(2 pi t / period - lag))`` and its ``mean_v`` is
    :func:`bz_like_wave` at the same phase (``lags``, rad, default 0: a gel fires later for a
    positive lag), so neighbours touch while swollen and part while shrunk, as the
    campaign's gels do; the recorded gaps are :func:`square_gaps` (squares turned by
    ``orientation``).  ``box`` (Lx, Ly): a floor ``[0, Lx] x [0, Ly]`` recorded as a world
    run records its grid (``grid_shape``, ``grid_h`` = 1)."""
    time = np.asarray(time, dtype=float)
    xy = np.asarray(xy, dtype=float)
    n_gel = xy.shape[1]
    lags = np.zeros(n_gel) if lags is None else np.asarray(lags, dtype=float)
    phase = 2 * np.pi * time[:, None] / float(period) - lags[None, :]
    h = half_width * (1.0 + swell * np.cos(phase))
    gaps = square_gaps(xy, h, orientation)
    ds = run_dataset(time, xy, orientation=orientation, mean_v=bz_like_wave(phase),
                     volume=(2 * h) ** 3, gel_width=2 * half_width, surface_gap=gaps, **kwargs)
    if box is not None:
        lx, ly = (float(v) for v in box)
        ds.attrs["grid_shape"] = str((int(round(lx)), int(round(ly)), int(round(4 * half_width))))
        ds.attrs["grid_h"] = 1.0
    return ds


def grouped_row(groups_per_block, *, n_gel: int = 8, block: float = 1000.0, dt: float = 2.0,
                first: float = 17.0, spacing: float = 18.0, side: float = 10.9,
                lags=None) -> xr.Dataset:
    """A row of ``n_gel`` :func:`breathing_gels` along x, ``spacing`` apart from ``first``,
    gathered block by block: in block k (from ``k * block`` T0 on) the gels stand in the
    groups ``groups_per_block[k]`` (lists of gels), each group ``side`` apart centre to
    centre (touching while swollen) about its gels' mean start, a lone gel at its start.
    The floor is ``[0, first + spacing * (n_gel - 1) + first] x [0, 2 first]``; ``lags``
    (rad, per gel) as in :func:`breathing_gels`."""
    start = first + spacing * np.arange(n_gel)
    t = np.arange(0.0, block * len(groups_per_block) + 0.5 * dt, dt)
    x = np.empty((t.size, n_gel))
    for k, groups in enumerate(groups_per_block):
        rows = t >= k * block if k else np.ones(t.size, dtype=bool)
        for gels in groups:
            gels = np.asarray(gels)
            offsets = (np.arange(gels.size) - 0.5 * (gels.size - 1)) * side
            x[np.ix_(rows, gels)] = start[gels].mean() + offsets
    xy = np.stack([x, np.full_like(x, first)], axis=-1)
    return breathing_gels(t, xy, box=(start[-1] + first, 2 * first), lags=lags)
