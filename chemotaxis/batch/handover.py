"""The stacked hand-over of u between grid cells and gels, when the occupancy changes.

docs/model.md, "Occupancy and hand-over"; the numpy form is
:func:`chemotaxis.reference.handover_reference`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from chemotaxis.occupancy import nearest_element


@njit(cache=True)
def batch_handover(element_start, U, element_volume, element_phi, element_centroid,
                   new_cells, new_start, covered, old_cells, old_start, uncovered, u_flat, h,
                   ny, nz, cell_volume):
    """The world's hand-over of u between grid cells and gels, for every gel.

    Per gel, in gel order: each covered cell (``new_cells`` where ``covered``) gives its
    amount ``u h^3`` to the nearest element and is emptied; then each uncovered cell
    (``old_cells`` where ``uncovered``) receives from its nearest element
    ``min(ut h^3, U / (2 k))`` (at least 0; ``k`` the uncovered cells that element
    serves), all amounts taken from the U after the covered cells' gifts
    (docs/model.md, "Occupancy and hand-over"; the numpy oracle is
    :func:`chemotaxis.reference.handover_reference`).
    """
    for g in range(element_start.shape[0] - 1):
        e0 = element_start[g]
        e1 = element_start[g + 1]
        for i in range(new_start[g], new_start[g + 1]):
            if covered[i]:
                c = new_cells[i]
                ci, rem = divmod(c, ny * nz)
                cj, ck = divmod(rem, nz)
                m = nearest_element(element_centroid, e0, e1, (ci + 0.5) * h,
                                    (cj + 0.5) * h, (ck + 0.5) * h)
                U[m] += u_flat[c] * cell_volume
                u_flat[c] = 0.0
        a = old_start[g]
        b = old_start[g + 1]
        n_un = 0
        for i in range(a, b):
            if uncovered[i]:
                n_un += 1
        if n_un == 0:
            continue
        elem = np.empty(n_un, dtype=np.int64)
        cells = np.empty(n_un, dtype=np.int64)
        counts = np.zeros(e1 - e0, dtype=np.int64)
        j = 0
        for i in range(a, b):
            if uncovered[i]:
                c = old_cells[i]
                ci, rem = divmod(c, ny * nz)
                cj, ck = divmod(rem, nz)
                m = nearest_element(element_centroid, e0, e1, (ci + 0.5) * h,
                                    (cj + 0.5) * h, (ck + 0.5) * h)
                elem[j] = m
                cells[j] = c
                counts[m - e0] += 1
                j += 1
        amount = np.empty(n_un)
        for j in range(n_un):
            m = elem[j]
            ut = U[m] / (element_volume[m] * (1.0 - element_phi[m]))
            amount[j] = max(min(ut * cell_volume, 0.5 * U[m] / counts[m - e0]), 0.0)
        for j in range(n_un):
            U[elem[j]] -= amount[j]
            u_flat[cells[j]] = amount[j] / cell_volume
