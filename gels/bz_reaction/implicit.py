"""The BZ reaction's implicit stage: Newton's solve of ``y - c R(y) = b`` for one element
(the implicit stages of the world's coupled step, docs/model.md "Coupled step")."""

from __future__ import annotations

import math

from numba import njit

IMPLICIT_TOL = 1e-12
IMPLICIT_MAX_ITER = 40


@njit(cache=True, error_model="numpy")
def implicit_stage_1(b_u, b_v, a, light, c, eps, q, f):
    """Solve ``y - c R(y) = b`` for one element, ``y = (u, v)``, ``R`` the Oregonator
    rates (:func:`~gels.bz_reaction.rates.bz_rates_one`) and ``c > 0`` (``gamma dt`` of an
    implicit stage of the coupled step, :func:`chemotaxis.batch.batch_implicit_reaction`).

    Newton's method from ``y = b`` with the analytic Jacobian
    (:func:`~gels.bz_reaction.rates.bz_jacobian`).  ``R_u`` grows without bound as ``u``
    falls to ``-q a^2`` from above while the left side's ``u`` falls, so a root with
    ``u > -q a^2`` exists for any ``b``; an iterate that would cross ``-q a^2`` goes
    halfway there instead.  Returns ``(u, v, iterations)``, iterations
    ``IMPLICIT_MAX_ITER + 1`` when it did not converge.

    Equation: docs/model.md, "Coupled step".
    """
    a2 = a * a
    qa2 = q * a2
    u = b_u
    v = b_v
    if u <= -qa2:
        u = 0.0  # above the pole
    for it in range(1, IMPLICIT_MAX_ITER + 1):
        inv_s = 1.0 / (u + qa2)
        ratio = (u - qa2) * inv_s
        drive = a * (f * v + light)
        r_u = a2 * u - u * u - drive * ratio
        r_v = eps * (a2 * u - a * v)
        g_u = u - c * r_u - b_u
        g_v = v - c * r_v - b_v
        m_uu = 1.0 - c * (a2 - 2.0 * u - drive * 2.0 * qa2 * inv_s * inv_s)
        m_uv = c * a * f * ratio
        m_vu = -c * eps * a2
        m_vv = 1.0 + c * eps * a
        inv_det = 1.0 / (m_uu * m_vv - m_uv * m_vu)
        du = -(m_vv * g_u - m_uv * g_v) * inv_det
        dv = -(m_uu * g_v - m_vu * g_u) * inv_det
        if not (math.isfinite(du) and math.isfinite(dv)):
            return u, v, IMPLICIT_MAX_ITER + 1
        if u + du <= -qa2:
            du = -0.5 * (u + qa2)
        u += du
        v += dv
        if abs(du) <= IMPLICIT_TOL * (abs(u) + qa2) and abs(dv) <= IMPLICIT_TOL * (abs(v) + qa2):
            return u, v, it
    return u, v, IMPLICIT_MAX_ITER + 1
