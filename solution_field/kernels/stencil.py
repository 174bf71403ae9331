"""The stencil of :mod:`solution_field.kernels` as written there, cell by cell: the
neighbour sum, the reaction rate, the masked Laplacian and the amount lost through the
walls.  :mod:`solution_field.kernels.explicit` is the fast form of the same sum.
"""

from __future__ import annotations

from numba import njit, prange


@njit(cache=True, inline="always")
def _stencil_sum(u, active, i, j, k, nx, ny, nz, uc, wall_a, wall_b):
    """Sum of the six neighbour differences ``d_n`` of cell ``(i, j, k)`` (:mod:`solution_field.kernels`)."""
    s = 0.0
    if i == 0:
        s += (wall_a[0] - 1.0) * uc + wall_b[0]
    elif active[i - 1, j, k] != 0:
        s += u[i - 1, j, k] - uc
    if i == nx - 1:
        s += (wall_a[1] - 1.0) * uc + wall_b[1]
    elif active[i + 1, j, k] != 0:
        s += u[i + 1, j, k] - uc
    if j == 0:
        s += (wall_a[2] - 1.0) * uc + wall_b[2]
    elif active[i, j - 1, k] != 0:
        s += u[i, j - 1, k] - uc
    if j == ny - 1:
        s += (wall_a[3] - 1.0) * uc + wall_b[3]
    elif active[i, j + 1, k] != 0:
        s += u[i, j + 1, k] - uc
    if k == 0:
        s += (wall_a[4] - 1.0) * uc + wall_b[4]
    elif active[i, j, k - 1] != 0:
        s += u[i, j, k - 1] - uc
    if k == nz - 1:
        s += (wall_a[5] - 1.0) * uc + wall_b[5]
    elif active[i, j, k + 1] != 0:
        s += u[i, j, k + 1] - uc
    return s


@njit(cache=True, inline="always")
def reaction_rate(uc, reaction_code, rate):
    """``R(u)``: 0, ``-rate u^2`` or ``-rate u`` for codes 0, 1, 2.

    Written with selects, ``(-u rate) u`` or ``(-rate) u`` (for code 1 with rate 1 the same
    product as ``-u * u``), so that a loop over cells keeps no branch on the code.
    """
    p = -uc * rate if reaction_code == 1 else -rate
    return p * uc if (reaction_code == 1 or reaction_code == 2) else 0.0


@njit(cache=True, parallel=True)
def masked_laplacian(u, active, inv_h2, wall_a, wall_b, out):
    """Fill ``out`` ``(nx, ny, nz)`` with the masked 7-point Laplacian of ``u`` (0 in occupied cells).

    Equation: docs/model.md, "Solution".
    """
    nx, ny, nz = u.shape
    for i in prange(nx):
        for j in range(ny):
            for k in range(nz):
                if active[i, j, k] == 0:
                    out[i, j, k] = 0.0
                else:
                    uc = u[i, j, k]
                    out[i, j, k] = _stencil_sum(u, active, i, j, k, nx, ny, nz, uc,
                                                wall_a, wall_b) * inv_h2



@njit(cache=True)
def wall_loss(u, active, h, dt, wall_a, wall_b, loss):
    """Amount leaving through each wall face over ``dt``: ``loss`` ``(6,)``.

    ``loss_f = -dt h sum_{active edge cells of f} ((a_f - 1) u_edge + b_f)``: the
    diffusive flux ``-(u_ghost - u_edge)/h`` through each face area ``h^2``, outward
    positive, the same term the Laplacian adds to the edge cell.  No-flux faces give 0.

    Equation: docs/model.md, "Solution".
    """
    nx, ny, nz = u.shape
    for f in range(6):
        am1 = wall_a[f] - 1.0
        b = wall_b[f]
        s = 0.0
        if am1 != 0.0 or b != 0.0:
            axis = f // 2
            if axis == 0:
                i = 0 if f % 2 == 0 else nx - 1
                for j in range(ny):
                    for k in range(nz):
                        if active[i, j, k] != 0:
                            s += am1 * u[i, j, k] + b
            elif axis == 1:
                j = 0 if f % 2 == 0 else ny - 1
                for i in range(nx):
                    for k in range(nz):
                        if active[i, j, k] != 0:
                            s += am1 * u[i, j, k] + b
            else:
                k = 0 if f % 2 == 0 else nz - 1
                for i in range(nx):
                    for j in range(ny):
                        if active[i, j, k] != 0:
                            s += am1 * u[i, j, k] + b
        loss[f] = -dt * h * s

