"""The solution grid's explicit step of another git revision against this working tree.

Both versions of :func:`solution_field.kernels.explicit_step` run in this process on the
same arrays, in turns (the machine's speed drifts over seconds, so a ratio taken in turns
scatters less than two separate runs), on 1 thread and on all threads.  The other
revision's ``solution_field/kernels.py`` (a module) or ``solution_field/kernels/`` (a
package) is taken with ``git show`` into a temporary folder and imported under another
name; it must import nothing of the project but its own submodules.  Each grid has four
occupied blocks on its floor, like gels, so that the masked rows run as well as the full
ones.  The outputs of the two versions are compared bit for bit first.  The load average
is printed before and after each grid, since other processes on the machine distort it.

    python -m studies.bench.kernel_revision main
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numba
import numpy as np

from solution_field import kernels
from studies.bench.solution import seconds_per_call

ROOT = Path(__file__).resolve().parent.parent


def load_revision_kernels(revision, folder):
    """Import ``solution_field.kernels`` as it is at git ``revision``, from ``folder``."""
    def git(*args):
        return subprocess.run(["git", *args], cwd=ROOT, check=True, capture_output=True,
                              text=True).stdout

    sha = git("rev-parse", "--short", revision).strip()
    name = f"kernels_{sha}"
    package = Path(folder) / name
    package.mkdir()
    listing = git("ls-tree", "-r", "--name-only", revision, "solution_field/").split()
    files = [p for p in listing if p == "solution_field/kernels.py"
             or p.startswith("solution_field/kernels/")]
    if not files:
        raise SystemExit(f"{revision} has no solution_field/kernels")
    for path in files:
        target = (package / "__init__.py" if path == "solution_field/kernels.py"
                  else package / path.removeprefix("solution_field/kernels/"))
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(git("show", f"{revision}:{path}"))
    spec = importlib.util.spec_from_file_location(name, package / "__init__.py",
                                                  submodule_search_locations=[str(package)])
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return sha, module


def _floor_blocks(shape, size):
    """Active mask of ``shape`` with four ``size``-cube blocks occupied on the floor."""
    nx, ny, _ = shape
    active = np.ones(shape, dtype=np.uint8)
    for fx in (0.3, 0.7):
        for fy in (0.3, 0.7):
            i, j = int(fx * nx) - size // 2, int(fy * ny) - size // 2
            active[i:i + size, j:j + size, 0:size] = 0
    return active


def _median_seconds(fns, min_time, rounds):
    """Median and least seconds per call of each of ``fns``, their timed runs in turns.

    On a shared machine the least is the better estimate of the code's own cost (other
    processes only ever add time); the median says how the machine felt.
    """
    for fn in fns:
        fn()
    times = [[] for _ in fns]
    for _ in range(rounds):
        for fn, out in zip(fns, times):
            out.append(seconds_per_call(fn, min_time))
    return [(statistics.median(t), min(t)) for t in times]


def compare(old, shape, block, threads, rounds=11, min_time=0.1):
    """``(median, least)`` seconds per call of the old and the new step on ``shape``."""
    rng = np.random.default_rng(0)
    u = rng.uniform(0.0, 0.1, shape)
    active = _floor_blocks(shape, block)
    a = np.array([0.0, 0.0, 0.0, 0.0, 1.0, 1.0])  # u = 0 side walls, no-flux floor/ceiling
    b = np.zeros(6)
    outs = {}

    def step(module, key):
        u_new = np.empty_like(u)
        partial = np.empty(shape[0])

        def run():
            outs[key] = (module.explicit_step(u, active, 1.0, 0.1, a, b, 1, 1.0, -0.25, u_new,
                                              partial), u_new, partial)
        return run

    fns = [step(old, "old"), step(kernels, "new")]
    numba.set_num_threads(threads)
    for fn in fns:
        fn()
    same = all(np.array_equal(x, y) for x, y in zip(outs["old"], outs["new"]))
    if not same:
        raise SystemExit(f"{shape}: the two revisions' outputs differ")
    return _median_seconds(fns, min_time, rounds)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("revision", help="the git revision to compare with, e.g. main")
    ap.add_argument("--rounds", type=int, default=11)
    ap.add_argument("--threads", type=int, nargs="*", default=None,
                    help="thread counts to time (default: 1 and all)")
    args = ap.parse_args(argv)
    cases = [((44, 44, 14), 6), ((100, 100, 30), 10), ((200, 200, 40), 20)]
    all_threads = numba.config.NUMBA_NUM_THREADS
    with tempfile.TemporaryDirectory() as folder:
        sha, old = load_revision_kernels(args.revision, folder)
        print(f"explicit_step: {sha} (old) against the working tree (new), medians and least of "
              f"{args.rounds} timed runs in turns, numba {numba.__version__}, "
              f"{os.cpu_count()} cpus")
        print(f"{'grid':>14} {'threads':>7} {'old us':>9} {'new us':>9} {'new/old':>8} "
              f"{'least old':>9} {'least new':>9} {'new/old':>8}   load before -> after")
        rows = []
        for shape, block in cases:
            for threads in args.threads or sorted({1, all_threads}):
                before = os.getloadavg()[0]
                t_old, t_new = compare(old, shape, block, threads, args.rounds)
                after = os.getloadavg()[0]
                (m_old, l_old), (m_new, l_new) = t_old, t_new
                print(f"{str(shape):>14} {threads:>7} {1e6 * m_old:9.1f} {1e6 * m_new:9.1f} "
                      f"{m_new / m_old:8.3f} {1e6 * l_old:9.1f} {1e6 * l_new:9.1f} "
                      f"{l_new / l_old:8.3f}   {before:.2f} -> {after:.2f}")
                rows.append({"grid": list(shape), "threads": threads,
                             "old_median_s": m_old, "new_median_s": m_new,
                             "old_least_s": l_old, "new_least_s": l_new,
                             "load": [before, after]})
        numba.set_num_threads(all_threads)
    return rows


if __name__ == "__main__":
    main()
