"""Plain numpy twins of the kernels in :mod:`solution_field.kernels`.

Same equations, same face order (x-, x+, y-, y+, z-, z+) and the same order of the
floating-point sums per cell, written with whole-array slicing.  They are the reference
the kernel tests compare against, and the vectorised-numpy baseline of the benchmark.
Knows nothing about gels.
"""

from __future__ import annotations

import numpy as np


def _edge(axis: int, side: int, n: int) -> tuple:
    idx = [slice(None)] * 3
    idx[axis] = 0 if side == 0 else n - 1
    return tuple(idx)


def _shifted(axis: int, side: int, n: int) -> tuple[tuple, tuple]:
    """(cells that have a neighbour on ``side``, those neighbours) as index tuples."""
    cells = [slice(None)] * 3
    nbrs = [slice(None)] * 3
    if side == 0:
        cells[axis] = slice(1, n)
        nbrs[axis] = slice(0, n - 1)
    else:
        cells[axis] = slice(0, n - 1)
        nbrs[axis] = slice(1, n)
    return tuple(cells), tuple(nbrs)


def stencil_sum_reference(u, active, wall_a, wall_b):
    """Sum of the six neighbour differences per cell (kernels module docstring), all cells."""
    act = np.asarray(active).astype(bool)
    s = np.zeros_like(u, dtype=np.float64)
    for axis in range(3):
        n = u.shape[axis]
        for side in (0, 1):
            f = 2 * axis + side
            d = np.zeros_like(s)
            cells, nbrs = _shifted(axis, side, n)
            d[cells] = np.where(act[nbrs], u[nbrs] - u[cells], 0.0)
            e = _edge(axis, side, n)
            d[e] = (wall_a[f] - 1.0) * u[e] + wall_b[f]
            s = s + d
    return s


def masked_laplacian_reference(u, active, inv_h2, wall_a, wall_b):
    """Masked 7-point Laplacian, 0 in occupied cells: ``(nx, ny, nz)``."""
    act = np.asarray(active).astype(bool)
    return np.where(act, stencil_sum_reference(u, active, wall_a, wall_b) * inv_h2, 0.0)


def reaction_rate_reference(u, reaction_code, rate):
    """``R(u)`` for codes 0 (none), 1 (``-rate u^2``), 2 (``-rate u``)."""
    if reaction_code == 1:
        return -rate * u * u
    if reaction_code == 2:
        return -rate * u
    return np.zeros_like(u)


def explicit_step_reference(u, active, inv_h2, dt, wall_a, wall_b, reaction_code, rate):
    """``(u_new, sum R(u) over active cells, max |u| over active cells)``."""
    act = np.asarray(active).astype(bool)
    lap = stencil_sum_reference(u, active, wall_a, wall_b) * inv_h2
    r = reaction_rate_reference(u, reaction_code, rate)
    u_new = np.where(act, u + dt * (lap + r), u)
    absmax = float(np.abs(u[act]).max()) if act.any() else 0.0
    return u_new, float(r[act].sum()), absmax


def wall_loss_reference(u, active, h, dt, wall_a, wall_b):
    """Amount leaving through each face over ``dt``, ``(6,)`` (outward positive)."""
    act = np.asarray(active).astype(bool)
    loss = np.zeros(6)
    for f in range(6):
        axis, side = divmod(f, 2)
        e = _edge(axis, side, u.shape[axis])
        term = (wall_a[f] - 1.0) * u[e] + wall_b[f]
        loss[f] = -dt * h * float(term[act[e]].sum())
    return loss


def react_exact_reference(u, active, dt, reaction_code, rate):
    """``(u_new, sum (u_new - u), min (1 + rate dt u))`` of the exact reaction step on active
    cells (disproportionation ``-rate u^2``)."""
    act = np.asarray(active).astype(bool)
    if reaction_code == 1:
        den = 1.0 + rate * dt * u
        safe = act & (den > 0.0)
        u_new = np.where(safe, u / np.where(safe, den, 1.0), u)
        dmin = min(1.0, float(den[act].min())) if act.any() else 1.0
    elif reaction_code == 2:
        u_new = np.where(act, u * np.exp(-rate * dt), u)
        dmin = 1.0
    else:
        u_new = u.copy()
        dmin = 1.0
    return u_new, float((u_new - u)[act].sum()), dmin


def active_sum_reference(u, active):
    """Sum of ``u`` over active cells."""
    return float(u[np.asarray(active).astype(bool)].sum())


def active_absmax_reference(u, active):
    """Max of ``|u|`` over active cells (0 if none)."""
    act = np.asarray(active).astype(bool)
    return float(np.abs(u[act]).max()) if act.any() else 0.0
