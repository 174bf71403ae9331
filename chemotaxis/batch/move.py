"""The symmetric step's node move in one compiled call: every RKC2 stage, its contact
forces and the stage combination, explicit or with the contact's core implicit.

:func:`rkc_move` runs ``parts`` steps of ``s`` stages over ``h`` each from the current
positions and velocities of a world's stacked arrays (:class:`chemotaxis.batch.GelBatch`),
calling the force-only mechanics pass (:func:`chemotaxis.batch.mechanics.batch_mechanics`)
and the contact from its neighbour list (:mod:`chemotaxis.contact.neighbour_list`, rebuilt inside
when a node has moved more than the skin) at every stage, with no Python between stages.

**Explicit** (``implicit`` false): RKC2 (:func:`gels.rkc.coefficients`), the arithmetic of
:meth:`chemotaxis.steppers.rkc_move.RKCMove.rkc_step` (its Python reference, the same
bits), the contact forces in every stage's force.

**Implicit contact** (``implicit`` true; docs/numerics.md, "The contact's stiffness out of
the stage count"): the move ``dr/dt = v(r)`` is split as

    v(r) = f_E(r) + f_I(r),   f_I(r) = D F_core(r),   f_E(r) = v(r) - D F_core(r)

with ``F_core`` the repulsive core's share of the contact forces (gel pairs within the
cutoff and the walls) and ``D`` each node's mobility at the start of the move, with the
floor's constraint (zero where the mechanics pass zeroes the velocity).  ``f_E`` holds the
gels' own forces, the adhesive well and ``(M(r) - D) F_core``, whose stiffness is the
change of a node's mobility over a move times the contact's (a breathing gel changes its
mobility by about a percent per half move).  The step is the IMEX RKC2 of
:func:`gels.rkc.imex_coefficients` (numpy reference :func:`gels.rkc.imex_rkc_step`): its
explicit stages take RKC2's stability interval for the gels' rate alone, and each stage
solves

    W_j = R_j + c D F_core(W_j),   c = mu~_1 h

by Newton's method with the Gauss-Newton matrix ``I + c D K``, ``K = sum k g g^T`` over
the node-triangle pairs in the core (``g`` the gradient of the distance: ``n`` on the
node, ``-w_i n`` on the triangle's nodes) and ``k e e^T`` over the nodes within the cutoff
of a wall; symmetric positive definite after scaling by ``D^(1/2)``, solved by conjugate
gradients on the nodes the pairs touch.  The pairs are held fixed during the iterations
(each node with the triangle that was closest, so the force is a smooth function of the
nodes), then the full evaluation at the solution checks them; when a node's closest
triangle changed (it crossed a fold of the other surface, where the closest-triangle
force jumps) the iterations go on with the new pairs, up to :data:`MAX_ROUNDS` times.
After that the last iterate is kept: where the force jumps, the stage equation may have
no solution, and the residual left is the jump times ``c D`` (counted, and largest one
reported in ``counts``).  A Newton iteration that does not converge (not finite, or above
:data:`FAIL_FACTOR` times its tolerance after :data:`MAX_NEWTON`) gives up: the caller takes the explicit
move instead (:meth:`chemotaxis.steppers.rkc_move.RKCMove.advance`).

Serial except for the mechanics pass (parallel over gels, the same bits on any thread
count), so a move gives the same bits on any thread count.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from chemotaxis.batch.mechanics import FORCES, batch_mechanics
from chemotaxis.contact.kernels import contact_with_triangle, wall_distance
from chemotaxis.contact.neighbour_list import ensure_list, list_forces
from gels.constitutive import mobility
from gels.rkc import stage_combination

#: the Newton iteration of a stage stops when no node's residual exceeds
#: ``max(TOL_FLOOR, TOL_COEF h^3)`` (L0): an error of order h^3 per stage is of the order of
#: the step's own local error, so the method stays second order, and at the campaign's
#: half step h = 0.0625 it is 1e-9 L0 (a node of a settled square moves about 0.02 L0
#: per half step); 1e-13 is about the round-off of the residual of a position of 50 L0
TOL_COEF = 4e-6
TOL_FLOOR = 1e-13
#: ... or when it stalls below STALL_FACTOR times that tolerance; it gives up above
#: FAIL_FACTOR times it after MAX_NEWTON iterations
STALL_FACTOR = 100.0
FAIL_FACTOR = 1e5
MAX_NEWTON = 40
#: rounds of Newton iterations with refreshed pairs before a jump of the force is accepted;
#: a round ends the solve when the residual with the pairs found at its result is within
#: ROUND_FACTOR times the tolerance, and a jump left above JUMP_FAIL (L0) fails the solve
MAX_ROUNDS = 4
ROUND_FACTOR = 10.0
JUMP_FAIL = 1e-4
#: a round whose residual is not below this fraction of the last round's ends the rounds
JUMP_STALL = 0.1
#: conjugate gradients stop at this fraction of the right-hand side's norm (an inexact
#: Newton step: the outer iteration's rate is set by the Gauss-Newton matrix, about 0.03)
CG_TOL = 1e-3
MAX_CG = 200

#: what ``counts`` (float64) holds, by index
COUNT_PASSES, COUNT_CONTACT, COUNT_BUILDS, COUNT_NEWTON, COUNT_CG, COUNT_ROUNDS, \
    COUNT_JUMPS, COUNT_FAILED, COUNT_JUMP_RESIDUAL, COUNT_STAGES = range(10)
N_COUNTS = 10

#: the move's outcome
MOVED, IMPLICIT_FAILED = 0, 1


@njit(cache=True)
def _mechanics(mech, positions, extra, velocity):
    """The force-only pass at ``positions`` with the contact forces ``extra``."""
    (node_start, element_start, element_nodes, W, pi_factor, chi0, chi1, c0v0, phi0, lambda0,
     node_element_start, floor_mode, face_area_vectors, element_volume, element_centroid,
     element_phi, element_pressure, element_min_jacobian, corner_f1, corner_faces, node_force,
     node_phi, _, guard_k, guard_j) = mech
    batch_mechanics(node_start, element_start, positions, element_nodes, W, pi_factor, 2, chi0,
                    chi1, c0v0, phi0, lambda0, node_element_start, extra, floor_mode, FORCES,
                    face_area_vectors, element_volume, element_centroid, element_phi,
                    element_pressure, element_min_jacobian, corner_f1, corner_faces,
                    node_force, node_phi, velocity, guard_k, guard_j)


@njit(cache=True)
def _contact(con, nl, positions, out, core, assign, stats, counts):
    """The contact forces at ``positions`` from the list (rebuilt if stale); returns the
    list and the assignment array (new when the list was rebuilt)."""
    (node_start, triangles, triangle_start, surface, surface_start, cutoff, stiffness, depth,
     width, walls, ceiling, hi, reach, skin) = con
    nl, rebuilt = ensure_list(positions, nl, node_start, triangles, triangle_start, surface,
                              surface_start, reach, cutoff, skin, walls, ceiling, hi)
    if rebuilt:
        counts[COUNT_BUILDS] += 1
    if assign.shape[0] != nl[3].shape[0]:
        assign = np.empty(nl[3].shape[0], dtype=np.int64)
    n_gel, close_work = list_forces(positions, nl, node_start, triangles, triangle_start,
                                    surface, surface_start, cutoff, stiffness, depth, width, hi,
                                    out, core, assign, stats)
    stats[3] = n_gel
    stats[4] = close_work
    counts[COUNT_CONTACT] += 1
    return nl, assign


@njit(cache=True)
def move_mobility(mech, out):
    """``D (N, 3)``: each node's mobility from its elements' phi (of the last mechanics
    pass: the current nodes at the start of a move), summed in the pass's order, zero in
    the components the floor holds (as the pass sets the velocity)."""
    node_start, lambda0, phi0 = mech[0], mech[9], mech[8]
    node_element_start, floor_mode, element_phi = mech[10], mech[11], mech[15]
    node_element = mech[22]
    for g in range(node_start.shape[0] - 1):
        for n in range(node_start[g], node_start[g + 1]):
            total = 0.0
            for i in range(node_element_start[n], node_element_start[n + 1]):
                total += element_phi[node_element[i]]
            mob = mobility(total / (node_element_start[n + 1] - node_element_start[n]),
                           lambda0[g], phi0[g])
            mode = floor_mode[n]
            out[n, 0] = 0.0 if mode == 2 else mob
            out[n, 1] = 0.0 if mode == 2 else mob
            out[n, 2] = mob if mode == 0 else 0.0


@njit(cache=True)
def rkc_move(mech, con, nl, positions, velocity, extra, h, parts, s, coef, implicit, work,
             counts, start_core, start_assign, have_start):
    """``parts`` RKC2 steps of ``s`` stages over ``h`` each (module docstring) from
    ``positions`` and ``velocity`` (those of the current nodes, with ``extra`` the contact
    forces there), in place.  ``mech``: the mechanics pass's arrays
    (:meth:`chemotaxis.steppers.rkc_move.RKCMove` builds them); ``con``: the contact's
    topology and parameters, or an empty tuple's worth with ``triangles`` of zero rows for
    a world without contact; ``nl``: its neighbour list; ``coef``: the coefficients of
    :func:`gels.rkc.coefficients` (explicit) or :func:`gels.rkc.imex_coefficients`;
    ``work``: thirteen ``(N, 3)`` arrays; ``counts`` (:data:`N_COUNTS`,) is added to.
    With ``have_start``, ``start_core`` and ``start_assign`` are the core's forces and the
    pairs of the list ``nl`` at the current nodes (the contact's last evaluation there),
    which the implicit move then takes instead of evaluating them again.

    Returns ``(nl, status, assign, stats)``: the list as it stands, :data:`MOVED` or
    :data:`IMPLICIT_FAILED` (then positions, velocity and ``extra`` are those on entry),
    and of the last contact evaluation its pairs and ``(contacts, energy, nearest, gel
    contacts, close work)``; after an implicit move that evaluation is at the final nodes,
    with ``extra`` and ``work[11]`` (the core's forces) its forces."""
    has_contact = con[1].shape[0] > 0
    stats = np.zeros(5)
    assign = np.empty(nl[3].shape[0], dtype=np.int64)
    start_pos = work[8]
    start_vel = work[9]
    start_pos[...] = positions
    start_vel[...] = velocity
    start_extra = extra.copy()
    no_core = np.zeros((0, 3))
    for part in range(parts):
        if part > 0:  # the velocities where the last part ended
            if has_contact:
                nl, assign = _contact(con, nl, positions, extra, no_core, assign, stats, counts)
            _mechanics(mech, positions, extra, velocity)
            counts[COUNT_PASSES] += 1
        if not implicit:
            nl, assign = _explicit_step(mech, con, nl, positions, velocity, extra, h, s, coef,
                                        work, counts, stats, assign, has_contact)
        else:
            given = have_start and part == 0
            if given:
                work[11][...] = start_core
                assign = start_assign.copy()
            nl, assign, ok = _implicit_step(mech, con, nl, positions, velocity, extra, h, s,
                                            coef, work, counts, stats, assign, given)
            if not ok:
                positions[...] = start_pos
                velocity[...] = start_vel
                extra[...] = start_extra
                counts[COUNT_FAILED] += 1
                return nl, IMPLICIT_FAILED, assign, stats
        counts[COUNT_STAGES] += s
    return nl, MOVED, assign, stats


@njit(cache=True)
def _explicit_step(mech, con, nl, positions, velocity, extra, h, s, coef, work, counts, stats,
                   assign, has_contact):
    """One RKC2 step: the recursion of :func:`gels.rkc.rkc_step` with the world's forces."""
    mut1, mu, nu, mut, gt = coef[0][0], coef[1], coef[2], coef[3], coef[4]
    y0, f0, prev2, prev = work[0], work[1], work[2], work[3]
    no_core = np.zeros((0, 3))
    c = mut1 * h
    a = y0.reshape(-1)
    p = positions.reshape(-1)
    fv = velocity.reshape(-1)
    f0r = f0.reshape(-1)
    q2 = prev2.reshape(-1)
    q = prev.reshape(-1)
    for i in range(a.shape[0]):
        a[i] = p[i]
        f0r[i] = fv[i]
        q2[i] = p[i]
        q[i] = f0r[i] * c + a[i]
    for j in range(2, s + 1):
        positions[...] = prev
        if has_contact:
            nl, assign = _contact(con, nl, positions, extra, no_core, assign, stats, counts)
        _mechanics(mech, positions, extra, velocity)
        counts[COUNT_PASSES] += 1
        # Y_j into prev2 (it holds Y_{j-2}, read once here)
        stage_combination(prev2, y0, prev, velocity, f0, nu[j], 1.0 - mu[j] - nu[j], mu[j],
                          mut[j] * h, gt[j] * h)
        prev, prev2 = prev2, prev
    positions[...] = prev
    return nl, assign


@njit(cache=True)
def _implicit_step(mech, con, nl, positions, velocity, extra, h, s, coef, work, counts, stats,
                   assign, given):
    """One IMEX RKC2 step with the contact's core implicit (module docstring); the core's
    forces at the start are evaluated unless ``given`` (then in ``work[11]``, with their
    pairs in ``assign``).  Returns ``(nl, assign, converged)``."""
    c1, mu, nu, mut, gt, kap, lam, rho = (coef[0][0], coef[1], coef[2], coef[3], coef[4],
                                          coef[5], coef[6], coef[7])
    y0, fe0, prev2, prev = work[0], work[1], work[2], work[3]
    fi0, fi1, fi2, fe, dmob, core = work[4], work[5], work[6], work[7], work[10], work[11]
    r = work[12]
    n_nodes = positions.shape[0]
    y0[...] = positions
    move_mobility(mech, dmob)
    if not given:
        nl, assign = _contact(con, nl, positions, extra, core, assign, stats, counts)
    for n in range(n_nodes):
        for ax in range(3):
            fi0[n, ax] = dmob[n, ax] * core[n, ax]
            fe0[n, ax] = velocity[n, ax] - fi0[n, ax]
    c = c1 * h
    prev2[...] = y0
    for n in range(n_nodes):
        for ax in range(3):
            r[n, ax] = y0[n, ax] + c * fe0[n, ax]
    tol = max(TOL_FLOOR, TOL_COEF * h * h * h)
    nl, assign, ok = _stage_solve(con, nl, r, c, dmob, fi0, positions, extra, core, assign,
                                  stats, counts, tol)
    if not ok:
        return nl, assign, False
    prev[...] = positions
    for n in range(n_nodes):
        for ax in range(3):
            fi1[n, ax] = dmob[n, ax] * core[n, ax]
    fi2[...] = fi0
    for j in range(2, s + 1):
        _mechanics(mech, positions, extra, velocity)  # at W_{j-1}, with its contact forces
        counts[COUNT_PASSES] += 1
        for n in range(n_nodes):
            for ax in range(3):
                fe[n, ax] = velocity[n, ax] - fi1[n, ax]
        cy0 = 1.0 - mu[j] - nu[j]
        for n in range(n_nodes):
            for ax in range(3):
                r[n, ax] = (cy0 * y0[n, ax] + mu[j] * prev[n, ax] + nu[j] * prev2[n, ax]
                            + mut[j] * h * fe[n, ax] + gt[j] * h * fe0[n, ax]
                            + h * (kap[j] * fi0[n, ax] + lam[j] * fi1[n, ax]
                                   + rho[j] * fi2[n, ax]))
        nl, assign, ok = _stage_solve(con, nl, r, c, dmob, fi1, positions, extra, core, assign,
                                      stats, counts, tol)
        if not ok:
            return nl, assign, False
        prev, prev2 = prev2, prev
        prev[...] = positions
        fi1, fi2 = fi2, fi1
        for n in range(n_nodes):
            for ax in range(3):
                fi1[n, ax] = dmob[n, ax] * core[n, ax]
    return nl, assign, True


@njit(cache=True)
def _stage_solve(con, nl, r, c, dmob, guess, z, extra, core, assign, stats, counts, tol):
    """``z`` with ``z = r + c D F_core(z)`` (module docstring), from ``r + c guess``, to
    ``tol``; on return ``extra`` and ``core`` hold the contact forces at ``z`` (all, and the
    core's) and ``assign`` its pairs.  Returns ``(nl, assign, converged)``."""
    (node_start, triangles, triangle_start, surface, surface_start, cutoff, stiffness, depth,
     width, walls, ceiling, hi, reach, skin) = con
    n_nodes = z.shape[0]
    for n in range(n_nodes):
        for ax in range(3):
            z[n, ax] = r[n, ax] + c * guess[n, ax]
    slot = np.full(n_nodes, -1, dtype=np.int64)
    worst = np.inf
    for rounds in range(MAX_ROUNDS):
        before = worst
        counts[COUNT_ROUNDS] += 1
        nodes, ok = _newton(nl, node_start, triangles, r, c, dmob, z, assign, slot, cutoff,
                            stiffness, hi, counts, tol)
        for i in range(nodes.shape[0]):
            slot[nodes[i]] = -1
        if not ok:
            return nl, assign, False
        # the full evaluation at z: its pairs, and the stage equation's residual with them
        nl, assign = _contact(con, nl, z, extra, core, assign, stats, counts)
        worst = 0.0
        for n in range(n_nodes):
            for ax in range(3):
                g = abs(z[n, ax] - r[n, ax] - c * dmob[n, ax] * core[n, ax])
                if not g <= worst:
                    worst = g if g == g else np.inf
        if worst <= ROUND_FACTOR * tol:
            return nl, assign, True
        if worst > JUMP_STALL * before:
            break  # no better with the new pairs: the force jumps there
    # the pairs kept changing: a node on a fold of the other surface; keep the last iterate
    counts[COUNT_JUMPS] += 1
    if not worst <= JUMP_FAIL:
        return nl, assign, False
    counts[COUNT_JUMP_RESIDUAL] = max(counts[COUNT_JUMP_RESIDUAL], worst)
    return nl, assign, True


@njit(cache=True)
def _newton(nl, node_start, triangles, r, c, dmob, z, assign, slot, cutoff, stiffness, hi,
            counts, tol):
    """Newton's iteration of ``z = r + c D F(z)`` with the pairs of ``assign`` held (a
    pair whose node leaves the core is set to -1 in ``assign``), to ``tol``.  Returns the
    nodes it touched (their ``slot`` entries set) and whether it converged."""
    point_node = nl[3]
    wall_node, wall_id = nl[6], nl[7]
    n_entries = point_node.shape[0]
    n_walls = wall_node.shape[0]
    # the nodes the pairs touch, in a compact numbering
    nodes = np.empty(4 * n_entries + n_walls + 1, dtype=np.int64)
    m = 0
    gel_of = np.empty(n_entries, dtype=np.int64)  # the gel whose triangles entry e meets
    pairs, block_start = nl[1], nl[2]
    for p in range(pairs.shape[0]):
        for side in range(2):
            for e in range(block_start[2 * p + side], block_start[2 * p + side + 1]):
                gel_of[e] = pairs[p, 1 - side]
    for e in range(n_entries):
        t = assign[e]
        if t < 0:
            continue
        gb = gel_of[e]
        cand = (point_node[e], node_start[gb] + triangles[t, 0], node_start[gb] + triangles[t, 1],
                node_start[gb] + triangles[t, 2])
        for k in range(4):
            n = cand[k]
            if slot[n] < 0:
                slot[n] = m
                nodes[m] = n
                m += 1
    for i in range(n_walls):
        n = wall_node[i]
        if slot[n] < 0:
            slot[n] = m
            nodes[m] = n
            m += 1
    nodes = nodes[:m]
    # nodes the pairs no longer touch take z = r (their core force is zero now)
    for n in range(z.shape[0]):
        if slot[n] < 0:
            z[n, 0] = r[n, 0]
            z[n, 1] = r[n, 1]
            z[n, 2] = r[n, 2]
    if m == 0:
        return nodes, True
    force = np.empty((m, 3))
    g = np.empty((m, 3))
    sq = np.empty((m, 3))
    for i in range(m):
        for ax in range(3):
            sq[i, ax] = math.sqrt(dmob[nodes[i], ax])
    # the held pairs in the core now: compact nodes, weights, normal
    n_act = 0
    ids = np.empty((n_entries, 4), dtype=np.int64)
    wn = np.empty((n_entries, 6))  # weights (3), normal (3)
    act = np.zeros(n_entries, dtype=np.bool_)
    w_axis = np.empty(n_walls, dtype=np.int64)  # the walls within the cutoff now (-1: not)
    cg = np.empty((5, m, 3))  # the conjugate gradients' vectors
    last = np.inf
    worst = np.inf
    converged = False
    for it in range(MAX_NEWTON):
        counts[COUNT_NEWTON] += 1
        force[...] = 0.0
        n_act = 0
        for e in range(n_entries):
            t = assign[e]
            act[e] = False
            if t < 0:
                continue
            gb = gel_of[e]
            p = point_node[e]
            v0 = node_start[gb] + triangles[t, 0]
            v1 = node_start[gb] + triangles[t, 1]
            v2 = node_start[gb] + triangles[t, 2]
            sd, nx, ny, nz, wa, wb, wc = contact_with_triangle(z[p, 0], z[p, 1], z[p, 2], z,
                                                               v0, v1, v2)
            if not sd < cutoff:
                continue
            act[e] = True
            ids[n_act, 0] = slot[p]
            ids[n_act, 1] = slot[v0]
            ids[n_act, 2] = slot[v1]
            ids[n_act, 3] = slot[v2]
            wn[n_act, 0] = wa
            wn[n_act, 1] = wb
            wn[n_act, 2] = wc
            wn[n_act, 3] = nx
            wn[n_act, 4] = ny
            wn[n_act, 5] = nz
            f = stiffness * (cutoff - sd)
            i0, i1, i2, i3 = ids[n_act, 0], ids[n_act, 1], ids[n_act, 2], ids[n_act, 3]
            n_act += 1
            for ax in range(3):
                fa = f * wn[n_act - 1, 3 + ax]
                force[i0, ax] += fa
                force[i1, ax] -= wa * fa
                force[i2, ax] -= wb * fa
                force[i3, ax] -= wc * fa
        for i in range(n_walls):
            n = wall_node[i]
            w = wall_id[i]
            sd = wall_distance(z, n, w, hi)
            w_axis[i] = -1
            if sd < cutoff:
                ax = w // 2 if w < 4 else 2
                w_axis[i] = ax
                sign = -1.0 if (w == 4 or w % 2 == 1) else 1.0
                force[slot[n], ax] += sign * stiffness * (cutoff - sd)
        worst = 0.0
        finite = True
        for i in range(m):
            n = nodes[i]
            for ax in range(3):
                g[i, ax] = z[n, ax] - r[n, ax] - c * dmob[n, ax] * force[i, ax]
                a = abs(g[i, ax])
                if not math.isfinite(a):
                    finite = False
                elif a > worst:
                    worst = a
        if not finite:
            worst = np.inf
            break
        if worst <= tol or (worst <= STALL_FACTOR * tol and worst > 0.5 * last):
            converged = True
            break
        last = worst
        # (I + c S K S) y = -S^-1 g on the free components, S = D^(1/2); delta = S y
        _cg(g, sq, c * stiffness, ids, wn, n_act, wall_node, w_axis, slot, cg, counts)
        y = cg[0]
        for i in range(m):
            n = nodes[i]
            for ax in range(3):
                z[n, ax] += sq[i, ax] * y[i, ax]
    return nodes, converged or worst <= FAIL_FACTOR * tol


@njit(cache=True)
def _cg(g, sq, ck, ids, wn, n_act, wall_node, w_axis, slot, cg, counts):
    """Conjugate gradients for ``(I + ck S K' S) y = b`` into ``cg[0]``, ``b = -g / S`` where
    ``S > 0`` and 0 where ``S = 0`` (those components keep ``delta = 0``: their ``g`` is
    zero), ``K' = K / k``; ``cg (5, m, 3)`` holds y, the residual, p and A p."""
    m = g.shape[0]
    y, res, p, ap = cg[0], cg[1], cg[2], cg[3]
    rr = 0.0
    for i in range(m):
        for ax in range(3):
            b = -g[i, ax] / sq[i, ax] if sq[i, ax] > 0.0 else 0.0
            y[i, ax] = 0.0
            res[i, ax] = b
            p[i, ax] = b
            rr += b * b
    target = CG_TOL * CG_TOL * rr
    for it in range(MAX_CG):
        if rr <= target or rr == 0.0:
            break
        counts[COUNT_CG] += 1
        _apply(p, ap, sq, ck, ids, wn, n_act, wall_node, w_axis, slot)
        pap = 0.0
        for i in range(m):
            for ax in range(3):
                pap += p[i, ax] * ap[i, ax]
        if not pap > 0.0:
            break
        alpha = rr / pap
        rr_new = 0.0
        for i in range(m):
            for ax in range(3):
                y[i, ax] += alpha * p[i, ax]
                res[i, ax] -= alpha * ap[i, ax]
                rr_new += res[i, ax] * res[i, ax]
        beta = rr_new / rr
        rr = rr_new
        for i in range(m):
            for ax in range(3):
                p[i, ax] = res[i, ax] + beta * p[i, ax]


@njit(cache=True)
def _apply(x, out, sq, ck, ids, wn, n_act, wall_node, w_axis, slot):
    """``out = (I + ck S K' S) x`` (the Gauss-Newton matrix of the held pairs in the core
    and of the walls within the cutoff, per unit stiffness)."""
    m = x.shape[0]
    for i in range(m):
        for ax in range(3):
            out[i, ax] = x[i, ax]
    for e in range(n_act):
        i0, i1, i2, i3 = ids[e, 0], ids[e, 1], ids[e, 2], ids[e, 3]
        wa, wb, wc = wn[e, 0], wn[e, 1], wn[e, 2]
        t = 0.0
        for ax in range(3):
            t += wn[e, 3 + ax] * (sq[i0, ax] * x[i0, ax] - wa * sq[i1, ax] * x[i1, ax]
                                  - wb * sq[i2, ax] * x[i2, ax] - wc * sq[i3, ax] * x[i3, ax])
        t *= ck
        for ax in range(3):
            tn = t * wn[e, 3 + ax]
            out[i0, ax] += sq[i0, ax] * tn
            out[i1, ax] -= sq[i1, ax] * wa * tn
            out[i2, ax] -= sq[i2, ax] * wb * tn
            out[i3, ax] -= sq[i3, ax] * wc * tn
    for i in range(wall_node.shape[0]):
        ax = w_axis[i]
        if ax >= 0:
            j = slot[wall_node[i]]
            out[j, ax] += ck * sq[j, ax] * sq[j, ax] * x[j, ax]
