"""Whether waves run through a cluster of gels in a line, from the gels' firing order along
it: the row's "cluster continues to oscillate with waves propagating throughout the array
of gels".

Over the last ``window`` T0 of one replica (the assembly rule's 1000 T0), for the gels of
one cluster:

* **order**: the gels sorted by their position along the cluster's long axis (the first
  principal axis of their centroids at the window's last record), so a row is read end to
  end, from small x (:func:`long_axis_order`);
* **firings**: each gel's upward crossings of its ``mean_v`` level and its own period
  (:func:`analysis.firing.gel_events`); the period ``P`` is the mean of the gels' own;
* **lag** of each neighbour pair along the order, ``(k, k + 1)``: gel k + 1's firing
  nearest each of gel k's, within ``P / 2``, minus it (:func:`analysis.firing.pair_lags`),
  their circular mean (:func:`analysis.firing.circular_lag`); positive when the next gel
  along the axis fires later;
* **verdict**, with ``tau = P /`` :data:`IN_PHASE_FRACTION`:
  ``in phase`` when every pair's ``|lag| < tau`` (the gels fire together, no wave);
  ``travelling`` when every pair's lag has one sign and at least half of them exceed
  ``tau`` (a wave from one end to the other; its ``source`` is the end that fires first);
  ``outward`` when the lags go from negative to positive once along the order, each pair
  beyond ``tau`` in the sign of its side except at most one in phase at the change (a
  pacemaker inside, one gel or two firing together: waves run from gel ``source`` to both
  ends); ``inward`` the opposite (the ends fire first); ``irregular`` otherwise, or when a
  gel does not oscillate or a pair has no lag.

``wave_speed``: the distance between the first and the last gel's centroids over the time
the wave takes from one to the other (the sum of the lags along the way), for a travelling
wave; NaN otherwise.  Reads datasets only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from analysis.dataset import times, xy_positions
from analysis.firing import circular_lag, gel_events, pair_lags

WINDOW = 1000.0
#: a pair is "in phase" when its lag is below the period over this
IN_PHASE_FRACTION = 20.0


@dataclass
class ChainWave:
    """The firing order along one cluster (module docstring)."""

    order: list[int]                 # gels along the long axis
    period: float
    lags: list[float]                # pair (k, k + 1) along the order, T0
    verdict: str
    source: int | None = None        # the gel the wave starts from
    wave_speed: float = float("nan")  # L0 per T0, a travelling wave only
    firing_order: list[int] = field(default_factory=list)  # gels by their mean phase

    def text(self) -> str:
        lags = ", ".join(f"{x:+.1f}" for x in self.lags)
        where = f" from gel {self.source}" if self.source is not None else ""
        speed = f", {self.wave_speed:.2f} L0/T0" if np.isfinite(self.wave_speed) else ""
        return (f"{self.verdict}{where}{speed}: gels along the cluster "
                f"{'-'.join(map(str, self.order))}, lags [{lags}] T0 of a period "
                f"{self.period:.1f} T0, firing order {'-'.join(map(str, self.firing_order))}")


def long_axis_order(xy: np.ndarray) -> np.ndarray:
    """Positions (rows of ``xy``) sorted along their first principal axis, pointed along its
    larger component: a row is read from small x, a column from small y."""
    xy = np.asarray(xy, dtype=float)
    centred = xy - xy.mean(axis=0)
    if len(xy) < 2:
        return np.arange(len(xy))
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    axis = vt[0]
    axis = axis * np.sign(axis[np.argmax(np.abs(axis))])  # its larger component positive
    return np.argsort(centred @ axis, kind="stable")


def classify_lags(lags, period: float) -> tuple[str, int | None]:
    """(verdict, index along the order of the source) of a chain's pair lags (module
    docstring); the source index is 0 or the last for a travelling wave, the gel where the
    lags change sign for an outward one."""
    lags = np.asarray(lags, dtype=float)
    if lags.size == 0 or not np.all(np.isfinite(lags)) or not period > 0:
        return "irregular", None
    tau = period / IN_PHASE_FRACTION
    if np.all(np.abs(lags) < tau):
        return "in phase", None
    big = np.abs(lags) >= tau
    if np.all(lags > 0) and big.sum() >= 0.5 * lags.size:
        return "travelling", 0
    if np.all(lags < 0) and big.sum() >= 0.5 * lags.size:
        return "travelling", lags.size
    # one change of sign along the order, with at most one pair in phase, at the change
    small = np.flatnonzero(~big)
    signs = np.sign(lags[big])
    change = np.flatnonzero(np.diff(signs) != 0)
    at_change = small.size == 0 or (small.size == 1 and 0 < small[0] < lags.size - 1
                                    and np.sign(lags[small[0] - 1]) != np.sign(lags[small[0] + 1]))
    if change.size == 1 and at_change:
        k = int(np.flatnonzero(big)[change[0]]) + 1   # the gel after the last pair of the first sign
        if signs[0] < 0 < signs[-1]:
            return "outward", k
        return "inward", None
    return "irregular", None


def chain_wave(ds: xr.Dataset, gels, window: float = WINDOW, *, t_end: float | None = None,
               variable: str = "mean_v") -> ChainWave:
    """The firing order along ``gels`` (one cluster) over ``[t_end - window, t_end]``."""
    gels = [int(g) for g in gels]
    t = times(ds)
    t_end = float(t[-1]) if t_end is None else float(t_end)
    keep = (t >= t_end - window - 1e-9) & (t <= t_end + 1e-9)
    tw = t[keep]
    v = ds[variable].transpose("time", "gel").values[keep]
    xy = xy_positions(ds)[keep][-1]
    order = [gels[i] for i in long_axis_order(xy[gels])]
    firings = {}
    periods = []
    for g in order:
        events = gel_events(tw, v[:, g])
        firings[g] = np.asarray(events.firing, dtype=float)
        if np.isfinite(events.period):
            periods.append(float(events.period))
    if len(periods) < len(order):
        return ChainWave(order, float("nan"), [], "irregular")
    period = float(np.mean(periods))
    lags = [circular_lag(pair_lags(firings[a], firings[b], period), period)[0]
            for a, b in zip(order[:-1], order[1:])]
    verdict, k = classify_lags(lags, period)
    source = None if k is None else order[k]
    # every gel's phase relative to the first along the order, by the lags summed
    phase = np.concatenate([[0.0], np.cumsum(lags)]) if np.all(np.isfinite(lags)) else None
    firing_order = ([order[i] for i in np.argsort(phase, kind="stable")] if phase is not None
                    else [])
    speed = float("nan")
    if verdict == "travelling":
        distance = float(np.linalg.norm(xy[order[-1]] - xy[order[0]]))
        speed = distance / abs(float(np.sum(lags)))
    return ChainWave(order, period, [float(x) for x in lags], verdict, source, speed,
                     firing_order)


def is_chain(gels, bonds) -> bool:
    """Whether the bonds among ``gels`` form one path (a line of gels, no branch or loop)."""
    gels = set(int(g) for g in gels)
    edges = [(int(i), int(j)) for i, j, *_ in bonds if int(i) in gels and int(j) in gels]
    if len(gels) < 2 or len(edges) != len(gels) - 1:
        return False
    degree = {g: 0 for g in gels}
    for i, j in edges:
        degree[i] += 1
        degree[j] += 1
    return max(degree.values()) <= 2 and sum(d == 1 for d in degree.values()) == 2


def chain_waves_text(replicas, results, min_size: int = 3) -> str:
    """Markdown list: the firing order along every cluster of at least ``min_size`` gels at
    the end of each replica whose bonds form a line (``replicas``: (seed, dataset) pairs;
    ``results``: their :class:`analysis.many_gels.ManyGelResult`), or '' when none is."""
    lines = []
    for (_, ds), r in zip(replicas, results):
        end = r.end
        for c in end.clusters:
            if c.size >= min_size and is_chain(c.gels, end.bonds):
                w = chain_wave(ds, c.gels, end.window[1] - end.window[0], t_end=end.window[1])
                lines.append(f"- {r.label}: cluster of {c.size}: {w.text()}")
    if not lines:
        return ""
    return ("waves along the clusters in a line at the end (analysis.chain_waves; lags of "
            "neighbours along the cluster, + when the next fires later):\n\n" + "\n".join(lines))
