"""Clusters of gels in contact, from the gels' recorded surface gaps (or, for older
datasets, from centroids and gel sizes).

**Contact rule.**  Two gels touch when their ``surface_gap`` (recorded by every world run:
the smallest distance from a surface node of one gel to the other's swollen surface, L0)
is below ``CONTACT_GAP`` = 1.0 L0, i.e. less than one solution cell lies between the
surfaces.  Gels pressed together by the contact repulsion sit below its cutoff (0.5 L0);
gels 1.5 L0 apart do not touch, whatever their size or orientation.  A NaN gap (a
record from before the variable existed) is not a contact.

**Fallback** for datasets without ``surface_gap`` (runs written before it, synthetic
datasets) or when asked for with ``rule="centroid"``: contact when the distance between
centroids is below ``contact_factor * (size_i + size_j)``, where a gel's size is its
half-width: half the cube root of its ``volume`` at that time (or a ``gel_size`` given by
the user, one number or one per gel).  ``CONTACT_FACTOR`` = 1.25: cubes touching face to
face are 1.0 apart in these units, cubes turned 45 degrees corner-to-face about 1.21,
next-but-one gels in a row 2.  This rule only approximates the gels' extent (it calls
swollen cubes up to 0.25 widths, about 2 L0, apart "touching"), so the rule used is
recorded: the ``contact_rule`` attribute of the labels and
:attr:`analysis.outcomes.ReplicaOutcome.contact_rule`.

Clusters are the connected components of the contact graph
(``scipy.sparse.csgraph.connected_components``), labelled at each time so that the
cluster holding the lowest gel position gets label 0, the next 1, and so on.

Knows nothing about simulations: reads datasets only.
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from gel_errors import ParameterError
from analysis.dataset import check_positive, positions_3d, require_replica

#: contact if the surface gap (L0) is below this
CONTACT_GAP = 1.0
#: breathing gels: a pair is bonded (a ring touching, :mod:`analysis.ring`; a cluster over a
#: window, :mod:`analysis.breathing`) when in contact in at least this fraction of the
#: records (breathing gels of the shipped size touch for about 0.3 of each cycle)
TOUCHING = 0.1
#: fallback: contact if centroid distance < CONTACT_FACTOR * (half-width_i + half-width_j)
CONTACT_FACTOR = 1.25
#: the ``rule`` argument: "auto" takes surface gaps when the dataset has them
CONTACT_RULES = ("auto", "surface_gap", "centroid")
GAP_VARIABLE = "surface_gap"


def gel_half_widths(ds: xr.Dataset, gel_size=None) -> np.ndarray:
    """Half-width of each gel at each time, shape (time, gel): ``gel_size`` if given,
    else cbrt(volume) / 2."""
    ds = require_replica(ds)
    shape = (ds.sizes["time"], ds.sizes["gel"])
    if gel_size is not None:
        size = np.asarray(gel_size, dtype=float)
        if size.ndim > 1 or (size.ndim == 1 and size.size != shape[1]) or not np.all(size > 0):
            raise ParameterError("gel_size", gel_size,
                                     f"a half-width > 0, one number or {shape[1]} numbers")
        return np.broadcast_to(size, shape).astype(float)
    if "volume" not in ds.variables:
        raise ParameterError("gel_size", None, "a half-width when the dataset has no 'volume'")
    volume = np.asarray(ds["volume"].transpose("time", "gel").values, dtype=float)
    return 0.5 * np.cbrt(volume)


def contact_matrix(positions, half_widths, contact_factor: float = CONTACT_FACTOR) -> np.ndarray:
    """Boolean (gel, gel) matrix of gels in contact at one time (diagonal False).

    positions: (gel, n_axis) centroids; half_widths: (gel,).
    """
    contact_factor = check_positive("contact_factor", contact_factor)
    positions = np.asarray(positions, dtype=float)
    half_widths = np.asarray(half_widths, dtype=float)
    distance = np.linalg.norm(positions[:, None, :] - positions[None, :, :], axis=-1)
    reach = contact_factor * (half_widths[:, None] + half_widths[None, :])
    contact = distance < reach
    np.fill_diagonal(contact, False)
    return contact


def canonical_labels(labels: np.ndarray) -> np.ndarray:
    """Relabel so that labels appear in order of their lowest gel position."""
    _, first = np.unique(labels, return_index=True)
    order = np.argsort(first)
    mapping = np.empty(order.size, dtype=int)
    mapping[order] = np.arange(order.size)
    return mapping[np.unique(labels, return_inverse=True)[1]]


def contact_rule(ds: xr.Dataset, rule: str = "auto", gel_size=None) -> str:
    """The rule :func:`cluster_labels` applies: "surface_gap" or "centroid"."""
    if rule not in CONTACT_RULES:
        raise ParameterError("rule", rule, f"one of {list(CONTACT_RULES)}")
    has_gap = GAP_VARIABLE in ds.variables
    if rule == "surface_gap" and not has_gap:
        raise ParameterError("rule", rule, "'centroid' or 'auto' for a dataset without "
                                 "'surface_gap' (written before it was recorded)")
    if rule == "auto":
        return "surface_gap" if has_gap and gel_size is None else "centroid"
    return rule


def _gap_contacts(ds: xr.Dataset, contact_gap: float):
    gap = ds[GAP_VARIABLE].transpose("time", "gel", ...).values
    n_gel = ds.sizes["gel"]
    if gap.shape[1:] != (n_gel, n_gel):
        raise ParameterError("surface_gap", f"shape {gap.shape}", "(time, gel, gel_other)")

    def block(t0, t1):
        with np.errstate(invalid="ignore"):
            return np.asarray(gap[t0:t1], dtype=float) < contact_gap
    return block


def _centroid_contacts(ds: xr.Dataset, gel_size, contact_factor: float):
    positions = positions_3d(ds)
    half = gel_half_widths(ds, gel_size)

    def block(t0, t1):
        p = positions[t0:t1]
        distance = np.linalg.norm(p[:, :, None, :] - p[:, None, :, :], axis=-1)
        h = half[t0:t1]
        return distance < contact_factor * (h[:, :, None] + h[:, None, :])
    return block


def cluster_labels(ds: xr.Dataset, gel_size=None, contact_factor: float = CONTACT_FACTOR,
                   contact_gap: float = CONTACT_GAP, rule: str = "auto") -> xr.DataArray:
    """Cluster label of each gel at each time: DataArray (time, gel) of int.

    ``rule`` (module docstring): "auto" uses ``surface_gap < contact_gap`` when the
    dataset records it and no ``gel_size`` is given, else the centroid rule; the rule
    used is the ``contact_rule`` attribute of the result.  Contacts are evaluated for a
    block of records at once; the graph search runs only on records whose contact
    pattern differs from the previous record's.
    """
    ds = require_replica(ds)
    contact_factor = check_positive("contact_factor", contact_factor)
    contact_gap = check_positive("contact_gap", contact_gap)
    used = contact_rule(ds, rule, gel_size)
    contacts = (_gap_contacts(ds, contact_gap) if used == "surface_gap"
                else _centroid_contacts(ds, gel_size, contact_factor))
    n_time, n_gel = ds.sizes["time"], ds.sizes["gel"]
    labels = np.empty((n_time, n_gel), dtype=int)
    block = max(1, 4_000_000 // max(1, n_gel * n_gel))
    previous = None
    for t0 in range(0, n_time, block):
        contact = contacts(t0, t0 + block)
        contact[:, np.arange(n_gel), np.arange(n_gel)] = False
        contact |= contact.transpose(0, 2, 1)
        for k in range(contact.shape[0]):
            if previous is not None and np.array_equal(contact[k], previous[0]):
                labels[t0 + k] = previous[1]
                continue
            _, raw = connected_components(csr_matrix(contact[k]), directed=False)
            labels[t0 + k] = canonical_labels(raw)
            previous = (contact[k].copy(), labels[t0 + k].copy())
    attrs = {"contact_rule": used}
    attrs.update({"contact_gap": float(contact_gap)} if used == "surface_gap"
                 else {"contact_factor": float(contact_factor)})
    return xr.DataArray(labels, dims=("time", "gel"),
                        coords={"time": ds["time"].values, "gel": ds["gel"].values},
                        name="cluster_label", attrs=attrs)


def cluster_sizes(labels: xr.DataArray) -> xr.DataArray:
    """Sizes of the clusters at each time, largest first, padded with 0: (time, rank)."""
    values = np.asarray(labels.values)
    n_gel = values.shape[1]
    sizes = np.zeros_like(values)
    for t, row in enumerate(values):
        counts = np.sort(np.bincount(row))[::-1]
        counts = counts[counts > 0]
        sizes[t, :counts.size] = counts
    return xr.DataArray(sizes, dims=("time", "rank"),
                        coords={"time": labels["time"].values, "rank": np.arange(n_gel)},
                        name="cluster_size")


def n_clusters(labels: xr.DataArray, min_size: int = 1) -> xr.DataArray:
    """Number of clusters with at least ``min_size`` gels at each time: (time)."""
    sizes = cluster_sizes(labels)
    return (sizes >= int(min_size)).sum("rank").rename("n_clusters")


def clusters_at(labels: xr.DataArray, time_index: int = -1) -> list[list[int]]:
    """Clusters at one record as lists of gel positions, largest first (ties: lowest gel)."""
    row = np.asarray(labels.values)[time_index]
    groups = [sorted(np.flatnonzero(row == k).tolist()) for k in np.unique(row)]
    return sorted(groups, key=lambda g: (-len(g), g[0]))


def connected_since(labels: xr.DataArray, members) -> int | None:
    """First record of the final stretch in which all ``members`` share one cluster
    (None if they are apart at the last record)."""
    values = np.asarray(labels.values)[:, list(members)]
    together = (values == values[:, :1]).all(axis=1)
    if not together[-1]:
        return None
    apart = np.flatnonzero(~together)
    return int(apart[-1] + 1) if apart.size else 0
