"""Two checkouts side by side on one machine: the speed ratio of new code against old.

Each case is a command of :mod:`studies.bench.checkpoint` (a checkpoint) or
:mod:`studies.bench.world` (a scene) run in a subprocess with ``PYTHONPATH`` set to the
old or the new checkout, one repeat per run, old and new alternated ``--rounds`` times so
a drifting machine load hits both alike.  Prints every run's line (with its load
average), then per case the medians of T0 per minute, their spread, and the ratio of the
medians; for a checkpoint, the lines of the mechanics passes' fraction of the machine's
ceiling follow each run's line (:func:`studies.bench.checkpoint.ceiling_line`, in code
that has it).  ``--pair`` also runs two copies of each side at once (the two workers of an
ensemble), and turns their T0 per minute into replicas of ``--replica-t0`` per hour::

    python -m studies.bench.versus --old /path/to/old/checkout \\
        --checkpoint runs/bench/n8.checkpoint --dt 0.125 --span 400 \\
        --scene four-square:600 --rounds 3
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
from pathlib import Path

NEW = str(Path(__file__).resolve().parents[2])
RATE = re.compile(r"\s(\d+) T0/min")


def _command(case, threads):
    kind, target, dt, span = case
    if kind == "checkpoint":
        # the old name's file runs this checkout's studies under any checkout's code
        cmd = [sys.executable, os.path.join(NEW, "studies", "bench_checkpoint.py"), target,
               "--span", str(span), "--repeats", "1", "--threads", str(threads)]
        return cmd + (["--dt", str(dt)] if dt else [])
    cmd = [sys.executable, os.path.join(NEW, "studies", "bench", "world.py"), "--scenes", target,
           "--span", str(span), "--repeats", "1", "--threads", str(threads)]
    return cmd + (["--variant", f"dt:run.dt={dt}"] if dt else [])


def _rate(case, out):
    if case[0] == "checkpoint":
        lines = [line for line in out.splitlines() if " T0/min " in line]
        # the mechanics passes against the machine's ceiling, in code that measures it
        passes = [line.rstrip() for line in out.splitlines() if " pass: " in line]
        return float(RATE.search(lines[-1]).group(1)), "\n".join([lines[-1].strip(), *passes])
    for line in out.splitlines():  # bench_world's row: scene gels elements cells dt sub s/T0 T0/min
        tokens = line.split()
        if case[1] in tokens[:2]:
            return float(tokens[tokens.index(case[1]) + 7]), line.strip()
    raise RuntimeError(f"no rate in:\n{out}")


def run_once(root, case, threads=1, copies=1):
    """T0/min of each of ``copies`` simultaneous runs of ``case`` with ``root`` first on
    the path; their lines."""
    env = dict(os.environ, PYTHONPATH=root)
    procs = [subprocess.Popen(_command(case, threads), env=env, cwd=root, text=True,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
             for _ in range(copies)]
    results = []
    for p in procs:
        out, _ = p.communicate()
        if p.returncode:
            raise RuntimeError(f"{case} under {root} failed:\n{out}")
        results.append(_rate(case, out))
    return results


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--old", required=True, help="the old checkout (a git worktree)")
    ap.add_argument("--new", default=NEW)
    ap.add_argument("--checkpoint", action="append", default=[], metavar="PATH[:SPAN]")
    ap.add_argument("--scene", action="append", default=[], metavar="NAME[:SPAN]")
    ap.add_argument("--dt", action="append", type=float, default=[],
                    help="time steps to run every case at (default: its own)")
    ap.add_argument("--span", type=float, default=100.0)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--pair", action="store_true", help="also two copies at once per side")
    ap.add_argument("--replica-t0", type=float, default=4000.0)
    args = ap.parse_args(argv)
    cases = []
    for kind, items in (("checkpoint", args.checkpoint), ("scene", args.scene)):
        for item in items:
            target, _, span = item.rpartition(":") if ":" in item else (item, "", "")
            target = target or item
            for dt in args.dt or [None]:
                cases.append((kind, os.path.abspath(target) if kind == "checkpoint" else target,
                              dt, float(span) if span else args.span))
    print(f"old {args.old}, new {args.new}; load average {os.getloadavg()[0]:.2f} at the start",
          flush=True)
    summary = []
    for case in cases:
        rates = {"old": [], "new": []}
        for r in range(args.rounds):
            for side, root in (("old", args.old), ("new", args.new)):
                (rate, line), = run_once(root, case)
                rates[side].append(rate)
                print(f"  round {r + 1} {side}: {line}", flush=True)
        med = {k: statistics.median(v) for k, v in rates.items()}
        summary.append((case, rates, med))
        print(f"{case[1]} dt {case[2] or 'own'}: old {med['old']:.0f} T0/min "
              f"{sorted(rates['old'])}, new {med['new']:.0f} {sorted(rates['new'])}: "
              f"ratio {med['new'] / med['old']:.2f} (load {os.getloadavg()[0]:.2f})", flush=True)
        if args.pair:
            for side, root in (("old", args.old), ("new", args.new)):
                pair = run_once(root, case, copies=2)
                each = [p[0] for p in pair]
                per_hour = sum(60.0 * e / args.replica_t0 for e in each)
                print(f"  two at once, {side}: {each} T0/min each, {per_hour:.1f} replicas of "
                      f"{args.replica_t0:.0f} T0 per hour (load {os.getloadavg()[0]:.2f})",
                      flush=True)
    print(f"load average {os.getloadavg()[0]:.2f} at the end")
    return summary


if __name__ == "__main__":
    main()
