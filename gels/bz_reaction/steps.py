"""The BZ reaction's explicit steps on concentrations and amounts: explicit Euler (the
papers' scheme) and ROS2 (a 2-stage L-stable linearly implicit W-method, one 2x2 solve
per stage, with a positivity fallback), one element (:func:`react_element`, which every
gel's reaction goes through: :func:`reaction_on_amounts` for a lone gel,
:func:`chemotaxis.batch.batch_chemistry` for a world) or arrays in place
(:func:`explicit_euler_reaction`, :func:`rosenbrock_reaction`), and the schemes by name.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from gel_errors import ParameterError
from gels.bz_reaction.rates import bz_rates_one, check_light

#: gamma of ROS2 (Verwer, Spee, Blom, Hundsdorfer, SIAM J. Sci. Comput. 20, 1999):
#: 1 + 1/sqrt(2) makes the scheme L-stable.
ROS2_GAMMA = 1.0 + 1.0 / math.sqrt(2.0)

#: deepest halving level of the positivity fallback (dt / 2**20 ~ dt * 1e-6).
FALLBACK_MAX_LEVEL = 20


@njit(cache=True, error_model="numpy")
def _ros2_1(u, v, a, light, h, eps, q, f):
    """One plain ROS2 step of one element (see rosenbrock_step_reference).

    Same formulas as the reference, arranged for speed: one reciprocal of
    u + q a^2 shared by F and J, one of the 2x2 determinant shared by both
    stages (3 divisions per step instead of 8).  Returns (u1, v1, u_stage).

    Equation: docs/model.md, "BZ reaction".
    """
    a2 = a * a
    qa2 = q * a2
    inv_s = 1.0 / (u + qa2)
    ratio = (u - qa2) * inv_s
    drive = a * (f * v + light)
    r_u = a2 * u - u * u - drive * ratio
    r_v = eps * (a2 * u - a * v)
    j_uu = a2 - 2.0 * u - drive * 2.0 * qa2 * inv_s * inv_s
    j_uv = -a * f * ratio
    g = ROS2_GAMMA * h
    m_uu = 1.0 - g * j_uu
    m_uv = -g * j_uv
    m_vu = -g * eps * a2
    m_vv = 1.0 + g * eps * a
    inv_det = 1.0 / (m_uu * m_vv - m_uv * m_vu)
    k1_u = (m_vv * r_u - m_uv * r_v) * inv_det
    k1_v = (m_uu * r_v - m_vu * r_u) * inv_det
    u_stage = u + h * k1_u
    r_u, r_v = bz_rates_one(u_stage, v + h * k1_v, a, light, eps, q, f)
    b_u = r_u - 2.0 * k1_u
    b_v = r_v - 2.0 * k1_v
    k2_u = (m_vv * b_u - m_uv * b_v) * inv_det
    k2_v = (m_uu * b_v - m_vu * b_u) * inv_det
    return (u + h * (1.5 * k1_u + 0.5 * k2_u), v + h * (1.5 * k1_v + 0.5 * k2_v),
            u_stage)


@njit(cache=True, error_model="numpy")
def _step_is_safe(u0, u1, v1, qa2):
    """Positivity criterion of the fallback.

    The exact solution never enters u <= q a^2 from above: F(q a^2, v) =
    q a^4 (1 - q) > 0 for any v and Phi, so {u > q a^2} is forward invariant.
    A step that lands at or below q a^2 from above has therefore overshot the
    stiff layer (it is a discretisation artefact, and it is what precedes a
    crossing of -q a^2 where the rational term changes sign).  From below
    q a^2 (after transport or at start) F > 0 while u > -q a^2 and f v + Phi >= 0,
    so an accepted step must not decrease u.  The same test is applied to the
    internal stage u_n + h k1: a stage below -q a^2 flips the sign of the
    rational term and can throw u up to the oxidised branch (u ~ 1) in one
    step, which the final value alone does not reveal (seen at dt = 0.04 at the
    fall into the reduced phase, a premature spike).  No margin above q a^2: on the
    limit cycle u comes within about 1e-3 q a^2 of the layer, so any margin would sub-step every reduced-phase step.
    """
    if not (math.isfinite(u1) and math.isfinite(v1)):
        return False
    if u1 > qa2:
        return True
    return u1 >= u0


@njit(cache=True, error_model="numpy")
def _ros2_safe_1(u, v, a, light, dt, eps, q, f):
    """ROS2 step of one element with the positivity fallback.

    Tries the full dt; while a (sub)step is not safe it halves it (recursive
    bisection done iteratively: after a right half completes, the parent
    interval is complete and the next attempt is at the parent's level).
    Returns (u, v, n_substeps); n_substeps == 1 means no fallback.  If a
    step is still unsafe at FALLBACK_MAX_LEVEL (or the input is not finite)
    it is accepted as is and the caller's stability check reports it.

    Equation: docs/model.md, "BZ reaction".
    """
    qa2 = q * a * a
    if not (math.isfinite(u) and math.isfinite(v)):
        u1, v1, u_stage = _ros2_1(u, v, a, light, dt, eps, q, f)
        return u1, v1, 1
    u1, v1, u_stage = _ros2_1(u, v, a, light, dt, eps, q, f)
    if _step_is_safe(u, u1, v1, qa2) and _step_is_safe(u, u_stage, v1, qa2):
        return u1, v1, 1
    max_level = FALLBACK_MAX_LEVEL
    full = np.int64(1) << max_level     # dt in units of dt / 2**max_level
    pos = np.int64(0)
    level = 1
    n_sub = 0
    while pos < full:
        h = dt / (np.int64(1) << level)
        u1, v1, u_stage = _ros2_1(u, v, a, light, h, eps, q, f)
        safe = _step_is_safe(u, u1, v1, qa2) and _step_is_safe(u, u_stage, v1, qa2)
        if not safe and level < max_level:
            level += 1
            continue
        u = u1
        v = v1
        n_sub += 1
        if not (math.isfinite(u) and math.isfinite(v)):
            return u, v, n_sub      # give up: the check kernel reports it
        pos += np.int64(1) << (max_level - level)
        # climb while the interval just finished was a right child
        while level > 1 and pos % (np.int64(1) << (max_level - level + 1)) == 0:
            level -= 1
    return u, v, n_sub


#: Newton iterations of an implicit stage stop at this relative step (or at
#: IMPLICIT_MAX_ITER, which leaves the last iterate and counts the element)


@njit(cache=True, error_model="numpy")
def explicit_euler_reaction(u, v, phi, light, dt, eps, q, f):
    """Explicit Euler reaction step, in place (docs/model.md, "BZ reaction").

    u, v, phi: float64 (n,); light: float64 (n,) or (0,) for a dark gel.
    Stable for dt below :func:`reaction_dt_limit` (about 2e-3 to 4.5e-3 on the
    limit cycle).  Returns 0 (no fallback), for symmetry with the Rosenbrock step.
    """
    n = u.shape[0]
    check_light(n, light)
    if light.shape[0] == 0:
        for i in range(n):
            ru, rv = bz_rates_one(u[i], v[i], 1.0 - phi[i], 0.0, eps, q, f)
            u[i] += dt * ru
            v[i] += dt * rv
    else:
        for i in range(n):
            ru, rv = bz_rates_one(u[i], v[i], 1.0 - phi[i], light[i], eps, q, f)
            u[i] += dt * ru
            v[i] += dt * rv
    return 0


@njit(cache=True, error_model="numpy")
def rosenbrock_reaction(u, v, phi, light, dt, eps, q, f):
    """ROS2 reaction step with positivity fallback, in place.

    u, v, phi: float64 (n,); light: float64 (n,) or (0,) for a dark gel.
    Per element: one 2x2 solve per stage of (I - gamma dt J) k = R, gamma =
    1 + 1/sqrt(2) (L-stable, second order for any J).  Elements whose step would
    take u to or below q a^2 are re-done with recursively halved sub-steps.
    Returns the number of elements that needed fallback sub-steps.

    Equation: docs/model.md, "BZ reaction".
    """
    n = u.shape[0]
    check_light(n, light)
    n_fallback = 0
    if light.shape[0] == 0:
        for i in range(n):
            u1, v1, ns = _ros2_safe_1(u[i], v[i], 1.0 - phi[i], 0.0, dt, eps, q, f)
            u[i] = u1
            v[i] = v1
            if ns > 1:
                n_fallback += 1
    else:
        for i in range(n):
            u1, v1, ns = _ros2_safe_1(u[i], v[i], 1.0 - phi[i], light[i], dt, eps, q, f)
            u[i] = u1
            v[i] = v1
            if ns > 1:
                n_fallback += 1
    return n_fallback


@njit(cache=True, parallel=True, error_model="numpy")
def reaction_on_amounts(amount_u, amount_v, element_volume, phi, light, dt, eps, q, f,
                        scheme_id):
    """One reaction step on the amounts ``U = u V``, ``W = v V`` at fixed volume, in place.

    Per element: ``u = U / V``, ``v = W / V``, the step of the scheme
    (``scheme_id`` 0 explicit Euler, 1 ROS2 with the positivity fallback, as in
    :func:`explicit_euler_reaction` and :func:`rosenbrock_reaction`), then
    ``U = u V``, ``W = v V``: the operations of the separate divisions, kernel and
    products, fused, so the result is the same to the last bit (tested).  ``light`` as
    for the other kernels.  Returns the number of elements that needed fallback sub-steps.

    Equation: docs/model.md, "BZ reaction".
    """
    n = amount_u.shape[0]
    check_light(n, light)
    dark = light.shape[0] == 0
    n_fallback = 0
    for i in prange(n):
        n_fallback += react_element(amount_u, amount_v, element_volume, phi,
                                    0.0 if dark else light[i], i, dt, eps, q, f, scheme_id)
    return n_fallback


@njit(cache=True, inline="always", error_model="numpy")
def react_element(amount_u, amount_v, element_volume, phi, light, i, dt, eps, q, f, scheme_id):
    """The reaction step (R 10-13, docs/model.md "BZ reaction") of element i, in place on
    its amounts ``U = u V``, ``W = v V`` at fixed volume; ``light`` is its Phi.

    Every caller steps the reaction through this function: :func:`reaction_on_amounts`
    (one gel) and :func:`chemotaxis.batch.batch_chemistry` (all gels of a world).
    Returns 1 when the element needed fallback sub-steps, else 0.
    """
    vol = element_volume[i]
    u = amount_u[i] / vol
    v = amount_v[i] / vol
    fell_back = 0
    if scheme_id == 0:
        ru, rv = bz_rates_one(u, v, 1.0 - phi[i], light, eps, q, f)
        u += dt * ru
        v += dt * rv
    else:
        u, v, ns = _ros2_safe_1(u, v, 1.0 - phi[i], light, dt, eps, q, f)
        if ns > 1:
            fell_back = 1
    amount_u[i] = u * vol
    amount_v[i] = v * vol
    return fell_back


#: integrators selectable by name (issue 3); each has the signature
#: ``kernel(u, v, phi, light, dt, eps, q, f) -> n_fallback_elements``.
REACTION_SCHEMES = {
    "explicit_euler": explicit_euler_reaction,
    "rosenbrock": rosenbrock_reaction,
}
#: the ``scheme_id`` of each scheme name in :func:`react_element`
SCHEME_IDS = {"explicit_euler": 0, "rosenbrock": 1}


def scheme_id(name: str) -> int:
    """The ``scheme_id`` of :func:`reaction_on_amounts` for a scheme name."""
    if name not in SCHEME_IDS:
        raise ParameterError("reaction_scheme", name, "one of " + ", ".join(SCHEME_IDS))
    return SCHEME_IDS[name]


def reaction_scheme(name: str):
    """The in-place reaction kernel called ``name`` ("explicit_euler" or "rosenbrock")."""
    if name not in REACTION_SCHEMES:
        raise ParameterError("reaction_scheme", name, "one of " + ", ".join(REACTION_SCHEMES))
    return REACTION_SCHEMES[name]
