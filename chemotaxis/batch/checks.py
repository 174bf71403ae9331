"""The stacked yes/no state check and amount sum of a world's gels.

:func:`batch_state_ok` answers the world's stop checks for every gel in one compiled
pass (:meth:`chemotaxis.world.World.check` runs the detailed Python checks only when it
fails); :func:`gel_amounts` is the gels' total U, summed gel by gel as a lone gel's is.
"""

from __future__ import annotations

from numba import njit

from chemotaxis.batch.state_checks import mechanics_ok
from gels.bz_reaction import amounts_state_ok


@njit(cache=True)
def gel_amounts(amount, element_start):
    """``sum(U_g.sum() for g in gels)``: per-gel sums added in gel order."""
    total = 0.0
    for g in range(element_start.shape[0] - 1):
        total += amount[element_start[g]:element_start[g + 1]].sum()
    return total


@njit(cache=True)
def batch_state_ok(node_positions, element_min_jacobian, element_phi, U, W, element_volume,
                   element_start, q):
    """True when every gel passes :func:`chemotaxis.batch.state_checks.mechanics_ok` and its
    chemistry's :func:`gels.bz_reaction.amounts_state_ok` (``q`` per gel)."""
    if not mechanics_ok(node_positions, element_min_jacobian, element_phi):
        return False
    for g in range(element_start.shape[0] - 1):
        s, e = element_start[g], element_start[g + 1]
        if not amounts_state_ok(U[s:e], W[s:e], element_volume[s:e], element_phi[s:e], q[g]):
            return False
    return True
