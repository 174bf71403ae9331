"""Every benchmark of the project in one command; prints tables and writes JSON.

* gel kernels: element-steps per second, numba on 1 and all threads, numpy reference
  (:mod:`studies.bench.gel`);
* the solution step: cell-steps per second, numba and numpy, and a plain array copy
  of the same size as the memory-bandwidth bound (:mod:`studies.bench.solution`);
* whole scenes: wall time per simulated T0 split into gels, solution, exchange and
  contact and recording, and the exchange cost per surface face
  (:mod:`studies.bench.world`, median of 3 runs per scene);
* start-up: import plus the first step of the default scene in a fresh process, on a
  cold numba cache (an empty cache folder) and on a warm one (median of 3 each);
* peak memory (max RSS) of this process.

Figures are medians of several runs after a warm-up; the thread count, the load
average and the machine are recorded with them.

    chemotaxis bench [--json bench.json] [--quick]      or   python -m studies.bench.suite
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time

import numba

STARTUP = ("import time; t = time.perf_counter(); "
           "from experiments.scenes import load_scene; from experiments.single_gel import build_gel; "
           "from gels.stepping import SingleGelStepper; "
           "_, scene, _ = load_scene('bz-gel'); g = build_gel(scene, 0); "
           "SingleGelStepper(g, 0.02, mechanics_substeps='auto').step(); "
           "print(time.perf_counter() - t)")


def startup_time(cache_dir):
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    start = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", STARTUP], env=env, capture_output=True, text=True,
                         check=True)
    return {"wall_s": time.perf_counter() - start, "in_process_s": float(out.stdout.strip())}


def _median_run(runs):
    runs = sorted(runs, key=lambda r: r["wall_s"])
    return dict(runs[len(runs) // 2], runs_wall_s=[r["wall_s"] for r in runs])


def main(argv=None):
    from studies.bench import gel as bench_gel, solution as bench_solution, world as bench_world
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", default="bench.json")
    ap.add_argument("--quick", action="store_true", help="small sizes only")
    args = ap.parse_args(argv)
    from experiments.output_path import check_output_path
    check_output_path(args.json, force=True, name="--json")  # before, not after, the work
    report = {"machine": platform.platform(), "cpus": os.cpu_count(),
              "numba": numba.__version__, "threads": numba.config.NUMBA_NUM_THREADS,
              "load_average_start": os.getloadavg()}
    report["gel_kernels"] = bench_gel.main([10, 20] if args.quick else [10, 20, 40])
    report["solution_step"] = bench_solution.main(((100, 100, 30),) if args.quick
                                                  else ((100, 100, 30), (200, 200, 40)))
    scenes = ["gel-in-solution", "four-square"] if args.quick else list(bench_world.DEFAULT_SCENES)
    report["scenes"] = bench_world.main(["--scenes", *scenes, "--span", "5" if args.quick else "20"])
    cold_runs, warm_runs = [], []
    for _ in range(1 if args.quick else 3):
        with tempfile.TemporaryDirectory() as cache:
            cold_runs.append(startup_time(cache))
            warm_runs.append(startup_time(cache))
    report["startup_cold_cache"] = _median_run(cold_runs)
    report["startup_warm_cache"] = _median_run(warm_runs)
    print(f"start-up (import + first step): cold cache {report['startup_cold_cache']['wall_s']:.1f} s,"
          f" warm cache {report['startup_warm_cache']['wall_s']:.1f} s")
    report["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    report["load_average_end"] = os.getloadavg()
    print(f"peak memory {report['peak_rss_mb']:.0f} MB; load average at the end "
          f"{report['load_average_end'][0]:.2f}")
    from chemotaxis.output import atomic_target
    with atomic_target(args.json) as tmp, open(tmp, "w") as fh:
        json.dump(report, fh, indent=1)
    print(f"written {args.json}")
    return report


if __name__ == "__main__":
    main()
