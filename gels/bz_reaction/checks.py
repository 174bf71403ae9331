"""The BZ reaction's stability check: non-finite u or v, or u <= -q a^2 (below it the
rational term of F changes sign and the run explodes)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from gel_errors import StabilityError


@njit(cache=True, error_model="numpy")
def first_bad_element(u, v, phi, q):
    """Index of the first element with non-finite u or v, or u <= -q (1-phi)^2; -1 if none.

    u, v, phi: float64 (n,).  Below -q a^2 the rational term of F changes sign
    and the run explodes.
    """
    for i in range(u.shape[0]):
        ui = u[i]
        if not (math.isfinite(ui) and math.isfinite(v[i])):
            return i
        a = 1.0 - phi[i]
        if ui <= -q * a * a:
            return i
    return -1


@njit(cache=True, error_model="numpy")
def amounts_state_ok(amount_u, amount_v, element_volume, element_phi, q):
    """True when :func:`check_reaction_state` would pass on ``u = U/V``, ``v = W/V``.

    One pass over the amounts (no temporaries); the yes/no form of the check for
    the world's every-step checks.  NaN fails, as in the check.
    """
    for m in range(amount_u.shape[0]):
        u = amount_u[m] / element_volume[m]
        v = amount_v[m] / element_volume[m]
        if not (math.isfinite(u) and math.isfinite(v)):
            return False
        a = 1.0 - element_phi[m]
        if u <= -q * a * a:
            return False
    return True


def check_reaction_state(u, v, phi, q, *, step=None, time=None, gel=None):
    """Raise :class:`StabilityError` if any element is non-finite or has u <= -q a^2.

    The check name is ``"non_finite"`` or ``"u_below_minus_q_a2"``; the error
    carries the element index (and gel, step, time when given), the value and
    the limit.
    """
    i = int(first_bad_element(u, v, np.ascontiguousarray(phi, dtype=np.float64), float(q)))
    if i < 0:
        return
    where = f"element {i}" if gel is None else f"gel {gel} element {i}"
    ui, vi, phii = float(u[i]), float(v[i]), float(phi[i])
    if not (math.isfinite(ui) and math.isfinite(vi)):
        raise StabilityError("non_finite", where=where, step=step, time=time,
                             value=f"u = {ui!r}, v = {vi!r}", limit="finite",
                             hint="reduce dt or use the rosenbrock reaction scheme")
    limit = -q * (1.0 - phii) ** 2
    raise StabilityError("u_below_minus_q_a2", where=where, step=step, time=time,
                         value=f"u = {ui:.6g}", limit=f"u > -q (1-phi)^2 = {limit:.6g}",
                         hint="reduce dt below the reaction limit or use the rosenbrock scheme")
