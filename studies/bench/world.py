"""Benchmark of whole scenes: wall time per simulated T0, split by part.

For each scene: build it (seed 0) with the recorder of a real run (the scene's
``record_every`` and ``snapshot_every``), run ``warmup`` T0 (compilation and first
limits excluded), then ``span`` T0 timed, ``repeats`` times; print the median wall
seconds per T0, simulated T0 per wall-clock minute, and the split into gels
(mechanics + chemistry), solution, exchange (probes, fluxes, occupancy and
hand-over), contact and recording; the rest is checks, limits and the budget.
Threads: numba's default (all cores) unless ``--threads`` is given.  ``--variant
LABEL:KEY=VALUE;KEY=VALUE`` (repeatable) runs every scene once per variant, with those
scene overrides, the variants' runs taken in turns so a drifting machine load hits all
alike (``--variant 'euler:run.coupling=euler;run.dt=0.02' --variant heun:run.dt=0.025``).

    python -m studies.bench.world [--scenes four-square two-gels] [--span 20]
"""

from __future__ import annotations

import argparse
import os
import time

import numba

from experiments.scenes import load_scene
from experiments.world_scene import build_world, is_world_scene

DEFAULT_SCENES = ("gel-in-solution", "two-gels", "four-square", "eight-row", "sixteen-colony")


def bench_scene(name, span=20.0, warmup=2.0, repeats=3, variants=None):
    """Median over ``repeats`` runs of ``span`` T0, each on a freshly built world: a list
    with one result per variant (``{label: overrides}``, default the scene as it is), the
    variants run in turns."""
    variants = variants or {"": []}
    runs = {label: [] for label in variants}
    for _ in range(repeats):
        for label, overrides in variants.items():
            runs[label].append(_one_run(name, span, warmup, overrides))
    results = []
    for label, rs in runs.items():
        rs.sort(key=lambda r: r["wall_per_T0"])
        best = dict(rs[len(rs) // 2], variant=label)
        best["T0_per_min_runs"] = [r["T0_per_min"] for r in rs]
        results.append(best)
    return results


def parse_variant(text):
    """``LABEL:KEY=VALUE;KEY=VALUE`` -> (label, [overrides]) (``;`` apart, as values
    may hold commas)."""
    label, sep, rest = text.partition(":")
    if not sep or not label:
        raise SystemExit(f"--variant {text!r}: expected LABEL:KEY=VALUE[;KEY=VALUE...]")
    return label, [item for item in rest.split(";") if item]


def _one_run(name, span, warmup, overrides=()):
    from chemotaxis.recording import RunRecorder  # the old name: any checkout has it
    _, scene, _ = load_scene(name, overrides)
    if not is_world_scene(scene):
        raise SystemExit(f"{name} is not a world scene")
    world, run = build_world(scene, 0)
    recorder = RunRecorder(world, snapshot_every=run.get("snapshot_every"))
    spent = [0.0]

    def record(w):
        t = time.perf_counter()
        recorder(w)
        spent[0] += time.perf_counter() - t

    every = run.get("record_every", 1.0)
    world.run(warmup, every, record)
    for key in world.timers:
        world.timers[key] = 0.0
    spent[0] = 0.0
    start = time.perf_counter()
    world.run(warmup + span, every, record)
    wall = time.perf_counter() - start
    world.timers["recording"] = spent[0]
    cells = 1
    for n in world.grid.shape:
        cells *= n
    faces = sum(s.gel.mesh.surface_faces.shape[0] for s in world.slots)
    steps = int(round(span / world.dt))
    return {"scene": name, "gels": len(world.gels), "surface_faces": faces,
            "exchange_s_per_face_step": world.timers["exchange"] / (faces * steps),
            "elements": sum(g.mesh.n_elements for g in world.gels), "cells": cells,
            "dt": world.dt, "substeps": world.n_sub, "wall_per_T0": wall / span,
            "T0_per_min": 60.0 * span / wall,
            **{f"frac_{k}": v / wall for k, v in world.timers.items()}}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", nargs="*", default=list(DEFAULT_SCENES))
    ap.add_argument("--span", type=float, default=20.0)
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--variant", action="append", default=[],
                    help="LABEL:KEY=VALUE;... scene overrides; repeat to compare variants")
    args = ap.parse_args(argv)
    variants = dict(parse_variant(v) for v in args.variant) or None
    if args.threads:
        numba.set_num_threads(args.threads)
    print(f"scene benchmark, {numba.get_num_threads()} numba threads")
    print(f"load average {os.getloadavg()[0]:.2f} at the start")
    print(f"{'variant':>8} {'scene':>16} {'gels':>4} {'elements':>8} {'cells':>7} {'dt':>5} {'sub':>3} "
          f"{'s/T0':>8} {'T0/min':>8} {'gels%':>6} {'sol%':>5} {'exch%':>6} {'cont%':>6} "
          f"{'rec%':>5}   (median of {args.repeats})")
    rows = []
    for name in args.scenes:
        for r in bench_scene(name, args.span, repeats=args.repeats, variants=variants):
            rows.append(r)
            print(f"{r['variant']:>8} {r['scene']:>16} {r['gels']:>4} {r['elements']:>8} {r['cells']:>7} {r['dt']:>5} "
                  f"{r['substeps']:>3} {r['wall_per_T0']:8.4f} {r['T0_per_min']:8.0f} "
                  f"{100 * r['frac_gels']:6.1f} {100 * r['frac_solution']:5.1f} "
                  f"{100 * r['frac_exchange']:6.1f} {100 * r['frac_contact']:6.1f} "
                  f"{100 * r['frac_recording']:5.1f}")
    print(f"load average {os.getloadavg()[0]:.2f} at the end")
    return rows


if __name__ == "__main__":
    main()
