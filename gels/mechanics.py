"""Geometry and mechanics of the gLSM: element geometry, pressure, F1, F2, mobility.

Geometry. For each hexahedral element: the outward vector area of each face,
``A_f = (d1 x d2) / 2`` with ``d1 = r2 - r0`` and ``d2 = r3 - r1`` the face
diagonals, which is exact for a bilinear face; the volume
``V = (1/3) sum_f A_f . (c_f - r_ref)`` with ``c_f`` the mean of the face's four
nodes, which is exact for the trilinear element (the divergence theorem applied
face by face: writing a bilinear face as ``c + a s + b t + e s t`` on
``[-1, 1]^2``, the flux of ``x`` through it integrates to ``4 c . (a x b)`` and
``A_f = 4 a x b``).  Subtracting a reference point ``r_ref`` (the element's first
node) changes nothing because the face areas of a closed surface sum to zero,
and it keeps round-off small far from the origin; the passes do all of an element's
arithmetic relative to that node, on blocks of elements laid out for vector
instructions (:mod:`gels.element_block`).  The element centre is the
mean of its eight nodes; ``phi = phi0 Delta^3 / V``.  An element is inverted
when any of its eight corner Jacobians (the triple product of the +x, +y, +z
edges through a corner) is <= 0; each is 1 for the reference cube.

Mechanics. Equations (docs/model.md, "Pressure" to "Mobility and node motion"; review eqs. R 4,
R 15-R 17):

* Pressure ``P = -[phi + ln(1 - phi) + (chi0 + chi1 phi) phi^2] + c0v0 phi/(2 phi0) + pi_int``.
  Larger P swells the gel.
* Elastic force on node n: ``F1_n = (c0v0 Delta / 12) sum_m sum_p (r_p - r_n)`` over
  the elements m that contain n and the four partners p of n in m (three face
  diagonals, one body diagonal).  It is ``-grad`` of the element energy
  ``E_m = (c0v0 Delta / 24) sum over the 16 partner pairs |r_p - r_q|^2``; for a
  homogeneous deformation ``F`` of a cube the partner vectors satisfy
  ``sum d d^T = 12 Delta^2 I``, so ``E_m = (c0v0/2) Delta^3 tr(F^T F)``: the
  neo-Hookean ``I1`` term of review eq. R 2.
* Pressure force: ``F2_n = (1/4) sum_m P_m sum_{faces f of m touching n} A_f`` with
  outward face areas; for an affinely deformed element this is exactly ``P dV/dr_n``.
* Mobility ``M_n = 8 Lambda0 (1 - phibar_n) (phibar_n/phi0)^(-1/2) / Delta^3``,
  ``phibar_n`` the mean phi over the existing elements that contain n
  (a choice of this project: only existing elements count, so surface
  nodes are not diluted by empty space).
* Node motion (R 15): ``dr_n/dt = M_n (F1_n + F2_n + extra_n)``.

Forces are computed in two race-free passes: :func:`element_forces` loops over
elements and writes each element's share of the force on each of its eight
corners into its own slots (together with the geometry and the pressure, so the
corners are read once); :func:`gather_node_velocity` loops over nodes and sums the
shares through the CSR incidence of :class:`gels.mesh.GelMesh`, then applies the
mobility.  Nothing is scattered into shared arrays, so the result does not depend
on the thread count.  ``Delta = 1`` throughout.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from gels.constitutive import mobility, osmotic_pressure
from gels.element_block import (BLOCK, block_geometry, block_scratch, corner_f1,
                                corner_face_sum, corner_guard_element, min_corner_jacobians,
                                store_centroids)

ELEMENTS_PER_CHUNK = 64
"""Elements per parallel work item of :func:`element_forces` (results do not depend on it)."""


@njit(cache=True, inline="always")
def element_state(vol, has_pi, pi_c, pi_power, chi0, chi1, c0v0, phi0):
    """``(phi, P)`` of an element of volume ``vol``: ``phi = phi0 / V`` and the pressure
    with the interaction term ``pi_c phi**pi_power`` when ``has_pi``.

    Equation: docs/model.md, "Gel geometry", "Pressure".
    """
    p = phi0 / vol
    pres = osmotic_pressure(p, chi0, chi1, c0v0, phi0)
    if has_pi:
        pres += pi_c * p ** pi_power
    return p, pres


@njit(cache=True)
def element_range(node_positions, element_nodes, m0, m1, pi_coeff, pi_scale, pi_power, chi0,
                  chi1, c0v0, phi0, face_area_vectors, element_volume, element_centroid,
                  element_phi, element_pressure, element_min_jacobian, node_contrib,
                  guard_k, guard_j):
    """The elements ``m0 <= m < m1``, block by block (:mod:`gels.element_block`): face
    areas, volume, phi, pressure, centre, smallest corner Jacobian and the F1 + F2 share
    of each corner into ``node_contrib (ne, 8, 3)``.  The interaction coefficient of
    element m is ``pi_coeff[m] * pi_scale`` when ``pi_coeff`` is not empty.  With
    ``guard_k > 0`` an element with a corner Jacobian below ``guard_j`` adds the corner
    guard's force (:func:`gels.element_block.corner_guard_element`); the others are
    untouched, bit for bit.

    A lone gel's element pass (:func:`element_forces`); the world's one-pass
    :func:`chemotaxis.batch.mechanics.batch_mechanics` calls the same pieces.

    Equation: docs/model.md, "Gel geometry", "Pressure" and "Forces".
    """
    d, origin, fa, vol, s, q, worst, bad = block_scratch()
    guard = np.empty((8, 3))
    has_pi = pi_coeff.shape[0] > 0
    k = c0v0 / 12.0
    for mb in range(m0, m1, BLOCK):
        nb = min(BLOCK, m1 - mb)
        block_geometry(node_positions, element_nodes, mb, nb, d, origin, fa, vol, s)
        store_centroids(origin, s, nb, mb, element_centroid)
        min_corner_jacobians(d, nb, worst, bad)
        for i in range(nb):
            m = mb + i
            pi_c = pi_coeff[m] * pi_scale if has_pi else 0.0
            p, pres = element_state(vol[i], has_pi, pi_c, pi_power, chi0, chi1, c0v0, phi0)
            element_volume[m] = vol[i]
            element_phi[m] = p
            element_pressure[m] = pres
            element_min_jacobian[m] = worst[i]
            for f in range(6):
                for a in range(3):
                    face_area_vectors[m, f, a] = fa[f, a, i]
            q[i] = 0.25 * pres
        for l in range(8):
            for a in range(3):
                for i in range(nb):
                    node_contrib[mb + i, l, a] = (corner_f1(d, s, l, a, i, k)
                                                  + q[i] * corner_face_sum(fa, l, a, i))
        if guard_k > 0.0:
            for i in range(nb):
                if worst[i] < guard_j:
                    corner_guard_element(d, i, guard_k, guard_j, guard)
                    for l in range(8):  # (F1 + guard) + P/4 faces, as the world's passes
                        for a in range(3):
                            node_contrib[mb + i, l, a] = (
                                (corner_f1(d, s, l, a, i, k) + guard[l, a])
                                + q[i] * corner_face_sum(fa, l, a, i))


@njit(cache=True, parallel=True)
def element_forces(node_positions, element_nodes, pi_coeff, pi_power, chi0, chi1, c0v0, phi0,
                   face_area_vectors, element_volume, element_centroid, element_phi,
                   element_pressure, element_min_jacobian, node_contrib, guard_k=0.0,
                   guard_j=0.0):
    """One pass over elements: geometry, phi, pressure and each corner's force share.

    Writes face areas ``(ne, 6, 3)``, volumes, centres ``(ne, 3)``, phi, pressure,
    the smallest corner Jacobian determinant (for the inversion check; see
    the module docstring) and
    ``node_contrib (ne, 8, 3)``: the F1 + F2 that element m exerts on its local node
    l.  The interaction pressure is ``pi_int = pi_coeff[m] * phi**pi_power``
    (``pi_coeff`` of length 0 means none); a BZ gel storing the catalyst amount
    ``W = v V`` has ``pi_int = chi* v phi = (chi* W / phi0) phi**2``.  ``guard_k``,
    ``guard_j``: the corner guard's stiffness and threshold (docs/model.md, "Corner
    guard"; 0: off).

    The work is :func:`element_range` over chunks of :data:`ELEMENTS_PER_CHUNK` elements.

    Equation: docs/model.md, "Gel geometry", "Pressure", "Forces".
    """
    n_el = element_nodes.shape[0]
    n_chunks = (n_el + ELEMENTS_PER_CHUNK - 1) // ELEMENTS_PER_CHUNK
    for chunk in prange(n_chunks):
        m0 = chunk * ELEMENTS_PER_CHUNK
        element_range(node_positions, element_nodes, m0, min(m0 + ELEMENTS_PER_CHUNK, n_el),
                      pi_coeff, 1.0, pi_power, chi0, chi1, c0v0, phi0, face_area_vectors,
                      element_volume, element_centroid, element_phi, element_pressure,
                      element_min_jacobian, node_contrib, guard_k, guard_j)


@njit(cache=True, inline="always")
def gather_one(node_element_start, node_element, node_element_local, node_contrib, element_phi,
               extra_force, has_extra, with_mobility, lambda0, phi0, out, n):
    """Node n of :func:`gather_node_velocity`.

    Equation: docs/model.md, "Forces", "Mobility and node motion".
    """
    fx = 0.0
    fy = 0.0
    fz = 0.0
    acc = 0.0
    s0 = node_element_start[n]
    s1 = node_element_start[n + 1]
    for s in range(s0, s1):
        m = node_element[s]
        l = node_element_local[s]
        fx += node_contrib[m, l, 0]
        fy += node_contrib[m, l, 1]
        fz += node_contrib[m, l, 2]
        acc += element_phi[m]
    if has_extra:
        fx += extra_force[n, 0]
        fy += extra_force[n, 1]
        fz += extra_force[n, 2]
    mob = 1.0
    if with_mobility:
        mob = mobility(acc / (s1 - s0), lambda0, phi0)
    out[n, 0] = mob * fx
    out[n, 1] = mob * fy
    out[n, 2] = mob * fz


@njit(cache=True, parallel=True)
def gather_node_velocity(node_element_start, node_element, node_element_local, node_contrib,
                         element_phi, extra_force, with_mobility, lambda0, phi0, out):
    """Sum each node's force shares over its elements; times ``M_n`` if ``with_mobility``.

    ``extra_force`` is ``(nn, 3)`` (contact, filaments) or shape ``(0, 3)`` for none.
    With ``with_mobility`` false, ``out`` is the total force ``F1 + F2 + extra``.

    Equation: docs/model.md, "Forces", "Mobility and node motion".
    """
    n_nodes = out.shape[0]
    has_extra = extra_force.shape[0] > 0
    for n in prange(n_nodes):
        gather_one(node_element_start, node_element, node_element_local, node_contrib,
                   element_phi, extra_force, has_extra, with_mobility, lambda0, phi0, out, n)


def mixing_free_energy_density(phi, chi0, chi1):
    """Flory-Huggins density per unit current volume whose osmotic pressure is R 4's.

    ``f(phi) = (1 - phi) ln(1 - phi) + chi0 phi (1 - phi) - chi1 phi^3 / 2``
    satisfies ``phi f' - f = -[phi + ln(1 - phi) + (chi0 + chi1 phi) phi^2]`` (a term
    linear in phi is left out: it adds a constant for a fixed amount of polymer).
    """
    phi = np.asarray(phi, dtype=np.float64)
    return (1.0 - phi) * np.log1p(-phi) + chi0 * phi * (1.0 - phi) - 0.5 * chi1 * phi**3
