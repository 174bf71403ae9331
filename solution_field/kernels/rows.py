"""The loops over cells of :func:`solution_field.kernels.explicit.explicit_step`: one cell's
end, one face's term, and the branch-free loops over rows whose neighbourhood is all
solution (two rows at a time for long rows, runs of rows for short ones).

Flat C-order indices, unsigned (numba then adds no negative-index wraparound, and LLVM
vectorises the loop over the contiguous axis); neighbours at offsets ``sx = ny nz`` (x),
``sy = nz`` (y) and 1 (z).  Each cell gets the terms of
:func:`solution_field.kernels.stencil._stencil_sum` in its order x-, x+, y-, y+, z-, z+.
"""

from __future__ import annotations

from numba import njit, uint64

from solution_field.kernels.stencil import reaction_rate


@njit(cache=True, inline="always")
def finish_cell(uc, s, is_active, inv_h2, dt, reaction_code, rate, u_new_flat, c, r_lane,
                r_flag, k):
    """Last part of one cell of :func:`explicit_step`, branch-free (selects only).

    ``s`` is the cell's neighbour sum (:func:`~solution_field.kernels.stencil._stencil_sum`).
    Writes
    ``u_new_flat[c] = uc + dt (s inv_h2 + R(uc))``, or ``uc`` if the cell is occupied, and
    for an active cell adds ``R(uc)`` to ``r_lane[k]``.  Returns 1 if the cell is active
    and ``R(uc) <= r_flag``, else 0 (a NaN never is), so the caller counts such cells in
    an integer sum, which LLVM vectorises without reordering anything that rounds.
    """
    r = reaction_rate(uc, reaction_code, rate)
    un = uc + dt * (s * inv_h2 + r)
    u_new_flat[c] = un if is_active else uc
    r_lane[k] += r if is_active else 0.0
    return 1 if (is_active and r <= r_flag) else 0


@njit(cache=True, inline="always")
def row_is_full(active_flat, start, nz):
    """True if the ``nz`` cells from flat index ``start`` (one ``(i, j, :)`` row) are all active."""
    acc = active_flat[start]
    for k in range(1, nz):
        a = active_flat[start + uint64(k)]
        acc = a if a < acc else acc
    return acc != 0


@njit(cache=True, inline="always")
def face_term(u_flat, active_flat, c, off_down, off_up, uc, at_wall, am1, b):
    """``d_n`` of one face of cell ``c`` (module docstring), branch-free.

    The neighbour is at flat index ``c - off_down + off_up`` (one of the offsets is 0).  On
    a wall (``at_wall``) both offsets are 0, so the cell itself is read and discarded and
    the ghost term ``am1 uc + b`` is taken; otherwise the difference, or 0 if the
    neighbour is occupied.
    """
    n = c - off_down + off_up
    d = (u_flat[n] - uc) if active_flat[n] != 0 else 0.0
    return (am1 * uc + b) if at_wall else d


@njit(cache=True, inline="always")
def two_full_rows(u_flat, u_new_flat, base, sx, sy, nz, inv_h2, dt, a4, b4, a5, b5, square,
                  reaction_code, rate, r_lane, r_flag):
    """Rows ``j`` and ``j+1`` (flat start ``base`` and ``base + sy``), both full, in one loop
    over ``k`` (see :func:`~solution_field.kernels.explicit._slab_step`): ``u_flat[c0 + sy]`` is ``uc1`` and
    ``u_flat[c1 - sy]`` is ``uc0``, read once.  ``square`` (a constant at each call site)
    takes the reaction as ``(-u) u``, the product :func:`~solution_field.kernels.stencil.reaction_rate` forms for code 1,
    so that loop has no select on the code.  Returns the count of ``R(u) <= r_flag``."""
    one = uint64(1)
    over = 0
    base1 = base + sy
    for k in range(nz):
        kk = uint64(k)
        c0 = base + kk
        c1 = base1 + kk
        uc0 = u_flat[c0]
        uc1 = u_flat[c1]
        s0 = 0.0
        s0 += u_flat[c0 - sx] - uc0
        s0 += u_flat[c0 + sx] - uc0
        s0 += u_flat[c0 - sy] - uc0
        s0 += uc1 - uc0
        d0m = u_flat[c0 - one] - uc0
        s0 += (a4 * uc0 + b4) if k == 0 else d0m
        d0p = u_flat[c0 + one] - uc0
        s0 += (a5 * uc0 + b5) if k == nz - 1 else d0p
        s1 = 0.0
        s1 += u_flat[c1 - sx] - uc1
        s1 += u_flat[c1 + sx] - uc1
        s1 += uc0 - uc1
        s1 += u_flat[c1 + sy] - uc1
        d1m = u_flat[c1 - one] - uc1
        s1 += (a4 * uc1 + b4) if k == 0 else d1m
        d1p = u_flat[c1 + one] - uc1
        s1 += (a5 * uc1 + b5) if k == nz - 1 else d1p
        if square:
            r0 = (-uc0 * rate) * uc0  # rate 1: the same product as (-uc0) * uc0
            r1 = (-uc1 * rate) * uc1
        else:
            r0 = reaction_rate(uc0, reaction_code, rate)
            r1 = reaction_rate(uc1, reaction_code, rate)
        u_new_flat[c0] = uc0 + dt * (s0 * inv_h2 + r0)
        u_new_flat[c1] = uc1 + dt * (s1 * inv_h2 + r1)
        r_lane[k] = (r_lane[k] + r0) + r1
        over += (1 if r0 <= r_flag else 0) + (1 if r1 <= r_flag else 0)
    return over



LANE = 64
"""Lanes of the reaction sum over runs of full rows: cell ``p = j nz + k`` of a slab adds
to lane ``p mod LANE``.  A run loops over blocks of cells between multiples of ``LANE``,
so each block writes consecutive lanes, which LLVM vectorises like the cells, and a run
of short rows is one long loop instead of many short ones with scalar remainders."""


@njit(cache=True)
def full_run(u_flat, u_new_flat, z_wall, base, p0, p1, sx, sy, inv_h2, dt, a4, b4, a5, b5,
             reaction_code, rate, r_lane, r_flag):
    """Cells ``p0 <= p < p1`` of the slab at flat index ``base``: a run of full rows.

    In a full row (:func:`~solution_field.kernels.explicit._slab_step`) the four side terms are plain differences; the
    floor and ceiling terms are chosen by a select on ``z_wall[p]`` (bit 1: ``k = 0``,
    bit 2: ``k = nz-1``; the z neighbour, in the row before or after, is read and
    discarded: a full row is never the first or last of the array).  The reaction rates
    go to ``r_lane[p mod LANE]``.  Returns the count of cells with ``R(u) <= r_flag``.
    """
    one = uint64(1)
    over = 0
    start = p0
    while start < p1:
        stop = min((start // LANE + 1) * LANE, p1)
        q0 = start % LANE
        for t in range(stop - start):
            p = uint64(start + t)
            c = base + p
            w = z_wall[p]
            uc = u_flat[c]
            s = 0.0
            s += u_flat[c - sx] - uc
            s += u_flat[c + sx] - uc
            s += u_flat[c - sy] - uc
            s += u_flat[c + sy] - uc
            dzm = u_flat[c - one] - uc
            s += (a4 * uc + b4) if (w & 1) != 0 else dzm
            dzp = u_flat[c + one] - uc
            s += (a5 * uc + b5) if (w & 2) != 0 else dzp
            over += finish_cell(uc, s, True, inv_h2, dt, reaction_code, rate, u_new_flat,
                                c, r_lane, r_flag, q0 + t)
        start = stop
    return over

