"""Clusters and rings of four in runs of many gels, read per cycle (issue 38, item 2).

The four-gel assembly rule (:mod:`analysis.assembly`) carried over to a row of eight gels,
a colony of sixteen, or any number other than a ring.  For one replica, with ``t0`` its
first record and ``t_end`` its last:

**Windows.**  Each window is ``[e - window, e]`` (``window`` =
:data:`analysis.assembly.WINDOW` = 1000 T0) for ``e = t0 + window, t0 + window + step, ...``
and ``e = t_end`` (:func:`analysis.campaign.timeline_ends`).  ``step`` defaults to the window
(consecutive windows); a smaller step slides them.  The window ending at ``t_end`` is the
four-gel rule's window.

**Bonded pair.**  In a window the cycles are the four-gel rule's: ``P`` is the mean of the
gels' own periods (each gel's upward ``mean_v`` crossings, :func:`analysis.assembly.mean_period`)
and the window holds ``floor(window / P)`` whole cycles counted back from ``e``.  Two gels
are *bonded* when their closest surface gap, ``min(surface_gap[i, j], surface_gap[j, i])``,
is below ``contact_gap`` (1 L0) at least once in at least ``assembled_fraction`` (80 %) of
those cycles (:func:`analysis.assembly.window_bonds`).  Every pair is tested, not only
neighbours.  The window's one ``P`` is kept, as in the square, rather than a period per pair.
The gels of a row or colony beat within a few per cent of each other: 0.024-0.026 per T0
in the runs so far, against 0.0246 +- 0.0004 for 6^3 gels in a row.  Over a cycle a few per
cent off its own, a pair still meets its touching spell, which lasts about a third of a cycle.

**Cluster.**  A connected set of bonded gels: the connected components of the bond graph,
with a lone gel as a cluster of one.  A cluster's *centre* is the mean, over the window's
records, of its gels' x-y centroids.  Its *distance* is that centre's distance from the box
centre (L0).  A world run's floor is ``[0, nx h] x [0, ny h]``, with ``nx, ny`` from its
``grid_shape`` attribute and ``h`` from ``grid_h``, so the centre is
``(nx h / 2, ny h / 2)``.  Without those attributes the ``[box] size`` of the scene TOML is
used (after a ``box.size=`` override), or a centre the caller gives; failing all three the
distances are NaN (:func:`box_centre`).

**Body turn.**  A cluster of at least two gels turns about its own centre by the four-gel
rule's turn: the least-squares slope of its :func:`analysis.rotation.rotation_angle` times
the span, over the last ``turn_span`` (2000 T0) of records ending at ``e``, in
``n_blocks`` (8) blocks.  It *turns as one body* when the turn exceeds ``pinwheel_turn``
(0.25 rad) and at least ``same_sign_blocks`` (7) blocks share its sign.

**Neighbour pairs.**  A packed square also bonds its diagonals.  Cubes 0.5 L0 apart face to
face are 0.7 L0 apart corner to corner, and the four-gel campaign's still squares (8^3 gels)
hold their diagonals at 0.62-0.73 L0 in every cycle.  So a ring is not read off the bond
graph alone.  Two gels are *neighbours* when no third gel lies clearly nearer to both of
them: there is no ``k`` with ``max(d_ik, d_jk) < lune * d_ij``, where ``d`` is the
distance between the gels' window-mean centres and ``lune`` = :data:`LUNE` = 0.9
(:func:`neighbour_pairs`).  This is the relative neighbourhood graph with a 10 % margin,
which keeps near ties, such as the three sides of an equilateral triangle.  A square's
diagonal, sqrt 2 times its side, is never a neighbour pair; its sides always are.  In the
square of the four-gel rule the neighbour pairs are the sides, as there.

**Ring of four.**  Four gels ``a, b, c, d`` are a ring when ``a-b``, ``b-c``, ``c-d`` and
``d-a`` are bonded neighbour pairs and neither diagonal ``a-c`` nor ``b-d`` is one: a
chordless 4-cycle of the graph of bonded neighbours (:func:`rings_of_four`).  A rhombus of
two near-equilateral triangles has its short diagonal as a bonded neighbour pair.  It is
two triangles, not a ring.  A rhombus is a ring when its angles lie between about 67 and
113 degrees.  Every such set of four is enumerated, listed counter-clockwise from its
lowest gel.

**Overlapping rings.**  Every ring is reported on its own, with its own verdict, so one gel
can sit in several rings.  A 4 x 4 block holds nine, one per unit square, and neighbouring
rings share a side.  A replica's **pinwheels** are counted as the largest number of
pinwheel rings of which no two share a gel (:func:`disjoint_rings`).  Rings that share gels
cannot all turn as free pinwheels, and a colony of sixteen holds at most four disjoint
rings, the most the review counts.  The number of every ring judged a pinwheel is given
beside it.

**The ring's verdict.**  The ring is judged by the four-gel rule
(:func:`analysis.assembly.classify_assembly`) on its four gels, with its loop as the
neighbour pairs, on the records of the last ``max(window, turn_span)``.  It is assembled
when every loop pair touches in at least 80 % of the cycles of the four gels' own mean
period.  At the 80 % margin a ring whose bonds hold on the window's ``P`` can miss on its
own four gels' ``P``; it is then *other*.  Its turn over 2000 T0 and its 8 blocks then make
it a pinwheel (with its chirality), still, or other.  The wave around the ring is read too, with whether it runs
against the turn.
A ring that is its whole cluster is judged on its own turn.
**Inside a larger cluster** the ring is judged on its turn relative to the cluster's body,
``Theta_ring(t) - Theta_body(t)`` (``turn_reference``), each about its own centre.  A body
turning rigidly at ``Omega`` turns every ring in it at ``Omega`` about the ring's own
centre, since a rigid rotation turns any subset of points by the same angle about that
subset's centroid.  The relative turn is then zero and the ring is still.  A ring turning
inside an otherwise still cluster keeps most of its turn.  The body's Theta is the mean
over its gels, so four turning gels of sixteen give the body a quarter of the ring's turn
and leave the ring three quarters of it.  The cluster's body turn and the ring's own turn
are reported beside the verdict.  A ring that carries further gels round with it as
one rigid body is, by this rule, a body that turns: it reads as still, with the body's turn
beside it.

**Settled** (issue 38, item 3): the partition of the gels into clusters is the same in the
window ending at ``t_end`` and in the one ending ``lag`` (1000 T0) before it.

:func:`classify_clusters` returns a :class:`ManyGelResult` per replica; the text functions
print the cluster timeline (sizes, distances from the box centre), the rings' verdicts
and the pinwheels per replica for ``chemotaxis analyze`` (lines starting with
``n-gel``) and ``chemotaxis table campaign`` (Markdown).  Reads datasets only.
"""

from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass, field
from itertools import combinations

import numpy as np
import xarray as xr
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from gel_errors import ParameterError
from analysis.assembly import (AssemblyRule, AssemblyVerdict, block_turns,
                               classify_assembly, group_of, make_rule, positive, same_sign_count,
                               turn_angle, window_bonds)
from analysis.campaign import SETTLE_LAG, timeline_ends
from analysis.clusters import GAP_VARIABLE
from analysis.dataset import require_replica, times, xy_positions
from analysis.rotation import rotation_angle

#: two gels are neighbours unless a third lies nearer to both than this fraction of their
#: distance (the relative neighbourhood graph with a 10 % margin)
LUNE = 0.9
#: the ring of four has four gels
RING = 4
#: pinwheels per replica shown as their own column in the histogram, the review's range
HISTOGRAM_TOP = 4
#: the review's colony (Kuksenok et al. 2014) and what it found, set beside the histogram
REVIEW_COLONY = 16
#: the first word of every line ``chemotaxis analyze`` prints from this rule (the outcome
#: table has a row ``clusters`` already)
PREFIX = "n-gel"
REVIEW_TEXT = ("the review's colony of sixteen: 1 of 8 runs with four pinwheels, the other 7 "
               "with two or three")


# ----------------------------------------------------------------------------- geometry

def box_centre(ds: xr.Dataset, centre=None) -> tuple[float, float] | None:
    """The centre of the floor (x, y in L0): ``centre`` if given, else half of
    ``grid_shape * grid_h`` (a world run's attributes), else half of the scene TOML's
    ``[box] size`` (after a ``box.size=`` override), else None."""
    if centre is not None:
        try:
            xy = np.asarray(centre, dtype=float).ravel()
        except (TypeError, ValueError):
            xy = np.array([])
        if xy.size != 2 or not np.isfinite(xy).all():
            raise ParameterError("box_centre", centre, "two finite numbers (x, y) in L0")
        return float(xy[0]), float(xy[1])
    shape, h = ds.attrs.get("grid_shape"), ds.attrs.get("grid_h")
    if shape is not None and h is not None:
        cells = [float(x) for x in re.findall(r"[-+0-9.eE]+", str(shape))]
        if len(cells) >= 2:
            return 0.5 * cells[0] * float(h), 0.5 * cells[1] * float(h)
    size = None
    override = re.search(r"box\.size=\[([^\]]*)\]", str(ds.attrs.get("scene_overrides", "")))
    if override:
        size = [float(x) for x in override.group(1).split(",")]
    elif "scene_toml" in ds.attrs:
        try:
            size = tomllib.loads(str(ds.attrs["scene_toml"])).get("box", {}).get("size")
        except tomllib.TOMLDecodeError:
            size = None
    if size is not None and len(size) >= 2:
        return 0.5 * float(size[0]), 0.5 * float(size[1])
    return None


def neighbour_pairs(xy, lune: float = LUNE) -> np.ndarray:
    """(gel, gel) bool: gels ``i, j`` with no ``k`` such that ``max(d_ik, d_jk) < lune *
    d_ij`` (module docstring), ``xy`` (gel, 2) their centres."""
    lune = positive("lune", lune)
    xy = np.asarray(xy, dtype=float)
    d = np.linalg.norm(xy[:, None, :] - xy[None, :, :], axis=-1)
    # between[i, j, k]: k sits nearer to both i and j (k = i or j never does: max = d_ij)
    between = np.maximum(d[:, None, :], d[None, :, :]) < lune * d[:, :, None]
    out = ~between.any(axis=2)
    np.fill_diagonal(out, False)
    return out


def rings_of_four(graph, xy) -> list[tuple[int, int, int, int]]:
    """Every chordless 4-cycle of ``graph`` ((gel, gel) bool, symmetric), each as its loop
    counter-clockwise (by the signed area of ``xy``, (gel, 2)) from its lowest gel, sorted."""
    g = np.asarray(graph, dtype=bool)
    xy = np.asarray(xy, dtype=float)
    found = set()
    out = []
    for a, c in combinations(range(g.shape[0]), 2):
        if g[a, c]:
            continue
        common = np.flatnonzero(g[a] & g[c])
        for b, d in combinations(common.tolist(), 2):
            if g[b, d] or frozenset((a, b, c, d)) in found:
                continue
            found.add(frozenset((a, b, c, d)))
            loop = [a, b, c, d]
            p = xy[loop]
            area = 0.5 * np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1])
            if area < 0:
                loop = [a, d, c, b]
            k = loop.index(min(loop))
            out.append(tuple(int(x) for x in loop[k:] + loop[:k]))
    return sorted(out)


def loop_pairs(loop) -> list[tuple[int, int]]:
    """The four sides of a ring's loop as sorted pairs."""
    return [tuple(sorted((loop[k], loop[(k + 1) % len(loop)]))) for k in range(len(loop))]


def disjoint_rings(rings, gels=None) -> list:
    """The largest set of ``rings`` no two of which share a gel; among sets of that size
    the first in the order given.  A ring is a collection of gels, or ``gels(ring)`` gives
    them.  Exact search: the rings of one replica are few."""
    sets = [frozenset(r if gels is None else gels(r)) for r in rings]
    best: list[int] = []

    def grow(start, chosen, used):
        nonlocal best
        if len(chosen) > len(best):
            best = list(chosen)
        if len(chosen) + (len(sets) - start) <= len(best):
            return
        for k in range(start, len(sets)):
            if not (sets[k] & used):
                grow(k + 1, chosen + [k], used | sets[k])

    grow(0, [], frozenset())
    return [rings[k] for k in best]


# ----------------------------------------------------------------------------- per window

@dataclass
class GelCluster:
    """One cluster of one window: its gels, where it sits and how its body turns."""

    gels: list[int]
    centre: tuple[float, float]          # x-y, L0, mean over the window's records
    distance: float                      # from the box centre, L0 (NaN without a box)
    body_turn: float = float("nan")      # rad over the turn span about its own centre, + ccw
    same_sign: int = 0                   # blocks turning with the span's sign
    n_blocks: int = 0

    @property
    def size(self) -> int:
        return len(self.gels)


@dataclass
class WindowClusters:
    """The bonds, clusters and rings of one window (module docstring)."""

    window: tuple[float, float]
    period: float
    n_cycles: int
    clusters: list[GelCluster]           # largest first, ties by lowest gel
    rings: list[tuple[int, int, int, int]]
    bonds: list[tuple[int, int, float]] = field(default_factory=list)  # bonded pairs, fraction
    note: str = ""

    @property
    def t_end(self) -> float:
        return self.window[1]

    @property
    def sizes(self) -> list[int]:
        return [c.size for c in self.clusters]

    @property
    def partition(self) -> frozenset:
        return frozenset(frozenset(c.gels) for c in self.clusters)

    @property
    def largest(self) -> int:
        return max(self.sizes) if self.clusters else 0

    @property
    def n_clusters(self) -> int:
        """Clusters of two or more gels."""
        return sum(s >= 2 for s in self.sizes)

    def size_text(self) -> str:
        """The clusters of two or more gels as ``4+2``, ``-`` for none."""
        return "+".join(str(s) for s in self.sizes if s >= 2) or "-"


def _body_turn(ds: xr.Dataset, gels, rule: AssemblyRule):
    """(turn, same-sign blocks) of ``gels`` about their own centre over ``ds`` (its records
    already cut to the turn span)."""
    t = times(ds)
    theta = rotation_angle(ds, gels).values
    turn = turn_angle(t, theta, float(t[0]), float(t[-1]))
    blocks = block_turns(t, theta, float(t[0]), float(t[-1]), rule.n_blocks)
    return turn, same_sign_count(blocks, turn)


def _span(ds: xr.Dataset, t: np.ndarray, start: float, end: float) -> xr.Dataset:
    return ds.isel(time=np.flatnonzero((t >= start - 1e-9) & (t <= end + 1e-9)))


def window_clusters(ds: xr.Dataset, rule: AssemblyRule | None = None, *,
                    t_end: float | None = None, centre=None, variable: str = "mean_v",
                    lune: float = LUNE, **overrides) -> WindowClusters:
    """Bonds, clusters (with their distance from the box centre ``centre``, see
    :func:`box_centre`, and their body turn) and rings of four of the window ending at
    ``t_end`` (default: the last record)."""
    rule = make_rule(rule, **overrides)
    ds = require_replica(ds, ("centroid", variable, GAP_VARIABLE))
    t = times(ds)
    end = float(t[-1]) if t_end is None else float(t_end)
    bonds = window_bonds(ds, rule, t_end=end, variable=variable)
    w_from = bonds.window[0]
    rows = (t >= w_from - 1e-9) & (t <= end + 1e-9)
    xy = xy_positions(ds)[rows].mean(axis=0) if rows.any() else xy_positions(ds)[-1]
    _, labels = connected_components(csr_matrix(bonds.bonded), directed=False)
    groups = sorted((np.flatnonzero(labels == k).tolist() for k in np.unique(labels)),
                    key=lambda g: (-len(g), g[0]))
    span = _span(ds, t, max(float(t[0]), end - rule.turn_span), end)
    clusters = []
    for gels in groups:
        c = xy[gels].mean(axis=0)
        distance = float(np.hypot(*(c - np.asarray(centre)))) if centre is not None else float("nan")
        cluster = GelCluster(gels, (float(c[0]), float(c[1])), distance)
        if len(gels) >= 2 and span.sizes["time"] >= 3:
            cluster.body_turn, cluster.same_sign = _body_turn(span, gels, rule)
            cluster.n_blocks = rule.n_blocks
        clusters.append(cluster)
    graph = bonds.bonded & neighbour_pairs(xy, lune)
    n = bonds.bonded.shape[0]
    pairs = [(i, j, float(bonds.fraction[i, j])) for i, j in combinations(range(n), 2)
             if bonds.bonded[i, j]]
    return WindowClusters(bonds.window, bonds.period, bonds.n_cycles, clusters,
                          rings_of_four(graph, xy), pairs, bonds.note)


# ----------------------------------------------------------------------------- rings

@dataclass
class RingVerdict:
    """A ring of four at the end of a replica, judged by the four-gel rule (module
    docstring); ``verdict.turn`` is relative to the body when ``relative``."""

    gels: tuple[int, int, int, int]      # the loop, counter-clockwise
    cluster: list[int]                   # every gel of the ring's cluster
    verdict: AssemblyVerdict
    ring_turn: float                     # the ring's own turn about its centre, rad
    body_turn: float = float("nan")      # its cluster's, when larger than the ring

    @property
    def relative(self) -> bool:
        return len(self.cluster) > RING

    @property
    def cls(self) -> str:
        return self.verdict.cls

    @property
    def group(self) -> str:
        return group_of(self.verdict.cls)


def judge_ring(ds: xr.Dataset, loop, cluster, rule: AssemblyRule | None = None, *,
               t_end: float | None = None, variable: str = "mean_v") -> RingVerdict:
    """The four-gel rule on the ring ``loop`` (four gel positions) of ``cluster``, judged at
    ``t_end`` (default the last record) on the records of the last ``max(window,
    turn_span)``: against the cluster's body turn when the cluster is larger than the ring."""
    rule = rule if rule is not None else AssemblyRule()
    ds = require_replica(ds, ("centroid", variable))
    loop = [int(g) for g in loop]
    cluster = sorted(int(g) for g in cluster)
    if len(set(loop)) != RING or not set(loop) <= set(cluster):
        raise ParameterError("loop", loop, f"four distinct gels of the cluster {cluster}")
    t = times(ds)
    end = float(t[-1]) if t_end is None else float(t_end)
    span = _span(ds, t, max(float(t[0]), end - max(rule.window, rule.turn_span)), end)
    ring = span.isel(gel=loop, **({"gel_other": loop} if "gel_other" in span.dims else {}))
    local = {g: k for k, g in enumerate(loop)}
    pairs = [(local[i], local[j]) for i, j in loop_pairs(loop)]
    st = times(span)
    s_from = max(float(st[0]), end - rule.turn_span)
    own = turn_angle(st, rotation_angle(ring).values, s_from, end)
    if len(cluster) > RING:
        body = rotation_angle(span, cluster)
        verdict = classify_assembly(ring, rule, variable=variable, pairs=pairs,
                                    turn_reference=body)
        body_turn = turn_angle(st, body.values, s_from, end)
    else:
        verdict = classify_assembly(ring, rule, variable=variable, pairs=pairs)
        body_turn = float("nan")
    return RingVerdict(tuple(loop), cluster, verdict, own, body_turn)


# ----------------------------------------------------------------------------- replica

@dataclass
class ManyGelResult:
    """One replica read by the N-gel rule: every window's clusters, the rings at the end and
    their verdicts, the window ``lag`` before the end (the settled test)."""

    label: str
    n_gels: int
    box_centre: tuple[float, float] | None
    windows: list[WindowClusters]
    rings: list[RingVerdict]
    before: WindowClusters | None = None
    lag: float = SETTLE_LAG

    @property
    def end(self) -> WindowClusters:
        return self.windows[-1]

    @property
    def settled(self) -> bool:
        return self.before is not None and self.before.partition == self.end.partition

    @property
    def pinwheel_rings(self) -> list[RingVerdict]:
        return [r for r in self.rings if r.cls == "pinwheel"]

    @property
    def pinwheels(self) -> list[RingVerdict]:
        """The largest set of pinwheel rings sharing no gel (module docstring)."""
        return disjoint_rings(self.pinwheel_rings, lambda ring: ring.gels)

    @property
    def n_pinwheels(self) -> int:
        return len(self.pinwheels)


def classify_clusters(ds: xr.Dataset, rule: AssemblyRule | None = None, *, step=None,
                      centre=None, lag: float = SETTLE_LAG, label: str = "",
                      variable: str = "mean_v", **overrides) -> ManyGelResult:
    """Read one replica by the N-gel rule (module docstring): the windows of ``window`` T0
    ending every ``step`` (default: the window) and at the last record, the rings of the
    last window judged, and the window ``lag`` before the end.  ``centre``: the box centre
    (x, y), if the dataset does not record its box."""
    rule = make_rule(rule, **overrides)
    ds = require_replica(ds, ("centroid", variable, GAP_VARIABLE))
    step = rule.window if step is None else positive("step", step)
    lag = positive("lag", lag)
    centre = box_centre(ds, centre)
    t = times(ds)
    ends = timeline_ends(float(t[0]), float(t[-1]), rule.window, step)
    windows = [window_clusters(ds, rule, t_end=e, centre=centre, variable=variable)
               for e in ends]
    final = windows[-1]
    members = {g: c.gels for c in final.clusters for g in c.gels}
    rings = [judge_ring(ds, loop, members[loop[0]], rule, variable=variable)
             for loop in final.rings]
    earlier = float(t[-1]) - lag
    before = None
    if earlier >= float(t[0]) + rule.window - 1e-9:
        match = [w for w in windows if abs(w.t_end - earlier) < 1e-6]
        before = match[0] if match else window_clusters(ds, rule, t_end=earlier, centre=centre,
                                                        variable=variable)
    return ManyGelResult(label, int(ds.sizes["gel"]), centre, windows, rings, before, lag)


# ----------------------------------------------------------------------------- text

def _cells(rows, ends, fmt):
    """Rows of table cells: one per label, one cell per window end ('' past a run's end)."""
    out = []
    for label, result in rows:
        by_end = {round(w.t_end, 6): w for w in result.windows}
        out.append([label] + [fmt(by_end[round(e, 6)]) if round(e, 6) in by_end else ""
                              for e in ends])
    return out


def _all_ends(results) -> list[float]:
    return sorted({round(w.t_end, 6) for r in results for w in r.windows})


def _grid(head, rows, prefix="") -> list[str]:
    widths = [max(len(str(x)) for x in col) for col in zip(head, *rows)]
    line = lambda cells: prefix + "  ".join(  # noqa: E731 - one table's format
        f"{str(c):<{w}}" if k == 0 else f"{str(c):>{w}}" for k, (c, w) in enumerate(zip(cells, widths)))
    return [line(head)] + [line(r) for r in rows]


def _f(x, spec=".2f"):
    return "-" if x is None or not np.isfinite(x) else format(x, spec)


def _cluster_cell(c: GelCluster) -> str:
    return f"{c.size}@{_f(c.distance, '.1f')}"


def rule_text(rule: AssemblyRule | None = None, step=None) -> str:
    """One line stating the rule the tables apply."""
    rule = rule if rule is not None else AssemblyRule()
    step = rule.window if step is None else step
    return (f"rule of issue 38 (analysis.many_gels): a pair is bonded when within "
            f"{rule.contact_gap:g} L0 at least once in >= {100 * rule.assembled_fraction:g} % "
            f"of the cycles (the gels' mean period) of a {rule.window:g} T0 window, windows "
            f"ending every {step:g} T0 and at the end; a cluster is a connected set of bonded "
            f"gels; a ring of four is a chordless 4-cycle of bonded neighbours, judged by the "
            f"four-gel rule, inside a larger cluster on its turn relative to the cluster's body")


def clusters_text(results, rule: AssemblyRule | None = None, step=None) -> str:
    """The text for ``chemotaxis analyze`` (every line starts with :data:`PREFIX`): the
    cluster sizes of every window, the largest cluster's distance from the box centre, the
    clusters at the end, the rings' verdicts and the pinwheels per replica."""
    results = list(results)
    p = PREFIX + " "
    ends = _all_ends(results)
    rows = [(r.label, r) for r in results]
    head = ["replica"] + [f"{e:.0f}" for e in ends]
    lines = [p + rule_text(rule, step),
             p + "clusters of >= 2 gels in each window (sizes; '-' none), at the window's end (T0):"]
    lines += _grid(head, _cells(rows, ends, lambda w: w.size_text()), p)
    lines.append(p + "the largest cluster's distance from the box centre (L0) in each window:")
    lines += _grid(head, _cells(rows, ends, lambda w: _f(w.clusters[0].distance, ".1f")
                                if w.largest >= 2 else "-"), p)
    lines.append(p + "at the end: each cluster of >= 2 gels as size@distance [gels] body turn "
                 "(rad in the last 2000 T0, same-sign blocks); settled: the same partition "
                 f"{results[0].lag if results else SETTLE_LAG:g} T0 before")
    for r in results:
        parts = [f"{_cluster_cell(c)} [{','.join(map(str, c.gels))}] {_f(c.body_turn, '+.3f')} "
                 f"{c.same_sign}/{c.n_blocks}" for c in r.end.clusters if c.size >= 2]
        alone = sum(c.size == 1 for c in r.end.clusters)
        lines.append(p + f"{r.label}: " + ("; ".join(parts) or "no cluster")
                     + f"; {alone} alone; settled {r.settled}"
                     + (f" ({r.end.note})" if r.end.note else ""))
    lines.append(p + "rings of four at the end (loop ccw), by the four-gel rule: class, turn "
                 "judged (relative to the body inside a larger cluster), the ring's own turn, "
                 "the body's, same-sign blocks, chirality, wave, against")
    for r in results:
        for ring in r.rings:
            v = ring.verdict
            lines.append(p + f"{r.label} ring {'-'.join(map(str, ring.gels))} in "
                         f"{len(ring.cluster)}: {v.cls} turn {_f(v.turn, '+.3f')}"
                         f"{' relative' if ring.relative else ''} own {_f(ring.ring_turn, '+.3f')}"
                         f" body {_f(ring.body_turn, '+.3f')} blocks {v.same_sign}/{len(v.blocks)} "
                         f"{v.chirality} wave {v.wave} against {v.wave_opposite_rotation} "
                         f"touched {_f(v.cycle_touch)}")
    lines += [p + line for line in pinwheel_text(results).splitlines()]
    return "\n".join(lines)


def pinwheel_counts(results) -> dict:
    """{replica label: (pinwheels sharing no gel, pinwheel rings, still rings, other rings)}."""
    return {r.label: (r.n_pinwheels, len(r.pinwheel_rings),
                      sum(x.cls == "still" for x in r.rings),
                      sum(x.group == "other" for x in r.rings)) for r in results}


def pinwheel_text(results) -> str:
    """Pinwheels per replica and how many replicas hold 0, 1, ... of them."""
    counts = pinwheel_counts(results)
    lines = ["pinwheels per replica (pinwheel rings sharing no gel; of all rings: pinwheel, "
             "still, other):"]
    for label, (n, pins, still, other) in counts.items():
        lines.append(f"{label}: {n} pinwheel(s); rings {pins} pinwheel, {still} still, "
                     f"{other} other")
    lines.append("replicas with n pinwheels: " + histogram_text([c[0] for c in counts.values()]))
    return "\n".join(lines)


def histogram_text(values, top: int = HISTOGRAM_TOP) -> str:
    """``0: 3, 1: 0, ..., 4: 1`` over ``0..max(top, max(values))``."""
    values = [int(v) for v in values]
    high = max([top] + values)
    return ", ".join(f"{k}: {values.count(k)}" for k in range(high + 1))


def seed_table(results) -> str:
    """Markdown: one row per replica, its clusters at the end and ``lag`` before, settled,
    the largest cluster and its distance from the box centre, the rings' classes and the
    pinwheels."""
    head = ["replica", "clusters at end", "before", "settled", "largest", "distance [L0]",
            "body turn [rad]", "rings", "pinwheel / still / other", "pinwheels"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in results:
        big = r.end.clusters[0] if r.end.clusters else None
        n, pins, still, other = pinwheel_counts([r])[r.label]
        cells = [r.label, r.end.size_text(), r.before.size_text() if r.before else "-",
                 str(r.settled), str(r.end.largest),
                 _f(big.distance, ".1f") if big is not None and big.size >= 2 else "-",
                 _f(big.body_turn, "+.3f") if big is not None and big.size >= 2 else "-",
                 str(len(r.rings)), f"{pins} / {still} / {other}", str(n)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def timeline_markdown(results) -> str:
    """Markdown: the clusters of >= 2 gels of every replica window by window, then the
    largest cluster and the number of clusters against time with their spread over
    replicas (mean, min-max)."""
    ends = _all_ends(results)
    head = "| replica | " + " | ".join(f"{e:.0f}" for e in ends) + " |"
    lines = ["clusters of >= 2 gels against time (window ends, T0):", "", head,
             "|" + "---|" * (len(ends) + 1)]
    for row in _cells([(r.label, r) for r in results], ends, lambda w: w.size_text()):
        lines.append("| " + " | ".join(row) + " |")
    for name, get in (("largest", lambda w: w.largest), ("clusters", lambda w: w.n_clusters)):
        cells = []
        for e in ends:
            values = [get(w) for r in results for w in r.windows if abs(w.t_end - e) < 1e-6]
            cells.append(f"{np.mean(values):.2f} ({min(values)}-{max(values)})" if values else "")
        lines.append(f"| {name}: mean (min-max) | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def rings_markdown(results) -> str:
    """Markdown list: every ring at the end of every replica with its verdict."""
    lines = []
    for r in results:
        for ring in r.rings:
            v = ring.verdict
            lines.append(f"- {r.label}: ring {'-'.join(map(str, ring.gels))} in a cluster of "
                         f"{len(ring.cluster)}: **{v.cls}**, turn {_f(v.turn, '+.3f')} rad"
                         + (f" relative to the body (own {_f(ring.ring_turn, '+.3f')}, body "
                            f"{_f(ring.body_turn, '+.3f')})" if ring.relative else "")
                         + f", {v.same_sign}/{len(v.blocks)} blocks, chirality {v.chirality}, "
                         f"wave {v.wave}, against its turn: {v.wave_opposite_rotation}")
    return "\n".join(lines) or "- no ring of four at the end of any replica"


def campaign_text(results, need: int | None = None, rule: AssemblyRule | None = None) -> str:
    """The campaign table's report of a folder of rows or colonies (Markdown): the rule, the
    seed table, the clusters against time, the rings, the pinwheels per replica, and how
    many replicas are settled against ``need`` (default: all)."""
    results = list(results)
    settled = sum(r.settled for r in results)
    unsettled = [r.label for r in results if not r.settled]
    need = len(results) if need is None else min(int(need), len(results))
    first, *rest = pinwheel_text(results).splitlines()
    parts = ["The N-gel " + rule_text(rule), "", seed_table(results), "", timeline_markdown(results), "",
             "rings of four at the end:", "", rings_markdown(results), "", first, ""]
    parts += [f"- {line}" for line in rest]
    if any(r.n_gels == REVIEW_COLONY for r in results):
        parts.append(f"- {REVIEW_TEXT}")
    parts += ["",
             f"settled (the same cluster partition at the end and "
             f"{results[0].lag if results else SETTLE_LAG:g} T0 before): {settled} of "
             f"{len(results)} (need {need}): " + ("stop" if settled >= need else "extend")
             + "; not settled: " + (", ".join(unsettled) or "none")]
    return "\n".join(parts)
