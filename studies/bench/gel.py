"""Benchmark of one gLSM mechanics step: element-steps per second.

A step is what :class:`gels.stepping.SingleGelStepper` does per mechanics
sub-step: element geometry, pressure, fused F1 + F2 + mobility, node move.  Run
for gels of N^3 nodes with the numba kernels on one thread and on all threads,
and with the plain numpy references of :mod:`gels.reference`.  Prints a table;
no pass/fail (speed targets live here, not in tests).

    python -m studies.bench.gel [N ...]      or      chemotaxis bench --sizes 10 20 40
"""

from __future__ import annotations

import sys
import time

import numba
import numpy as np

from gels import Gel, GelParams, box_mesh
from gels import reference


def _numba_step(gel, dt=0.05):
    gel.compute_velocity()  # one fused element pass (geometry, pressure, forces) + gather
    gel.move_nodes(dt)


def _numpy_step(gel, dt=0.05):
    p = gel.params
    mesh = gel.mesh
    areas, vol, _ = reference.element_geometry(gel.node_positions, mesh.element_nodes)
    phi = p.phi0 / vol
    pressure = reference.element_pressure(phi, None, p.chi0, p.chi1, p.c0v0, p.phi0)
    f1, f2 = reference.node_forces(gel.node_positions, mesh.element_nodes, areas, pressure, p.c0v0)
    mob = reference.node_mobility(phi, mesh.element_nodes, mesh.n_nodes, p.lambda0, p.phi0)
    gel.node_positions += dt * mob[:, None] * (f1 + f2)


def _time(fn, gel, min_time=0.3, min_reps=3, runs=5):
    """Median over ``runs`` of the mean time per call (after a warm-up call)."""
    fn(gel)  # warm up (compilation or caches)
    per_call = []
    for _ in range(runs):
        reps, start = 0, time.perf_counter()
        while True:
            fn(gel)
            reps += 1
            elapsed = time.perf_counter() - start
            if elapsed >= min_time and reps >= min_reps:
                break
        per_call.append(elapsed / reps)
    return float(np.median(per_call))


def bench(n, threads):
    gel = Gel(box_mesh((n, n, n)), GelParams(), stretch=1.1)
    ne = gel.mesh.n_elements
    numba.set_num_threads(threads)
    t = _time(_numba_step, gel)
    return ne, t


def main(sizes=None):
    sizes = sizes or [10, 20, 40]
    max_threads = numba.config.NUMBA_NUM_THREADS
    print(f"gLSM mechanics step, numba {numba.__version__}, {max_threads} threads available, "
          f"threading layer after first call shown below")
    print(f"{'nodes':>8} {'elements':>9} {'numpy ref':>12} {'numba 1 thr':>12} "
          f"{'numba %d thr' % max_threads:>12} {'x numpy':>8}   (million element-steps/s)")
    rows = []
    for n in sizes:
        gel = Gel(box_mesh((n, n, n)), GelParams(), stretch=1.1)
        ne = gel.mesh.n_elements
        t_np = _time(_numpy_step, gel, min_time=0.5, min_reps=2)
        _, t1 = bench(n, 1)
        _, tn = bench(n, max_threads)
        print(f"{n:>5}^3 {ne:>9d} {ne / t_np / 1e6:12.3f} {ne / t1 / 1e6:12.2f} "
              f"{ne / tn / 1e6:12.2f} {t_np / tn:8.1f}")
        rows.append({"nodes": n ** 3, "elements": ne, "numpy_element_steps_per_s": ne / t_np,
                     "numba_1_thread": ne / t1, f"numba_{max_threads}_threads": ne / tn,
                     "speedup_over_numpy": t_np / tn})
    numba.set_num_threads(max_threads)
    print(f"threading layer: {numba.threading_layer()}")
    return rows


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or None)
