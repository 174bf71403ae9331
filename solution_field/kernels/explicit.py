"""The explicit step of the solution grid, the grid's hot path: slab by slab, row by row.

:func:`explicit_step` writes the stencil of :mod:`solution_field.kernels.stencil`
branch-free, an occupied neighbour or a wall chosen by a select, so that LLVM vectorises
the loop over the contiguous ``k`` axis; rows whose neighbourhood is all solution skip
the mask (their loops are in :mod:`solution_field.kernels.rows`).  Each cell still gets
the terms of :func:`~solution_field.kernels.stencil._stencil_sum` in the same order, so
the result is the same to the last bit.
"""

from __future__ import annotations

import numpy as np
from numba import literally, njit, prange, uint64

from solution_field.kernels.rows import (LANE, face_term, finish_cell, full_run,
                                         row_is_full, two_full_rows)

RUNS_BELOW_NZ = 32
"""Grids with fewer cells than this along z step their full rows in runs
(:func:`~solution_field.kernels.rows.full_run`), the others row by row (one or two rows
per loop).  Measured once, when written, against the other path on one thread of the
2-core VM: runs are 1.3x faster for the four-square grid (44 x 44 x 14), the two-row loop
7 % faster at nz = 40 (200 x 200 x 40)."""


@njit(cache=True)
def _slab_step(u_flat, active_flat, u_new_flat, z_wall, runs, i, nx, ny, nz, full_m, full_c,
               full_p, inv_h2, dt, wall_a, wall_b, reaction_code, rate, r_lane, run_lane,
               r_flag):
    """Explicit update of the ``ny`` rows ``(i, j, :)`` of x slab ``i`` (row start ``base``).

    ``wxm``, ``wxp``, ``wym``, ``wyp``: the row lies on the x-, x+, y-, y+ wall (that
    offset is then 0, see :func:`~solution_field.kernels.rows.face_term`).  A ``full``
    row (no x or y wall, and the row and its four neighbour rows all solution) runs in a
    branch-free loop with plain differences, the floor and ceiling ghost terms chosen by a
    select (the z neighbours are read and discarded there: a full row is never the first
    or last of the array).  With ``runs`` (short rows, ``nz <`` :data:`RUNS_BELOW_NZ`;
    ``z_wall`` the floor and ceiling flags of each cell ``p = j nz + k``) each run of
    consecutive full rows is one loop over its cells
    (:func:`~solution_field.kernels.rows.full_run`), its reaction rates in ``run_lane``;
    otherwise two full rows in a row share one loop
    (:func:`~solution_field.kernels.rows.two_full_rows`), and a full row alone has its
    own.  The other rows (masked) use
    :func:`~solution_field.kernels.rows.face_term`, where an occupied neighbour adds
    ``0.0``, the same sum as skipping it: one branch-free loop over all ``nz`` cells with
    the floor and ceiling terms chosen by a select, except in the array's first and last
    row, whose outward z neighbours lie outside the array: there the cells
    ``1 <= k <= nz-2`` run in one loop and the cells ``k = 0`` and ``k = nz-1`` after it.
    The masked rows are written once for both kinds of grid: ``runs`` is made a
    compile-time constant (``literally``; :func:`_chunk_step` passes ``True`` or
    ``False``), so numba compiles one specialisation per kind with the other kind's
    branch pruned.  With ``runs`` a run-time flag, the one function was 11 % slower on the
    200 x 200 x 40 grid (a ``while`` loop over rows) or 16 % on 44 x 44 x 14 (a ``for``
    loop), against 1 % either way with the constant (``python -m
    studies.bench.kernel_revision``, one thread, when written).  ``full_m``, ``full_c``,
    ``full_p``: the row-is-full flags (``(ny,)``) of the slabs ``i-1``, ``i``, ``i+1``;
    the cells' reaction rates go to the lanes ``r_lane`` (``(nz,)``, see
    :func:`~solution_field.kernels.rows.finish_cell`).  Returns the number of active
    cells with ``R(u) <= r_flag``.
    """
    literally(runs)
    zero = uint64(0)
    one = uint64(1)
    sx = uint64(ny * nz)
    sy = uint64(nz)
    wxm = i == 0
    wxp = i == nx - 1
    a0 = wall_a[0] - 1.0
    a1 = wall_a[1] - 1.0
    a2 = wall_a[2] - 1.0
    a3 = wall_a[3] - 1.0
    b0 = wall_b[0]
    b1 = wall_b[1]
    b2 = wall_b[2]
    b3 = wall_b[3]
    a4 = wall_a[4] - 1.0
    a5 = wall_a[5] - 1.0
    b4 = wall_b[4]
    b5 = wall_b[5]
    oxm = zero if wxm else sx
    oxp = zero if wxp else sx
    over = 0
    j_next = 0  # the rows before it were updated with an earlier row
    for j in range(ny):
        if j < j_next:
            continue
        wym = j == 0
        wyp = j == ny - 1
        full = False
        if not (wxm or wxp or wym or wyp):
            full = (full_m[j] and full_p[j] and full_c[j - 1] and full_c[j]
                    and full_c[j + 1])
        base = uint64(i) * sx + uint64(j) * sy
        if full and runs:
            j_end = j + 1
            while (j_end < ny - 1 and full_m[j_end] and full_p[j_end]
                   and full_c[j_end + 1]):
                j_end += 1
            over += full_run(u_flat, u_new_flat, z_wall, uint64(i) * sx, j * nz,
                             j_end * nz, sx, sy, inv_h2, dt, a4, b4, a5, b5, reaction_code,
                             rate, run_lane, r_flag)
            j_next = j_end
            continue
        if (full and nz >= 2 and j + 2 < ny and full_m[j + 1] and full_p[j + 1]
                and full_c[j + 2]):
            # rows j and j+1 both full; the loop compiled twice, once for -u^2 (the
            # reaction of every shipped scene: a select on the code per cell costs it 10 %)
            if reaction_code == 1:
                over += two_full_rows(u_flat, u_new_flat, base, sx, sy, nz, inv_h2, dt, a4, b4,
                                      a5, b5, True, reaction_code, rate, r_lane, r_flag)
            else:
                over += two_full_rows(u_flat, u_new_flat, base, sx, sy, nz, inv_h2, dt, a4, b4,
                                      a5, b5, False, reaction_code, rate, r_lane, r_flag)
            j_next = j + 2
            continue
        if full and nz >= 2:
            for k in range(nz):
                c = base + uint64(k)
                uc = u_flat[c]
                s = 0.0
                s += u_flat[c - sx] - uc
                s += u_flat[c + sx] - uc
                s += u_flat[c - sy] - uc
                s += u_flat[c + sy] - uc
                dzm = u_flat[c - one] - uc
                s += (a4 * uc + b4) if k == 0 else dzm
                dzp = u_flat[c + one] - uc
                s += (a5 * uc + b5) if k == nz - 1 else dzp
                over += finish_cell(uc, s, True, inv_h2, dt, reaction_code, rate,
                                    u_new_flat, c, r_lane, r_flag, k)
            continue
        oym = zero if wym else sy
        oyp = zero if wyp else sy
        if not (wxm and wym) and not (wxp and wyp):
            # not the first or last row of the array: one loop over all nz cells, the
            # floor and ceiling terms chosen by a select (their z neighbour, in the row
            # before or after, is read and discarded)
            for k in range(nz):
                c = base + uint64(k)
                uc = u_flat[c]
                s = 0.0
                s += face_term(u_flat, active_flat, c, oxm, zero, uc, wxm, a0, b0)
                s += face_term(u_flat, active_flat, c, zero, oxp, uc, wxp, a1, b1)
                s += face_term(u_flat, active_flat, c, oym, zero, uc, wym, a2, b2)
                s += face_term(u_flat, active_flat, c, zero, oyp, uc, wyp, a3, b3)
                dzm = (u_flat[c - one] - uc) if active_flat[c - one] != 0 else 0.0
                s += (a4 * uc + b4) if k == 0 else dzm
                dzp = (u_flat[c + one] - uc) if active_flat[c + one] != 0 else 0.0
                s += (a5 * uc + b5) if k == nz - 1 else dzp
                over += finish_cell(uc, s, active_flat[c] != 0, inv_h2, dt, reaction_code,
                                    rate, u_new_flat, c, r_lane, r_flag, k)
            continue
        # the array's first or last row: the cells 1 <= k <= nz-2 first
        for k in range(1, nz - 1):
            c = base + uint64(k)
            uc = u_flat[c]
            s = 0.0
            s += face_term(u_flat, active_flat, c, oxm, zero, uc, wxm, a0, b0)
            s += face_term(u_flat, active_flat, c, zero, oxp, uc, wxp, a1, b1)
            s += face_term(u_flat, active_flat, c, oym, zero, uc, wym, a2, b2)
            s += face_term(u_flat, active_flat, c, zero, oyp, uc, wyp, a3, b3)
            s += (u_flat[c - one] - uc) if active_flat[c - one] != 0 else 0.0
            s += (u_flat[c + one] - uc) if active_flat[c + one] != 0 else 0.0
            over += finish_cell(uc, s, active_flat[c] != 0, inv_h2, dt, reaction_code,
                                rate, u_new_flat, c, r_lane, r_flag, k)
        # the floor cell (k = 0) and the ceiling cell (k = nz - 1) of the row
        for k in (0, nz - 1):
            c = base + uint64(k)
            uc = u_flat[c]
            s = 0.0
            s += face_term(u_flat, active_flat, c, oxm, zero, uc, wxm, a0, b0)
            s += face_term(u_flat, active_flat, c, zero, oxp, uc, wxp, a1, b1)
            s += face_term(u_flat, active_flat, c, oym, zero, uc, wym, a2, b2)
            s += face_term(u_flat, active_flat, c, zero, oyp, uc, wyp, a3, b3)
            if k == 0:
                s += (wall_a[4] - 1.0) * uc + wall_b[4]
            elif active_flat[c - one] != 0:
                s += u_flat[c - one] - uc
            if k == nz - 1:
                s += (wall_a[5] - 1.0) * uc + wall_b[5]
            elif active_flat[c + one] != 0:
                s += u_flat[c + one] - uc
            over += finish_cell(uc, s, active_flat[c] != 0, inv_h2, dt, reaction_code, rate,
                                u_new_flat, c, r_lane, r_flag, k)
    return over



@njit(cache=True)
def _full_rows(active_flat, i, ny, nz, out):
    """``out[j]`` (``(ny,)`` bool) = the row ``(i, j, :)`` is all active."""
    sx = uint64(ny * nz)
    for j in range(ny):
        out[j] = row_is_full(active_flat, uint64(i) * sx + uint64(j) * uint64(nz), nz)


@njit(cache=True)
def _chunk_step(u_flat, active_flat, u_new_flat, z_wall, runs, i_start, i_stop, nx, ny, nz,
                inv_h2, dt, wall_a, wall_b, reaction_code, rate, r_flag, partial_reaction):
    """The x slabs ``i_start <= i < i_stop`` in order, each with its own sum.

    Keeps the row-is-full flags of the slabs ``i-1``, ``i``, ``i+1`` (:func:`_full_rows`)
    as a sliding window, so the mask is scanned about once per step.  Per slab, the
    reaction rates of its active cells are summed per ``k`` lane (``(nz,)``, over ``j`` in
    order) and then over ``k`` in order into ``partial_reaction[i]``.  With ``runs``
    (short rows, see :func:`_slab_step`; ``z_wall`` its floor and ceiling flags) the
    cells of full rows go to the second set of lanes ``run_lane`` instead, whose sum in
    lane order is added last.  Returns the number of active cells with
    ``R(u) <= r_flag`` in the chunk.
    """
    r_lane = np.empty(nz)
    run_lane = np.zeros(LANE)
    full_m = np.zeros(ny, dtype=np.bool_)
    full_c = np.zeros(ny, dtype=np.bool_)
    full_p = np.zeros(ny, dtype=np.bool_)
    if i_start > 0:
        _full_rows(active_flat, i_start - 1, ny, nz, full_m)
    _full_rows(active_flat, i_start, ny, nz, full_c)
    over = 0
    for i in range(i_start, i_stop):
        if i + 1 < nx:
            _full_rows(active_flat, i + 1, ny, nz, full_p)
        r_lane[:] = 0.0
        if runs:
            run_lane[:] = 0.0
            over += _slab_step(u_flat, active_flat, u_new_flat, z_wall, True, i, nx, ny, nz,
                               full_m, full_c, full_p, inv_h2, dt, wall_a, wall_b,
                               reaction_code, rate, r_lane, run_lane, r_flag)
        else:
            over += _slab_step(u_flat, active_flat, u_new_flat, z_wall, False, i, nx, ny, nz,
                               full_m, full_c, full_p, inv_h2, dt, wall_a, wall_b,
                               reaction_code, rate, r_lane, run_lane, r_flag)
        r_sum = 0.0
        for k in range(nz):
            r_sum += r_lane[k]
        if runs:
            r_runs = 0.0
            for q in range(LANE):
                r_runs += run_lane[q]
            r_sum += r_runs
        partial_reaction[i] = r_sum
        full_m, full_c, full_p = full_c, full_p, full_m
    return over


SLABS_PER_CHUNK = 4
"""x slabs per parallel work item of :func:`explicit_step` (results do not depend on it)."""


@njit(cache=True, parallel=True)
def explicit_step(u, active, inv_h2, dt, wall_a, wall_b, reaction_code, rate, r_flag, u_new,
                  partial_reaction):
    """One explicit Euler step ``u_new = u + dt (lap u + R(u))`` on active cells.

    Occupied cells are copied unchanged.  Per x slab ``i`` it also writes
    ``partial_reaction[i] = sum R(u)`` over the active cells of the input (``(nx,)``), for
    the reaction budget, and it returns the number of active cells with ``R(u) <= r_flag``,
    for the stability limit: for ``R = -u^2`` the caller sets ``r_flag = -F^2``, ``F`` the
    largest ``|u|`` its ``dt`` allows, and looks at the cells only when one is flagged
    (:meth:`solution_field.SolutionGrid._r_flag`, :meth:`solution_field.SolutionGrid._step_explicit`).  An
    integer count vectorises as a plain sum and the
    compare reuses ``R``; a running max of ``|u|`` per lane, which this kernel kept
    before, cost 8-10 % of the step (measured when it was replaced).

    Each cell gets the terms of :func:`~solution_field.kernels.stencil._stencil_sum` in the same order, so ``u_new`` is the
    same, bit for bit (up to the sign of a zero), as ``u + dt (masked_laplacian + R)``.
    Row by row (:func:`_slab_step`): a branch-free loop over the contiguous axis that LLVM
    vectorises, without the mask where the row and its neighbours are all solution; for
    short rows the full ones in runs.  The
    parallel loop runs over fixed chunks of :data:`SLABS_PER_CHUNK` slabs
    (:func:`_chunk_step`).  Needs ``nz >= 2``
    (:class:`solution_field.SolutionGrid` asks for 3): with one cell per row the end-cell code of a
    masked row would visit that cell twice.  Each slab's sum is reduced over ``k`` lanes in a fixed order
    that does not depend on the thread count, though it is not the cell order of a plain
    loop (the last bits of ``partial_reaction`` differ from it).  Only the two-row loop,
    the bulk of a large grid, is compiled apart for ``-u^2`` (:func:`~solution_field.kernels.rows.two_full_rows`,
    8-15 % faster when written); specialising every loop on the reaction code tripled the compile
    time.

    Equation: docs/model.md, "Solution".
    """
    nx, ny, nz = u.shape
    n = nx * ny * nz
    u_flat = u.reshape(n)
    active_flat = active.reshape(n)
    u_new_flat = u_new.reshape(n)
    runs = nz < RUNS_BELOW_NZ
    z_wall = np.zeros(ny * nz if runs else 0, dtype=np.uint8)
    if runs:
        for j in range(ny):
            z_wall[j * nz] = 1
            z_wall[j * nz + nz - 1] |= 2
    n_chunks = (nx + SLABS_PER_CHUNK - 1) // SLABS_PER_CHUNK
    over = 0
    for chunk in prange(n_chunks):
        i_start = chunk * SLABS_PER_CHUNK
        i_stop = min(i_start + SLABS_PER_CHUNK, nx)
        over += _chunk_step(u_flat, active_flat, u_new_flat, z_wall, runs, i_start, i_stop,
                            nx, ny, nz, inv_h2, dt, wall_a, wall_b, reaction_code, rate,
                            r_flag, partial_reaction)
    return over


