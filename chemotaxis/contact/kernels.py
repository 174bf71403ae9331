"""The compiled contact search and forces behind :class:`chemotaxis.contact.Contact`.

The potential, its defaults and its step limit are described in :mod:`chemotaxis.contact.model`
(docs/model.md, "Contact"); this module holds the kernels that evaluate it on the
stacked arrays of a world: :func:`contact_forces` (broad phase, then each gel pair's
narrow phase and the walls), :func:`points_against_surface` (a gel's surface nodes
against another gel's triangles), :func:`wall_forces` and :func:`pair_force` (the force
and energy of one node at one distance).

The broad phase compares gel bounding boxes grown by the cutoff; the narrow phase
(:func:`points_against_surface`) keeps the points of A inside B's grown box and the
triangles of B whose grown box meets the points' box, bins those triangles into a
uniform cell grid (every cell their grown box touches; cell size half of ``r_c`` + the
largest triangle extent; :mod:`chemotaxis.contact.cell_grid`, shared with the neighbour
list's build) and tests each point against the triangles of its own cell whose
grown box holds it and whose own box is nearer than the closest triangle found so far
by more than the round-off of a computed distance (:data:`PRUNE_TOLERANCE`; measured on the
gathered 8^3 square: a call 145 -> 124 us, the same trajectory bits; tested against
measuring every triangle).  The cost is linear in the surface elements near the contact
(measured: 4 gels of 10^3 nodes, 2 x 2 square 0.3 apart, 840 active pairs: 0.4 ms a call
on one core; 8 gel widths apart: 20 us, the bounding boxes only).  Everything is serial: the
scatter of reactions into triangle nodes runs in a fixed order, so results do not depend
on the thread count.  The plain numpy reference is :mod:`chemotaxis.reference`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from chemotaxis.contact.cell_grid import (CELL_FACTOR, bin_triangles, cell_of,
                                          points_near_box, triangles_near_points)
from chemotaxis.contact.geometry import (bounding_box, box_distance_squared,
                                         closest_point_triangle, gel_boxes, near_gel_pairs,
                                         triangle_boxes)

#: a triangle is measured unless its box is farther from the point than the best distance
#: so far plus ``PRUNE_TOLERANCE * (1 + abs(px) + abs(py) + abs(pz))``: a computed
#: point-triangle distance is within about ``10 eps abs(p)`` of the exact one (the closest
#: point is a weighted sum of coordinates), which the box's distance bounds from below, so
#: a skipped triangle could not have come closer than the best (nor tied it: ties go to the
#: lower index, met first); the result is that of measuring them all
PRUNE_TOLERANCE = 1e-12


@njit(cache=True)
def contact_with_triangle(px, py, pz, pos, t0, t1, t2):
    """Distance of p to one triangle, the unit direction away from it, the weights.

    Returns ``(s, nx, ny, nz, wa, wb, wc)`` with ``s = |p - c|``, ``n = (p - c)/s``;
    at ``s = 0`` (p on the triangle) ``n`` is the triangle's outward unit normal.
    """
    ax = pos[t0, 0]
    ay = pos[t0, 1]
    az = pos[t0, 2]
    bx = pos[t1, 0]
    by = pos[t1, 1]
    bz = pos[t1, 2]
    cx = pos[t2, 0]
    cy = pos[t2, 1]
    cz = pos[t2, 2]
    wa, wb, wc = closest_point_triangle(px, py, pz, ax, ay, az, bx, by, bz,
                                       cx, cy, cz)
    dx = px - (wa * ax + wb * bx + wc * cx)
    dy = py - (wa * ay + wb * by + wc * cy)
    dz = pz - (wa * az + wb * bz + wc * cz)
    d = math.sqrt(dx * dx + dy * dy + dz * dz)
    if d > 0.0:
        return d, dx / d, dy / d, dz / d, wa, wb, wc
    nx = (by - ay) * (cz - az) - (bz - az) * (cy - ay)
    ny = (bz - az) * (cx - ax) - (bx - ax) * (cz - az)
    nz = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    nn = math.sqrt(nx * nx + ny * ny + nz * nz)
    if nn > 0.0:
        return 0.0, nx / nn, ny / nn, nz / nn, wa, wb, wc
    return 0.0, 0.0, 0.0, 0.0, wa, wb, wc


#: the name the tests have used for it
_contact_with_triangle = contact_with_triangle


@njit(cache=True, inline="always")
def wall_distance(pos, n, w, hi):
    """Signed distance of node ``n`` from wall ``w`` (0: x = 0, 1: x = Lx, 2: y = 0,
    3: y = Ly, 4: z = Lz; ``hi = (Lx, Ly, Lz)``), positive inside the box, computed as
    :func:`wall_forces` computes it."""
    if w == 4:
        return hi[2] - pos[n, 2]
    ax = w // 2
    if w % 2 == 1:
        return hi[ax] - pos[n, ax]
    return pos[n, ax] - 0.0


@njit(cache=True, inline="always")
def pair_force(s, cutoff, stiffness, depth, width):
    """Force along ``n`` (positive: apart) and energy of a point at distance ``s`` from the
    other gel's surface: the repulsive core ``k/2 (r_c - s)^2`` for ``s < r_c`` and, when
    ``depth > 0``, the adhesive well ``-depth (1 - x^2)^2``, ``x = (s - r_c) / width``, for
    ``r_c <= s < r_c + width`` (``-depth`` inside the core): continuous with a continuous
    force, the largest pull ``1.54 depth / width`` at ``x = 1/sqrt(3)``, none beyond.

    Equation: docs/model.md, "Contact".
    """
    if s < cutoff:
        gap = cutoff - s
        return stiffness * gap, 0.5 * stiffness * gap * gap - depth
    x = (s - cutoff) / width
    if depth == 0.0 or x >= 1.0:
        return 0.0, 0.0
    one = 1.0 - x * x
    return -4.0 * depth * x * one / width, -depth * one * one


@njit(cache=True)
def points_against_surface(pos_a, points, pos_b, tris_b, box_b, tri_box_b, cutoff, stiffness,
                            depth, width, force_a, force_b, pair_stats):
    """Repel the points of gel A from the surface of gel B (and, with ``depth > 0``,
    pull those within ``cutoff + width`` towards it, :func:`pair_force`); add forces into
    both gels.

    pos_a (na, 3), points (np,) node indices into pos_a, pos_b (nb, 3), tris_b (nt, 3)
    int64, box_b (6,) B's bounding box (lo, hi), tri_box_b (nt, 6) the triangles' boxes
    (:func:`triangle_boxes`), force_a (na, 3) and force_b (nb, 3) accumulate.  ``pair_stats`` (2,) or
    (3,) float64 gets ``+= (active pairs, energy)``: the pairs within r_c of B's surface, the
    energy of :func:`pair_force` (module docstring; docs/model.md, "Contact"); a third entry
    is lowered to the smallest point-surface distance found within the search's reach
    (``cutoff``, or ``cutoff + width`` with the well).  Serial scatter.
    """
    reach = cutoff + width if depth > 0.0 else cutoff
    cutoff_core = cutoff
    cutoff = reach  # the search below reaches as far as any force
    n_tri = tris_b.shape[0]
    n_pts = points.shape[0]
    if n_tri == 0 or n_pts == 0:
        return
    # points of A inside B's grown box, B's triangles near them, binned into cells
    cand, nc, plo, phi = points_near_box(pos_a, points, box_b, cutoff)
    if nc == 0:
        return
    tsel, nts, extent = triangles_near_points(tri_box_b, cutoff, plo, phi)
    if nts == 0:
        return
    h, dims, start, cell_tris = bin_triangles(tri_box_b, tsel, nts, cutoff, plo, phi, extent,
                                              nc)
    # narrow phase: each point against the triangles of its cell
    n_pairs = 0
    energy = 0.0
    nearest = np.inf  # the smallest point-surface distance found within the reach
    for i in range(nc):
        n = cand[i]
        px = pos_a[n, 0]
        py = pos_a[n, 1]
        pz = pos_a[n, 2]
        c = cell_of(px, py, pz, plo, h, dims)
        best_s = cutoff
        slack = PRUNE_TOLERANCE * (1.0 + abs(px) + abs(py) + abs(pz))
        bound = best_s + slack
        best_t = -1
        bnx = 0.0
        bny = 0.0
        bnz = 0.0
        bwa = 0.0
        bwb = 0.0
        bwc = 0.0
        for q in range(start[c], start[c + 1]):
            t = tsel[cell_tris[q]]
            if (px < tri_box_b[t, 0] - cutoff or px > tri_box_b[t, 3] + cutoff
                    or py < tri_box_b[t, 1] - cutoff or py > tri_box_b[t, 4] + cutoff
                    or pz < tri_box_b[t, 2] - cutoff or pz > tri_box_b[t, 5] + cutoff):
                continue
            # a triangle whose box is farther than the best so far cannot win: not measured
            if box_distance_squared(px, py, pz, tri_box_b, t) > bound * bound:
                continue
            s, nx, ny, nz, wa, wb, wc = contact_with_triangle(px, py, pz, pos_b, tris_b[t, 0],
                                                               tris_b[t, 1], tris_b[t, 2])
            if s < best_s or (s == best_s and best_t >= 0 and t < best_t):
                best_s = s
                bound = s + slack
                best_t = t
                bnx = nx
                bny = ny
                bnz = nz
                bwa = wa
                bwb = wb
                bwc = wc
        if best_t < 0:
            continue
        if best_s < nearest:
            nearest = best_s
        f, e = pair_force(best_s, cutoff_core, stiffness, depth, width)
        energy += e
        if best_s < cutoff_core:
            n_pairs += 1
        fx = f * bnx
        fy = f * bny
        fz = f * bnz
        force_a[n, 0] += fx
        force_a[n, 1] += fy
        force_a[n, 2] += fz
        v0 = tris_b[best_t, 0]
        v1 = tris_b[best_t, 1]
        v2 = tris_b[best_t, 2]
        force_b[v0, 0] -= bwa * fx
        force_b[v0, 1] -= bwa * fy
        force_b[v0, 2] -= bwa * fz
        force_b[v1, 0] -= bwb * fx
        force_b[v1, 1] -= bwb * fy
        force_b[v1, 2] -= bwb * fz
        force_b[v2, 0] -= bwc * fx
        force_b[v2, 1] -= bwc * fy
        force_b[v2, 2] -= bwc * fz
    pair_stats[0] += n_pairs
    pair_stats[1] += energy
    if pair_stats.shape[0] > 2 and nearest < pair_stats[2]:
        pair_stats[2] = nearest


@njit(cache=True)
def wall_forces(pos, points, lo, hi, active, cutoff, stiffness, force, pair_stats):
    """Walls ``x = lo[0], x = hi[0], y = lo[1], y = hi[1], z = hi[2]`` (each if ``active``).

    pos (nn, 3), points (np,) int64, lo/hi (3,), active (5,) bool for the walls in that
    order.  A point at signed distance ``s < r_c`` from an active wall gets ``k (r_c - s)``
    along the wall's inward normal; ``pair_stats += (contacts, energy)``.

    Equation: docs/model.md, "Contact".
    """
    n_pairs = 0
    energy = 0.0
    for i in range(points.shape[0]):
        n = points[i]
        for w in range(5):
            if not active[w]:
                continue
            ax = w // 2 if w < 4 else 2
            if w == 4 or w % 2 == 1:
                s = hi[ax] - pos[n, ax]
                sign = -1.0
            else:
                s = pos[n, ax] - lo[ax]
                sign = 1.0
            if s < cutoff:
                gap = cutoff - s
                force[n, ax] += sign * stiffness * gap
                energy += 0.5 * stiffness * gap * gap
                n_pairs += 1
    pair_stats[0] += n_pairs
    pair_stats[1] += energy


@njit(cache=True)
def contact_forces(positions, node_start, triangles, triangle_start, surface,
                   surface_start, cutoff, stiffness, walls, ceiling, lo, hi, out,
                           stats, depth=0.0, width=1.0):
    """The contact forces of docs/model.md ("Contact") on stacked arrays.

    The layout of :meth:`chemotaxis.contact.Contact.forces`.  Gel pairs whose bounding boxes (grown by the
    cutoff) overlap search each other's surfaces: each surface node of one against the
    triangles of the other (:func:`points_against_surface`), then every gel near a wall
    against it (:func:`wall_forces`).  ``stats`` (3,) receives the contact count, the
    energy and the smallest node-surface distance between gels within the search's reach
    (inf when none is that near).  Returns ``(gel contacts, close work)``.
    """
    n_gels = node_start.shape[0] - 1
    out[...] = 0.0
    stats[0] = 0.0
    stats[1] = 0.0
    if stats.shape[0] > 2:
        stats[2] = np.inf
    rc = cutoff + width if depth > 0.0 else cutoff  # the broad phase's reach
    boxes = gel_boxes(positions, node_start)
    tri_boxes = np.empty((triangles.shape[0], 6))
    have_box = np.zeros(n_gels, dtype=np.bool_)
    close_work = 0
    # the pairs whose grown boxes overlap, ascending (a cell list, not all pairs)
    pairs, _ = near_gel_pairs(boxes, rc)
    for p in range(pairs.shape[0]):
        a = pairs[p, 0]
        b = pairs[p, 1]
        pa = positions[node_start[a]:node_start[a + 1]]
        pb = positions[node_start[b]:node_start[b + 1]]
        ta = triangles[triangle_start[a]:triangle_start[a + 1]]
        tb = triangles[triangle_start[b]:triangle_start[b + 1]]
        sa = surface[surface_start[a]:surface_start[a + 1]]
        sb = surface[surface_start[b]:surface_start[b + 1]]
        close_work += sa.shape[0] + tb.shape[0] + sb.shape[0] + ta.shape[0]
        if not have_box[b]:
            triangle_boxes(pb, tb, tri_boxes[triangle_start[b]:triangle_start[b + 1]])
            have_box[b] = True
        if not have_box[a]:
            triangle_boxes(pa, ta, tri_boxes[triangle_start[a]:triangle_start[a + 1]])
            have_box[a] = True
        oa = out[node_start[a]:node_start[a + 1]]
        ob = out[node_start[b]:node_start[b + 1]]
        points_against_surface(pa, sa, pb, tb, boxes[b],
                                tri_boxes[triangle_start[b]:triangle_start[b + 1]], cutoff,
                                stiffness, depth, width, oa, ob, stats)
        points_against_surface(pb, sb, pa, ta, boxes[a],
                                tri_boxes[triangle_start[a]:triangle_start[a + 1]], cutoff,
                                stiffness, depth, width, ob, oa, stats)
    n_gel = int(stats[0])
    rc = cutoff  # the walls only repel
    if walls or ceiling:
        lx = hi[0]
        ly = hi[1]
        lz = hi[2]
        near = np.zeros(5, dtype=np.bool_)
        for g in range(n_gels):
            near[0] = walls and boxes[g, 0] < rc
            near[1] = walls and lx - boxes[g, 3] < rc
            near[2] = walls and boxes[g, 1] < rc
            near[3] = walls and ly - boxes[g, 4] < rc
            near[4] = ceiling and lz - boxes[g, 5] < rc
            if near[0] or near[1] or near[2] or near[3] or near[4]:
                wall_forces(positions[node_start[g]:node_start[g + 1]],
                             surface[surface_start[g]:surface_start[g + 1]], lo, hi, near, rc,
                             stiffness, out[node_start[g]:node_start[g + 1]], stats)
    return n_gel, close_work
