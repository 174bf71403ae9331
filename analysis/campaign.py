"""Campaign tables of issue 29 (items 2, 3 and 5) on the assembly rule of
:mod:`analysis.assembly`.

Per seed (:func:`seed_results`): the class at the end and at ``lag`` (:data:`SETTLE_LAG` =
1000 T0) before the end; the replica is **settled** when both are the same.

Per ensemble (:func:`group_counts`, :func:`summary_text`):

* counts of pinwheel, still and other (``assembled_unsteady`` + ``not_assembled``) with
  Wilson score intervals at 95 % (:func:`analysis.statistics.wilson_interval`, i.e.
  ``scipy.stats.binomtest(k, n).proportion_ci(method="wilson")``): for k of n, z the normal
  quantile, ``(k + z^2/2 +- z sqrt(k (n-k)/n + z^2/4)) / (n + z^2)``;
* the chirality split of the pinwheels, ``ccw`` against ``cw``, with the two-sided
  binomial test of an even split (``scipy.stats.binomtest(n_ccw, n_pinwheels, 0.5)``);
* per pinwheel, its chirality and whether its wave (:func:`analysis.oscillation.wave_direction`
  over the last window) runs against its rotation;
* the pinwheel / still frequency ratio, ``mean f_pinwheel / mean f_still``, with a bootstrap
  interval over seeds (:func:`analysis.statistics.ratio_of_means_interval`:
  ``scipy.stats.bootstrap``, BCa, the two groups resampled apart, fixed seed 0).

Against time (:func:`class_timeline`): every replica classified as if it ended at
``t = first, first + step, ..., t_end`` (default 1000, 1500, ...), each on its own last
window; :func:`timeline_text` and :func:`plot_class_timeline` show where the classes stop
changing.

Seed by seed (:func:`compare_ensembles`, item 2): two ensembles of the same seeds (say
dt = 0.125 and 0.0625): the class of each seed in both, how many agree, and the mean over
seeds, with its standard deviation across seeds (ddof = 1), of R (mean distance of the
centroids to their centre over the last window), the touching fraction (the rule's cycle
fraction, and the old fraction of records) and the frequency.  **Decision rule**: the
larger dt is used when the classes agree in at least ``min_agree`` (:data:`MIN_AGREE` = 7)
of the seeds compared and, for each of R, the cycle touching fraction and the frequency,
``|mean_a - mean_b| <= max(sd_a, sd_b)``; otherwise the smaller.

Item 3's extension rule (:func:`extension_plan`): the seeds not settled are the ones to
extend; the campaign stops when at least ``need`` (:data:`SETTLED_NEEDED` = 30) are settled
(all of them in an ensemble of fewer replicas).

Two ensembles of different scenes (item 5: a wall scene against the open box,
:func:`contrast_ensembles`): each class's count and fraction with its Wilson interval in both,
and Fisher's exact test (``scipy.stats.fisher_exact``, two-sided) of the 2 x 2 table
(this class or not, in A or B); the chirality split of each with its binomial test.

Reads datasets only.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr
from scipy import stats

from gel_errors import ParameterError
from analysis.assembly import CLASSES, LETTERS, AssemblyRule, AssemblyVerdict, classify_assembly
from analysis.statistics import CONFIDENCE, ratio_of_means_interval, wilson_interval

#: the settled test compares the class at the end with the class this long before (T0)
SETTLE_LAG = 1000.0
#: first window end and step of the classes against time (T0)
TIMELINE_FIRST = 1000.0
TIMELINE_STEP = 500.0
#: item 2: seeds whose classes must agree for the larger dt
MIN_AGREE = 7
#: item 3: the campaign stops when at least this many replicas are settled
SETTLED_NEEDED = 30
GROUPS = ("pinwheel", "still", "other")


# ----------------------------------------------------------------------------- reading

def folder_replicas(folder) -> list[tuple[int, Path]]:
    """(seed, file) of every finished replica of an ensemble folder, in seed order: the
    seeds ``manifest.json`` marks done, or, without a manifest, every ``*.nc`` file (its
    ``seed`` attribute, else its position)."""
    folder = Path(folder)
    manifest = folder / "manifest.json"
    out = []
    if manifest.exists():
        seeds = json.loads(manifest.read_text()).get("seeds", {})
        for key, entry in seeds.items():
            path = folder / str(entry.get("file", ""))
            if entry.get("state") == "done" and path.is_file():
                out.append((int(key), path))
    else:
        for k, path in enumerate(sorted(p for p in folder.glob("*.nc") if not p.name.startswith("."))):
            with xr.open_dataset(path) as ds:
                seed = ds.attrs.get("seed", k)
            out.append((int(seed), path))
    if not out:
        raise ParameterError("folder", str(folder), "an ensemble folder with finished replicas")
    return sorted(out)


def folder_failures(folder) -> list[tuple[int, str, str]]:
    """(seed, check, stop reason) of every seed that ``manifest.json`` marks failed, in seed
    order (none without a manifest): the replicas the tables leave out."""
    manifest = Path(folder) / "manifest.json"
    if not manifest.exists():
        return []
    seeds = json.loads(manifest.read_text()).get("seeds", {})
    return sorted((int(key), str(e.get("check") or e.get("error_type") or "error"),
                   str(e.get("stop_reason") or e.get("error") or ""))
                  for key, e in seeds.items() if e.get("state") == "failed")


def failures_note(folder, replaced=()) -> str | None:
    """One line naming the failed seeds and where each stopped (None when none failed); the
    seeds of ``replaced`` are read from another folder instead of being left out."""
    failed = folder_failures(folder)
    if not failed:
        return None
    replaced = set(replaced)
    at = [f"seed {seed} ({check}{_stop_time(reason)})" for seed, check, reason in failed]
    out = [s for s, _, _ in failed if s not in replaced]
    where = "left out of the tables" if not replaced else (
        "read from a stand-in below" + (f", except seed(s) {', '.join(map(str, out))}, left "
                                        "out of the tables" if out else ""))
    return (f"{len(failed)} seed(s) stopped by a failed check or an error, {where}: "
            + ", ".join(at))


def _stop_time(reason: str) -> str:
    marker = " at t = "
    if marker not in reason:
        return ""
    return ", t = " + reason.split(marker, 1)[1].split(":", 1)[0].split(",", 1)[0]


def load_replicas(folder) -> list[tuple[int, xr.Dataset]]:
    """(seed, dataset loaded in memory) of every finished replica of ``folder``."""
    out = []
    for seed, path in folder_replicas(folder):
        with xr.open_dataset(path) as ds:
            out.append((seed, ds.load()))
    return out


# ----------------------------------------------------------------------------- per seed

@dataclass
class SeedResult:
    seed: int
    end: AssemblyVerdict
    before: AssemblyVerdict | None      # judged ``lag`` before the end (None: run too short)

    @property
    def settled(self) -> bool:
        return self.before is not None and self.before.cls == self.end.cls


def seed_result(seed: int, ds: xr.Dataset, rule: AssemblyRule | None = None,
                lag: float = SETTLE_LAG) -> SeedResult:
    """The class of one replica at its end and ``lag`` before it."""
    end = classify_assembly(ds, rule)
    t = ds["time"].values
    earlier = float(t[-1]) - float(lag)
    before = classify_assembly(ds, rule, t_end=earlier) if earlier > float(t[0]) else None
    return SeedResult(int(seed), end, before)


def seed_results(replicas, rule: AssemblyRule | None = None,
                 lag: float = SETTLE_LAG) -> list[SeedResult]:
    """:func:`seed_result` of every (seed, dataset)."""
    return [seed_result(seed, ds, rule, lag) for seed, ds in replicas]


# ----------------------------------------------------------------------------- statistics

def group_counts(results, confidence: float = CONFIDENCE) -> dict:
    """{group: (count, fraction, wilson low, wilson high)} for pinwheel, still, other."""
    n = len(results)
    out = {}
    for group in GROUPS:
        k = sum(r.end.group == group for r in results)
        lo, hi = wilson_interval(k, n, confidence)
        out[group] = (k, k / n if n else float("nan"), lo, hi)
    return out


def chirality_split(results) -> tuple[int, int, float]:
    """(ccw, cw, two-sided binomial-test p-value of an even split) of the pinwheels; the
    p-value is NaN without pinwheels."""
    pinwheels = [r.end for r in results if r.end.cls == "pinwheel"]
    ccw = sum(v.chirality == "ccw" for v in pinwheels)
    cw = len(pinwheels) - ccw
    p = float(stats.binomtest(ccw, len(pinwheels), 0.5).pvalue) if pinwheels else float("nan")
    return ccw, cw, p


def frequency_ratio(results, seed: int = 0) -> tuple[float, float, float]:
    """mean f of the pinwheels / mean f of the still assemblies and its bootstrap interval
    (:func:`analysis.statistics.ratio_of_means_interval`); NaN without one of the groups."""
    fp = [r.end.frequency for r in results if r.end.cls == "pinwheel"]
    fs = [r.end.frequency for r in results if r.end.cls == "still"]
    return ratio_of_means_interval(fp, fs, seed=seed)


def _f(x, spec=".3f"):
    return "-" if x is None or (isinstance(x, float) and not np.isfinite(x)) else format(x, spec)


def seed_table(results, old=None) -> str:
    """Markdown: one row per seed, the rule's class at the end and ``lag`` before, settled,
    the figures behind the class and, with ``old`` ({seed: {column: value}}), the old rules."""
    old = old or {}
    extra = sorted({k for row in old.values() for k in row})
    head = ["seed", "class", "before", "settled", "cycles", "pairs touched (worst)",
            "all pairs", "worst approach [L0]", "records touched", "turn [rad]", "same-sign blocks",
            "chirality", "wave", "against", "f [1/T0]", "R [L0]"] + extra
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in results:
        v = r.end
        cells = [str(r.seed), v.cls, r.before.cls if r.before else "-", str(r.settled),
                 str(v.n_cycles), _f(v.cycle_touch, ".2f"), _f(v.all_pairs_touch, ".2f"),
                 _f(v.worst_approach, ".2f"), _f(v.record_touch, ".2f"), _f(v.turn, "+.3f"),
                 f"{v.same_sign}/{len(v.blocks)}", v.chirality, v.wave,
                 "-" if v.wave_opposite_rotation is None else str(v.wave_opposite_rotation),
                 _f(v.frequency, ".4f"), _f(v.R, ".2f")]
        cells += [str(old.get(r.seed, {}).get(k, "")) for k in extra]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def summary_text(results, confidence: float = CONFIDENCE) -> str:
    """The ensemble's outcome table (module docstring), Markdown lines."""
    n = len(results)
    level = int(round(100 * confidence))
    counts = group_counts(results, confidence)
    lines = [f"| class | count of {n} | fraction | Wilson {level} % |", "|---|---|---|---|"]
    for group in GROUPS:
        k, frac, lo, hi = counts[group]
        lines.append(f"| {group} | {k} | {_f(frac)} | [{_f(lo)}, {_f(hi)}] |")
    unsteady = sum(r.end.cls == "assembled_unsteady" for r in results)
    settled = sum(r.settled for r in results)
    judged = sum(r.before is not None for r in results)
    lines.append("")
    lines.append(f"- other: {unsteady} assembled but unsteady, "
                 f"{sum(r.end.cls == 'not_assembled' for r in results)} not assembled")
    lines.append(f"- settled (same class at the end and {SETTLE_LAG:g} T0 before): "
                 f"{settled} of {judged}")
    ccw, cw, p = chirality_split(results)
    lines.append(f"- chirality of the {ccw + cw} pinwheel(s): ccw {ccw}, cw {cw}; binomial test "
                 f"of an even split p = {_f(p)}")
    pins = [r for r in results if r.end.cls == "pinwheel"]
    for r in pins:
        lines.append(f"  - seed {r.seed}: {r.end.chirality}, turn {r.end.turn:+.3f} rad, wave "
                     f"{r.end.wave}, against its rotation: {r.end.wave_opposite_rotation}")
    against = [r.end.wave_opposite_rotation for r in pins if r.end.wave_opposite_rotation is not None]
    lines.append(f"- pinwheels whose wave runs against their rotation: {sum(against)} of {len(pins)}"
                 + (f" ({len(pins) - len(against)} without a travelling wave)"
                    if len(against) < len(pins) else ""))
    ratio, lo, hi = frequency_ratio(results)
    fp = [r.end.frequency for r in results if r.end.cls == "pinwheel"]
    fs = [r.end.frequency for r in results if r.end.cls == "still"]
    lines.append(f"- frequency pinwheel / still: {_f(float(np.nanmean(fp)) if fp else np.nan, '.4f')}"
                 f" / {_f(float(np.nanmean(fs)) if fs else np.nan, '.4f')} per T0 = {_f(ratio)} "
                 f"[{_f(lo)}, {_f(hi)}] (bootstrap {level} % over seeds; {len(fp)} and {len(fs)})")
    return "\n".join(lines)


# ----------------------------------------------------------------------------- time

def timeline_ends(t_start: float, t_end: float, first: float = TIMELINE_FIRST,
                  step: float = TIMELINE_STEP) -> np.ndarray:
    """``t_start + first, + step, ...`` up to ``t_end``, and ``t_end`` itself."""
    if not (np.isfinite(step) and step > 0):
        raise ParameterError("step", step, "a finite number > 0")
    ends = np.arange(t_start + first, t_end + 1e-9, step)
    if ends.size == 0 or ends[-1] < t_end - 1e-9:
        ends = np.append(ends, t_end)
    return ends


def class_timeline(replicas, rule: AssemblyRule | None = None, first: float = TIMELINE_FIRST,
                   step: float = TIMELINE_STEP) -> tuple[np.ndarray, dict]:
    """(window ends, {seed: [class letter at each end, "" past a replica's end]})."""
    starts = [float(ds["time"].values[0]) for _, ds in replicas]
    stops = [float(ds["time"].values[-1]) for _, ds in replicas]
    ends = timeline_ends(min(starts), max(stops), first, step)
    rows = {}
    for (seed, ds), stop in zip(replicas, stops):
        rows[seed] = [LETTERS[classify_assembly(ds, rule, t_end=e).cls] if e <= stop + 1e-9 else ""
                      for e in ends]
    return ends, rows


def timeline_text(ends, rows) -> str:
    """Markdown: one row of class letters per seed, then the count of each class per end."""
    head = "| seed | " + " | ".join(f"{e:.0f}" for e in ends) + " |"
    lines = ["classes against time (P pinwheel, S still, u assembled but unsteady, "
             "n not assembled), each judged on the window ending at t:", "",
             head, "|" + "---|" * (len(ends) + 1)]
    for seed, letters in rows.items():
        lines.append(f"| {seed} | " + " | ".join(letters) + " |")
    for cls in CLASSES:
        letter = LETTERS[cls]
        counts = [sum(r[i] == letter for r in rows.values()) for i in range(len(ends))]
        lines.append(f"| {letter} count | " + " | ".join(str(c) for c in counts) + " |")
    return "\n".join(lines)


def plot_class_timeline(ends, rows, path, title: str = ""):
    """Raster of the classes, seeds down and window ends across, with the counts of
    pinwheels and still assemblies against time beneath it."""
    from matplotlib.colors import ListedColormap
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    order = [LETTERS[c] for c in CLASSES]
    colours = ["#d62728", "#fdae6b", "#9ecae1", "#dddddd"]
    seeds = list(rows)
    grid = np.full((len(seeds), len(ends)), np.nan)
    for i, seed in enumerate(seeds):
        grid[i] = [order.index(x) if x else np.nan for x in rows[seed]]
    fig = Figure(figsize=(8, 0.18 * len(seeds) + 3.2))
    top, bottom = fig.subplots(2, 1, sharex=True,
                               gridspec_kw={"height_ratios": [max(len(seeds), 4), 4]})
    half = 0.5 * (ends[1] - ends[0]) if len(ends) > 1 else 250.0
    top.imshow(grid, aspect="auto", cmap=ListedColormap(colours), vmin=-0.5, vmax=3.5,
               interpolation="nearest",
               extent=(ends[0] - half, ends[-1] + half, len(seeds) - 0.5, -0.5))
    top.set_yticks(range(len(seeds)))
    top.set_yticklabels([str(s) for s in seeds], fontsize=6)
    top.set_ylabel("seed")
    if title:
        top.set_title(title, fontsize=8)
    top.legend(handles=[Patch(color=c, label=k.replace("_", " ")) for c, k in zip(colours, CLASSES)],
               fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    for cls, colour in zip(CLASSES[:2], colours[:2]):
        counts = [sum(r[i] == LETTERS[cls] for r in rows.values()) for i in range(len(ends))]
        bottom.plot(ends, counts, "o-", color=colour, label=cls, lw=1, ms=3)
    bottom.set_ylabel("replicas")
    bottom.set_xlabel("end of the window judged (T0)")
    bottom.legend(fontsize=7)
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    return Path(path)


# ----------------------------------------------------------------------------- item 2

QUANTITIES = (("R", "R [L0]"), ("cycle_touch", "touching, fraction of cycles"),
              ("record_touch", "touching, fraction of records"), ("frequency", "frequency [1/T0]"))
#: the quantities whose means must agree for the larger dt
DECIDING = ("R", "cycle_touch", "frequency")


def mean_and_spread(values) -> tuple[float, float]:
    """(mean, standard deviation across seeds with ddof = 1; NaN for one value) of the
    finite values."""
    x = np.asarray([v for v in values if np.isfinite(v)], dtype=float)
    if x.size == 0:
        return float("nan"), float("nan")
    return float(x.mean()), float(x.std(ddof=1)) if x.size > 1 else float("nan")


def means_agree(a, b) -> bool:
    """``|mean_a - mean_b| <= max(sd_a, sd_b)`` for two (mean, sd) pairs; False when a
    figure is NaN."""
    (ma, sa), (mb, sb) = a, b
    spread = np.nanmax([sa, sb]) if np.isfinite([sa, sb]).any() else float("nan")
    if not np.isfinite([ma, mb, spread]).all():
        return False
    return bool(abs(ma - mb) <= spread)


@dataclass
class Comparison:
    seeds: list[int]
    classes: list[tuple[str, str]]
    agree: int
    quantities: dict          # name -> ((mean_a, sd_a), (mean_b, sd_b), agree)
    use_larger: bool


def compare_ensembles(a, b, min_agree: int = MIN_AGREE) -> Comparison:
    """Compare two lists of :class:`SeedResult` seed by seed (the seeds both hold); see the
    module docstring for the decision rule.  ``a`` is the larger dt."""
    if isinstance(min_agree, bool) or not isinstance(min_agree, (int, np.integer)) or min_agree < 1:
        raise ParameterError("min_agree", min_agree, "an integer >= 1")
    by_a = {r.seed: r.end for r in a}
    by_b = {r.seed: r.end for r in b}
    seeds = sorted(set(by_a) & set(by_b))
    if not seeds:
        raise ParameterError("seeds", (sorted(by_a), sorted(by_b)), "two ensembles sharing seeds")
    classes = [(by_a[s].cls, by_b[s].cls) for s in seeds]
    agree = sum(x == y for x, y in classes)
    quantities = {}
    for name, _ in QUANTITIES:
        qa = mean_and_spread([getattr(by_a[s], name) for s in seeds])
        qb = mean_and_spread([getattr(by_b[s], name) for s in seeds])
        quantities[name] = (qa, qb, means_agree(qa, qb))
    use_larger = agree >= min(int(min_agree), len(seeds)) and all(
        quantities[name][2] for name in DECIDING)
    return Comparison(seeds, classes, agree, quantities, bool(use_larger))


def comparison_text(c: Comparison, names=("a", "b"), min_agree: int = MIN_AGREE) -> str:
    """Markdown: the classes seed by seed, the agreement, the means with their spread, and
    the decision."""
    na, nb = names
    lines = [f"| seed | {na} | {nb} | same |", "|---|---|---|---|"]
    for s, (x, y) in zip(c.seeds, c.classes):
        lines.append(f"| {s} | {x} | {y} | {x == y} |")
    lines += ["", f"classes agree in {c.agree} of {len(c.seeds)} seeds", "",
              f"| quantity | {na}: mean +- sd | {nb}: mean +- sd | agree within spread |",
              "|---|---|---|---|"]
    for name, label in QUANTITIES:
        (ma, sa), (mb, sb), ok = c.quantities[name]
        lines.append(f"| {label} | {_f(ma, '.4f')} +- {_f(sa, '.4f')} | {_f(mb, '.4f')} +- "
                     f"{_f(sb, '.4f')} | {ok}{'' if name in DECIDING else ' (not deciding)'} |")
    need = min(int(min_agree), len(c.seeds))
    lines += ["", f"decision (classes agree in >= {need} of {len(c.seeds)} and the means of "
              f"{', '.join(DECIDING)} within the larger sd): use "
              + (f"the larger step ({na})" if c.use_larger else f"the smaller step ({nb})")]
    return "\n".join(lines)


# ----------------------------------------------------------------------------- item 3

def extension_plan(results, need: int = SETTLED_NEEDED) -> tuple[list[int], bool]:
    """(seeds to extend: those not settled, whether the campaign may stop: at least ``need``
    settled, or all of them in an ensemble of fewer than ``need`` replicas)."""
    if isinstance(need, bool) or not isinstance(need, (int, np.integer)) or need < 0:
        raise ParameterError("need", need, "an integer >= 0")
    unsettled = [r.seed for r in results if not r.settled]
    return unsettled, len(results) - len(unsettled) >= min(int(need), len(results))


def extension_text(results, need: int = SETTLED_NEEDED) -> str:
    seeds, stop = extension_plan(results, need)
    listed = ",".join(str(s) for s in seeds) or "none"
    return (f"settled {len(results) - len(seeds)} of {len(results)} "
            f"(need {min(int(need), len(results))}): "
            + ("stop" if stop else "extend") + f"; not settled: {listed}")


# ----------------------------------------------------------------------------- item 5

def contrast_ensembles(a, b, confidence: float = CONFIDENCE) -> dict:
    """{group: ((k_a, n_a, lo_a, hi_a), (k_b, n_b, lo_b, hi_b), Fisher p)} for pinwheel,
    still and other, and ``"chirality"``: (split of a, split of b) from
    :func:`chirality_split`."""
    out = {}
    na, nb = len(a), len(b)
    for group in GROUPS:
        ka = sum(r.end.group == group for r in a)
        kb = sum(r.end.group == group for r in b)
        p = (float(stats.fisher_exact([[ka, na - ka], [kb, nb - kb]]).pvalue)
             if na and nb else float("nan"))
        out[group] = ((ka, na, *wilson_interval(ka, na, confidence)),
                      (kb, nb, *wilson_interval(kb, nb, confidence)), p)
    out["chirality"] = (chirality_split(a), chirality_split(b))
    return out


def contrast_text(a, b, names=("a", "b"), confidence: float = CONFIDENCE) -> str:
    """Markdown of :func:`contrast_ensembles`."""
    c = contrast_ensembles(a, b, confidence)
    level = int(round(100 * confidence))
    na, nb = names
    lines = [f"| class | {na} | {nb} | Fisher exact p |", "|---|---|---|---|"]
    for group in GROUPS:
        (ka, ma, la, ha), (kb, mb, lb, hb), p = c[group]
        lines.append(f"| {group} | {ka} of {ma} [{_f(la)}, {_f(ha)}] | {kb} of {mb} "
                     f"[{_f(lb)}, {_f(hb)}] | {_f(p)} |")
    lines.append("")
    lines.append(f"(Wilson {level} % intervals.) Chirality of the pinwheels, ccw / cw and the "
                 "binomial test of an even split:")
    for name, (ccw, cw, p) in zip(names, c["chirality"]):
        lines.append(f"- {name}: ccw {ccw}, cw {cw}, p = {_f(p)}")
    return "\n".join(lines)
