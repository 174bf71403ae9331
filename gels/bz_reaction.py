"""BZ reaction (Oregonator inside a gel) per element: rates, steppers, checks.

Implements the local chemistry of docs/model.md ("BZ reaction", review eqs. R 10-13) with
a = 1 - phi and Q = q a^2::

    F(u, v) = a^2 u - u^2 - a (f v + Phi) (u - Q) / (u + Q)
    G(u, v) = a^2 u - a v
    du/dt = F,   dv/dt = eps G          (reaction part only)

and the reaction half of the time stepping:

* the analytic Jacobian :func:`bz_jacobian` (numpy; the numpy references of the steps
  are in :mod:`gels.reference`);
* numba kernels: the rates of one element :func:`bz_rates_one`, its step on the amounts
  :func:`react_element` (every gel's reaction goes through it:
  :func:`reaction_on_amounts` for a lone gel, :func:`chemotaxis.batch.batch_chemistry`
  for a world), and the in-place steps on concentrations for the 0-D driver
  :func:`explicit_euler_reaction` (the papers' scheme) and :func:`rosenbrock_reaction`
  (ROS2, a 2-stage L-stable linearly implicit W-method, one 2x2 solve per stage, with a
  positivity fallback);
* the stability check :func:`first_bad_element` / :func:`check_reaction_state`
  (u <= -q a^2, non-finite u or v) and the time-step estimate
  :func:`reaction_dt_limit`.

Light: every kernel takes ``light`` as a float64 array, either one value per
element or of length 0 for a gel in the dark; the kernels branch once, outside
the element loop, so a dark gel pays nothing for the light term.

Numba flags: ``cache=True`` and ``error_model="numpy"`` (a division by zero
gives inf/NaN, which the check reports, instead of raising from deep inside a
kernel; it also lets LLVM vectorise the Euler loop).  No ``fastmath``: it would
remove the NaN checks.  Measured cost (2-core box, serial): explicit Euler
about 1-3 ns per element-step, ROS2 about 18-20 ns (two rate evaluations,
three divisions, not vectorised).

Array conventions: ``u``, ``v``, ``phi`` (and ``light`` when lit) are 1-D
C-contiguous float64 arrays of shape (n_elements,).  ``u`` and ``v`` are the
concentrations per unit total volume.

This module knows nothing about the mesh, transport, mechanics or scenes: the
caller hands it the per-element state and does the operator splitting.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from gels.bz_params import BZParams
from gel_errors import ParameterError, StabilityError

#: gamma of ROS2 (Verwer, Spee, Blom, Hundsdorfer, SIAM J. Sci. Comput. 20, 1999):
#: 1 + 1/sqrt(2) makes the scheme L-stable.
ROS2_GAMMA = 1.0 + 1.0 / math.sqrt(2.0)

#: deepest halving level of the positivity fallback (dt / 2**20 ~ dt * 1e-6).
FALLBACK_MAX_LEVEL = 20

_EMPTY = np.zeros(0, dtype=np.float64)


# --------------------------------------------------------------------------
# numpy: the light per element and the analytic Jacobian
# --------------------------------------------------------------------------

def light_array(light, n):
    """``light`` as one float64 value per element: None, a scalar or a length-0 array
    (dark) become an array of ``n``."""
    if light is None:
        return np.zeros(n)
    light = np.asarray(light, dtype=np.float64)
    if light.ndim == 0:
        return np.full(n, float(light))
    if light.size == 0:
        return np.zeros(n)
    return light


def bz_jacobian(u, v, phi, light, eps, q, f):
    """Analytic Jacobian of (F, eps G) with respect to (u, v), numpy reference.

    Returns ``(J_uu, J_uv, J_vu, J_vv)``, each of shape (n,)::

        J_uu = a^2 - 2 u - a (f v + Phi) 2 Q / (u + Q)^2
        J_uv = -a f (u - Q) / (u + Q)
        J_vu = eps a^2,     J_vv = -eps a
    """
    u = np.asarray(u, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    phi = np.asarray(phi, dtype=np.float64)
    light = light_array(light, np.broadcast(u, v, phi).shape or ())
    a = 1.0 - phi
    qa2 = q * a * a
    s = u + qa2
    j_uu = a * a - 2.0 * u - a * (f * v + light) * 2.0 * qa2 / (s * s)
    j_uv = -a * f * (u - qa2) / s
    j_vu = eps * a * a * np.ones_like(u)
    j_vv = -eps * a * np.ones_like(u)
    return j_uu, j_uv, j_vu, j_vv


def reaction_dt_limit(u, v, phi, light, params: BZParams) -> float:
    """Explicit Euler's stability limit of the reaction, 2 / max over elements of ``|lambda(J)|``.

    ``J`` is the 2x2 Jacobian of (F, eps G) in each element.  For a real
    negative eigenvalue, ``2/|lambda|`` is exactly Euler's limit; for a complex pair
    the exact limit ``2|Re lambda|/|lambda|^2`` is smaller, but on the BZ limit
    cycle the binding eigenvalue is the real, stiff one of the reduced phase
    (u ~ q a^2), so ``2/max|lambda|`` is the figure that matters.  Along the limit
    cycle of the default gel (f = 0.7) ``max|lambda|`` is about 443 at phi = 0.139
    (limit 4.5e-3), 617 at phi = 0.0685 (3.2e-3) and 798 at phi = 0 (2.5e-3);
    so 450 to 800.  Returns ``inf`` when every
    eigenvalue is zero.
    """
    j_uu, j_uv, j_vu, j_vv = bz_jacobian(u, v, phi, light, params.eps,
                                         params.q, params.f)
    lam = np.abs(_eigvals_2x2(j_uu, j_uv, j_vu, j_vv))
    lam_max = float(np.max(lam)) if lam.size else 0.0
    if not math.isfinite(lam_max):
        return 0.0
    return math.inf if lam_max == 0.0 else 2.0 / lam_max


def _eigvals_2x2(j_uu, j_uv, j_vu, j_vv):
    half_tr = 0.5 * (j_uu + j_vv)
    det = j_uu * j_vv - j_uv * j_vu
    disc = (half_tr * half_tr - det).astype(np.complex128)
    root = np.sqrt(disc)
    return np.concatenate([np.atleast_1d(half_tr + root),
                           np.atleast_1d(half_tr - root)])


# --------------------------------------------------------------------------
# numba kernels: one element
# --------------------------------------------------------------------------

@njit(cache=True, error_model="numpy")
def bz_rates_one(u, v, a, light, eps, q, f):
    """Oregonator rates of one element, review eqs. R 10-13 (docs/model.md "BZ reaction").

    ``a = 1 - phi``, ``Q = q a^2``: ``F = a^2 u - u^2 - a (f v + Phi) (u - Q) / (u + Q)``
    and ``eps G = eps (a^2 u - a v)``; returns ``(du/dt, dv/dt)`` of the reaction.
    """
    qa2 = q * a * a
    rate_u = a * a * u - u * u - a * (f * v + light) * (u - qa2) / (u + qa2)
    rate_v = eps * (a * a * u - a * v)
    return rate_u, rate_v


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
IMPLICIT_TOL = 1e-12
IMPLICIT_MAX_ITER = 40


@njit(cache=True, error_model="numpy")
def implicit_stage_1(b_u, b_v, a, light, c, eps, q, f):
    """Solve ``y - c R(y) = b`` for one element, ``y = (u, v)``, ``R`` the Oregonator
    rates (:func:`bz_rates_one`) and ``c > 0`` (``gamma dt`` of an implicit stage of the
    coupled step, :func:`chemotaxis.batch.batch_implicit_reaction`).

    Newton's method from ``y = b`` with the analytic Jacobian (:func:`bz_jacobian`).
    ``R_u`` grows without bound as ``u`` falls to ``-q a^2`` from above while the left
    side's ``u`` falls, so a root with ``u > -q a^2`` exists for any ``b``; an iterate that
    would cross ``-q a^2`` goes halfway there instead.  Returns ``(u, v, iterations)``,
    iterations ``IMPLICIT_MAX_ITER + 1`` when it did not converge.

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


# --------------------------------------------------------------------------
# numba kernels: arrays of elements, in place
# --------------------------------------------------------------------------

@njit(cache=True, error_model="numpy")
def _check_light(n, light):
    if light.shape[0] != 0 and light.shape[0] != n:
        raise ValueError("light must have length 0 (dark) or one value per element")


@njit(cache=True, error_model="numpy")
def explicit_euler_reaction(u, v, phi, light, dt, eps, q, f):
    """Explicit Euler reaction step, in place (docs/model.md, "BZ reaction").

    u, v, phi: float64 (n,); light: float64 (n,) or (0,) for a dark gel.
    Stable for dt below :func:`reaction_dt_limit` (about 2e-3 to 4.5e-3 on the
    limit cycle).  Returns 0 (no fallback), for symmetry with the Rosenbrock step.
    """
    n = u.shape[0]
    _check_light(n, light)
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
    _check_light(n, light)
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
    _check_light(n, light)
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


@njit(cache=True, error_model="numpy")
def bz_rates_kernel(u, v, phi, light, eps, q, f, rate_u, rate_v):
    """Numba twin of :func:`bz_rates`: fills rate_u, rate_v (float64 (n,)).

    Equation: docs/model.md, "BZ reaction".
    """
    n = u.shape[0]
    _check_light(n, light)
    if light.shape[0] == 0:
        for i in range(n):
            rate_u[i], rate_v[i] = bz_rates_one(u[i], v[i], 1.0 - phi[i], 0.0, eps, q, f)
    else:
        for i in range(n):
            rate_u[i], rate_v[i] = bz_rates_one(u[i], v[i], 1.0 - phi[i], light[i], eps, q, f)


#: integrators selectable by name (issue 3); each has the signature
#: ``kernel(u, v, phi, light, dt, eps, q, f) -> n_fallback_elements``.
REACTION_SCHEMES = {
    "explicit_euler": explicit_euler_reaction,
    "rosenbrock": rosenbrock_reaction,
}
_SCHEME_IDS = {"explicit_euler": 0, "rosenbrock": 1}


def scheme_id(name: str) -> int:
    """The ``scheme_id`` of :func:`reaction_on_amounts` for a scheme name."""
    if name not in _SCHEME_IDS:
        raise ParameterError("reaction_scheme", name, "one of " + ", ".join(_SCHEME_IDS))
    return _SCHEME_IDS[name]


def reaction_scheme(name: str):
    """The in-place reaction kernel called ``name`` ("explicit_euler" or "rosenbrock")."""
    if name not in REACTION_SCHEMES:
        raise ParameterError("reaction_scheme", name, "one of " + ", ".join(REACTION_SCHEMES))
    return REACTION_SCHEMES[name]


# --------------------------------------------------------------------------
# 0-D driver (many steps inside numba; used by the tests and experiments)
# --------------------------------------------------------------------------

@njit(cache=True, error_model="numpy")
def _integrate(u, v, phi, light, dt, n_steps, eps, q, f, scheme_id, record_every):
    n_rec = n_steps // record_every + 1
    n = u.shape[0]
    u_hist = np.empty((n_rec, n))
    v_hist = np.empty((n_rec, n))
    u_hist[0, :] = u
    v_hist[0, :] = v
    n_fallback_steps = 0
    k = 1
    for step in range(1, n_steps + 1):
        if scheme_id == 0:
            explicit_euler_reaction(u, v, phi, light, dt, eps, q, f)
        else:
            n_fallback_steps += rosenbrock_reaction(u, v, phi, light, dt, eps, q, f)
        if step % record_every == 0:
            u_hist[k, :] = u
            v_hist[k, :] = v
            k += 1
    return u_hist, v_hist, n_fallback_steps


def integrate_reaction(u, v, phi, light, dt, n_steps, params: BZParams,
                       scheme: str = "rosenbrock", record_every: int = 1):
    """Integrate the reaction alone for ``n_steps`` steps of ``dt`` (0-D elements).

    ``u``, ``v`` are updated in place (float64 (n,)); ``light`` as for the
    kernels, or ``None`` for dark.  Returns ``(u_hist, v_hist, n_fallback)``:
    records of shape (n_steps // record_every + 1, n) at times
    ``k * record_every * dt`` and the summed count of elements that needed the
    positivity fallback (always 0 for explicit Euler).  No stability check is
    made here; call :func:`check_reaction_state` on the result.
    """
    if scheme not in _SCHEME_IDS:
        raise ParameterError("scheme", scheme, "one of " + ", ".join(_SCHEME_IDS))
    if record_every < 1:
        raise ParameterError("record_every", record_every, "an integer >= 1")
    light_arr = _EMPTY if light is None else np.ascontiguousarray(light, dtype=np.float64)
    return _integrate(u, v, np.ascontiguousarray(phi, dtype=np.float64), light_arr,
                      float(dt), int(n_steps), params.eps, params.q, params.f,
                      _SCHEME_IDS[scheme], int(record_every))


# --------------------------------------------------------------------------
# stability check
# --------------------------------------------------------------------------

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


# --------------------------------------------------------------------------
# 0-D reference (tests, experiments)
# --------------------------------------------------------------------------

def radau_reference_0d(phi, light, params: BZParams, y0, t_end, *, threshold=None,
                       rtol=1e-10, atol=1e-14):
    """Reference solution of the 0-D reaction by scipy's Radau (for checks only).

    One element at fixed ``phi`` and scalar ``light``; returns the scipy
    ``OdeResult`` (dense output on).  With ``threshold`` its ``t_events[0]``
    holds the upward crossings of u through it, located to the solver's
    tolerance.
    """
    from scipy.integrate import solve_ivp  # scipy only for this reference

    phi = float(phi)
    light = float(light or 0.0)
    eps, q, f = params.eps, params.q, params.f

    a = 1.0 - phi
    qa2 = q * a * a

    # the formulas of bz_rates_one / bz_jacobian, on Python floats (5x faster
    # than calling the array functions for one element)
    def rhs(t, y):
        u, v = float(y[0]), float(y[1])
        return [a * a * u - u * u - a * (f * v + light) * (u - qa2) / (u + qa2),
                eps * (a * a * u - a * v)]

    def jac(t, y):
        u, v = float(y[0]), float(y[1])
        s = u + qa2
        return [[a * a - 2.0 * u - a * (f * v + light) * 2.0 * qa2 / (s * s),
                 -a * f * (u - qa2) / s],
                [eps * a * a, -eps * a]]

    events = None
    if threshold is not None:
        def events(t, y):
            return y[0] - threshold
        events.direction = 1.0
    return solve_ivp(rhs, (0.0, float(t_end)), [float(y0[0]), float(y0[1])],
                     method="Radau", rtol=rtol, atol=atol, jac=jac, events=events,
                     dense_output=True)
