"""Benchmark of the solution-grid step: cell-steps per second.

One step = :meth:`solution_field.SolutionGrid.step` with the default walls
(no-flux floor and ceiling, u = 0 side walls) and the -u^2 reaction, explicit
method: the masked 7-point diffusion, the reaction, the wall-loss bookkeeping.
Compared with the vectorised numpy reference of :mod:`solution_field.reference`
and with the memory-bandwidth bound, a plain copy of an array of the grid's size
(``np.copyto``: one read and one write per cell; the step reads u and the mask and
writes u_new).  Each figure is the median of several timed runs after a warm-up
(the threaded step and the copy: 15 runs each, taken in turns, so that their ratio
sees the same machine); the load average is printed because other processes on the
machine distort it.  ``kernel`` is :func:`solution_field.kernels.explicit_step` alone on
fixed arrays (the step also checks the limit, sums the wall loss and swaps its arrays),
timed in the same turns.

    python -m studies.bench.solution
"""

from __future__ import annotations

import os
import statistics
import time

import numba
import numpy as np

from solution_field import SolutionGrid, kernels
from solution_field import reference


def seconds_per_call(fn, min_time):
    """Seconds per call of ``fn``, calling it until ``min_time`` has passed."""
    reps, start = 0, time.perf_counter()
    while True:
        fn()
        reps += 1
        elapsed = time.perf_counter() - start
        if elapsed >= min_time:
            return elapsed / reps


def _time(fn, min_time=0.2, runs=5):
    """Median seconds per call of ``fn`` over ``runs`` runs of at least ``min_time`` each."""
    fn()
    return statistics.median(seconds_per_call(fn, min_time) for _ in range(runs))


def _time_interleaved(fns, min_time=0.1, runs=15):
    """:func:`_time` for several functions, their runs interleaved: medians, in order.

    The machine's speed drifts over seconds; timing the step and the copy in turns keeps
    both in the same conditions, so their ratio (the % of copy) scatters less.
    """
    for fn in fns:
        fn()
    per_call = [[] for _ in fns]
    for _ in range(runs):
        for fn, out in zip(fns, per_call):
            out.append(seconds_per_call(fn, min_time))
    return [statistics.median(t) for t in per_call]


def main(shapes=((100, 100, 30), (200, 200, 40))):
    threads = numba.config.NUMBA_NUM_THREADS
    load = os.getloadavg()
    print(f"solution step (diffusion + -u^2 + walls), numba {numba.__version__}, "
          f"{os.cpu_count()} cpus, load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    print(f"{'grid':>14} {'cells':>9} {'numpy ref':>11} {'numba 1':>9} "
          f"{'numba %d' % threads:>9} {'kernel %d' % threads:>9} {'copy':>7} {'% copy':>7} "
          f"{'kernel':>7}   (1e9 cell-steps/s)")
    rows = []
    for shape in shapes:
        grid = SolutionGrid(shape, 1.0)
        rng = np.random.default_rng(0)
        grid.u = rng.uniform(0, 0.1, shape)
        dt = 0.1
        a, b = grid._wall_a, grid._wall_b
        active = np.ones(shape, dtype=np.uint8)
        u = grid.u.copy()
        u_copy = np.empty_like(u)

        def numpy_step():
            reference.explicit_step_reference(u, active, 1.0, dt, a, b, grid.reaction.code,
                                              grid.reaction.rate)

        u_next = np.empty_like(u)
        partial = np.empty(shape[0])
        r_flag = grid._r_flag(dt)

        def kernel_alone():  # the compiled step without the grid's bookkeeping around it
            kernels.explicit_step(u, active, 1.0, dt, a, b, grid.reaction.code,
                                  grid.reaction.rate, r_flag, u_next, partial)

        n = int(np.prod(shape))
        t_np = _time(numpy_step, 0.3, 3)
        numba.set_num_threads(1)
        t1 = _time(lambda: grid.step(dt))
        numba.set_num_threads(threads)
        tn, tk, t_copy = _time_interleaved([lambda: grid.step(dt), kernel_alone,
                                            lambda: np.copyto(u_copy, u)])
        print(f"{str(shape):>14} {n:>9d} {n / t_np / 1e9:11.3f} {n / t1 / 1e9:9.3f} "
              f"{n / tn / 1e9:9.3f} {n / tk / 1e9:9.3f} {n / t_copy / 1e9:7.3f} "
              f"{100 * t_copy / tn:6.0f}% {100 * t_copy / tk:6.0f}%")
        rows.append({"grid": list(shape), "cells": n, "numpy_cell_steps_per_s": n / t_np,
                     "numba_1_thread": n / t1, f"numba_{threads}_threads": n / tn,
                     f"kernel_alone_{threads}_threads": n / tk,
                     "copy_cells_per_s": n / t_copy, "fraction_of_copy_bound": t_copy / tn,
                     "kernel_fraction_of_copy_bound": t_copy / tk})
    return rows


if __name__ == "__main__":
    main()
