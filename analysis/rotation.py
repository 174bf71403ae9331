"""Rotation of an assembly of gels on the floor, and each gel's own spin.

Measures, from ``centroid(time, gel, axis)`` and ``orientation(time, gel)`` only:

* the cluster centre: the mean of the gels' centroids in x-y at each time;
* the assembly rotation angle Theta(t): the mean over gels of the unwrapped polar
  angle of each gel about the cluster centre, relative to its initial angle
  (gels closer to the centre than ``CENTRE_EXCLUSION`` times the mean radius are left
  out, since their polar angle is undefined);
* the angular velocity omega: least-squares slope of Theta(t) over the last
  ``late_fraction`` (default ``LATE_FRACTION`` = 0.5) of the run, or of the part after
  ``start_time`` (the classifier passes the time since which the assembly held
  together);
* the chirality: "ccw" for omega > threshold (counter-clockwise seen from above, +z),
  "cw" for omega < -threshold, "none" otherwise.  ``OMEGA_THRESHOLD`` = 1e-4 rad/T0
  (one turn in about 6e4 T0): gels drift less than a unit in 1e3 T0 (measured), so a pinwheel of radius ~10 turning at the gels' sliding speed is
  still above it, while a still square only sways by its breathing, whose slope over
  a window of thousands of T0 is orders of magnitude below;
* each gel's spin: the unwrapped ``orientation`` (relative to its initial value) and
  its late-time slope, with the same chirality rule.

Knows nothing about simulations: reads datasets only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from gel_errors import ParameterError
from analysis.dataset import (LATE_FRACTION, check_positive, gel_indices, late_window,
                              require_replica, times, xy_positions)

#: ``|omega|`` (rad/T0) below which an assembly (or a gel's spin) counts as not rotating
OMEGA_THRESHOLD = 1e-4
#: gels closer to the centre than this fraction of the mean radius are left out of Theta
CENTRE_EXCLUSION = 0.25
#: fewest records a slope is fitted to (fewer gives NaN)
MIN_FIT_SAMPLES = 3


def cluster_centre(ds: xr.Dataset, gels=None) -> xr.DataArray:
    """Mean of the centroids of ``gels`` (all by default) in x-y: DataArray (time, axis=[x, y])."""
    ds = require_replica(ds)
    index = gel_indices(ds, gels)
    centre = xy_positions(ds)[:, index, :].mean(axis=1)
    return xr.DataArray(centre, dims=("time", "axis"),
                        coords={"time": ds["time"].values, "axis": ["x", "y"]},
                        name="cluster_centre", attrs={"units": "L0"})


def polar_angles(ds: xr.Dataset, gels=None) -> xr.DataArray:
    """Unwrapped polar angle of each gel about the cluster centre of ``gels``: (time, gel), rad."""
    ds = require_replica(ds)
    index = gel_indices(ds, gels)
    xy = xy_positions(ds)[:, index, :]
    offset = xy - xy.mean(axis=1, keepdims=True)
    angle = np.unwrap(np.arctan2(offset[..., 1], offset[..., 0]), axis=0)
    return xr.DataArray(angle, dims=("time", "gel"),
                        coords={"time": ds["time"].values, "gel": ds["gel"].values[index]},
                        name="polar_angle", attrs={"units": "rad"})


def rotation_angle(ds: xr.Dataset, gels=None) -> xr.DataArray:
    """Theta(t): mean over gels of (unwrapped polar angle - initial polar angle), rad.

    Positive Theta is counter-clockwise seen from above.  Gels nearer the centre than
    ``CENTRE_EXCLUSION`` times the mean radius (at the first record) are left out.
    """
    ds = require_replica(ds)
    index = gel_indices(ds, gels)
    if index.size < 2:
        raise ParameterError("gels", list(index), "at least two gels to define a rotation")
    xy = xy_positions(ds)[:, index, :]
    offset = xy - xy.mean(axis=1, keepdims=True)
    radius = np.hypot(offset[..., 0], offset[..., 1])
    mean_radius = radius.mean(axis=1, keepdims=True)
    usable = (radius > CENTRE_EXCLUSION * mean_radius).all(axis=0)
    if not usable.any():
        usable = radius[0] > 0
    angle = np.unwrap(np.arctan2(offset[..., 1], offset[..., 0]), axis=0)
    theta = (angle - angle[0])[:, usable].mean(axis=1) if usable.any() else np.zeros(len(angle))
    return xr.DataArray(theta, dims=("time",), coords={"time": ds["time"].values},
                        name="rotation_angle", attrs={"units": "rad", "long_name": "Theta"})


def fit_slope(time, values, late_fraction: float = LATE_FRACTION,
              start_time: float | None = None) -> float:
    """Least-squares slope of ``values`` against ``time`` over the late window (NaN if too short)."""
    time = np.asarray(time, dtype=float)
    values = np.asarray(values, dtype=float)
    mask = late_window(time, late_fraction, start_time) & np.isfinite(values)
    if mask.sum() < MIN_FIT_SAMPLES or np.ptp(time[mask]) <= 0:
        return float("nan")
    t = time[mask] - time[mask].mean()
    y = values[mask]
    return float(np.dot(t, y - y.mean()) / np.dot(t, t))


def angular_velocity(ds: xr.Dataset, gels=None, late_fraction: float = LATE_FRACTION,
                     start_time: float | None = None) -> float:
    """omega = d Theta / dt (rad/T0) from a least-squares fit over the late window."""
    theta = rotation_angle(ds, gels)
    return fit_slope(theta["time"].values, theta.values, late_fraction, start_time)


def chirality(omega: float, threshold: float = OMEGA_THRESHOLD) -> str:
    """"ccw" if omega > threshold, "cw" if omega < -threshold, otherwise (or NaN) "none"."""
    threshold = check_positive("omega_threshold", threshold)
    if not np.isfinite(omega) or abs(omega) <= threshold:
        return "none"
    return "ccw" if omega > 0 else "cw"


def spin_angle(ds: xr.Dataset, period: float = 2.0 * np.pi) -> xr.DataArray:
    """Each gel's unwrapped ``orientation`` minus its initial value: (time, gel), rad.

    ``period`` is the period the recorded angle is wrapped with (2 pi; pi / 2 if a
    writer reduced a cube's orientation by its symmetry).
    """
    ds = require_replica(ds, ("centroid", "orientation"))
    period = check_positive("period", period)
    angle = np.asarray(ds["orientation"].transpose("time", "gel").values, dtype=float)
    angle = np.unwrap(angle, axis=0, period=period)
    return xr.DataArray(angle - angle[0], dims=("time", "gel"),
                        coords={"time": ds["time"].values, "gel": ds["gel"].values},
                        name="spin_angle", attrs={"units": "rad"})


def gel_spin(ds: xr.Dataset, late_fraction: float = LATE_FRACTION,
             start_time: float | None = None, period: float = 2.0 * np.pi) -> xr.DataArray:
    """Late-time spin rate of each gel about its own axis (rad/T0, + is ccw): (gel)."""
    angle = spin_angle(ds, period)
    time = angle["time"].values
    rate = [fit_slope(time, angle.values[:, j], late_fraction, start_time)
            for j in range(angle.sizes["gel"])]
    return xr.DataArray(np.asarray(rate), dims=("gel",), coords={"gel": angle["gel"].values},
                        name="spin_rate", attrs={"units": "rad/T0"})


@dataclass
class RotationSummary:
    """Rotation of one set of gels over its late window."""

    omega: float                 # rad/T0, + is counter-clockwise
    chirality: str               # "ccw", "cw" or "none"
    turned_angle: float          # omega times the window length, rad
    window: tuple[float, float]  # first and last time of the fit, T0
    gels: list[int] = field(default_factory=list)
    spin_rate: list[float] = field(default_factory=list)   # per gel, rad/T0
    spin_chirality: list[str] = field(default_factory=list)


def rotation_summary(ds: xr.Dataset, gels=None, late_fraction: float = LATE_FRACTION,
                     start_time: float | None = None,
                     omega_threshold: float = OMEGA_THRESHOLD) -> RotationSummary:
    """omega, chirality, turned angle and spins of ``gels`` over the late window."""
    ds = require_replica(ds)
    index = gel_indices(ds, gels)
    time = times(ds)
    mask = late_window(time, late_fraction, start_time)
    window = (float(time[mask][0]), float(time[mask][-1])) if mask.any() else (np.nan, np.nan)
    omega = angular_velocity(ds, index, late_fraction, start_time) if index.size >= 2 else float("nan")
    spins: list[float] = []
    if "orientation" in ds.variables:
        spins = [float(s) for s in gel_spin(ds, late_fraction, start_time).values[index]]
    return RotationSummary(
        omega=omega, chirality=chirality(omega, omega_threshold),
        turned_angle=float(omega * (window[1] - window[0])) if np.isfinite(omega) else float("nan"),
        window=window, gels=[int(i) for i in index], spin_rate=spins,
        spin_chirality=[chirality(s, omega_threshold) for s in spins])
