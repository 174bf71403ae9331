"""Clusters of breathing gels: bonds counted over windows of time, not record by record.

Oscillating BZ gels swell and shrink once per period.  Neighbours that have gathered touch
while swollen and part while shrunk, so the record-by-record contact graph of
:func:`analysis.clusters.cluster_labels` falls apart and joins up again every cycle.  Here
time is cut into windows of ``window`` T0 (default 500, about 12 periods of the shipped
gels); within a window two gels are *bonded* when their recorded surface gap is below
:data:`analysis.clusters.CONTACT_GAP` in at least :data:`analysis.clusters.TOUCHING` of the
window's records, the same rule that calls a ring of four gels touching
(:mod:`analysis.ring`).  The clusters of a window are the connected components of its
bond graph; every record of the window carries them, so the labels plug into
:func:`analysis.outcomes.count_pinwheels` (a cluster's rotation is fitted since it last
came together, to the resolution of a window).

* :func:`bond_labels`: the labels, (time, gel), like :func:`analysis.clusters.cluster_labels`;
* :func:`clusters_over_time`: per replica, the number of clusters of two or more gels and
  the largest cluster, window by window (the review's eight gels in a row: pairs and
  threes first, then one cluster);
* :func:`pinwheels_per_run`: rotating clusters of three or more gels at the end of each
  replica (the review's colony of 16: four pinwheels in one run of eight, two or three in
  the others).

Needs ``surface_gap``; reads datasets only.
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from gel_errors import ParameterError
from analysis.clusters import CONTACT_GAP, GAP_VARIABLE, TOUCHING, canonical_labels, cluster_sizes
from analysis.dataset import check_fraction, check_positive, require_replica, times

#: window over which bonds are counted (T0)
WINDOW = 500.0


def _window_index(t: np.ndarray, window: float) -> np.ndarray:
    """The window of each record; a last window shorter than half a window (the record at
    t_end of a run whose length is a whole number of windows, say) joins the one before."""
    index = np.floor((t - t[0]) / window + 1e-9).astype(int)
    last = index[-1]
    if last > 0 and t[-1] - (t[0] + last * window) < 0.5 * window:
        index[index == last] = last - 1
    return index


def bond_labels(ds: xr.Dataset, window: float = WINDOW, touching: float = TOUCHING,
                contact_gap: float = CONTACT_GAP) -> xr.DataArray:
    """Cluster label of each gel at each record from the bonds of the record's window."""
    ds = require_replica(ds, ("centroid",))
    window = check_positive("window", window)
    touching = check_fraction("touching", touching)
    contact_gap = check_positive("contact_gap", contact_gap)
    if GAP_VARIABLE not in ds.variables:
        raise ParameterError(GAP_VARIABLE, None, "a run that recorded surface gaps "
                                                "(every world run since they were added)")
    t = times(ds)
    gap = np.asarray(ds[GAP_VARIABLE].transpose("time", "gel", "gel_other").values, dtype=float)
    n_gel = gap.shape[1]
    with np.errstate(invalid="ignore"):
        contact = gap < contact_gap          # NaN (the diagonal) is no contact
    contact |= contact.transpose(0, 2, 1)
    index = _window_index(t, window)
    labels = np.empty((t.size, n_gel), dtype=int)
    for k in np.unique(index):
        rows = index == k
        bonded = contact[rows].mean(axis=0) >= touching
        np.fill_diagonal(bonded, False)
        _, raw = connected_components(csr_matrix(bonded), directed=False)
        labels[rows] = canonical_labels(raw)
    return xr.DataArray(labels, dims=("time", "gel"),
                        coords={"time": ds["time"].values, "gel": ds["gel"].values},
                        name="cluster_label",
                        attrs={"contact_rule": "breathing bonds", "window": window,
                               "touching": touching, "contact_gap": contact_gap})


def window_clusters(ds: xr.Dataset, window: float = WINDOW, **kwargs):
    """(window end times, clusters of >= 2 gels, largest cluster) for each whole window."""
    labels = bond_labels(ds, window, **kwargs)
    t = times(ds)
    index = _window_index(t, window)
    sizes = cluster_sizes(labels).values
    spacing = float(np.median(np.diff(t))) if t.size > 1 else window
    ends, counts, largest = [], [], []
    for k in np.unique(index):
        rows = np.flatnonzero(index == k)
        end = t[0] + (k + 1) * window
        if t[rows[-1]] < end - 1.5 * spacing:
            continue                      # the last window, cut short by t_end
        row = sizes[rows[0]]
        ends.append(end)
        counts.append(int(np.sum(row >= 2)))
        largest.append(int(row[0]))
    return np.array(ends), np.array(counts), np.array(largest)


def clusters_over_time(datasets, labels, window: float = WINDOW) -> str:
    """Text table: for each replica, ``clusters/largest`` in each window (clusters of two
    or more gels, the largest cluster's size), and the mean number of clusters."""
    rows = [(label, *window_clusters(ds, window)) for ds, label in zip(datasets, labels)]
    ends = max((r[1] for r in rows), key=len)
    head = f"{'replica':<36}" + "".join(f"{e:>8.0f}" for e in ends)
    lines = [f"breathing clusters (bonded in >= {TOUCHING:g} of the records of each {window:g} T0 "
             f"window): clusters of >= 2 gels / largest, at each window's end", head]
    for label, e, counts, largest in rows:
        lines.append(f"{label:<36}" + "".join(f"{c:>5d}/{m:<2d}" for c, m in zip(counts, largest)))
    mean = [np.mean([r[2][i] for r in rows if r[2].size > i]) for i in range(len(ends))]
    lines.append(f"{'mean clusters':<36}" + "".join(f"{m:>8.2f}" for m in mean))
    return "\n".join(lines)


def pinwheels_per_run(datasets, labels, window: float = WINDOW, **rotation_options) -> str:
    """Text: the rotating clusters of >= 3 gels at the end of each replica, their count
    and the runs with each count (the rotation fit of :func:`analysis.outcomes.cluster_rotations`
    on the breathing bonds)."""
    from analysis.outcomes import cluster_rotations
    lines = ["breathing pinwheels (bonded clusters of >= 3 gels turning at the end)"]
    counts = []
    for ds, label in zip(datasets, labels):
        rotations = cluster_rotations(ds, bond_labels(ds, window), **rotation_options)
        spinning = [r for r in rotations if r.chirality != "none"]
        counts.append(len(spinning))
        omegas = " ".join(f"{r.omega:+.2e}" for r in spinning) or "-"
        lines.append(f"{label:<36} clusters >= 3: {len(rotations)}  turning: {len(spinning)}  "
                     f"omega: {omegas}")
    values, freq = np.unique(counts, return_counts=True)
    split = ", ".join(f"{v} in {f}" for v, f in zip(values, freq))
    lines.append(f"pinwheels per run: mean {np.mean(counts):.2f} over {len(counts)} run(s); "
                 f"runs with n pinwheels: {split}")
    return "\n".join(lines)
