"""Compiled yes/no forms of the world's stop checks (docs/model.md, "Time-step limits and checks").

Each kernel answers "would the Python check raise?" in one pass over plain arrays, so
that a state that passes (nearly every step) costs no Python-level work.  A state
that fails is handed to the Python checks (:func:`gels.checks.check_mechanics`, the
chemistry's ``check``, :func:`chemotaxis.contact.geometry.check_no_overlap`), which raise the
detailed error; the kernels never decide what the error says.

* :func:`mechanics_ok`: finite nodes, every corner Jacobian > 0, 0 < phi < 1;
* :func:`all_finite`: a flat array holds no NaN or infinity;
* :func:`overlap_free`: no node outside the box (beyond ``tolerance``) and no node of
  one gel strictly inside another's closed surface, for all gels at once (their
  nodes stacked, triangles in each gel's own node numbering).

NaN fails every comparison, so it fails each kernel as it fails the Python check.  The chemistry's own yes/no form is its
``state_ok`` method (BZ: :func:`gels.bz_reaction.amounts_state_ok`).
The tests compare each kernel with its Python check on passing and failing states.
Knows arrays only: nothing about gels, chemistries or grids as objects.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from chemotaxis.contact.geometry import near_gel_pairs, ray_winding_binned


@njit(cache=True)
def mechanics_ok(node_positions, element_min_jacobian, element_phi):
    """True when :func:`gels.checks.check_mechanics` would pass."""
    for n in range(node_positions.shape[0]):
        for ax in range(3):
            if not math.isfinite(node_positions[n, ax]):
                return False
    for m in range(element_phi.shape[0]):
        if not element_min_jacobian[m] > 0.0:
            return False
        p = element_phi[m]
        if not (p > 0.0 and p < 1.0):
            return False
    return True


@njit(cache=True)
def all_finite(values):
    """True when the flat array ``values`` holds no NaN or infinity."""
    for i in range(values.shape[0]):
        if not math.isfinite(values[i]):
            return False
    return True


@njit(cache=True)
def overlap_free(positions, node_start, triangles, triangle_start, lx, ly, lz, tolerance):
    """True when :func:`chemotaxis.contact.geometry.check_no_overlap` would pass.

    ``positions (N, 3)``: the nodes of all gels stacked, gel g in rows
    ``node_start[g]:node_start[g + 1]``; ``triangles (T, 3)``: the closed surfaces
    stacked the same way with ``triangle_start``, each in its gel's own node numbering.
    """
    n_gels = node_start.shape[0] - 1
    hi = np.array([lx, ly, lz])
    boxes = np.empty((n_gels, 6))
    for g in range(n_gels):
        for ax in range(3):
            boxes[g, ax] = np.inf
            boxes[g, 3 + ax] = -np.inf
        for n in range(node_start[g], node_start[g + 1]):
            for ax in range(3):
                x = positions[n, ax]
                if not math.isfinite(x):
                    return False
                if x < -tolerance or x > hi[ax] + tolerance:
                    return False
                if x < boxes[g, ax]:
                    boxes[g, ax] = x
                if x > boxes[g, 3 + ax]:
                    boxes[g, 3 + ax] = x
    near, _ = near_gel_pairs(boxes, 0.0)  # a cell list: linear in the gels
    for q in range(2 * near.shape[0]):
        a = near[q // 2, q % 2]
        b = near[q // 2, 1 - q % 2]
        apart = False
        for ax in range(3):
            if boxes[a, ax] >= boxes[b, 3 + ax] or boxes[b, ax] >= boxes[a, 3 + ax]:
                apart = True
        if apart:
            continue
        pa = positions[node_start[a]:node_start[a + 1]]
        pb = positions[node_start[b]:node_start[b + 1]]
        count = 0
        inside = np.empty(pa.shape[0], dtype=np.int64)
        for n in range(pa.shape[0]):
            within = True
            for ax in range(3):
                if not (pa[n, ax] > boxes[b, ax] and pa[n, ax] < boxes[b, 3 + ax]):
                    within = False
            if within:
                inside[count] = n
                count += 1
        if count == 0:
            continue
        wind = np.empty(count, dtype=np.int64)
        ray_winding_binned(inside[:count], pa, pb,
                           triangles[triangle_start[b]:triangle_start[b + 1]], wind)
        for i in range(count):
            if wind[i] != 0:
                return False
    return True
