"""The assembly rule for breathing gels (issue 29, item 1): pinwheel, still, or other.

Gels whose size swings by +-20 % every cycle touch while swollen and part while shrunk, so
a rule on the records (:func:`analysis.screen_table.closed_assembly`: every pair below
0.5 L0 in half the records) undercounts their assemblies.  This rule reads the gels cycle
by cycle instead.  For one replica, with ``t_end`` its last record:

* **the cycle** ``P`` is the mean of the gels' own periods over the window
  ``[t_end - window, t_end]`` (``window`` = :data:`WINDOW` = 1000 T0): each gel's period is
  the slope of its upward ``mean_v`` crossings (:func:`analysis.oscillation.frequencies`),
  and ``P = mean_g P_g`` over the oscillating gels.  The mean of ``mean_v`` over the four
  gels would beat four times as fast in a ring whose wave circles, so it is not used.
* **the cycles** are the ``n = floor(window / P)`` whole cycles of the window counted back
  from ``t_end``: cycle ``k`` is ``[t_end - (n - k) P, t_end - (n - k - 1) P)`` (the last
  one closed), ``k = 0 .. n-1``.
* **the neighbour pairs** are those of :func:`analysis.ring.ring_neighbours` (each gel with
  its two nearest gels at the first record: the four sides of the square); a pair's gap is
  ``min(surface_gap[i, j], surface_gap[j, i])`` (:func:`pair_gaps`).
* a pair **touches in a cycle** when its smallest recorded gap in the cycle is below
  ``contact_gap`` (:data:`analysis.clusters.CONTACT_GAP` = 1 L0); its **cycle fraction** is
  the fraction of the ``n`` cycles in which it touches.
* **Assembled**: every neighbour pair touches in at least ``assembled_fraction``
  (:data:`ASSEMBLED_FRACTION` = 0.8) of the cycles: ``min over pairs of the cycle fraction
  >= 0.8`` (:func:`cycle_touch_fraction`).
* **the turn**: Theta(t) is the ring's rotation angle (:func:`analysis.rotation.rotation_angle`,
  the mean unwrapped polar angle of the gels about their centre; + is counter-clockwise
  seen from above).  The turn over an interval ``[a, b]`` is the least-squares slope of
  Theta over the records in it times ``b - a`` (:func:`turn_angle`); the span is the last
  ``turn_span`` (:data:`TURN_SPAN` = 2000 T0, or the whole run if it is shorter), cut into
  ``n_blocks`` (:data:`N_BLOCKS` = 8) equal blocks (250 T0 each).
* **Pinwheel**: assembled, ``|turn over the span| > pinwheel_turn`` (:data:`PINWHEEL_TURN` =
  0.25 rad), and at least ``same_sign_blocks`` (:data:`SAME_SIGN_BLOCKS` = 7) of the blocks
  turn with the sign of the whole span.  Its chirality is ``ccw`` for a positive turn,
  ``cw`` for a negative one.
* **Still**: assembled and ``|turn over the span| < still_turn`` (:data:`STILL_TURN` =
  0.05 rad).
* otherwise ``assembled_unsteady`` (assembled, neither pinwheel nor still) or
  ``not_assembled``; both count as *other* in the tables.

For runs of more gels than a ring (the row of eight, the colony of sixteen),
:func:`window_bonds` applies the same contact test to every pair over a window: two gels are
*bonded* when they touch in at least ``assembled_fraction`` of the cycles.
:func:`cycle_clusters` gives the connected components of the bonds over the last window, and
:mod:`analysis.many_gels` gives them window by window, with the rings of four inside them
judged by this rule (:func:`classify_assembly` with the ring's loop as ``pairs`` and, inside
a larger cluster, the cluster's body turn as ``turn_reference``).

A replica without recorded ``surface_gap``, or whose gels do not oscillate in the window
(no period, so no cycles), is ``not_assembled`` with the reason in
:attr:`AssemblyVerdict.note`.  Records are what the file keeps: in a compacted file (every
4th record, about 10 per cycle) a pair's closest approach in a cycle is the smallest of
those records, which can only overstate the gap.

:func:`classify_assembly` returns an :class:`AssemblyVerdict` with every figure behind the
class (cycle fractions, the worst pair's closest approach per cycle, the block turns, the
wave around the ring and whether it runs against the rotation, the frequency, R).  Reads
datasets only.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields

import numpy as np
import xarray as xr

from gel_errors import ParameterError
from analysis.clusters import CONTACT_GAP, GAP_VARIABLE
from analysis.dataset import require_replica, times, xy_positions
from analysis.oscillation import frequencies, wave_direction
from analysis.ring import ring_neighbours
from analysis.rotation import fit_slope, rotation_angle

#: window the cycles are read over (T0), ending at the last record
WINDOW = 1000.0
#: fraction of the cycles in which every neighbour pair must touch at least once
ASSEMBLED_FRACTION = 0.8
#: span over which the turn is measured (T0), ending at the last record
TURN_SPAN = 2000.0
#: blocks the span is cut into, and how many of them must turn with the span's sign
N_BLOCKS = 8
SAME_SIGN_BLOCKS = 7
#: a pinwheel turns by more than this over the span (rad); a still assembly by less than
PINWHEEL_TURN = 0.25
STILL_TURN = 0.05

#: the classes, in table order; the last two are "other"
CLASSES = ("pinwheel", "still", "assembled_unsteady", "not_assembled")
#: one letter per class, for rows of classes against time or per seed
LETTERS = {"pinwheel": "P", "still": "S", "assembled_unsteady": "u", "not_assembled": "n"}


def group_of(cls: str) -> str:
    """``pinwheel``, ``still`` or ``other`` (the two remaining classes)."""
    return cls if cls in ("pinwheel", "still") else "other"


def positive(name, value):
    """``value`` as a float, checked finite and > 0 (a :class:`gel_errors.ParameterError`
    naming ``name`` otherwise, for a non-number too)."""
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, "a finite number > 0") from None
    if not (np.isfinite(value) and value > 0.0):
        raise ParameterError(name, value, "a finite number > 0")
    return value


def _count(name, value, low, high):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not low <= value <= high:
        raise ParameterError(name, value, f"an integer {low} <= value <= {high}")
    return int(value)


@dataclass(frozen=True)
class AssemblyRule:
    """The thresholds of the rule (module docstring), checked when made: a bad value raises
    :class:`gel_errors.ParameterError` naming the parameter and its allowed range."""

    window: float = WINDOW
    contact_gap: float = CONTACT_GAP
    assembled_fraction: float = ASSEMBLED_FRACTION
    turn_span: float = TURN_SPAN
    n_blocks: int = N_BLOCKS
    same_sign_blocks: int = SAME_SIGN_BLOCKS
    pinwheel_turn: float = PINWHEEL_TURN
    still_turn: float = STILL_TURN

    def __post_init__(self):
        for name in ("window", "contact_gap", "turn_span", "pinwheel_turn"):
            object.__setattr__(self, name, positive(name, getattr(self, name)))
        fraction = self.assembled_fraction
        try:
            fraction = float(fraction)
        except (TypeError, ValueError):
            fraction = float("nan")
        if not 0.0 < fraction <= 1.0:
            raise ParameterError("assembled_fraction", self.assembled_fraction,
                                 "a fraction 0 < value <= 1")
        object.__setattr__(self, "assembled_fraction", fraction)
        _count("n_blocks", self.n_blocks, 1, 10_000)
        _count("same_sign_blocks", self.same_sign_blocks, 1, int(self.n_blocks))
        still = self.still_turn
        try:
            still = float(still)
        except (TypeError, ValueError):
            still = float("nan")
        if not (np.isfinite(still) and 0.0 < still <= self.pinwheel_turn):
            raise ParameterError("still_turn", self.still_turn,
                                 f"a number 0 < value <= pinwheel_turn = {self.pinwheel_turn:g}")
        object.__setattr__(self, "still_turn", still)

    @classmethod
    def names(cls) -> list[str]:
        return [f.name for f in fields(cls)]


def make_rule(rule: AssemblyRule | None = None, **overrides) -> AssemblyRule:
    """``rule`` (default :class:`AssemblyRule`) with ``overrides``; an unknown name raises."""
    base = rule if rule is not None else AssemblyRule()
    unknown = sorted(set(overrides) - set(AssemblyRule.names()))
    if unknown:
        raise ParameterError("rule", unknown, f"thresholds among {AssemblyRule.names()}")
    if not overrides:
        return base
    return AssemblyRule(**{**asdict(base), **overrides})


# ----------------------------------------------------------------------------- cycles

def mean_period(ds: xr.Dataset, variable: str = "mean_v") -> tuple[float, np.ndarray]:
    """(P, per-gel periods): the mean over the oscillating gels of each gel's own period of
    ``variable`` over the whole of ``ds`` (NaN when no gel oscillates)."""
    period = frequencies(ds, variable, late_fraction=1.0)["period"].values
    ok = np.isfinite(period) & (period > 0)
    return (float(period[ok].mean()) if ok.any() else float("nan")), period


def cycle_edges(t_from: float, t_end: float, period: float) -> np.ndarray:
    """Edges of the ``n = floor((t_end - t_from) / period)`` whole cycles ending at ``t_end``:
    ``t_end - period * (n, n-1, ..., 0)``; empty when no whole cycle fits or P is NaN."""
    if not (np.isfinite(period) and period > 0):
        return np.empty(0)
    n = int(np.floor((t_end - t_from) / period + 1e-9))
    if n < 1:
        return np.empty(0)
    return t_end - period * np.arange(n, -1, -1, dtype=float)


def pair_gaps(ds: xr.Dataset, pairs) -> np.ndarray:
    """Surface gap of each pair at each record, ``min(gap[i, j], gap[j, i])`` (NaN only when
    both are): shape (time, pair)."""
    gap = np.asarray(ds[GAP_VARIABLE].transpose("time", "gel", "gel_other").values, dtype=float)
    return np.stack([np.fmin(gap[:, i, j], gap[:, j, i]) for i, j in pairs], axis=1)


def closest_per_cycle(t: np.ndarray, gaps: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Smallest gap of each pair in each cycle, shape (cycle, pair): the records with
    ``edges[k] <= t < edges[k+1]`` (the last cycle closed at its end); NaN for a cycle
    without records."""
    n = max(len(edges) - 1, 0)
    out = np.full((n, gaps.shape[1]), np.nan)
    tol = 1e-9 * max(1.0, float(np.max(np.abs(edges)))) if n else 0.0
    for k in range(n):
        upper = (t <= edges[k + 1] + tol) if k == n - 1 else (t < edges[k + 1] - tol)
        rows = (t >= edges[k] - tol) & upper
        if rows.any():
            with np.errstate(all="ignore"):
                out[k] = np.nanmin(np.where(np.isfinite(gaps[rows]), gaps[rows], np.inf), axis=0)
    out[np.isinf(out)] = np.nan
    return out


def cycle_touch_fraction(closest: np.ndarray, contact_gap: float = CONTACT_GAP) -> float:
    """``min over pairs of (cycles in which the pair's closest gap < contact_gap) / cycles``:
    the fraction the rule compares with ``assembled_fraction`` (NaN without cycles)."""
    if closest.size == 0:
        return float("nan")
    return float(np.min(np.mean(closest < contact_gap, axis=0)))


def all_pairs_cycle_fraction(closest: np.ndarray, contact_gap: float = CONTACT_GAP) -> float:
    """Fraction of the cycles in which every pair touches (at least once each); at most
    :func:`cycle_touch_fraction`."""
    if closest.size == 0:
        return float("nan")
    return float(np.mean(np.all(closest < contact_gap, axis=1)))


def worst_approach(closest: np.ndarray) -> float:
    """Mean over cycles of the worst pair's closest approach, ``mean_k max_pairs min_t gap``
    (L0)."""
    if closest.size == 0:
        return float("nan")
    return float(np.nanmean(np.nanmax(closest, axis=1)))


# ----------------------------------------------------------------------------- turn

def turn_angle(t: np.ndarray, theta: np.ndarray, a: float, b: float) -> float:
    """Turn of the ring over ``[a, b]``: least-squares slope of ``theta`` over the records in
    it, times ``b - a`` (rad; NaN with fewer than three records)."""
    tol = 1e-9 * max(1.0, abs(b))
    rows = (t >= a - tol) & (t <= b + tol)
    if rows.sum() < 3:
        return float("nan")
    slope = fit_slope(t[rows], theta[rows], late_fraction=1.0)
    return float(slope * (b - a))


def block_turns(t: np.ndarray, theta: np.ndarray, a: float, b: float, n_blocks: int) -> np.ndarray:
    """:func:`turn_angle` of each of ``n_blocks`` equal blocks of ``[a, b]``."""
    edges = np.linspace(a, b, int(n_blocks) + 1)
    return np.array([turn_angle(t, theta, lo, hi) for lo, hi in zip(edges[:-1], edges[1:])])


def same_sign_count(blocks: np.ndarray, total: float) -> int:
    """Blocks whose turn has the (non-zero) sign of ``total``; 0 when ``total`` is 0 or NaN."""
    if not np.isfinite(total) or total == 0.0:
        return 0
    return int(np.sum(np.sign(blocks) == np.sign(total)))


def ring_radius(ds: xr.Dataset) -> np.ndarray:
    """R(t): mean distance of the centroids (x-y) from their common centre (L0)."""
    xy = xy_positions(ds)
    return np.linalg.norm(xy - xy.mean(axis=1, keepdims=True), axis=2).mean(axis=1)


# ----------------------------------------------------------------------------- verdict

@dataclass
class AssemblyVerdict:
    """The class of one replica and the figures behind it (module docstring)."""

    cls: str
    t_end: float
    window: tuple[float, float]
    assembled: bool = False
    period: float = float("nan")              # mean of the gels' own periods, T0
    frequency: float = float("nan")           # mean of the gels' own frequencies, 1/T0
    n_cycles: int = 0
    pair_fractions: list[float] = field(default_factory=list)  # per pair, cycles touched
    cycle_touch: float = float("nan")         # min over pairs: the rule's figure
    all_pairs_touch: float = float("nan")     # cycles in which every pair touched
    worst_approach: float = float("nan")      # L0, mean over cycles
    record_touch: float = float("nan")        # min over pairs of records below contact_gap
    turn: float = float("nan")                # rad over the span, + ccw
    span: tuple[float, float] = (float("nan"), float("nan"))
    blocks: list[float] = field(default_factory=list)
    same_sign: int = 0
    chirality: str = "none"                   # pinwheels only: "ccw" or "cw"
    wave: str = "none"
    wave_opposite_rotation: bool | None = None
    R: float = float("nan")                   # mean over the window, L0
    note: str = ""

    @property
    def letter(self) -> str:
        return LETTERS[self.cls]

    @property
    def group(self) -> str:
        return group_of(self.cls)

    def as_dict(self) -> dict:
        out = asdict(self)
        out["group"] = self.group
        return out


def judge_turn(verdict: AssemblyVerdict, t: np.ndarray, theta: np.ndarray,
               rule: AssemblyRule) -> AssemblyVerdict:
    """Fill ``verdict``'s turn (over the last ``turn_span`` of ``t``), its blocks and
    same-sign count from ``theta`` (rad, on the records ``t``), then its class: pinwheel
    (with its chirality), still or assembled but unsteady when it is assembled, and whether
    its wave runs against the turn.  ``verdict.wave`` and ``verdict.assembled`` must be set."""
    end = float(t[-1])
    s_from = max(float(t[0]), end - rule.turn_span)
    verdict.span = (s_from, end)
    verdict.turn = turn_angle(t, theta, s_from, end)
    verdict.blocks = [float(b) for b in block_turns(t, theta, s_from, end, rule.n_blocks)]
    verdict.same_sign = same_sign_count(np.asarray(verdict.blocks), verdict.turn)
    if verdict.assembled:
        turn = abs(verdict.turn)
        if turn > rule.pinwheel_turn and verdict.same_sign >= rule.same_sign_blocks:
            verdict.cls = "pinwheel"
            verdict.chirality = "ccw" if verdict.turn > 0 else "cw"
        elif turn < rule.still_turn:
            verdict.cls = "still"
        else:
            verdict.cls = "assembled_unsteady"
    if verdict.chirality in ("ccw", "cw") and verdict.wave in ("ccw", "cw"):
        verdict.wave_opposite_rotation = verdict.wave != verdict.chirality
    return verdict


def _on_records(reference, t: np.ndarray) -> np.ndarray:
    """``reference`` (a DataArray over ``time``) at the times ``t``, linearly between its
    records."""
    if not isinstance(reference, xr.DataArray) or reference.dims != ("time",):
        raise ParameterError("turn_reference", type(reference).__name__,
                             "a DataArray over 'time' (an angle in rad, as rotation_angle gives)")
    rt = np.asarray(reference["time"].values, dtype=float)
    if rt.size == 0 or t[0] < rt[0] - 1e-9 or t[-1] > rt[-1] + 1e-9:
        raise ParameterError("turn_reference", f"records {rt[:1]}..{rt[-1:]}",
                             f"an angle recorded over the whole of [{t[0]:g}, {t[-1]:g}]")
    return np.interp(t, rt, np.asarray(reference.values, dtype=float))


def classify_assembly(ds: xr.Dataset, rule: AssemblyRule | None = None, *,
                      t_end: float | None = None, variable: str = "mean_v", pairs=None,
                      turn_reference: xr.DataArray | None = None,
                      **overrides) -> AssemblyVerdict:
    """Classify one replica by the rule (module docstring), judged at its last record or
    at ``t_end`` (the records after it are left out).  ``overrides``: thresholds of
    :class:`AssemblyRule` by name.

    ``pairs`` (positions along ``gel``) replaces the ring's neighbour pairs, and
    ``turn_reference`` (an angle over ``time``, rad) is subtracted from the ring's Theta
    before its turn is measured: :mod:`analysis.many_gels` judges a ring of four inside a
    larger cluster on its own loop and by its turn relative to the cluster's body."""
    rule = make_rule(rule, **overrides)
    ds = require_replica(ds, ("centroid", variable))
    if pairs is None:
        pairs = ring_neighbours(ds)      # from the first record of the whole run
    else:
        n = ds.sizes["gel"]
        pairs = [(int(i), int(j)) for i, j in pairs]
        if not pairs or any(not (0 <= i < n and 0 <= j < n and i != j) for i, j in pairs):
            raise ParameterError("pairs", pairs, f"pairs of distinct gel positions in 0..{n - 1}")
    if t_end is not None:
        ds = ds.isel(time=np.flatnonzero(times(ds) <= float(t_end) + 1e-9))
        ds = require_replica(ds, ("centroid", variable))
    t = times(ds)
    end = float(t[-1])
    w_from = max(float(t[0]), end - rule.window)
    in_window = t >= w_from - 1e-9
    win = ds.isel(time=np.flatnonzero(in_window))
    verdict = AssemblyVerdict("not_assembled", end, (w_from, end))
    verdict.R = float(ring_radius(win).mean())

    notes = []
    if win.sizes["time"] >= 3:
        period, gel_periods = mean_period(win, variable)
        verdict.period = period
        freq = 1.0 / gel_periods
        if np.isfinite(freq).any():
            verdict.frequency = float(np.nanmean(freq))
    else:
        notes.append("fewer than 3 records in the window")

    if GAP_VARIABLE not in ds.variables:
        notes.append("no surface_gap recorded")
    elif not np.isfinite(verdict.period):
        notes.append("no gel oscillates: no cycles")
    else:
        gaps = pair_gaps(win, pairs)
        closest = closest_per_cycle(t[in_window], gaps, cycle_edges(w_from, end, verdict.period))
        verdict.n_cycles = int(closest.shape[0])
        if verdict.n_cycles:
            verdict.pair_fractions = [float(x) for x in np.mean(closest < rule.contact_gap, axis=0)]
            verdict.cycle_touch = cycle_touch_fraction(closest, rule.contact_gap)
            verdict.all_pairs_touch = all_pairs_cycle_fraction(closest, rule.contact_gap)
            verdict.worst_approach = worst_approach(closest)
            verdict.assembled = bool(verdict.cycle_touch >= rule.assembled_fraction)
        else:
            notes.append("no whole cycle in the window")
        with np.errstate(invalid="ignore"):
            verdict.record_touch = float(np.min(np.mean(gaps < rule.contact_gap, axis=0)))

    if win.sizes["time"] >= 3 and ds.sizes["gel"] >= 2:
        try:
            wave = wave_direction(win, None, None, variable, 1.0)
            verdict.wave = wave.direction
        except ParameterError:
            pass
    if ds.sizes["gel"] >= 2:
        theta = rotation_angle(ds).values
        if turn_reference is not None:
            theta = theta - _on_records(turn_reference, t)
        judge_turn(verdict, t, theta, rule)
    verdict.note = "; ".join(notes)
    return verdict


@dataclass
class WindowBonds:
    """Every pair's cycle fraction over one window (:func:`window_bonds`)."""

    window: tuple[float, float]
    period: float                 # mean of the gels' own periods over the window, T0
    n_cycles: int
    fraction: np.ndarray          # (gel, gel): cycles in which the pair touched / n_cycles
    bonded: np.ndarray            # (gel, gel) bool: fraction >= assembled_fraction
    note: str = ""


def window_bonds(ds: xr.Dataset, rule: AssemblyRule | None = None, *,
                 t_end: float | None = None, variable: str = "mean_v",
                 **overrides) -> WindowBonds:
    """The rule's contact test on every pair of gels over the window ``[t_end - window,
    t_end]`` (default: ending at the last record): the cycles are those of the mean of
    the gels' own periods over the window (:func:`mean_period`, :func:`cycle_edges`), a
    pair's fraction is the share of them in which its closest gap is below ``contact_gap``,
    and it is *bonded* at ``fraction >= assembled_fraction``.  No gel oscillating, or no
    whole cycle in the window, bonds nothing (the reason in ``note``).  Needs
    ``surface_gap``."""
    from itertools import combinations

    rule = make_rule(rule, **overrides)
    ds = require_replica(ds, ("centroid", variable, GAP_VARIABLE))
    t = times(ds)
    end = float(t[-1]) if t_end is None else float(t_end)
    w_from = max(float(t[0]), end - rule.window)
    rows = np.flatnonzero((t >= w_from - 1e-9) & (t <= end + 1e-9))
    n = ds.sizes["gel"]
    fraction = np.zeros((n, n))
    out = WindowBonds((w_from, end), float("nan"), 0, fraction, np.zeros((n, n), dtype=bool))
    if rows.size < 3:
        out.note = "fewer than 3 records in the window"
        return out
    win = ds.isel(time=rows)
    out.period, _ = mean_period(win, variable)
    pairs = list(combinations(range(n), 2))
    if not np.isfinite(out.period):
        out.note = "no gel oscillates: no cycles"
        return out
    closest = closest_per_cycle(t[rows], pair_gaps(win, pairs) if pairs else np.empty((rows.size, 0)),
                                cycle_edges(w_from, end, out.period))
    out.n_cycles = int(closest.shape[0])
    if not out.n_cycles:
        out.note = "no whole cycle in the window"
        return out
    for (i, j), f in zip(pairs, np.mean(closest < rule.contact_gap, axis=0)):
        fraction[i, j] = fraction[j, i] = float(f)
    out.bonded = fraction >= rule.assembled_fraction
    np.fill_diagonal(out.bonded, False)
    return out


def cycle_clusters(ds: xr.Dataset, rule: AssemblyRule | None = None, *, variable: str = "mean_v",
                   **overrides) -> list[int]:
    """Sizes (largest first) of the clusters of gels bonded by the rule's contact test over
    the last window (:func:`window_bonds`: every pair, not only ring neighbours); the
    clusters are the connected components of the bonds.  Needs ``surface_gap``; every gel
    is its own cluster when no gel oscillates.  :mod:`analysis.many_gels` reads the same
    bonds window by window."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    bonds = window_bonds(ds, rule, variable=variable, **overrides)
    _, labels = connected_components(csr_matrix(bonds.bonded), directed=False)
    return sorted((int(c) for c in np.bincount(labels)), reverse=True)
