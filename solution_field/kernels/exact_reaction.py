"""The exact reaction over a step on the active cells (the split step of the spectral
method, :mod:`solution_field.spectral`)."""

from __future__ import annotations

import math

from numba import njit, prange


@njit(cache=True, parallel=True)
def react_exact(u, active, dt, reaction_code, rate, u_new, partial_change, partial_min_denominator):
    """Exact reaction over ``dt`` on active cells (the split step of the spectral method).

    ``none``: ``u``; disproportionation (``-rate u^2``): ``u / (1 + rate dt u)``; linear
    decay: ``u exp(-rate dt)``.  Occupied cells are copied.  Per x slab ``i``:
    ``partial_change[i] = sum (u_new - u)`` over active cells, and
    ``partial_min_denominator[i] = min (1 + rate dt u)`` (disproportionation only, else 1);
    a value ``<= 0`` means ``u`` would blow up within ``dt`` and that cell is left as is.

    Equation: docs/model.md, "Solution".
    """
    nx, ny, nz = u.shape
    decay = math.exp(-rate * dt)
    kdt = dt * rate  # disproportionation: dt itself for rate 1
    for i in prange(nx):
        c_sum = 0.0
        dmin = 1.0
        for j in range(ny):
            for k in range(nz):
                uc = u[i, j, k]
                un = uc
                if active[i, j, k] != 0:
                    if reaction_code == 1:
                        den = 1.0 + kdt * uc
                        if den < dmin:
                            dmin = den
                        if den > 0.0:
                            un = uc / den
                    elif reaction_code == 2:
                        un = uc * decay
                    c_sum += un - uc
                u_new[i, j, k] = un
        partial_change[i] = c_sum
        partial_min_denominator[i] = dmin

