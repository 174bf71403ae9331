"""Marking the grid's cells occupied by a gel or free again."""

from __future__ import annotations

from numba import njit


@njit(cache=True)
def mark_cells(active_flat, occupied, freed):
    """Set ``active_flat[occupied] = 0`` then ``active_flat[freed] = 1`` (flat indices).

    Returns the change in the number of occupied cells (repeated indices count once).
    """
    change = 0
    for i in range(occupied.shape[0]):
        c = occupied[i]
        if active_flat[c] != 0:
            active_flat[c] = 0
            change += 1
    for i in range(freed.shape[0]):
        c = freed[i]
        if active_flat[c] == 0:
            active_flat[c] = 1
            change -= 1
    return change
