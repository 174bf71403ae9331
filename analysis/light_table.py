"""The light's table: turning rings, dark and lit from ``t_on`` on, as text (what
``chemotaxis table light`` prints; :mod:`experiments.tables` is its command line).

The first folder is the dark ensemble, the others lit ensembles of the same seeds whose
light goes on at ``t_on`` (they are the dark runs, bit for bit, up to it); only the seeds
finished in every folder count.  Per seed: whether the ring is assembled by the assembly
rule over the window before the light (:mod:`analysis.assembly`, ending at ``t_on``), its
turn rate before the light (rad per 1000 T0; dark and lit agree), its rate after it and
its answer in each folder (:mod:`analysis.light_response`: stopped, slowed, kept,
reversed; started or still for a ring that did not turn), and the rule's class at the end.
Then the steady rule (:mod:`analysis.light_response`): per seed the lit span's
turn rate, its blocks turning with that sign, its windows assembled by the four-gel rule,
and the steady answer (reversed, kept, came_apart, stopped, unsteady; started, drifted or
still: a steady turn counts as reversed, kept or started only for a ring assembled through
the lit span) with the answer of the turn alone and the old answer beside it, the counts per
folder, and the steady reversals of each lit folder against the dark one (McNemar).
Then per folder the counts of the answers, the sign of the turning rings after the light
(ccw / cw with the binomial test of an even split: does the light set the direction?), and,
over the rings that turned before the light, "stopped or slowed" in each lit folder against
the dark one, seed by seed: the runs are paired (the same seed, the same run up to
``t_on``), so the test is McNemar's exact one, a binomial test on the seeds where the two
disagree.

More sets of the same lights, on other rings (another gel size, lit at its own time), give
their tables in turn and then the paired test pooled over every set (:func:`pooled`), the
k-th lit folder of each set with the k-th of the first (the seeds are distinct rings, so
their pairs add).  Reads datasets only.
"""

from __future__ import annotations

from pathlib import Path

from scipy import stats

from analysis.assembly import classify_assembly
from analysis.campaign import load_replicas
from analysis.light_response import (ANSWERS, BEFORE, SETTLE, STEADY_ANSWERS, answer_counts,
                                     light_response)


def folder_responses(folder, t_on, before=BEFORE, settle=SETTLE) -> dict:
    """``{seed: (LightResponse, class before t_on, end class)}`` of every finished replica
    of ``folder``."""
    return {seed: (light_response(ds, t_on, before, settle),
                   classify_assembly(ds, t_end=t_on).cls, classify_assembly(ds).cls)
            for seed, ds in load_replicas(folder)}


def common_seeds(results) -> list[int]:
    """The seeds finished in every folder."""
    return sorted(set.intersection(*(set(r) for r in results)))


def seed_rows(names, results) -> str:
    """Markdown: one row per seed present in every folder."""
    head = ("| seed | class before | before |"
            + "".join(f" {n}: after | {n}: answer | {n}: end |" for n in names))
    lines = [head, "|---|---|---|" + "---|---|---|" * len(names)]
    for s in common_seeds(results):
        row = f"| {s} | {results[0][s][1]} | {results[0][s][0].rate_before:+.3f} |"
        for r in results:
            resp, _, cls = r[s]
            row += f" {resp.rate_after:+.3f} | {resp.answer} | {cls} |"
        lines.append(row)
    return "\n".join(lines)


def direction_split(responses) -> tuple[int, int, float]:
    """(ccw, cw, binomial p of an even split) of the rings turning after the light."""
    turning = [r for r in responses if r.answer in ("kept", "reversed", "started")]
    ccw = sum(r.rate_after > 0 for r in turning)
    cw = len(turning) - ccw
    p = float(stats.binomtest(ccw, ccw + cw).pvalue) if turning else float("nan")
    return ccw, cw, p


def paired_test(dark, lit, halted=("stopped", "slowed"),
                steady=False) -> tuple[int, int, int, int, int, float]:
    """Over the seeds whose ring turned before the light (paired dark and lit answers):
    (turning seeds, answer among ``halted`` lit, dark, lit only, dark only, McNemar's exact
    p); ``steady`` reads the steady rule's answers instead."""
    def said(r):
        return r.steady if steady else r.answer
    turned = [s for s in dark if dark[s].answer in ("stopped", "slowed", "kept", "reversed")]
    lit_h = [s for s in turned if said(lit[s]) in halted]
    dark_h = [s for s in turned if said(dark[s]) in halted]
    lit_only = len(set(lit_h) - set(dark_h))
    dark_only = len(set(dark_h) - set(lit_h))
    n = lit_only + dark_only
    p = float(stats.binomtest(lit_only, n).pvalue) if n else 1.0
    return len(turned), len(lit_h), len(dark_h), lit_only, dark_only, p


def held(resp) -> str:
    """The lit windows assembled, as ``k/n`` (``-`` without recorded gaps)."""
    return "-" if resp.assembled_windows < 0 else f"{resp.assembled_windows}/{resp.n_windows}"


def steady_rows(names, results) -> str:
    """Markdown: the steady rule over the lit span, one row per seed, the windows assembled,
    the answer of the turn alone and the old answer beside."""
    head = ("| seed | before |" + "".join(f" {n}: lit span | {n}: blocks | {n}: assembled | "
                                         f"{n}: steady | {n}: turn alone | {n}: old answer |"
                                         for n in names))
    lines = [head, "|---|---|" + "---|---|---|---|---|---|" * len(names)]
    for s in common_seeds(results):
        row = f"| {s} | {results[0][s][0].rate_before:+.3f} |"
        for r in results:
            resp = r[s][0]
            row += (f" {resp.rate_lit:+.3f} | {resp.same_sign}/{resp.n_blocks} | {held(resp)} |"
                    f" {resp.steady} | {resp.turn_alone} | {resp.answer} |")
        lines.append(row)
    return "\n".join(lines)


def steady_summary(names, results) -> str:
    """Per folder the steady answers' counts; per lit folder, the reversals against the dark
    twins (McNemar's exact test over the rings that turned before the light)."""
    seeds = common_seeds(results)
    by_folder = [{s: r[s][0] for s in seeds} for r in results]
    lines = ["| folder | " + " | ".join(STEADY_ANSWERS) + " |",
             "|---|" + "---|" * len(STEADY_ANSWERS)]
    for name, resp in zip(names, by_folder):
        counts = answer_counts(resp.values(), steady=True)
        lines.append(f"| {name} | " + " | ".join(str(counts[a]) for a in STEADY_ANSWERS) + " |")
    for name, lit in zip(names[1:], by_folder[1:]):
        n, rev_lit, rev_dark, lit_only, dark_only, p = paired_test(by_folder[0], lit,
                                                                   ("reversed",), steady=True)
        lines.append(f"\n{name} against {names[0]}, the {n} rings that turned before the "
                     f"light: reversed (steady rule) {rev_lit} lit, {rev_dark} dark; {lit_only} "
                     f"seeds only lit, {dark_only} only dark, McNemar exact p = {p:.3g}")
    return "\n".join(lines)


def summary(names, results) -> str:
    seeds = common_seeds(results)
    by_folder = [{s: r[s][0] for s in seeds} for r in results]
    lines = [f"Over the {len(seeds)} seeds finished in every folder.", "",
             "| folder | " + " | ".join(ANSWERS) + " | turning after: ccw / cw (p) |",
             "|---|" + "---|" * (len(ANSWERS) + 1)]
    for name, resp in zip(names, by_folder):
        counts = answer_counts(resp.values())
        ccw, cw, p = direction_split(resp.values())
        lines.append(f"| {name} | " + " | ".join(str(counts[a]) for a in ANSWERS)
                     + f" | {ccw} / {cw} ({'-' if ccw + cw == 0 else f'{p:.3g}'}) |")
    for name, lit in zip(names[1:], by_folder[1:]):
        n, halted_lit, halted_dark, lit_only, dark_only, p = paired_test(by_folder[0], lit)
        lines.append(f"\n{name} against {names[0]}, the {n} rings that turned before the "
                     f"light: stopped or slowed {halted_lit} lit, {halted_dark} dark; {lit_only} "
                     f"seeds only lit, {dark_only} only dark, McNemar exact p = {p:.3g}")
    return "\n".join(lines)


def pooled(sets) -> str:
    """The paired test over every set of ``(names, results)``, the k-th lit folder of each
    set together: the discordant pairs add, and McNemar's exact test reads their sum."""
    lines = [f"Pooled over {len(sets)} sets of rings:"]
    for k in range(1, min(len(names) for names, _ in sets)):
        n = lit_h = dark_h = lit_only = dark_only = 0
        for names, results in sets:
            seeds = common_seeds(results)
            dark = {s: results[0][s][0] for s in seeds}
            lit = {s: results[k][s][0] for s in seeds}
            a, b, c, d, e, _ = paired_test(dark, lit)
            n, lit_h, dark_h, lit_only, dark_only = (n + a, lit_h + b, dark_h + c,
                                                     lit_only + d, dark_only + e)
        m = lit_only + dark_only
        p = float(stats.binomtest(lit_only, m).pvalue) if m else 1.0
        lit_names = " + ".join(names[k] for names, _ in sets)
        lines.append(f"- {lit_names}: the {n} rings that turned before the light: stopped or "
                     f"slowed {lit_h} lit, {dark_h} dark; {lit_only} seeds only lit, "
                     f"{dark_only} only dark, McNemar exact p = {p:.3g}")
    return "\n".join(lines)


def set_text(folders, t_on, before=BEFORE, settle=SETTLE):
    """``(names, results, text)`` of one set: the dark folder and its lit ones."""
    names = [Path(f).name for f in folders]
    results = [folder_responses(f, t_on, before, settle) for f in folders]
    t_off = max(r[s][0].t_off for r in results for s in r)
    windows = max(r[s][0].n_windows for r in results for s in r)
    parts = [f"## The light from t = {t_on:g} T0: turn rates in rad per 1000 T0, before over "
             f"the {before:g} T0 before it, after from {settle:g} T0 after it to the end\n",
             seed_rows(names, results), "", summary(names, results),
             f"\n### The steady rule over the lit span, from {t_on:g} T0 to the end (up to "
             f"{t_off:g} T0): its rate in rad per 1000 T0, its blocks turning with that sign, "
             f"and its windows (up to {windows}) assembled by the four-gel rule\n",
             steady_rows(names, results), "", steady_summary(names, results)]
    return names, results, "\n".join(parts)


def light_report(sets, before=BEFORE, settle=SETTLE) -> str:
    """The tables of every set ``(t_on, folders)`` in turn, then, for more than one set,
    the paired test pooled over them (:func:`pooled`)."""
    done, parts = [], []
    for t_on, folders in sets:
        names, results, text = set_text(folders, t_on, before, settle)
        done.append((names, results))
        parts += [text, ""]
    if len(done) > 1:
        parts.append(pooled(done))
    return "\n".join(parts)
