"""Ensemble statistics over replicas: outcome fractions, chirality split, frequencies.

* Outcome fractions with Wilson score intervals at ``CONFIDENCE`` = 95 %
  (``scipy.stats.binomtest(k, n).proportion_ci(method="wilson")``): unlike the normal
  approximation it stays inside [0, 1] and is sensible for the 8-16 replicas an
  ensemble of long runs affords, including 0 of n and n of n.
* Chirality split among pinwheels ("ccw" against "cw"), with the same intervals.
* Mean oscillation frequency (1/T0 and Hz) per outcome, with the ratio of pinwheels
  to non-rotating assemblies and a Welch t-test p-value when both have >= 2 replicas.

The table is an ``xarray.Dataset`` (no pandas); :func:`format_table` renders it as
plain text.  Knows nothing about simulations.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr
from scipy import stats

from gel_errors import ParameterError
from analysis.outcomes import OUTCOMES, ReplicaOutcome

#: confidence level of the Wilson intervals
CONFIDENCE = 0.95
CHIRALITIES = ("ccw", "cw")


def wilson_interval(successes: int, trials: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion; (nan, nan) for zero trials."""
    successes, trials = int(successes), int(trials)
    if trials < 0 or not 0 <= successes <= max(trials, 0):
        raise ParameterError("successes", (successes, trials), "0 <= successes <= trials")
    if not 0.0 < float(confidence) < 1.0:
        raise ParameterError("confidence", confidence, "0 < confidence < 1")
    if trials == 0:
        return (float("nan"), float("nan"))
    ci = stats.binomtest(successes, trials).proportion_ci(confidence_level=float(confidence),
                                                          method="wilson")
    return (float(ci.low), float(ci.high))


def ratio_of_means_interval(a, b, confidence: float = CONFIDENCE, n_resamples: int = 9999,
                            seed: int = 0) -> tuple[float, float, float]:
    """mean(a) / mean(b) and its bootstrap interval (BCa, ``scipy.stats.bootstrap``, the two
    samples resampled apart, a fixed ``seed`` so a table rebuilds the same); NaN bounds when
    a sample has fewer than two values or does not vary."""
    a = np.asarray([x for x in a if np.isfinite(x)], dtype=float)
    b = np.asarray([x for x in b if np.isfinite(x)], dtype=float)
    if a.size == 0 or b.size == 0:
        return float("nan"), float("nan"), float("nan")
    ratio = float(a.mean() / b.mean())
    if a.size < 2 or b.size < 2 or np.ptp(a) == 0.0 or np.ptp(b) == 0.0:
        return ratio, float("nan"), float("nan")
    res = stats.bootstrap((a, b), lambda x, y, axis=-1: np.mean(x, axis=axis) / np.mean(y, axis=axis),
                    confidence_level=confidence, n_resamples=n_resamples, vectorized=True,
                    paired=False, random_state=np.random.default_rng(seed))
    return ratio, float(res.confidence_interval.low), float(res.confidence_interval.high)


def _as_outcome(item) -> ReplicaOutcome:
    if isinstance(item, ReplicaOutcome):
        return item
    if isinstance(item, str):
        return ReplicaOutcome(outcome=item, n_gels=0, cluster_sizes=[])
    if isinstance(item, dict):
        return ReplicaOutcome(**item)
    raise ParameterError("outcomes", type(item).__name__, "ReplicaOutcome, dict or outcome name")


def outcome_table(outcomes, confidence: float = CONFIDENCE) -> xr.Dataset:
    """Counts, fractions and Wilson intervals of outcomes; chirality split; frequencies."""
    items = [_as_outcome(o) for o in outcomes]
    unknown = sorted({o.outcome for o in items} - set(OUTCOMES))
    if unknown:
        raise ParameterError("outcomes", unknown, f"outcomes among {list(OUTCOMES)}")
    n = len(items)
    counts = np.array([sum(o.outcome == name for o in items) for name in OUTCOMES])
    ci = np.array([wilson_interval(k, n, confidence) for k in counts]).reshape(len(OUTCOMES), 2)

    freq = {name: np.array([o.frequency for o in items if o.outcome == name and np.isfinite(o.frequency)])
            for name in OUTCOMES}
    freq_hz = {name: np.array([o.frequency_hz for o in items
                               if o.outcome == name and np.isfinite(o.frequency_hz)]) for name in OUTCOMES}

    def _mean(x):
        return float(x.mean()) if x.size else float("nan")

    def _std(x):
        return float(x.std(ddof=1)) if x.size >= 2 else float("nan")

    pinwheels = [o for o in items if o.outcome == "pinwheel"]
    chir_counts = np.array([sum(o.chirality == c for o in pinwheels) for c in CHIRALITIES])
    chir_ci = np.array([wilson_interval(k, len(pinwheels), confidence) for k in chir_counts]).reshape(2, 2)

    fp, fn = freq["pinwheel"], freq["non_rotating_assembly"]
    ratio = float(fp.mean() / fn.mean()) if fp.size and fn.size else float("nan")
    pvalue = (float(stats.ttest_ind(fp, fn, equal_var=False).pvalue)
              if fp.size >= 2 and fn.size >= 2 and (np.ptp(fp) > 0 or np.ptp(fn) > 0) else float("nan"))
    opposite = sum(o.wave_opposite_rotation is True for o in pinwheels)

    return xr.Dataset(
        {"count": ("outcome", counts),
         "fraction": ("outcome", counts / n if n else np.full(len(OUTCOMES), np.nan)),
         "ci_low": ("outcome", ci[:, 0]),
         "ci_high": ("outcome", ci[:, 1]),
         "frequency_mean": ("outcome", [_mean(freq[k]) for k in OUTCOMES], {"units": "1/T0"}),
         "frequency_std": ("outcome", [_std(freq[k]) for k in OUTCOMES], {"units": "1/T0"}),
         "frequency_n": ("outcome", [freq[k].size for k in OUTCOMES]),
         "frequency_hz_mean": ("outcome", [_mean(freq_hz[k]) for k in OUTCOMES], {"units": "Hz"}),
         "chirality_count": ("chirality", chir_counts),
         "chirality_fraction": ("chirality", chir_counts / len(pinwheels) if pinwheels
                                else np.full(2, np.nan)),
         "chirality_ci_low": ("chirality", chir_ci[:, 0]),
         "chirality_ci_high": ("chirality", chir_ci[:, 1])},
        coords={"outcome": list(OUTCOMES), "chirality": list(CHIRALITIES)},
        attrs={"n_replicas": n, "confidence": float(confidence),
               "frequency_ratio_pinwheel_to_non_rotating": ratio,
               "frequency_welch_pvalue": pvalue,
               "pinwheels_with_wave_opposite_rotation": int(opposite),
               "mean_n_pinwheels": float(np.mean([o.n_pinwheels for o in items])) if n else float("nan")})


def _fmt(x, spec=".4g") -> str:
    if x is None:
        return "-"
    if isinstance(x, float) and not math.isfinite(x):
        return "-"
    return format(x, spec)


def format_table(table: xr.Dataset, outcomes=None) -> str:
    """Plain-text rendering of :func:`outcome_table` (and one line per replica if given)."""
    n = int(table.attrs.get("n_replicas", 0))
    level = int(round(100 * float(table.attrs.get("confidence", CONFIDENCE))))
    lines = []
    if outcomes:
        items = [_as_outcome(o) for o in outcomes]
        width = max([7] + [len(o.label) for o in items])
        lines.append(f"{'replica':<{width}}  {'outcome':<22} {'clusters':<10} {'omega/T0^-1':>12} "
                     f"{'chir':>5} {'wave':>11} {'f [1/T0]':>10} {'f [Hz]':>10} {'pinwheels':>9}")
        for o in items:
            sizes = "+".join(str(s) for s in o.cluster_sizes) or "-"
            lines.append(f"{o.label:<{width}}  {o.outcome:<22} {sizes:<10} {_fmt(o.omega, '.3e'):>12} "
                         f"{o.chirality:>5} {o.wave_direction:>11} {_fmt(o.frequency):>10} "
                         f"{_fmt(o.frequency_hz):>10} {o.n_pinwheels:>9d}")
        lines.append("")
        rules = {r: sum(o.contact_rule == r for o in items) for r in ("surface_gap", "centroid")}
        if any(rules.values()):
            lines.append(f"contact rule: surface gap below the contact gap for {rules['surface_gap']}"
                         f" replica(s), centroid fallback (no surface_gap recorded) for "
                         f"{rules['centroid']}")
    lines.append(f"outcomes of {n} replica(s), Wilson {level} % intervals")
    lines.append(f"{'outcome':<22} {'count':>5} {'fraction':>8}  {'interval':<17} "
                 f"{'f mean [1/T0]':>13} {'f sd':>9} {'f mean [Hz]':>11}")
    for k, name in enumerate(table["outcome"].values):
        row = table.isel(outcome=k)
        interval = f"[{_fmt(float(row.ci_low), '.3f')}, {_fmt(float(row.ci_high), '.3f')}]"
        lines.append(f"{str(name):<22} {int(row['count']):>5d} {_fmt(float(row.fraction), '.3f'):>8}  "
                     f"{interval:<17} {_fmt(float(row.frequency_mean)):>13} "
                     f"{_fmt(float(row.frequency_std)):>9} {_fmt(float(row.frequency_hz_mean)):>11}")
    n_pin = int(table["count"].sel(outcome="pinwheel"))
    chir = ", ".join(
        f"{c} {int(table.chirality_count.sel(chirality=c))}"
        f" [{_fmt(float(table.chirality_ci_low.sel(chirality=c)), '.3f')},"
        f" {_fmt(float(table.chirality_ci_high.sel(chirality=c)), '.3f')}]"
        for c in table["chirality"].values)
    lines.append(f"chirality of {n_pin} pinwheel(s): {chir}")
    lines.append("pinwheel / non-rotating frequency ratio: "
                 f"{_fmt(float(table.attrs['frequency_ratio_pinwheel_to_non_rotating']))}"
                 f" (Welch p = {_fmt(float(table.attrs['frequency_welch_pvalue']))})")
    lines.append(f"pinwheels whose wave travels against the rotation: "
                 f"{table.attrs['pinwheels_with_wave_opposite_rotation']} of {n_pin}")
    lines.append(f"mean number of pinwheels per replica (clusters >= 3 gels): "
                 f"{_fmt(float(table.attrs['mean_n_pinwheels']), '.3g')}")
    return "\n".join(lines)
