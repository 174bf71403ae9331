"""Whether a cluster in a line parts where its waves meet (issue 38, item 3: why the row of
eight parts inside).

A pinwheel turns against its wave (docs/results.md): each gel moves toward the neighbour
that fired before it. In a line fired from both ends, the waves meet at a gel that fires
after both its neighbours. If each gel moves toward the side its wave came from, the gels
on either side of that meeting move apart, and the line parts next to it. This module
checks that against every parting of a cluster in a line
(:func:`analysis.cluster_partings.partings` of clusters that are chains,
:func:`analysis.chain_waves.is_chain`):

* the firing lags along the cluster over the window before it parts
  (:func:`analysis.chain_waves.chain_wave`: pair ``k`` joins the k-th and (k+1)-th gel
  along the long axis; its lag is positive when the (k+1)-th fires later);
  a line whose long-axis order does not follow its bonds (bent) is left out;
* a **meeting**: an inner gel ``m`` that fires after both neighbours (pair ``m - 1``
  positive, pair ``m`` negative). Its two pairs are the **meeting bonds**. The signs alone
  decide, however small the lag;
* a cut is **at a meeting** when it is a meeting bond. By **chance**, with each cut
  equally likely at any of the cluster's ``n - 1`` bonds, a cut is at a meeting with the
  probability (meeting bonds) / (n - 1). The expected count is the sum over the cuts.

Reads datasets and the rule's results only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from analysis.chain_waves import chain_wave, is_chain
from analysis.cluster_partings import partings


@dataclass(frozen=True)
class PartingWaves:
    """The firing along one cluster in a line before it parts (module docstring)."""

    label: str
    t_from: float
    order: tuple[int, ...]          # the gels along the cluster
    lags: tuple[float, ...]         # pair k: (k+1)-th gel's firing minus the k-th's, T0
    meetings: tuple[int, ...]       # the gels that fire after both neighbours
    cut_bonds: tuple[int, ...]      # the cuts as pair indices along the order
    at_meeting: tuple[bool, ...]    # per cut: is it a meeting bond?
    chance: float                   # probability that a cut at a random bond is a meeting bond


def meeting_positions(lags) -> list[int]:
    """Positions ``m`` along a line (1 to n - 2) of the gels that fire after both
    neighbours: ``lags[m - 1] > 0 > lags[m]``."""
    lags = np.asarray(lags, dtype=float)
    return [m for m in range(1, lags.size) if lags[m - 1] > 0 > lags[m]]


def parting_waves(ds, result, parted=None, min_size: int = 3) -> list[PartingWaves]:
    """The firing before every parting of a cluster in a line of at least ``min_size``
    gels in one replica (its dataset ``ds`` and its N-gel ``result``); ``parted``: its
    partings, when already found (:func:`analysis.cluster_partings.partings`)."""
    windows = {float(w.t_end): w for w in result.windows}
    out = []
    for p in partings(result, min_size=min_size) if parted is None else parted:
        if p.size < min_size:
            continue
        before = windows[p.t_from]
        if not is_chain(p.gels, before.bonds):
            continue
        wave = chain_wave(ds, p.gels, before.window[1] - before.window[0], t_end=p.t_from)
        if len(wave.lags) != len(wave.order) - 1 or not np.all(np.isfinite(wave.lags)):
            continue
        order = tuple(wave.order)
        meets = meeting_positions(wave.lags)
        bonds = {k for m in meets for k in (m - 1, m)}
        if any(abs(order.index(i) - order.index(j)) != 1 for i, j in p.cut):
            continue   # a bent line: its long axis does not follow its bonds
        cuts = tuple(sorted(min(order.index(i), order.index(j)) for i, j in p.cut))
        out.append(PartingWaves(p.label, p.t_from, order, tuple(wave.lags),
                                tuple(order[m] for m in meets), cuts,
                                tuple(k in bonds for k in cuts),
                                len(bonds) / (len(order) - 1)))
    return out


def _tally(found) -> str:
    hits = sum(sum(w.at_meeting) for w in found)
    cuts = sum(len(w.cut_bonds) for w in found)
    expected = sum(w.chance * len(w.cut_bonds) for w in found)
    return f"{hits} of {cuts}; by chance {expected:.1f}"


def parting_waves_text(found, n_gels: int | None = None) -> str:
    """One line per parting of a cluster in a line, and the count of cuts at a meeting
    against the count expected by chance (with ``n_gels``, that of the clusters of all gels
    apart); empty when there is none."""
    found = list(found)
    if not found:
        return ""
    head = ("where the waves meet, before a cluster in a line parts (analysis.parting_waves; "
            "lags of neighbours along the cluster in the window before, + when the next "
            "fires later; a meeting: a gel firing after both neighbours; a cut at a "
            "meeting: one of that gel's two bonds):")
    lines = [head, ""]
    for w in found:
        lags = " ".join(f"{x:+.1f}" for x in w.lags)
        meets = ", ".join(map(str, w.meetings)) or "none"
        cuts = ", ".join(f"{w.order[k]}-{w.order[k + 1]} ({'at a meeting' if at else 'not'})"
                         for k, at in zip(w.cut_bonds, w.at_meeting))
        lines.append(f"- {w.label}, {w.t_from:.0f} T0: gels {'-'.join(map(str, w.order))}, "
                     f"lags [{lags}] T0; meetings at gel {meets}; cut {cuts}")
    lines.append(f"- cuts at a meeting: {_tally(found)} (each cut at a random bond of its "
                 "cluster)")
    whole = [w for w in found if len(w.order) == n_gels]
    if whole:
        lines.append(f"- of the clusters of all {n_gels} gels: {_tally(whole)}")
    return "\n".join(lines)
