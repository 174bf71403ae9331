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

Two kinds of pass, chosen by ``full``:

* **full**: everything a reader of the geometry needs as well, stored per element: the
  face area vectors, the centroid and the smallest corner Jacobian.  The world takes it
  where the checks, the occupancy, the exchange, the chemistry or the recorder read the
  geometry (once after each half move of the symmetric step).
* **force-only**: the face vectors stay in a per-gel scratch and neither the centroid
  nor the Jacobians are computed; volume, phi and pressure are stored (the mobility reads
  phi).  The RKC2 stages, the parts of a move, the velocities after a change of W at
  fixed nodes and the power iterations of the limits need only the velocities.  After a
  force-only pass at other positions the stored face vectors, centroids and Jacobians
  belong to the last full pass; the world takes a full pass before anything reads them.

Cost per element (counted in ``studies.bench_checkpoint``'s ceiling): a force-only pass
reads 24 coordinates and W and writes 3 element numbers and 24 node sums.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from gels.constitutive import mobility
from gels.mechanics import (corner_share, element_state, faces_and_volume, load_corners,
                            min_corner_jacobian)


@njit(cache=True, inline="always")
def gel_mechanics(node_positions, element_nodes, n0, n1, m0, m1, W, pi_scale, pi_power, chi0,
                  chi1, c0v0, phi0, lambda0, node_element_start, extra_force, has_extra,
                  floor_mode, full, face_area_vectors, element_volume, element_centroid,
                  element_phi, element_pressure, element_min_jacobian, node_force, node_phi,
                  node_velocity):
    """One gel of :func:`batch_mechanics`: nodes ``n0:n1``, elements ``m0:m1`` (stacked
    numbering), ``pi_c = W[m] pi_scale`` with power ``pi_power``."""
    c = np.empty((8, 3))
    scratch = np.empty((6, 3))
    k = c0v0 / 12.0
    for n in range(n0, n1):
        node_force[n, 0] = 0.0
        node_force[n, 1] = 0.0
        node_force[n, 2] = 0.0
        node_phi[n] = 0.0
    for m in range(m0, m1):
        load_corners(node_positions, element_nodes, m, c)
        fa = face_area_vectors[m] if full else scratch
        vol = faces_and_volume(c, fa)
        p, pres = element_state(vol, True, W[m] * pi_scale, pi_power, chi0, chi1, c0v0, phi0)
        element_volume[m] = vol
        element_phi[m] = p
        element_pressure[m] = pres
        if full:
            sx = 0.0
            sy = 0.0
            sz = 0.0
            for l in range(8):
                sx += c[l, 0]
                sy += c[l, 1]
                sz += c[l, 2]
            element_centroid[m, 0] = sx / 8.0
            element_centroid[m, 1] = sy / 8.0
            element_centroid[m, 2] = sz / 8.0
            element_min_jacobian[m] = min_corner_jacobian(c)
        q = 0.25 * pres
        for l in range(8):
            fx, fy, fz = corner_share(c, fa, l, k, q)
            n = element_nodes[m, l]
            node_force[n, 0] += fx
            node_force[n, 1] += fy
            node_force[n, 2] += fz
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
                    floor_mode, full, face_area_vectors, element_volume, element_centroid,
                    element_phi, element_pressure, element_min_jacobian, node_force, node_phi,
                    node_velocity):
    """:meth:`gels.Gel.compute_velocity` of every gel (BZ interaction, no filaments), in
    one pass per gel (module docstring; ``full`` false: force-only).

    Stacked arrays in one numbering: nodes of gel g in rows
    ``node_start[g]:node_start[g+1]``, elements in ``element_start[g]:...``;
    ``element_nodes`` and the CSR pointer ``node_element_start`` point into the stacks.
    ``pi_c = W * pi_factor[g]`` with power ``pi_power`` (``chi* W / phi0`` and 2 for BZ).
    ``extra_force (N, 3)`` or ``(0, 3)``; ``floor_mode`` per node: 0 free, 1 zero z
    velocity, 2 anchored.  ``node_force (N, 3)`` and ``node_phi (N,)`` are work arrays.
    """
    has_extra = extra_force.shape[0] > 0
    for g in prange(node_start.shape[0] - 1):
        gel_mechanics(node_positions, element_nodes, node_start[g], node_start[g + 1],
                      element_start[g], element_start[g + 1], W, pi_factor[g], pi_power,
                      chi0[g], chi1[g], c0v0[g], phi0[g], lambda0[g], node_element_start,
                      extra_force, has_extra, floor_mode, full, face_area_vectors,
                      element_volume, element_centroid, element_phi, element_pressure,
                      element_min_jacobian, node_force, node_phi, node_velocity)
