"""The arithmetic of an element pass, on blocks of elements laid out for SIMD.

Every mechanics pass (the lone gel's :func:`gels.mechanics.element_forces`, the world's
:func:`chemotaxis.batch.mechanics.batch_mechanics`) works on :data:`BLOCK` elements at a
time.  Their corners are gathered once into a block ``d (8, 3, BLOCK)``: corner ``l``,
axis ``a``, element ``i`` of the block, relative to the element's first node (its
position is kept in ``origin (3, BLOCK)``).  Each formula below is then a loop over the
block's elements with unit stride, which the compiler turns into vector instructions;
measured on the gathered 8^3 square (``studies.bench.checkpoint``): a force-only pass over
2048 elements took about half the time of the element-at-a-time pass it replaced.

Relative coordinates keep the round-off of every formula at the scale of an element
(about 1) rather than of its place in the box (up to about 50 L0).  The arithmetic of each
element is the same in every pass and on every thread count, so a lone gel and the
world give the same bits (tested).

The formulas (docs/model.md, "Gel geometry", "Pressure", "Forces"; :mod:`gels.mechanics`
derives them):

* face ``f`` with local nodes ``(a0, a1, a2, a3)``: ``A_f = (d_a2 - d_a0) x (d_a3 - d_a1) / 2``
  (:func:`faces_and_volume`);
* ``V = (1/3) sum_f A_f . (d_a0 + d_a1 + d_a2 + d_a3) / 4``, the divergence theorem with
  the first node as reference point (:func:`faces_and_volume`);
* F1 on corner ``l``: ``k sum_p (d_p - d_l)`` over its four partners ``p`` (the nodes that
  differ from ``l`` in two or three lattice offsets).  With ``S = sum of all eight d``,
  the partners' sum is ``S - d_l - d_{l^1} - d_{l^2} - d_{l^4}``, so
  ``F1_l = k (S - 5 d_l - d_{l^1} - d_{l^2} - d_{l^4})`` (:func:`corner_f1`), 5 operations
  per corner and axis (besides the sum ``S``, which the eight corners share) instead of 8;
* the face sum of corner ``l``, which the pressure multiplies: the three faces
  ``0 + a``, ``2 + b``, ``4 + c`` at ``l = a + 2b + 4c`` (:func:`corner_face_sum`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from gels.mesh import FACE_NODES, NODE_FACES

#: elements per block: a multiple of the vector width (4 doubles), small enough that a
#: block's corners, faces and forces (about 20 kB) stay in the first-level cache
BLOCK = 16

_FACE_NODES = FACE_NODES
_NODE_FACES = NODE_FACES


@njit(cache=True, inline="always")
def block_scratch():
    """The work arrays of one block: ``(d, origin, fa, vol, s, q, worst, bad)``, the shapes
    the functions below take (``q`` for ``P / 4`` per element)."""
    return (np.empty((8, 3, BLOCK)), np.empty((3, BLOCK)), np.empty((6, 3, BLOCK)),
            np.empty(BLOCK), np.empty((3, BLOCK)), np.empty(BLOCK), np.empty(BLOCK),
            np.empty(BLOCK))


@njit(cache=True, inline="always")
def block_geometry(node_positions, element_nodes, m0, nb, d, origin, fa, vol, s):
    """The geometry every pass needs of elements ``m0 .. m0 + nb - 1``: their relative
    corners (:func:`load_block`), faces and volumes (:func:`faces_and_volume`) and corner
    sums (:func:`corner_sums`)."""
    load_block(node_positions, element_nodes, m0, nb, d, origin)
    faces_and_volume(d, fa, vol, nb)
    corner_sums(d, s, nb)


@njit(cache=True, inline="always")
def load_block(node_positions, element_nodes, m0, nb, d, origin):
    """Corners of elements ``m0 .. m0 + nb - 1`` into ``d``, relative to each element's
    first node, whose position goes to ``origin``."""
    for i in range(nb):
        n = element_nodes[m0 + i, 0]
        for a in range(3):
            origin[a, i] = node_positions[n, a]
            d[0, a, i] = 0.0
    for l in range(1, 8):
        for i in range(nb):
            n = element_nodes[m0 + i, l]
            for a in range(3):
                d[l, a, i] = node_positions[n, a] - origin[a, i]


@njit(cache=True, inline="always")
def faces_and_volume(d, fa, vol, nb):
    """The outward face area vectors ``fa (6, 3, BLOCK)`` and volumes ``vol (BLOCK,)`` of
    the block ``d`` (module docstring).

    Equation: docs/model.md, "Gel geometry".
    """
    fn = _FACE_NODES
    for i in range(nb):
        vol[i] = 0.0
    for f in range(6):
        a0 = fn[f, 0]
        a1 = fn[f, 1]
        a2 = fn[f, 2]
        a3 = fn[f, 3]
        for i in range(nb):
            d1x = d[a2, 0, i] - d[a0, 0, i]
            d1y = d[a2, 1, i] - d[a0, 1, i]
            d1z = d[a2, 2, i] - d[a0, 2, i]
            d2x = d[a3, 0, i] - d[a1, 0, i]
            d2y = d[a3, 1, i] - d[a1, 1, i]
            d2z = d[a3, 2, i] - d[a1, 2, i]
            ax = 0.5 * (d1y * d2z - d1z * d2y)
            ay = 0.5 * (d1z * d2x - d1x * d2z)
            az = 0.5 * (d1x * d2y - d1y * d2x)
            fa[f, 0, i] = ax
            fa[f, 1, i] = ay
            fa[f, 2, i] = az
            cx = 0.25 * (d[a0, 0, i] + d[a1, 0, i] + d[a2, 0, i] + d[a3, 0, i])
            cy = 0.25 * (d[a0, 1, i] + d[a1, 1, i] + d[a2, 1, i] + d[a3, 1, i])
            cz = 0.25 * (d[a0, 2, i] + d[a1, 2, i] + d[a2, 2, i] + d[a3, 2, i])
            vol[i] += ax * cx + ay * cy + az * cz
    for i in range(nb):
        vol[i] = vol[i] / 3.0


@njit(cache=True, inline="always")
def corner_sums(d, s, nb):
    """``s (3, BLOCK)``: the sum of each element's eight relative corners."""
    for a in range(3):
        for i in range(nb):
            s[a, i] = (d[1, a, i] + d[2, a, i] + d[3, a, i] + d[4, a, i] + d[5, a, i]
                       + d[6, a, i] + d[7, a, i])


@njit(cache=True, inline="always")
def corner_f1(d, s, l, a, i, k):
    """Axis ``a`` of the F1 share of element ``i``'s corner ``l``:
    ``k (S - 5 d_l - d_{l^1} - d_{l^2} - d_{l^4})`` (module docstring, ``k = c0v0 / 12``).

    Equation: docs/model.md, "Forces".
    """
    return k * (s[a, i] - 5.0 * d[l, a, i] - d[l ^ 1, a, i] - d[l ^ 2, a, i] - d[l ^ 4, a, i])


@njit(cache=True, inline="always")
def corner_face_sum(fa, l, a, i):
    """Axis ``a`` of the sum of the three faces of element ``i`` at its corner ``l``,
    which ``P / 4`` multiplies into the F2 share.

    Equation: docs/model.md, "Forces".
    """
    return fa[_NODE_FACES[l, 0], a, i] + fa[_NODE_FACES[l, 1], a, i] + fa[_NODE_FACES[l, 2], a, i]


@njit(cache=True, inline="always")
def store_centroids(origin, s, nb, m0, element_centroid):
    """The element centres, ``origin + S / 8``, into rows ``m0 ..`` of ``element_centroid``."""
    for i in range(nb):
        for a in range(3):
            element_centroid[m0 + i, a] = origin[a, i] + s[a, i] / 8.0


@njit(cache=True, inline="always")
def min_corner_jacobians(d, nb, worst, bad):
    """``worst (BLOCK,)``: each element's smallest corner Jacobian (the triple product of
    the +x, +y, +z edges through a corner), the inversion check's number; NaN when any
    of them is not finite.  ``bad (BLOCK,)`` is scratch: ``det - det`` summed, 0 unless a
    Jacobian is NaN or infinite, so that the minimum is a select the compiler vectorises."""
    for i in range(nb):
        worst[i] = np.inf
        bad[i] = 0.0
    for l in range(8):
        a0 = l & 6
        b0 = l & 5
        c0 = l & 3
        for i in range(nb):
            exx = d[a0 | 1, 0, i] - d[a0, 0, i]
            exy = d[a0 | 1, 1, i] - d[a0, 1, i]
            exz = d[a0 | 1, 2, i] - d[a0, 2, i]
            eyx = d[b0 | 2, 0, i] - d[b0, 0, i]
            eyy = d[b0 | 2, 1, i] - d[b0, 1, i]
            eyz = d[b0 | 2, 2, i] - d[b0, 2, i]
            ezx = d[c0 | 4, 0, i] - d[c0, 0, i]
            ezy = d[c0 | 4, 1, i] - d[c0, 1, i]
            ezz = d[c0 | 4, 2, i] - d[c0, 2, i]
            det = (exx * (eyy * ezz - eyz * ezy) - exy * (eyx * ezz - eyz * ezx)
                   + exz * (eyx * ezy - eyy * ezx))
            w = worst[i]
            worst[i] = det if det < w else w
            bad[i] += det - det
    for i in range(nb):
        if bad[i] != 0.0:
            worst[i] = np.nan


@njit(cache=True)
def corner_guard_element(d, i, kappa, j_min, out):
    """The corner guard's force on the eight corners of block element ``i`` into
    ``out (8, 3)`` (overwritten): for every corner ``l`` whose Jacobian
    ``J_l = e_x . (e_y x e_z)`` (the +x, +y, +z edges through it, as
    :func:`min_corner_jacobians`) is below ``j_min``, ``kappa (j_min - J_l) dJ_l/dr``.
    It is minus the gradient of ``(kappa / 2) sum_l max(0, j_min - J_l)^2``, and with
    ``dJ/de_x = e_y x e_z`` (and cyclically) each edge's term goes to its two ends with
    opposite signs, so the forces sum to zero.

    Equation: docs/model.md, "Corner guard".
    """
    e = np.empty((3, 3))      # the corner's edges e_x, e_y, e_z
    g = np.empty((3, 3))      # dJ/de of each edge
    ends = np.empty((3, 2), dtype=np.int64)
    for l in range(8):
        for a in range(3):
            out[l, a] = 0.0
    for l in range(8):
        for k in range(3):    # edge k runs from the corner with bit k clear to the one set
            lo = l & (7 ^ (1 << k))
            ends[k, 0] = lo | (1 << k)
            ends[k, 1] = lo
            for a in range(3):
                e[k, a] = d[lo | (1 << k), a, i] - d[lo, a, i]
        for k in range(3):
            p, q = (k + 1) % 3, (k + 2) % 3
            g[k, 0] = e[p, 1] * e[q, 2] - e[p, 2] * e[q, 1]
            g[k, 1] = e[p, 2] * e[q, 0] - e[p, 0] * e[q, 2]
            g[k, 2] = e[p, 0] * e[q, 1] - e[p, 1] * e[q, 0]
        jac = e[0, 0] * g[0, 0] + e[0, 1] * g[0, 1] + e[0, 2] * g[0, 2]
        if not jac < j_min:
            continue
        c = kappa * (j_min - jac)
        for k in range(3):
            for a in range(3):
                out[ends[k, 0], a] += c * g[k, a]
                out[ends[k, 1], a] -= c * g[k, a]
