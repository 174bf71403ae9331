"""Where a cluster parts: the bonds cut between one window and the next (issue 38, item 3).

The row of eight gathers into one cluster and parts again (results/many-gels-n8). This
module says where it parts, from the windows of the N-gel rule
(:func:`analysis.many_gels.classify_clusters`; a pair is bonded when its gels touch in
>= 80 % of the cycles of a 1000 T0 window):

* a cluster of window k **parts** when its gels lie in more than one cluster of window
  k + 1. Its **pieces** are its gels grouped by their cluster of window k + 1 (a piece
  that joins gels from outside counts its own gels only);
* its **cut bonds** are its bonds of window k whose two gels lie in different pieces: the
  places where it came apart (a bond lost inside a piece is not a cut);
* a cut bond is **at an end** when one of its gels had that one bond only in the cluster
  at window k: a chain's end gel, or a gel hanging on by one bond. The others are
  **inner**. A cut at an end takes one gel away; an inner cut splits the cluster into
  pieces of two or more (in a chain) or leaves it joined round another way (in a loop it
  takes two cuts).

With the replica's dataset, each cut bond carries the median surface gap of its two gels
over the window before and the window after (``surface_gap``; gels that breathe touch
while swollen, so a bonded pair's median gap is some L0 above the rule's 1 L0): how far
the cut opened.

Clusters of fewer than ``min_size`` gels (default 3) are left out: a pair that parts has
only its one bond, at an end. Reads the rule's results only.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

import numpy as np

from analysis.clusters import GAP_VARIABLE

#: clusters smaller than this are not followed (a pair's one bond is always at an end)
MIN_SIZE = 3


@dataclass(frozen=True)
class Parting:
    """One cluster that parts between two windows (module docstring)."""

    label: str
    t_from: float                      # the end of the window in which it was whole, T0
    t_to: float                        # the end of the next window
    gels: tuple[int, ...]              # the cluster, ascending
    pieces: tuple[int, ...]            # sizes of its pieces, largest first
    cut: tuple[tuple[int, int], ...]   # its bonds between different pieces
    at_end: tuple[bool, ...]           # per cut bond: does it hold a gel of one bond?
    gap_before: tuple[float, ...] = ()  # per cut bond: median surface gap, window before, L0
    gap_after: tuple[float, ...] = ()   # ... and the window after (NaN without a dataset)

    @property
    def size(self) -> int:
        return len(self.gels)


def _bond_pairs(window) -> set:
    return {(min(i, j), max(i, j)) for i, j, _ in window.bonds}


def _median_gaps(ds, window, cut) -> tuple[float, ...]:
    if ds is None:
        return tuple(math.nan for _ in cut)
    t = ds["time"].values
    rows = (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)
    gap = ds[GAP_VARIABLE].values[rows]
    return tuple(float(np.median(gap[:, i, j])) if gap.shape[0] else math.nan for i, j in cut)


def partings(result, ds=None, min_size: int = MIN_SIZE) -> list[Parting]:
    """Every parting of a cluster of at least ``min_size`` gels in one replica's N-gel
    ``result`` (a :class:`analysis.many_gels.ManyGelResult`), in time order; with the
    replica's dataset ``ds``, the cut bonds' median gaps (module docstring)."""
    found = []
    windows = result.windows
    for before, after in zip(windows, windows[1:]):
        home = {g: k for k, c in enumerate(after.clusters) for g in c.gels}
        bonds = _bond_pairs(before)
        for cluster in before.clusters:
            gels = sorted(cluster.gels)
            if len(gels) < min_size:
                continue
            pieces = Counter(home[g] for g in gels)
            if len(pieces) < 2:
                continue
            inside = [(i, j) for i, j in sorted(bonds) if i in cluster.gels and j in cluster.gels]
            degree = Counter(g for pair in inside for g in pair)
            cut = tuple((i, j) for i, j in inside if home[i] != home[j])
            found.append(Parting(result.label, float(before.t_end), float(after.t_end),
                                 tuple(gels), tuple(sorted(pieces.values(), reverse=True)),
                                 cut, tuple(degree[i] == 1 or degree[j] == 1 for i, j in cut),
                                 _median_gaps(ds, before.window, cut),
                                 _median_gaps(ds, after.window, cut)))
    return found


def _cut_text(pair, end, before, after) -> str:
    where = "end" if end else "inner"
    if math.isfinite(before) and math.isfinite(after):
        where += f", gap {before:.1f} -> {after:.1f} L0"
    return f"{pair[0]}-{pair[1]} ({where})"


def parting_line(p: Parting) -> str:
    """``seed 3: 4000 -> 5000 T0, 8 into 5+3, cut 4-5 (inner, gap 2.3 -> 5.5 L0)``."""
    nan = (math.nan,) * len(p.cut)
    cuts = ", ".join(_cut_text(*c) for c in zip(p.cut, p.at_end, p.gap_before or nan,
                                                 p.gap_after or nan))
    return (f"{p.label}: {p.t_from:.0f} -> {p.t_to:.0f} T0, {p.size} into "
            f"{'+'.join(map(str, p.pieces))}, cut {cuts or 'none'}")


def partings_text(all_partings, n_gels: int | None = None) -> str:
    """The partings of a campaign, one line each, and the count of cuts at an end against
    inner ones; with ``n_gels``, those of the clusters of all gels counted apart."""
    all_partings = list(all_partings)
    head = ("clusters that part between windows (analysis.cluster_partings; cut: a bond of "
            "the earlier window between gels the later one puts in different clusters; at an "
            f"end: a gel of one bond in its cluster; clusters of >= {MIN_SIZE} gels):")
    if not all_partings:
        return head + "\n\n- no cluster parts"
    lines = [head, ""] + [f"- {parting_line(p)}" for p in all_partings]
    lines.append(f"- {_count(all_partings)}")
    if n_gels is not None:
        whole = [p for p in all_partings if p.size == n_gels]
        if whole:
            lines.append(f"- of the clusters of all {n_gels} gels: {_count(whole)}")
    return "\n".join(lines)


def _count(ps) -> str:
    ends = sum(sum(p.at_end) for p in ps)
    cuts = sum(len(p.cut) for p in ps)
    lone = sum(p.pieces.count(1) for p in ps)
    return (f"{len(ps)} parting(s), {cuts} cut bond(s): {ends} at an end, {cuts - ends} "
            f"inner; {lone} piece(s) of one gel" + _gap_summary(ps))


def _gap_summary(ps) -> str:
    before = [g for p in ps for g in p.gap_before if math.isfinite(g)]
    after = [g for p in ps for g in p.gap_after if math.isfinite(g)]
    if not before or not after:
        return ""
    return (f"; the cut bonds' median gap {np.median(before):.1f} L0 before (range "
            f"{min(before):.1f}-{max(before):.1f}), {np.median(after):.1f} after "
            f"({min(after):.1f}-{max(after):.1f})")
