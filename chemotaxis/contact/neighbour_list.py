"""The contact's neighbour list: candidate node-triangle pairs kept while no node moves
more than a skin, and a broad phase over gel boxes that stays linear in the gels.

The contact (docs/model.md, "Contact"; :mod:`chemotaxis.contact`) repels every surface
node ``p`` of gel A from the closest point of gel B's surface within the search's reach
``R`` (the cutoff, plus the adhesive well's width when there is one).  The full search
(:func:`chemotaxis.contact.kernels.contact_forces`) builds its boxes, triangle selection
and cell grid anew at every call, and a node move calls it at every RKC2 stage.  Here the
search is split:

* :func:`build_list`, at positions ``r0``: for every gel pair whose boxes come within
  ``R + 2 skin`` (:func:`near_gel_pairs`), and both directions, every surface node of A
  with the triangles of B whose box is within ``R + 2 skin`` of it (the candidates, the
  nearest box first), and every surface node within ``r_c + skin`` of an active wall;
* :func:`list_forces`, at positions ``r`` with ``|r - r0| <= skin`` for every node
  (:func:`list_valid`): each listed node against its candidates only.  A node and a
  triangle each move at most ``skin``, so their distance changes by at most ``2 skin``
  (the closest point is a convex combination of the triangle's nodes) and every triangle
  within ``R`` of a node now is among its candidates.  Of those the evaluation measures
  exactly the ones the full search measures (the grown-box test of the node against each
  triangle's box now, then the same pruning) and keeps the same winner (smallest
  distance, ties to the lower index), then adds the forces in the full search's order
  (gel pairs ascending, A's nodes against B, then B's against A, nodes in surface order,
  then the walls gel by gel): the same numbers to the bit (tested,
  ``tests/test_contact_list.py``, over random moves within the skin and a move beyond it
  that forces a rebuild).

:func:`near_gel_pairs` finds the gel pairs whose boxes come within a margin by a cell list
over the boxes' centres in the floor's plane (cell side the largest box extent plus the
margin, so only neighbouring cells can hold a pair; the cells sorted by key and searched
by bisection): ``O(n log n)`` plus the pairs tested, not all ``n (n - 1) / 2``.  Its
count of box tests goes to ``World.work["contact_pair_tests"]``.

The numpy references are :func:`chemotaxis.reference.reference_forces` (the forces,
brute force) and :func:`chemotaxis.reference.near_pairs_reference` (all pairs).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from chemotaxis.contact.cell_grid import (bin_triangles, cell_of, points_near_box,
                                          triangles_near_points)
from chemotaxis.contact.geometry import (bounding_box, box_distance_squared, gel_boxes,
                                         near_gel_pairs, triangle_boxes)
from chemotaxis.contact.kernels import (PRUNE_TOLERANCE, contact_with_triangle, pair_force,
                                        wall_distance)

#: how far (L0) a node may move from where the list was built before it is rebuilt; a
#: node and a triangle then close by at most twice this (module docstring)
DEFAULT_SKIN = 0.25
#: an entry's closest triangle is reported (``assign``) when it is within the cutoff plus
#: this (L0): the pairs an implicit stage holds, those in the core and those that may
#: enter it within the stage (:mod:`chemotaxis.batch.move`)
HOLD_MARGIN = 0.1


@njit(cache=True)
def _candidates(pos_a, points, shift_a, pos_b, tri_box_b, box_b, radius, tri_shift,
                point_node, cand_start, cand_tri, n_entries, n_cands):
    """Append the points of A (stacked numbers ``shift_a + points``) with their candidate
    triangles of B (stacked rows ``tri_shift + t``): those whose box is within ``radius``.
    Returns the new ``(point_node, cand_start, cand_tri, n_entries, n_cands)`` (grown when
    full)."""
    n_tri = tri_box_b.shape[0]
    n_pts = points.shape[0]
    if n_tri == 0 or n_pts == 0:
        return point_node, cand_start, cand_tri, n_entries, n_cands
    cand, nc, plo, phi = points_near_box(pos_a, points, box_b, radius)
    if nc == 0:
        return point_node, cand_start, cand_tri, n_entries, n_cands
    tsel, nts, extent = triangles_near_points(tri_box_b, radius, plo, phi)
    if nts == 0:
        return point_node, cand_start, cand_tri, n_entries, n_cands
    h, dims, start, cell_tris = bin_triangles(tri_box_b, tsel, nts, radius, plo, phi, extent,
                                              nc)
    r2 = radius * radius
    near2 = np.empty(64)  # the squared box distances of one point's candidates
    # points in surface order, each with its candidates by box distance
    for i in range(nc):
        n = cand[i]
        px = pos_a[n, 0]
        py = pos_a[n, 1]
        pz = pos_a[n, 2]
        c = cell_of(px, py, pz, plo, h, dims)
        first = n_cands
        k = 0
        for q in range(start[c], start[c + 1]):
            t = tsel[cell_tris[q]]
            d2 = box_distance_squared(px, py, pz, tri_box_b, t)
            if d2 >= r2:
                continue
            if n_cands == cand_tri.shape[0]:
                grown = np.empty(2 * n_cands + 64, dtype=np.int64)
                grown[:n_cands] = cand_tri[:n_cands]
                cand_tri = grown
            if k == near2.shape[0]:
                grown2 = np.empty(2 * k)
                grown2[:k] = near2
                near2 = grown2
            # nearest box first (insertion; ties keep the ascending order): the evaluation
            # then meets the closest triangle early and prunes the rest by their boxes
            j = k
            while j > 0 and near2[j - 1] > d2:
                near2[j] = near2[j - 1]
                cand_tri[first + j] = cand_tri[first + j - 1]
                j -= 1
            near2[j] = d2
            cand_tri[first + j] = tri_shift + t
            k += 1
            n_cands += 1
        if n_cands == first:
            continue
        if n_entries + 1 >= point_node.shape[0]:
            grown_p = np.empty(2 * n_entries + 64, dtype=np.int64)
            grown_p[:n_entries] = point_node[:n_entries]
            point_node = grown_p
            grown_s = np.empty(2 * n_entries + 65, dtype=np.int64)
            grown_s[:n_entries + 1] = cand_start[:n_entries + 1]
            cand_start = grown_s
        point_node[n_entries] = shift_a + n
        n_entries += 1
        cand_start[n_entries] = n_cands
    return point_node, cand_start, cand_tri, n_entries, n_cands


@njit(cache=True)
def build_list(positions, node_start, triangles, triangle_start, surface, surface_start,
               reach, cutoff, skin, walls, ceiling, hi):
    """The neighbour list at ``positions`` (module docstring): a tuple
    ``(ref, pairs, block_start, point_node, cand_start, cand_tri, wall_node, wall_id,
    tests)``:
    the positions it was built at, the gel pairs ``(P, 2)`` within ``reach + 2 skin``,
    for pair p the entries of A against B in ``block_start[2p]:block_start[2p + 1]`` and
    of B against A up to ``block_start[2p + 2]``, each entry's node (stacked) with its
    candidate triangles (stacked rows of ``triangles``) in
    ``cand_tri[cand_start[e]:cand_start[e + 1]]``, and the (node, wall) pairs within
    ``cutoff + skin`` of the walls ``0 .. 4`` (x = 0, x = Lx, y = 0, y = Ly, z = Lz; those
    active by ``walls`` and ``ceiling``), gel by gel, node by node, wall by wall, and
    ``tests (1,)`` the box tests of its broad phase (:func:`near_gel_pairs`)."""
    radius = reach + 2.0 * skin
    boxes = gel_boxes(positions, node_start)
    pairs, tests = near_gel_pairs(boxes, radius)
    n_pairs = pairs.shape[0]
    block_start = np.zeros(2 * n_pairs + 1, dtype=np.int64)
    point_node = np.empty(64, dtype=np.int64)
    cand_start = np.zeros(65, dtype=np.int64)
    cand_tri = np.empty(256, dtype=np.int64)
    n_entries = 0
    n_cands = 0
    tri_boxes = np.empty((triangles.shape[0], 6))
    have = np.zeros(node_start.shape[0] - 1, dtype=np.bool_)
    for p in range(n_pairs):
        for side in range(2):
            a = pairs[p, side]
            b = pairs[p, 1 - side]
            for g in (a, b):
                if not have[g]:
                    triangle_boxes(positions[node_start[g]:node_start[g + 1]],
                                   triangles[triangle_start[g]:triangle_start[g + 1]],
                                   tri_boxes[triangle_start[g]:triangle_start[g + 1]])
                    have[g] = True
            point_node, cand_start, cand_tri, n_entries, n_cands = _candidates(
                positions[node_start[a]:node_start[a + 1]],
                surface[surface_start[a]:surface_start[a + 1]], node_start[a],
                positions[node_start[b]:node_start[b + 1]],
                tri_boxes[triangle_start[b]:triangle_start[b + 1]], boxes[b], radius,
                triangle_start[b], point_node, cand_start, cand_tri, n_entries, n_cands)
            block_start[2 * p + side + 1] = n_entries
    wall_node = np.empty(64, dtype=np.int64)
    wall_id = np.empty(64, dtype=np.int64)
    n_wall = 0
    if walls or ceiling:
        near = cutoff + skin
        for g in range(node_start.shape[0] - 1):
            for i in range(surface_start[g], surface_start[g + 1]):
                n = node_start[g] + surface[i]
                for w in range(5):
                    if (w < 4 and not walls) or (w == 4 and not ceiling):
                        continue
                    if not wall_distance(positions, n, w, hi) < near:
                        continue
                    if n_wall == wall_node.shape[0]:
                        gn = np.empty(2 * n_wall, dtype=np.int64)
                        gn[:n_wall] = wall_node
                        wall_node = gn
                        gw = np.empty(2 * n_wall, dtype=np.int64)
                        gw[:n_wall] = wall_id
                        wall_id = gw
                    wall_node[n_wall] = n
                    wall_id[n_wall] = w
                    n_wall += 1
    return (positions.copy(), pairs, block_start, point_node[:n_entries].copy(),
            cand_start[:n_entries + 1].copy(), cand_tri[:n_cands].copy(),
            wall_node[:n_wall].copy(), wall_id[:n_wall].copy(), np.array([tests]))


@njit(cache=True)
def list_valid(positions, nl, skin, surface, surface_start, node_start):
    """True while no surface node is farther than ``skin`` from where the list ``nl`` was
    built (false for a non-finite position, and for a list of other nodes)."""
    ref = nl[0]
    if ref.shape[0] != positions.shape[0]:
        return False
    s2 = skin * skin
    for g in range(node_start.shape[0] - 1):
        for i in range(surface_start[g], surface_start[g + 1]):
            n = node_start[g] + surface[i]
            dx = positions[n, 0] - ref[n, 0]
            dy = positions[n, 1] - ref[n, 1]
            dz = positions[n, 2] - ref[n, 2]
            if not dx * dx + dy * dy + dz * dz <= s2:
                return False
    return True


@njit(cache=True)
def list_forces(positions, nl, node_start, triangles, triangle_start, surface, surface_start,
                cutoff, stiffness, depth, width, hi, out, core, assign, stats):
    """The contact forces of docs/model.md ("Contact") from the neighbour list ``nl``
    (valid at ``positions``: :func:`list_valid`), into ``out (N, 3)``: the numbers of
    :func:`chemotaxis.contact.kernels.contact_forces` (module docstring).

    ``core (N, 3)`` (or ``(0, 3)``: not wanted) gets the repulsive core's share alone, gel
    pairs and walls, added in the same order; ``assign (E,)`` each entry's closest
    triangle when it is within the cutoff plus :data:`HOLD_MARGIN`, else -1.  ``stats (3,)``: contacts, energy, the
    nearest node-surface distance between gels within the reach (inf if none).  Returns
    ``(gel contacts, close work)``, the close work counted as the full search counts it
    (surface nodes and triangles of the gel pairs whose boxes come within the reach)."""
    ref, pairs, block_start, point_node, cand_start, cand_tri, wall_node, wall_id, _ = nl
    out[...] = 0.0
    with_core = core.shape[0] > 0
    if with_core:
        core[...] = 0.0
    stats[0] = 0.0
    stats[1] = 0.0
    stats[2] = np.inf
    reach = cutoff + width if depth > 0.0 else cutoff
    n_gels = node_start.shape[0] - 1
    boxes = np.empty((n_gels, 6))
    tri_boxes = np.empty((triangles.shape[0], 6))
    have_tri = np.zeros(triangles.shape[0], dtype=np.bool_)  # boxes of candidates only
    have_box = np.zeros(n_gels, dtype=np.bool_)
    n_pairs_core = 0
    energy = 0.0
    nearest = np.inf
    close_work = 0
    for p in range(pairs.shape[0]):
        a = pairs[p, 0]
        b = pairs[p, 1]
        for g in (a, b):
            if not have_box[g]:
                bounding_box(positions[node_start[g]:node_start[g + 1]], boxes[g])
                have_box[g] = True
        if (boxes[a, 0] > boxes[b, 3] + reach or boxes[a, 1] > boxes[b, 4] + reach
                or boxes[a, 2] > boxes[b, 5] + reach or boxes[b, 0] > boxes[a, 3] + reach
                or boxes[b, 1] > boxes[a, 4] + reach or boxes[b, 2] > boxes[a, 5] + reach):
            for e in range(block_start[2 * p], block_start[2 * p + 2]):
                assign[e] = -1
            continue  # as the full search: the pair is not searched
        close_work += (surface_start[a + 1] - surface_start[a] + triangle_start[b + 1]
                       - triangle_start[b] + surface_start[b + 1] - surface_start[b]
                       + triangle_start[a + 1] - triangle_start[a])
        for side in range(2):
            gb = pairs[p, 1 - side]
            nb0 = node_start[gb]
            block_energy = 0.0  # summed per direction and pair, as the full search does
            for e in range(block_start[2 * p + side], block_start[2 * p + side + 1]):
                n = point_node[e]
                px = positions[n, 0]
                py = positions[n, 1]
                pz = positions[n, 2]
                best_s = reach
                slack = PRUNE_TOLERANCE * (1.0 + abs(px) + abs(py) + abs(pz))
                bound = best_s + slack
                best_t = -1
                bnx = bny = bnz = 0.0
                bwa = bwb = bwc = 0.0
                for q in range(cand_start[e], cand_start[e + 1]):
                    t = cand_tri[q]
                    if not have_tri[t]:
                        _triangle_box(positions, nb0 + triangles[t, 0], nb0 + triangles[t, 1],
                                      nb0 + triangles[t, 2], tri_boxes, t)
                        have_tri[t] = True
                    if (px < tri_boxes[t, 0] - reach or px > tri_boxes[t, 3] + reach
                            or py < tri_boxes[t, 1] - reach or py > tri_boxes[t, 4] + reach
                            or pz < tri_boxes[t, 2] - reach or pz > tri_boxes[t, 5] + reach):
                        continue
                    if box_distance_squared(px, py, pz, tri_boxes, t) > bound * bound:
                        continue
                    s, nx, ny, nz, wa, wb, wc = contact_with_triangle(
                        px, py, pz, positions, nb0 + triangles[t, 0], nb0 + triangles[t, 1],
                        nb0 + triangles[t, 2])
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
                assign[e] = -1
                if best_t < 0:
                    continue
                if best_s < nearest:
                    nearest = best_s
                f, en = pair_force(best_s, cutoff, stiffness, depth, width)
                block_energy += en
                in_core = best_s < cutoff
                if in_core:
                    n_pairs_core += 1
                if best_s < cutoff + HOLD_MARGIN:
                    assign[e] = best_t
                _scatter(out, n, nb0 + triangles[best_t, 0], nb0 + triangles[best_t, 1],
                         nb0 + triangles[best_t, 2], f * bnx, f * bny, f * bnz, bwa, bwb, bwc)
                if with_core and in_core:
                    _scatter(core, n, nb0 + triangles[best_t, 0], nb0 + triangles[best_t, 1],
                             nb0 + triangles[best_t, 2], f * bnx, f * bny, f * bnz, bwa, bwb,
                             bwc)
            energy += block_energy
    n_wall = 0
    gel = -1
    gel_energy = 0.0  # summed per gel, as the full search's wall pass does
    for i in range(wall_node.shape[0]):
        n = wall_node[i]
        w = wall_id[i]
        if gel < 0 or n >= node_start[gel + 1]:
            energy += gel_energy
            gel_energy = 0.0
            gel = np.searchsorted(node_start, n, side="right") - 1
        s = wall_distance(positions, n, w, hi)
        if s < cutoff:
            gap = cutoff - s
            ax = w // 2 if w < 4 else 2
            sign = -1.0 if (w == 4 or w % 2 == 1) else 1.0
            out[n, ax] += sign * stiffness * gap
            if with_core:
                core[n, ax] += sign * stiffness * gap
            gel_energy += 0.5 * stiffness * gap * gap
            n_wall += 1
    energy += gel_energy
    stats[0] = n_pairs_core + n_wall
    stats[1] = energy
    stats[2] = nearest
    return n_pairs_core, close_work


@njit(cache=True, inline="always")
def _triangle_box(positions, v0, v1, v2, out, t):
    """The box of the triangle of nodes ``v0, v1, v2`` into ``out[t]``, as
    :func:`chemotaxis.contact.geometry.triangle_boxes` computes it."""
    for ax in range(3):
        x0 = positions[v0, ax]
        x1 = positions[v1, ax]
        x2 = positions[v2, ax]
        out[t, ax] = min(x0, x1, x2)
        out[t, 3 + ax] = max(x0, x1, x2)


@njit(cache=True, inline="always")
def _scatter(out, n, v0, v1, v2, fx, fy, fz, wa, wb, wc):
    """``f`` on node ``n``, ``-w_i f`` on the triangle's nodes, in the full search's order."""
    out[n, 0] += fx
    out[n, 1] += fy
    out[n, 2] += fz
    out[v0, 0] -= wa * fx
    out[v0, 1] -= wa * fy
    out[v0, 2] -= wa * fz
    out[v1, 0] -= wb * fx
    out[v1, 1] -= wb * fy
    out[v1, 2] -= wb * fz
    out[v2, 0] -= wc * fx
    out[v2, 1] -= wc * fy
    out[v2, 2] -= wc * fz


@njit(cache=True)
def ensure_list(positions, nl, node_start, triangles, triangle_start, surface, surface_start,
                reach, cutoff, skin, walls, ceiling, hi):
    """``(nl, rebuilt)``: the list, rebuilt at ``positions`` unless still valid there."""
    if list_valid(positions, nl, skin, surface, surface_start, node_start):
        return nl, False
    return build_list(positions, node_start, triangles, triangle_start, surface, surface_start,
                      reach, cutoff, skin, walls, ceiling, hi), True


def empty_list():
    """A list that is valid nowhere (its first use builds one)."""
    z = np.zeros(0, dtype=np.int64)
    return (np.zeros((0, 3)), np.zeros((0, 2), dtype=np.int64), np.zeros(1, dtype=np.int64),
            z, np.zeros(1, dtype=np.int64), z, z, z, np.zeros(1, dtype=np.int64))
