"""Where a world step's time goes: compiled kernels against Python and numpy.

Builds a scene (seed 0), runs 2 T0 (compilation and first limits), times ``span`` T0
plainly, then the next ``span`` T0 under cProfile, and sorts the profile's own times into
the numba dispatchers of the project's modules (the compiled kernels) and the rest (the
interpreter, numpy, dispatch).  cProfile slows the Python side only, so the kernel share it
prints is a lower bound.  Prints the load average with the timing.

    python -m studies.bench.profile_world [--scene four-square] [--span 10] [--threads 1]
        [--set KEY=VALUE ...]
"""

from __future__ import annotations

import argparse
import cProfile
import importlib
import os
import pstats
import time
from pathlib import Path

import numba
from numba.core.registry import CPUDispatcher

from experiments.scenes import load_scene
from experiments.world_scene import build_world

ROOT = str(Path(__file__).resolve().parents[1]) + os.sep


def kernel_rows(stats: pstats.Stats):
    """(total own time, [(own time, calls, name)] of the project's compiled kernels)."""
    total, rows = 0.0, []
    for (path, _, func), (_, calls, own, _, _) in stats.stats.items():
        total += own
        if not path.startswith(ROOT):
            continue
        module = path[len(ROOT):-3].replace(os.sep, ".")
        try:
            obj = getattr(importlib.import_module(module), func, None)
        except ImportError:
            continue
        if isinstance(obj, CPUDispatcher):
            rows.append((own, calls, f"{module}.{func}"))
    return total, sorted(rows, reverse=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="four-square")
    ap.add_argument("--span", type=float, default=10.0, help="T0 timed, then T0 profiled")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args(argv)
    if args.span <= 0 or args.threads < 1:
        ap.error(f"--span {args.span} must be > 0 and --threads {args.threads} >= 1")
    numba.set_num_threads(args.threads)
    _, scene, _ = load_scene(args.scene, args.set)
    world, _ = build_world(scene, 0)
    world.run(2.0)
    start = time.perf_counter()
    world.run(2.0 + args.span)
    wall = time.perf_counter() - start
    steps = args.span / world.dt
    print(f"{args.scene}, {args.threads} thread(s), load {os.getloadavg()[0]:.2f}: "
          f"{60 * args.span / wall:.0f} T0/min, dt {world.dt}, {1e3 * wall / steps:.3f} ms per step")
    profile = cProfile.Profile()
    profile.enable()
    world.run(2.0 + 2 * args.span)
    profile.disable()
    total, rows = kernel_rows(pstats.Stats(profile))
    kernels = sum(r[0] for r in rows)
    print(f"profiled {total:.3f} s over {steps:.0f} steps: kernels {kernels:.3f} s "
          f"({100 * kernels / total:.0f} %), Python and numpy {total - kernels:.3f} s "
          f"({100 * (total - kernels) / total:.0f} %)")
    for own, calls, name in rows[:12]:
        print(f"  {name:55s} {calls:6d} calls {1e6 * own / steps:8.1f} us/step "
              f"{100 * own / total:5.1f} %")


if __name__ == "__main__":
    main()
