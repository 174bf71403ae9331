"""The node velocities of every gel of a world in one compiled pass per evaluation.

:func:`batch_mechanics` is the world's mechanics pass (docs/model.md, "Gel geometry",
"Pressure", "Forces", "Mobility and node motion"): per gel, one loop over its elements
computes each element's faces, volume, phi and pressure and adds the F1 + F2 share of
each corner straight into that node's force and phi sums; one loop over its nodes adds
the extra (contact) force and applies the mobility and the floor.  Each gel is one work
item of a parallel loop and its nodes are written by that work item only, in element
order, so the result does not depend on the thread count; and since the CSR incidence of
:class:`gels.mesh.GelMesh` lists a node's elements in ascending order, every node's sum
is taken in the order of the two-pass :func:`gels.mechanics.gather_one`: the same bits as
the lone gel's :func:`gels.mechanics.element_forces` with
:func:`gels.mechanics.gather_node_velocity` (tested).

Three kinds of pass, chosen by ``kind``:

* **full** (:data:`FULL`): everything a reader of the geometry needs as well, stored per
  element: the face area vectors, the centroid and the smallest corner Jacobian, and each
  corner's F1 share and face sum (the parts of its force that do not depend on W).  The
  world takes it where the checks, the occupancy, the exchange, the chemistry or the
  recorder read the geometry (once after each half move of the symmetric step).
* **force-only** (:data:`FORCES`): the face vectors stay in a per-gel scratch and neither
  the centroid nor the Jacobians are computed; volume, phi and pressure are stored (the
  mobility reads phi).  The RKC2 stages, the parts of a move and the power iterations of
  the limits need only the velocities.  After a force-only pass at other positions the
  stored geometry belongs to the last full pass; the world takes a full pass before
  anything reads it.
* **pressure-only** (:data:`PRESSURE`): the nodes have not moved since the last full pass,
  only W has (the chemistry's stages): the pressure of every element from its stored
  volume and the new W, and each corner's force ``F1 share + P/4 face sum`` from the
  stored parts, summed as the full pass sums them, so the same bits as a full pass at
  these nodes, for a tenth of its work.

The elements go block by block (:mod:`gels.element_block`): their corners gathered once,
each formula a unit-stride loop over the block, then each corner's share added into its
node in element order.  Cost per element (counted in ``studies.bench.checkpoint``'s
ceiling): a force-only pass reads 24 coordinates and W and writes 3 element numbers and
24 node sums.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from gels.constitutive import mobility
from gels.element_block import (BLOCK, block_geometry, block_scratch, corner_face_sum,
                                corner_guard_element, min_corner_jacobians, store_centroids)
from gels.element_block import corner_f1 as block_corner_f1
from gels.mechanics import element_state


#: the kinds of pass (module docstring)
FORCES, FULL, PRESSURE = 0, 1, 2


@njit(cache=True)
def gel_mechanics(node_positions, element_nodes, n0, n1, m0, m1, W, pi_scale, pi_power, chi0,
                  chi1, c0v0, phi0, lambda0, node_element_start, extra_force, has_extra,
                  floor_mode, kind, face_area_vectors, element_volume, element_centroid,
                  element_phi, element_pressure, element_min_jacobian, corner_f1,
                  corner_faces, node_force, node_phi, node_velocity, guard_k, guard_j):
    """One gel of :func:`batch_mechanics`: nodes ``n0:n1``, elements ``m0:m1`` (stacked
    numbering), ``pi_c = W[m] pi_scale`` with power ``pi_power``; the elements block by
    block (:mod:`gels.element_block`).  With ``guard_k > 0`` the corner guard's force of
    an element with a corner Jacobian below ``guard_j`` joins its F1 share (so a
    pressure-only pass, which reuses the stored share, has it too); other elements are
    untouched, bit for bit."""
    d, origin, fa, vol, s, q, worst, bad = block_scratch()
    guard = np.empty((8, 3))
    guarded = guard_k > 0.0
    share = np.empty((8, 3, BLOCK))  # each corner's F1 + F2, and in a full pass its parts
    f1b = np.empty((8, 3, BLOCK))
    gb = np.empty((8, 3, BLOCK))
    k = c0v0 / 12.0
    full = kind == FULL
    for n in range(n0, n1):
        node_force[n, 0] = 0.0
        node_force[n, 1] = 0.0
        node_force[n, 2] = 0.0
        node_phi[n] = 0.0
    for mb in range(m0, m1, BLOCK):
        nb = min(BLOCK, m1 - mb)
        if kind == PRESSURE:
            for i in range(nb):
                vol[i] = element_volume[mb + i]
        else:
            block_geometry(node_positions, element_nodes, mb, nb, d, origin, fa, vol, s)
        for i in range(nb):
            m = mb + i
            p, pres = element_state(vol[i], True, W[m] * pi_scale, pi_power, chi0, chi1, c0v0,
                                    phi0)
            if kind != PRESSURE:
                element_volume[m] = vol[i]
            element_phi[m] = p
            element_pressure[m] = pres
            q[i] = 0.25 * pres
        if kind == PRESSURE:  # the stored parts with the new pressure, into the nodes
            for i in range(nb):
                m = mb + i
                p = element_phi[m]
                for l in range(8):
                    n = element_nodes[m, l]
                    node_force[n, 0] += corner_f1[m, l, 0] + q[i] * corner_faces[m, l, 0]
                    node_force[n, 1] += corner_f1[m, l, 1] + q[i] * corner_faces[m, l, 1]
                    node_force[n, 2] += corner_f1[m, l, 2] + q[i] * corner_faces[m, l, 2]
                    node_phi[n] += p
            continue
        if full:
            store_centroids(origin, s, nb, mb, element_centroid)
            min_corner_jacobians(d, nb, worst, bad)
            for l in range(8):
                for a in range(3):
                    for i in range(nb):
                        f1 = block_corner_f1(d, s, l, a, i, k)
                        g = corner_face_sum(fa, l, a, i)
                        f1b[l, a, i] = f1
                        gb[l, a, i] = g
                        share[l, a, i] = f1 + q[i] * g
            if guarded:
                for i in range(nb):
                    if worst[i] < guard_j:
                        corner_guard_element(d, i, guard_k, guard_j, guard)
                        for l in range(8):  # the guard joins the stored F1 share
                            for a in range(3):
                                f1b[l, a, i] += guard[l, a]
                                share[l, a, i] = f1b[l, a, i] + q[i] * gb[l, a, i]
            for i in range(nb):  # the stored parts, element by element
                m = mb + i
                element_min_jacobian[m] = worst[i]
                for f in range(6):
                    for a in range(3):
                        face_area_vectors[m, f, a] = fa[f, a, i]
                for l in range(8):
                    for a in range(3):
                        corner_f1[m, l, a] = f1b[l, a, i]
                        corner_faces[m, l, a] = gb[l, a, i]
        else:
            for l in range(8):
                for a in range(3):
                    for i in range(nb):
                        share[l, a, i] = (block_corner_f1(d, s, l, a, i, k)
                                          + q[i] * corner_face_sum(fa, l, a, i))
            if guarded:
                min_corner_jacobians(d, nb, worst, bad)
                for i in range(nb):
                    if worst[i] < guard_j:
                        corner_guard_element(d, i, guard_k, guard_j, guard)
                        for l in range(8):  # (F1 + guard) + P/4 faces, as the full pass
                            for a in range(3):
                                share[l, a, i] = ((block_corner_f1(d, s, l, a, i, k)
                                                   + guard[l, a])
                                                  + q[i] * corner_face_sum(fa, l, a, i))
        for i in range(nb):  # into the nodes in element order (module docstring)
            p = element_phi[mb + i]
            for l in range(8):
                n = element_nodes[mb + i, l]
                node_force[n, 0] += share[l, 0, i]
                node_force[n, 1] += share[l, 1, i]
                node_force[n, 2] += share[l, 2, i]
                node_phi[n] += p
    for n in range(n0, n1):
        fx = node_force[n, 0]
        fy = node_force[n, 1]
        fz = node_force[n, 2]
        if has_extra:
            fx += extra_force[n, 0]
            fy += extra_force[n, 1]
            fz += extra_force[n, 2]
        mob = mobility(node_phi[n] / (node_element_start[n + 1] - node_element_start[n]),
                       lambda0, phi0)
        mode = floor_mode[n]
        node_velocity[n, 0] = 0.0 if mode == 2 else mob * fx
        node_velocity[n, 1] = 0.0 if mode == 2 else mob * fy
        node_velocity[n, 2] = 0.0 if mode != 0 else mob * fz


@njit(cache=True, parallel=True)
def batch_mechanics(node_start, element_start, node_positions, element_nodes, W, pi_factor,
                    pi_power, chi0, chi1, c0v0, phi0, lambda0, node_element_start, extra_force,
                    floor_mode, kind, face_area_vectors, element_volume, element_centroid,
                    element_phi, element_pressure, element_min_jacobian, corner_f1,
                    corner_faces, node_force, node_phi, node_velocity, guard_k, guard_j):
    """:meth:`gels.Gel.compute_velocity` of every gel (BZ interaction, no filaments), in
    one pass per gel of the given ``kind`` (module docstring).

    Stacked arrays in one numbering: nodes of gel g in rows
    ``node_start[g]:node_start[g+1]``, elements in ``element_start[g]:...``;
    ``element_nodes`` and the CSR pointer ``node_element_start`` point into the stacks.
    ``pi_c = W * pi_factor[g]`` with power ``pi_power`` (``chi* W / phi0`` and 2 for BZ).
    ``extra_force (N, 3)`` or ``(0, 3)``; ``floor_mode`` per node: 0 free, 1 zero z
    velocity, 2 anchored.  ``corner_f1`` and ``corner_faces (E, 8, 3)`` hold the W-free
    parts of the corner forces (written by a full pass, read by a pressure-only one);
    ``node_force (N, 3)`` and ``node_phi (N,)`` are work arrays.  ``guard_k``,
    ``guard_j`` per gel: the corner guard's stiffness (0: off) and threshold
    (docs/model.md, "Corner guard").
    """
    has_extra = extra_force.shape[0] > 0
    for g in prange(node_start.shape[0] - 1):
        gel_mechanics(node_positions, element_nodes, node_start[g], node_start[g + 1],
                      element_start[g], element_start[g + 1], W, pi_factor[g], pi_power,
                      chi0[g], chi1[g], c0v0[g], phi0[g], lambda0[g], node_element_start,
                      extra_force, has_extra, floor_mode, kind, face_area_vectors,
                      element_volume, element_centroid, element_phi, element_pressure,
                      element_min_jacobian, corner_f1, corner_faces, node_force, node_phi,
                      node_velocity, guard_k[g], guard_j[g])
