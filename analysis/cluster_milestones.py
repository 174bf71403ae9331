"""When a row or a colony gathers: the time to the first pair, to clusters of two or three,
to every gel in a cluster and to one cluster of all (issue 38, item 3).

The review's row "arrange[s] themselves first in smaller clusters of two or three gels and
then finally in a single cluster". Each stage is read off the windows of the N-gel rule
(:func:`analysis.many_gels.classify_clusters`: a pair is bonded when its gels touch in
>= 80 % of the cycles of a 1000 T0 window). The time of a stage is the end of the first
window in which it holds:

* **first touch**: the first record in which any two gels' surfaces come within the
  rule's contact gap (1 L0). This is the only time read from the records, not from the
  windows; it bounds the first pair from below;
* **first pair**: a bonded pair;
* **clusters of 2-3** (*project*: the review gives no count): the clusters of two or more
  gels all hold two or three, and together they hold at least half the gels;
* **all in clusters**: no gel is alone;
* **one cluster**: one cluster holds every gel;
* **kept**: one cluster of every gel in the last window as well;
* **held**: of the windows from the first one cluster on, how many hold one cluster (a
  row that gathers and parts again holds it in some of them only).

A stage that never holds has the time NaN, printed ``-``.  Reads the rule's results only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from analysis.clusters import GAP_VARIABLE

#: the clusters of the "2-3" stage hold at most this many gels each
SMALL_CLUSTER = 3
#: ... and together at least this share of the gels
SMALL_SHARE = 0.5


@dataclass(frozen=True)
class Milestones:
    """The stages of one replica (module docstring); times in T0, NaN if never."""

    label: str
    first_touch: float
    first_pair: float
    small_clusters: float
    all_in_clusters: float
    one_cluster: float
    kept: bool
    held: tuple[int, int] = (0, 0)     # (windows with one cluster, windows since the first)


def _first(windows, holds) -> float:
    for w in windows:
        if holds(w):
            return float(w.t_end)
    return math.nan


def _small(window, n_gels: int) -> bool:
    sizes = [s for s in window.sizes if s >= 2]
    return bool(sizes) and max(sizes) <= SMALL_CLUSTER and sum(sizes) >= SMALL_SHARE * n_gels


def first_touch(ds, gap: float) -> float:
    """The first recorded time at which two different gels' surfaces are within ``gap``."""
    g = ds[GAP_VARIABLE].values
    n = g.shape[1]
    off = ~np.eye(n, dtype=bool)
    close = np.any((g < gap) & off[None, :, :], axis=(1, 2))
    hit = np.flatnonzero(close)
    return float(ds["time"].values[hit[0]]) if hit.size else math.nan


def milestones(ds, result, gap: float = 1.0) -> Milestones:
    """The stages of a replica from its N-gel ``result`` (a
    :class:`analysis.many_gels.ManyGelResult`) and its dataset ``ds`` (for the first touch).
    ``gap``: the rule's contact gap (L0)."""
    n, ws = result.n_gels, result.windows
    one = _first(ws, lambda w: w.largest == n)
    since = [w for w in ws if w.t_end >= one]          # none when one cluster never forms
    return Milestones(
        result.label, first_touch(ds, gap),
        _first(ws, lambda w: w.n_clusters >= 1),
        _first(ws, lambda w: _small(w, n)),
        _first(ws, lambda w: min(w.sizes) >= 2),
        one, bool(ws and ws[-1].largest == n),
        (sum(w.largest == n for w in since), len(since)))


def _cell(x: float) -> str:
    return "-" if not np.isfinite(x) else f"{x:.0f}"


def _spread(values) -> str:
    v = np.asarray([x for x in values if np.isfinite(x)], dtype=float)
    if not v.size:
        return "-"
    return f"{np.median(v):.0f} ({v.min():.0f}-{v.max():.0f})"


FIELDS = (("first touch", "first_touch"), ("first pair", "first_pair"),
          ("clusters of 2-3", "small_clusters"), ("all in clusters", "all_in_clusters"),
          ("one cluster", "one_cluster"))


def milestones_markdown(stages) -> str:
    """A Markdown table: one row per replica, then the median (min-max) over the replicas
    that reached each stage, and how many did."""
    stages = list(stages)
    head = ["replica"] + [name for name, _ in FIELDS] + ["one cluster at the end",
                                                         "windows in one cluster since"]
    rows = [[m.label] + [_cell(getattr(m, key)) for _, key in FIELDS]
            + [str(m.kept), f"{m.held[0]} of {m.held[1]}" if m.held[1] else "-"]
            for m in stages]
    rows.append(["median (min-max)"] + [_spread(getattr(m, key) for m in stages)
                                        for _, key in FIELDS] + ["", ""])
    rows.append(["replicas reaching it"]
                + [f"{sum(np.isfinite(getattr(m, key)) for m in stages)} of {len(stages)}"
                   for _, key in FIELDS]
                + [f"{sum(m.kept for m in stages)} of {len(stages)}",
                   f"{sum(m.held[0] for m in stages)} of {sum(m.held[1] for m in stages)}"])
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)
