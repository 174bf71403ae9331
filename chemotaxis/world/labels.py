"""Which gel holds each solution cell: the world's occupancy labels and their changes.

``labels`` is the flat ``(nx*ny*nz,)`` array of the grid, -1 for a solution cell and
the gel's index for a cell inside a gel.  When the gels move, :func:`relabel` replaces
every gel's old inside-set by its new one and reports, per gel, which of its new cells
were solution before (*covered*: they hand their u to the gel) and which of its old
cells are solution now (*uncovered*: they receive u from the gel).  A cell that passes
straight from one gel to another is neither.  Where two new sets overlap the later
gel's label wins.  :func:`relabel_reference` is the numpy form the tests compare with.
Knows flat cell indices only: nothing about geometry, gels or the grid's fields.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def relabel(labels, old_cells, old_start, new_cells, new_start, covered, uncovered):
    """Update ``labels`` in place from the old to the new inside-sets of every gel.

    Gel g's old cells are ``old_cells[old_start[g]:old_start[g + 1]]``, its new cells
    likewise.  Writes the masks ``covered (len(new_cells),)`` and
    ``uncovered (len(old_cells),)`` and returns the per-gel counts ``(n_covered,
    n_uncovered)``, each ``(n_gels,)``.
    """
    n_gels = new_start.shape[0] - 1
    n_covered = np.zeros(n_gels, dtype=np.int64)
    n_uncovered = np.zeros(n_gels, dtype=np.int64)
    for g in range(n_gels):
        for i in range(new_start[g], new_start[g + 1]):
            covered[i] = labels[new_cells[i]] == -1
            if covered[i]:
                n_covered[g] += 1
    for i in range(old_cells.shape[0]):
        labels[old_cells[i]] = -1
    for g in range(n_gels):
        for i in range(new_start[g], new_start[g + 1]):
            labels[new_cells[i]] = g
    for g in range(n_gels):
        for i in range(old_start[g], old_start[g + 1]):
            uncovered[i] = labels[old_cells[i]] == -1
            if uncovered[i]:
                n_uncovered[g] += 1
    return n_covered, n_uncovered


def relabel_reference(labels, old_sets, new_sets):
    """numpy form of :func:`relabel` on lists of per-gel sets; returns the cell lists."""
    covered = [new[labels[new] == -1] for new in new_sets]
    for old in old_sets:
        labels[old] = -1
    for g, new in enumerate(new_sets):
        labels[new] = g
    uncovered = [old[labels[old] == -1] for old in old_sets]
    return covered, uncovered
