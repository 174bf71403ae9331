"""Classification of a replica: pinwheel, non-rotating assembly, clusters, or not assembled.

Rules, applied to the clusters at the last record (see :mod:`analysis.clusters` for the
contact rule: recorded surface gap below 1 L0, or the centroid rule as a fallback for
datasets without gaps; :attr:`ReplicaOutcome.contact_rule` says which was used):

* one cluster holding every gel (the 4-gel square of the review) is an *assembly*.
  Its rotation is fitted over the last ``late_fraction`` (``LATE_FRACTION`` = 0.5) of
  the stretch since it last came together.  ``"pinwheel"`` if ``|omega|`` >
  ``omega_threshold`` (``OMEGA_THRESHOLD`` = 1e-4 rad/T0, see
  :mod:`analysis.rotation`), otherwise ``"non_rotating_assembly"``.  Whether the wave
  travels opposite to the rotation (the review's pinwheel) is reported, not required.
  An assembly that formed too recently to fit a slope (fewer than
  ``MIN_FIT_SAMPLES`` records) is not yet assembled.
* ``"clusters"``: more than one cluster of at least 2 gels.
* ``"not_assembled"``: anything else (isolated gels, or one cluster of >= 2 gels
  beside single gels).

In a colony, each cluster of at least ``PINWHEEL_MIN_SIZE`` = 3 gels whose rotation
(about its own centre, since it last came together) exceeds the threshold counts as
one pinwheel: two gels can only tumble about each other, three is the smallest ring a
wave can circle.

Knows nothing about simulations: reads datasets only.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np
import xarray as xr

from gel_errors import ParameterError
from analysis.dataset import LATE_FRACTION, late_window, require_replica, time_scale_s, times
from analysis.clusters import (CONTACT_FACTOR, CONTACT_GAP, cluster_labels, clusters_at,
                               connected_since)
from analysis.oscillation import PHASE_SYNC_THRESHOLD, frequencies, phases, wave_direction
from analysis.rotation import MIN_FIT_SAMPLES, OMEGA_THRESHOLD, RotationSummary, rotation_summary

#: the possible outcomes of a replica, in table order
OUTCOMES = ("pinwheel", "non_rotating_assembly", "clusters", "not_assembled")
#: smallest cluster that counts as a pinwheel in a colony
PINWHEEL_MIN_SIZE = 3


@dataclass
class ReplicaOutcome:
    """What one replica ended as, with the measurements behind the verdict."""

    outcome: str
    n_gels: int
    cluster_sizes: list[int]
    omega: float = float("nan")            # rad/T0 of the whole assembly (+ is ccw)
    chirality: str = "none"
    turned_angle: float = float("nan")     # rad over the fit window
    window: tuple[float, float] = (float("nan"), float("nan"))
    assembled_since: float | None = None   # time (T0) since which all gels are one cluster
    wave_direction: str = "none"
    wave_opposite_rotation: bool | None = None
    frequency: float = float("nan")        # mean over oscillating gels, 1/T0
    frequency_hz: float = float("nan")
    frequencies: list[float] = field(default_factory=list)  # per gel, 1/T0
    n_pinwheels: int = 0
    pinwheel_omegas: list[float] = field(default_factory=list)
    seed: int | None = None
    label: str = ""
    contact_rule: str = ""                 # "surface_gap" or "centroid" (analysis.clusters)

    def as_dict(self) -> dict:
        return asdict(self)


def _start_time(time: np.ndarray, since: int | None) -> float | None:
    return None if since is None else float(time[since])


def cluster_rotations(ds: xr.Dataset, labels: xr.DataArray | None = None, *, gel_size=None,
                      contact_factor: float = CONTACT_FACTOR,
                      contact_gap: float = CONTACT_GAP, rule: str = "auto",
                      omega_threshold: float = OMEGA_THRESHOLD,
                      late_fraction: float = LATE_FRACTION,
                      min_size: int = PINWHEEL_MIN_SIZE) -> list[RotationSummary]:
    """Rotation of every cluster of at least ``min_size`` gels at the last record, each
    about its own centre over the late part of the stretch since it came together."""
    ds = require_replica(ds)
    if labels is None:
        labels = cluster_labels(ds, gel_size, contact_factor, contact_gap, rule)
    time = times(ds)
    out = []
    for members in clusters_at(labels, -1):
        if len(members) < max(2, int(min_size)):
            continue
        start = _start_time(time, connected_since(labels, members))
        out.append(rotation_summary(ds, members, late_fraction, start, omega_threshold))
    return out


def count_pinwheels(ds: xr.Dataset, labels: xr.DataArray | None = None, **kwargs) -> int:
    """Number of rotating clusters of at least ``min_size`` (default 3) gels at the end."""
    return sum(r.chirality != "none" for r in cluster_rotations(ds, labels, **kwargs))


def classify(ds: xr.Dataset, *, gel_size=None, contact_factor: float = CONTACT_FACTOR,
             contact_gap: float = CONTACT_GAP, rule: str = "auto",
             omega_threshold: float = OMEGA_THRESHOLD, late_fraction: float = LATE_FRACTION,
             phase_threshold: float = PHASE_SYNC_THRESHOLD,
             pinwheel_min_size: int = PINWHEEL_MIN_SIZE, variable: str = "mean_v",
             label: str = "") -> ReplicaOutcome:
    """Classify one replica (see the module docstring for the rules)."""
    ds = require_replica(ds, ("centroid",))
    time = times(ds)
    n_gels = ds.sizes["gel"]
    labels = cluster_labels(ds, gel_size, contact_factor, contact_gap, rule)
    final = clusters_at(labels, -1)
    sizes = [len(c) for c in final]
    result = ReplicaOutcome(outcome="not_assembled", n_gels=n_gels, cluster_sizes=sizes,
                            label=label, contact_rule=labels.attrs["contact_rule"])

    start = None
    if len(final) == 1 and n_gels >= 2:
        start = _start_time(time, connected_since(labels, final[0]))
        rotation = rotation_summary(ds, None, late_fraction, start, omega_threshold)
        n_fit = int(late_window(time, late_fraction, start).sum())
        result.assembled_since = start
        if np.isfinite(rotation.omega) and n_fit >= MIN_FIT_SAMPLES:
            result.omega = rotation.omega
            result.chirality = rotation.chirality
            result.turned_angle = rotation.turned_angle
            result.window = rotation.window
            result.outcome = "pinwheel" if rotation.chirality != "none" else "non_rotating_assembly"
    elif sum(s >= 2 for s in sizes) > 1:
        result.outcome = "clusters"

    if variable in ds.variables:
        freq = frequencies(ds, variable, late_fraction, start)
        values = freq["frequency"].values
        result.frequencies = [float(f) for f in values]
        if np.isfinite(values).any():
            result.frequency = float(np.nanmean(values))
            result.frequency_hz = result.frequency / time_scale_s(ds)
        if n_gels >= 2:
            group = final[0] if len(final[0]) >= 2 else None
            phase = phases(ds, group[0] if group else None, variable, late_fraction, start)
            wave = wave_direction(ds, group, phase, variable, late_fraction, start, phase_threshold)
            result.wave_direction = wave.direction
            if result.chirality in ("ccw", "cw") and wave.direction in ("ccw", "cw"):
                result.wave_opposite_rotation = wave.direction != result.chirality

    rotations = cluster_rotations(ds, labels, omega_threshold=omega_threshold,
                                  late_fraction=late_fraction, min_size=pinwheel_min_size)
    spinning = [r for r in rotations if r.chirality != "none"]
    result.n_pinwheels = len(spinning)
    result.pinwheel_omegas = [r.omega for r in spinning]
    return result


def ensemble_outcomes(ds: xr.Dataset, **kwargs) -> list[ReplicaOutcome]:
    """Classify every replica of a dataset with a leading ``seed`` dimension."""
    if not isinstance(ds, xr.Dataset) or "seed" not in ds.dims:
        raise ParameterError("ds", getattr(ds, "dims", type(ds).__name__),
                                 "an ensemble dataset with a 'seed' dimension")
    out = []
    seeds = ds["seed"].values if "seed" in ds.coords else np.arange(ds.sizes["seed"])
    for i, seed in enumerate(seeds):
        replica = ds.isel(seed=i).load()
        outcome = classify(replica, **{"label": f"seed {seed}", **kwargs})
        try:
            outcome.seed = int(seed)
        except (TypeError, ValueError):
            outcome.seed = None
        out.append(outcome)
    return out
