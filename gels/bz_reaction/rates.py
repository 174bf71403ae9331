"""The BZ reaction's rates (Oregonator inside a gel, docs/model.md "BZ reaction", review
eqs. R 10-13), with a = 1 - phi and Q = q a^2::

    F(u, v) = a^2 u - u^2 - a (f v + Phi) (u - Q) / (u + Q)
    G(u, v) = a^2 u - a v
    du/dt = F,   dv/dt = eps G          (reaction part only)

the numba rates of one element :func:`bz_rates_one` and of an array
:func:`bz_rates_kernel`, the analytic Jacobian :func:`bz_jacobian` (numpy) and the
explicit step's limit :func:`reaction_dt_limit`; the light as an array per element
(:func:`light_array`, :func:`check_light`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from gels.bz_params import BZParams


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
def check_light(n, light):
    if light.shape[0] != 0 and light.shape[0] != n:
        raise ValueError("light must have length 0 (dark) or one value per element")


@njit(cache=True, error_model="numpy")
def bz_rates_kernel(u, v, phi, light, eps, q, f, rate_u, rate_v):
    """Numba twin of :func:`bz_rates`: fills rate_u, rate_v (float64 (n,)).

    Equation: docs/model.md, "BZ reaction".
    """
    n = u.shape[0]
    check_light(n, light)
    if light.shape[0] == 0:
        for i in range(n):
            rate_u[i], rate_v[i] = bz_rates_one(u[i], v[i], 1.0 - phi[i], 0.0, eps, q, f)
    else:
        for i in range(n):
            rate_u[i], rate_v[i] = bz_rates_one(u[i], v[i], 1.0 - phi[i], light[i], eps, q, f)
