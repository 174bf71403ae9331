"""Cost per gel against the number of gels: the square, the row and the colony of 8^3 gels,
apart and touching, timed in turns in one run.

Each state is a benchmark checkpoint of :mod:`studies.bench.states` (``make``); each is
timed ``rounds`` times in turns (:func:`studies.bench.states.time_state`, one thread), and
the median is kept.  Printed per state: T0 per minute, ms per gel per T0 and its ratio to
the first state of its kind (the square apart, or the square touching), the step split by
part per gel (gels: the compiled move with its contact, and the chemistry; exchange; the
rest) and the grid's cost per cell per T0 against the square's: the grid's share is what
its cells predict when that ratio is near 1.  The load average is printed with every line.

    python -m studies.bench.per_gel --apart runs/bench/square-early.ckpt \\
        runs/bench/row-early.ckpt runs/bench/colony-early.ckpt \\
        --touching runs/bench/pinwheel-p2.ckpt runs/bench/row-gathered.ckpt \\
        runs/bench/colony-gathered.ckpt --dt 0.125 --span 10 --rounds 3
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

#: the world's timers, and how the line names them
PARTS = ("gels", "contact", "exchange", "solution")


def per_gel_figures(r: dict) -> dict:
    """ms per gel per T0 of the whole step and of each part, and the grid's ns per cell per
    T0, from one :func:`studies.bench.states.time_state` result."""
    ms_per_t0 = 60e3 / r["T0_per_min"]
    out = {"per_gel": ms_per_t0 / r["gels"]}
    for part in PARTS:
        out[part] = r.get(f"frac_{part}", 0.0) * ms_per_t0 / r["gels"]
    out["rest"] = out["per_gel"] - sum(out[p] for p in PARTS)
    out["grid_ns_per_cell"] = 1e6 * r.get("frac_solution", 0.0) * ms_per_t0 / r["cells"]
    return out


def line(label, r, ref):
    f, f0 = per_gel_figures(r), per_gel_figures(ref)
    parts = " ".join(f"{p} {f[p]:.2f}" for p in (*PARTS, "rest"))
    return (f"{label}: {r['gels']} gels, {r['cells']} cells, {r['T0_per_min']:.0f} T0/min "
            f"[{r['T0_per_min_min']:.0f}-{r['T0_per_min_max']:.0f}] | {f['per_gel']:.2f} ms per gel per T0, "
            f"{f['per_gel'] / f0['per_gel']:.2f}x the square's | per gel per T0 (ms): {parts} | "
            f"grid {f['grid_ns_per_cell']:.1f} ns per cell per T0, "
            f"{f['grid_ns_per_cell'] / max(f0['grid_ns_per_cell'], 1e-30):.2f}x the square's | "
            f"stages/half {r['stages_per_half']:.2f} | load {r['load']:.2f}")


def main(argv=None):
    from studies.bench.checkpoint import summary
    from studies.bench.states import time_state
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--apart", nargs="+", default=[], help="checkpoints of gels apart, the square first")
    ap.add_argument("--touching", nargs="+", default=[], help="checkpoints of touching gels, the square first")
    ap.add_argument("--span", type=float, default=10.0)
    ap.add_argument("--warmup", type=float, default=2.0)
    ap.add_argument("--dt", type=float, default=None)
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args(argv)
    if args.span <= 0 or args.warmup < 0 or args.rounds < 1:
        ap.error(f"--span > 0, --warmup >= 0 and --rounds >= 1 (got {args.span}, "
                 f"{args.warmup}, {args.rounds})")
    groups = [(kind, paths) for kind, paths in (("apart", args.apart), ("touching", args.touching))
              if paths]
    if not groups:
        ap.error("give --apart and/or --touching checkpoints")
    for _, paths in groups:
        for p in paths:
            if not Path(p).is_file():
                ap.error(f"{p}: no such checkpoint")
    print(f"load average {os.getloadavg()} at the start, one thread, {args.rounds} rounds in turns")
    results = {p: [] for _, paths in groups for p in paths}
    for k in range(args.rounds):
        for p in results:
            r = time_state(p, args.span, args.warmup, args.dt, 1)
            results[p].append(r)
            print(f"  round {k + 1} {Path(p).stem}: {r['T0_per_min']:.0f} T0/min "
                  f"(load {r['load']:.2f})", flush=True)
    for kind, paths in groups:
        print(f"{kind}:")
        ref = summary(results[paths[0]])   # the median run, with the range of the rounds
        for p in paths:
            print("  " + line(Path(p).stem, summary(results[p]), ref), flush=True)
    print(f"load average {os.getloadavg()} at the end")


if __name__ == "__main__":
    main()
