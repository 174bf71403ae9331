"""The ceiling of the mechanics pass: its operations and bytes per element, and what a
plain numba kernel of the same arithmetic intensity reaches on this machine.

Counts (by hand from :mod:`chemotaxis.batch.mechanics` and :mod:`gels.element_block`; one
add, subtract, multiply or divide is one flop, ``log1p`` and ``sqrt`` count as one each),
per element:

* corners relative to the first node: 7 x 3, both passes;
* faces: two diagonals (6), cross product and halving (12), face centre (12), dot (6):
  6 x 36, both;
* volume / 3: 1; phi and the pressure with pi (R 4): 16; both;
* the sum of the eight corners: 18, both;
* centroid: 6, and the eight corner Jacobians with their finiteness sum: 8 x 25, the full
  pass only;
* corner shares: F1 from the corner sum (3 x 6), three faces (6), k F1 + q F2 (6): 8 x 30,
  both;
* scatter into the node sums (force and phi): 8 x 4, both;
* node loop (mobility, M F) per node, 1.42 nodes per element: 1.42 x 11, both.

Bytes per element that must come from beyond the core's registers, with each node's data
reused from cache by its eight elements (1.42 nodes per element in an 8^3 gel): reads of
the element's eight node indices (64), W (8), the node coordinates (1.42 x 24) and the
node sums read back in the node loop (1.42 x 32); writes of volume, phi and pressure
(24), the node sums (1.42 x 32) and the velocities (1.42 x 24); the full pass also writes
the 18 face numbers, the centroid and the Jacobian (176) and the W-free corner parts, the F1
share and the face sum of each corner (48 numbers, 384).

The ceiling kernel (:func:`intensity_kernel`) streams rows of the same bytes and does the
same number of multiply-adds per row in eight independent chains: what plain, simple numba
code reaches at this intensity.  ``python -m studies.numerics.mechanics_ceiling`` prints both, and
:mod:`studies.bench.checkpoint` prints the pass's fraction of it.
"""

from __future__ import annotations

import os
import time

import numpy as np
from numba import njit

NODES_PER_ELEMENT = 729 / 512  # an 8^3-element gel
FLOPS = {
    "force-only": 21 + 6 * 36 + 1 + 16 + 18 + 8 * 30 + 8 * 4 + NODES_PER_ELEMENT * 11,
    "full": 21 + 6 * 36 + 1 + 16 + 18 + 6 + 8 * 25 + 8 * 30 + 8 * 4 + NODES_PER_ELEMENT * 11,
}
BYTES = {
    "force-only": 64 + 8 + NODES_PER_ELEMENT * (24 + 32) + 24 + NODES_PER_ELEMENT * (32 + 24),
}
BYTES["full"] = BYTES["force-only"] + 176 + 384


@njit(cache=True)
def intensity_kernel(rows, out, rounds):
    """Per row of ``rows (n, k)``: eight independent chains ``a = a * x + x'`` over the
    row's values, ``rounds`` times (16 flops per round and value pair); the eight sums
    into ``out (n, 8)``."""
    n, k = rows.shape
    for i in range(n):
        a0 = a1 = a2 = a3 = a4 = a5 = a6 = a7 = 1.0
        for _ in range(rounds):
            for j in range(0, k - 1, 2):
                x = rows[i, j] * 1e-3
                y = rows[i, j + 1]
                a0 = a0 * x + y
                a1 = a1 * y + x
                a2 = a2 * x - y
                a3 = a3 * y - x
                a4 = a4 * x + 0.5
                a5 = a5 * y + 0.25
                a6 = a6 * x - 0.5
                a7 = a7 * y - 0.25
        out[i, 0] = a0
        out[i, 1] = a1
        out[i, 2] = a2
        out[i, 3] = a3
        out[i, 4] = a4
        out[i, 5] = a5
        out[i, 6] = a6
        out[i, 7] = a7


def ceiling(kind="force-only", elements=2048 * 4, repeats=30):
    """GFlop/s of :func:`intensity_kernel` at the pass's flops and bytes per element (best
    of ``repeats``)."""
    width = max(2, int(round((BYTES[kind] - 64) / 8)) // 2 * 2)  # doubles read per row
    per_round = 16 * (width // 2)
    rounds = max(1, int(round(FLOPS[kind] / per_round)))
    rows = np.random.default_rng(0).uniform(0.5, 1.0, (elements, width))
    out = np.empty((elements, 8))
    intensity_kernel(rows, out, rounds)
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        intensity_kernel(rows, out, rounds)
        best = min(best, time.perf_counter() - t)
    return elements * rounds * per_round / best / 1e9


def pass_rate(world, full=False, repeats=30):
    """GFlop/s of the world's mechanics pass on its current state (best of ``repeats``),
    by the counts above."""
    b = world._batch
    call = b.velocity if full else b.forces_only
    with_extra = world.contact is not None
    call(with_extra)
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        call(with_extra)
        best = min(best, time.perf_counter() - t)
    world._mechanics_state()  # the full state again
    ne = int(b.element_start[-1])
    return ne * FLOPS["full" if full else "force-only"] / best / 1e9, best


def main():
    import numba
    numba.set_num_threads(1)
    print(f"load average {os.getloadavg()[0]:.2f}, 1 thread")
    for kind in ("force-only", "full"):
        print(f"{kind:>10}: {FLOPS[kind]:.0f} flops, {BYTES[kind]:.0f} bytes per element "
              f"({FLOPS[kind] / BYTES[kind]:.2f} flop/byte); a plain kernel of that intensity: "
              f"{ceiling(kind):.2f} GFlop/s")
    print(f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
