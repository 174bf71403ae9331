"""The light's table (issue 29, item 6): turning rings, dark and lit from ``t_on`` on.

The first folder is the dark ensemble, the others lit ensembles of the same seeds whose
light goes on at ``--t-on`` (they are the dark runs, bit for bit, up to it).  Per seed: the
ring's turn rate before the light (rad per 1000 T0; dark and lit agree), its rate after it
and its answer in each folder (:mod:`analysis.light_response`: stopped, slowed, kept,
reversed; started or still for a ring that did not turn), and the assembly rule's class
at the end (:mod:`analysis.assembly`).  Then per folder the counts of the answers, the
sign of the turning rings after the light (ccw / cw with the binomial test of an even split:
does the light set the direction?), and Fisher's exact test of "stopped or slowed" in each
lit folder against the dark one::

    python -m studies.light_table DARK LIT [LIT ...] --t-on 6000
"""

from __future__ import annotations

import argparse
from pathlib import Path

from scipy import stats

from analysis.assembly import classify_assembly
from analysis.campaign import load_replicas
from analysis.light_response import ANSWERS, BEFORE, SETTLE, answer_counts, light_response


def folder_responses(folder, t_on, before=BEFORE, settle=SETTLE) -> dict:
    """``{seed: (LightResponse, end class)}`` of every finished replica of ``folder``."""
    return {seed: (light_response(ds, t_on, before, settle), classify_assembly(ds).cls)
            for seed, ds in load_replicas(folder)}


def seed_rows(names, results) -> str:
    """Markdown: one row per seed present in every folder."""
    seeds = sorted(set.intersection(*(set(r) for r in results)))
    head = "| seed | before |" + "".join(f" {n}: after | {n}: answer | {n}: end |" for n in names)
    lines = [head, "|---|---|" + "---|---|---|" * len(names)]
    for s in seeds:
        row = f"| {s} | {results[0][s][0].rate_before:+.3f} |"
        for r in results:
            resp, cls = r[s]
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


def summary(names, results) -> str:
    lines = ["| folder | " + " | ".join(ANSWERS) + " | turning after: ccw / cw (p) |",
             "|---|" + "---|" * (len(ANSWERS) + 1)]
    for name, r in zip(names, results):
        responses = [v[0] for v in r.values()]
        counts = answer_counts(responses)
        ccw, cw, p = direction_split(responses)
        lines.append(f"| {name} | " + " | ".join(str(counts[a]) for a in ANSWERS)
                     + f" | {ccw} / {cw} ({p:.3g}) |")
    dark = [v[0] for v in results[0].values()]
    k_dark = sum(r.answer in ("stopped", "slowed") for r in dark)
    for name, r in zip(names[1:], results[1:]):
        lit = [v[0] for v in r.values()]
        k_lit = sum(r_.answer in ("stopped", "slowed") for r_ in lit)
        p = stats.fisher_exact([[k_lit, len(lit) - k_lit], [k_dark, len(dark) - k_dark]]).pvalue
        lines.append(f"\n{name} against {names[0]}: stopped or slowed {k_lit} of {len(lit)} "
                     f"against {k_dark} of {len(dark)}, Fisher exact p = {p:.3g}")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+", help="the dark ensemble, then the lit ones")
    ap.add_argument("--t-on", type=float, required=True, help="when the light goes on (T0)")
    ap.add_argument("--before", type=float, default=BEFORE)
    ap.add_argument("--settle", type=float, default=SETTLE)
    args = ap.parse_args(argv)
    if len(args.folders) < 2:
        ap.error("give the dark ensemble and at least one lit one")
    names = [Path(f).name for f in args.folders]
    results = [folder_responses(f, args.t_on, args.before, args.settle) for f in args.folders]
    print(f"## The light from t = {args.t_on:g} T0: turn rates in rad per 1000 T0, before over "
          f"the {args.before:g} T0 before it, after from {args.settle:g} T0 after it to the end\n")
    print(seed_rows(names, results))
    print()
    print(summary(names, results))


if __name__ == "__main__":
    main()
