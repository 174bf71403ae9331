"""Second-order Runge-Kutta-Chebyshev (RKC2) coefficients for the node move.

The node motion ``dr/dt = v(r)`` is an overdamped relaxation: the eigenvalues of its
Jacobian are real and negative, up to ``-lambda_max`` (``gels.checks.mechanical_rates``,
plus the contact springs).  Forward Euler is stable while ``h lambda_max <= 2``;
the s-stage RKC2 method of Sommeijer, Shampine and Verwer (J. Comput. Appl. Math. 88,
315, 1998) is second order for any s >= 2 and stable on the real interval
``[-beta(s), 0]`` with ``beta(s) ~ 0.65 s^2``, so the cost of a step grows with the
square root of the stiffness instead of linearly.

With ``w0 = 1 + eps / s^2`` (damping ``eps = 2/13``), ``T_j`` the Chebyshev polynomials
of the first kind, ``w1 = T_s'(w0) / T_s''(w0)``, ``b_j = T_j''(w0) / T_j'(w0)^2``
(``b_0 = b_1 = b_2``) and ``a_j = 1 - b_j T_j(w0)``, one step from ``y0`` is::

    Y_0 = y0,   Y_1 = y0 + mu~_1 h F(y0)
    Y_j = (1 - mu_j - nu_j) y0 + mu_j Y_{j-1} + nu_j Y_{j-2}
          + mu~_j h F(Y_{j-1}) + gamma~_j h F(y0),          j = 2 .. s
    y1 = Y_s

with ``mu~_1 = b_1 w1``, ``mu_j = 2 b_j w0 / b_{j-1}``, ``nu_j = -b_j / b_{j-2}``,
``mu~_j = 2 b_j w1 / b_{j-1}``, ``gamma~_j = -a_{j-1} mu~_j``.  Its stability
polynomial is ``a_s + b_s T_s(w0 + w1 z)``, bounded by one on ``z in [-beta, 0]``,
``beta = (1 + w0) / w1``.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numba import njit

from gel_errors import ParameterError

DAMPING = 2.0 / 13.0
MAX_STAGES = 200


def _chebyshev(s, x):
    """``T_j(x), T_j'(x), T_j''(x)`` for j = 0 .. s (arrays of length s + 1)."""
    t = np.zeros(s + 1)
    dt = np.zeros(s + 1)
    ddt = np.zeros(s + 1)
    t[0], t[1] = 1.0, x
    dt[1] = 1.0
    for j in range(2, s + 1):
        t[j] = 2.0 * x * t[j - 1] - t[j - 2]
        dt[j] = 2.0 * t[j - 1] + 2.0 * x * dt[j - 1] - dt[j - 2]
        ddt[j] = 4.0 * dt[j - 1] + 2.0 * x * ddt[j - 1] - ddt[j - 2]
    return t, dt, ddt


@lru_cache(maxsize=None)
def coefficients(s):
    """``(mu~_1, mu, nu, mu~, gamma~)`` of the s-stage method; the arrays are indexed by
    the stage j (entries 0 and 1 unused)."""
    if int(s) != s or s < 2 or s > MAX_STAGES:
        raise ParameterError("stages", s, f"an integer in 2 .. {MAX_STAGES}")
    s = int(s)
    w0 = 1.0 + DAMPING / s ** 2
    t, dt, ddt = _chebyshev(s, w0)
    w1 = dt[s] / ddt[s]
    b = np.empty(s + 1)
    b[2:] = ddt[2:] / dt[2:] ** 2
    b[0] = b[1] = b[2]
    a = 1.0 - b * t
    mu = np.zeros(s + 1)
    nu = np.zeros(s + 1)
    mut = np.zeros(s + 1)
    gt = np.zeros(s + 1)
    for j in range(2, s + 1):
        mu[j] = 2.0 * b[j] * w0 / b[j - 1]
        nu[j] = -b[j] / b[j - 2]
        mut[j] = 2.0 * b[j] * w1 / b[j - 1]
        gt[j] = -a[j - 1] * mut[j]
    return b[1] * w1, mu, nu, mut, gt


@lru_cache(maxsize=None)
def imex_coefficients(s):
    """The s-stage IMEX RKC2 of the contact's implicit move (:func:`imex_rkc_step`):
    ``(c1, mu, nu, mut, gt, kap, lam, rho)``, arrays indexed by the stage j (entries 0
    and 1 unused but ``c1``), ``c1 = mu~_1 = w1 / w0``.

    The explicit part is RKC2's recursion with ``b_1 = 1 / w0`` (instead of ``b_2``), which
    gives ``mu~_j = mu_j mu~_1`` for every j (Shampine, Sommeijer and Verwer's IRKC, J.
    Comput. Appl. Math. 196, 485, 2006); the stability polynomial of the step,
    ``a_s + b_s T_s(w0 + w1 z)``, and so ``beta(s)``, are RKC2's.  The implicit part's
    weights of stage j are ``kap_j`` on ``F_I(W_0)``, ``lam_j`` on ``F_I(W_{j-1})``, ``rho_j``
    on ``F_I(W_{j-2})`` and ``c1`` on ``F_I(W_j)``: Verwer, Sommeijer and Hundsdorfer's (J.
    Comput. Phys. 201, 61, 2004) ``kap_j = gt_j - (1 - mu_j - nu_j) c1``, ``rho_j = -nu_j c1``,
    ``lam_j = 0``, whose weights in ``W_s`` sum to one but whose first moment ``b_I . c``
    is not 1/2 (the implicit part is then first order: measured, and ``1 + z + 3/2 z^2`` for
    s = 2 by hand), corrected in the last stage by moving ``delta = (1/2 - b_I . c) /
    c_{s-1}`` from ``F_I(W_0)`` to ``F_I(W_{s-1})``.  Every stage's weights sum to RKC2's
    ``mut_j + gt_j``, so the implicit and explicit abscissae agree and a state at which
    ``F_E + F_I = 0`` stays put; with the moment 1/2 the additive pair meets every
    order-2 condition (``b_E . c = b_I . c = 1/2``, one set of abscissae).  Measured on the
    scalar test ``y' = z_E y + z_I y`` (``tests/test_contact_implicit.py``): ``|R| <= 1`` for
    every ``z_E`` in ``[-beta(s), 0]`` and ``z_I <= 0`` and ``|R(z_E, -inf)| < 1``,
    s = 2 .. 40."""
    if int(s) != s or s < 2 or s > MAX_STAGES:
        raise ParameterError("stages", s, f"an integer in 2 .. {MAX_STAGES}")
    s = int(s)
    w0 = 1.0 + DAMPING / s ** 2
    t, dt, ddt = _chebyshev(s, w0)
    w1 = dt[s] / ddt[s]
    b = np.empty(s + 1)
    b[2:] = ddt[2:] / dt[2:] ** 2
    b[0] = b[2]
    b[1] = 1.0 / w0
    a = 1.0 - b * t
    mu = np.zeros(s + 1)
    nu = np.zeros(s + 1)
    mut = np.zeros(s + 1)
    gt = np.zeros(s + 1)
    kap = np.zeros(s + 1)
    lam = np.zeros(s + 1)
    rho = np.zeros(s + 1)
    c1 = b[1] * w1
    for j in range(2, s + 1):
        mu[j] = 2.0 * b[j] * w0 / b[j - 1]
        nu[j] = -b[j] / b[j - 2]
        mut[j] = 2.0 * b[j] * w1 / b[j - 1]
        gt[j] = -a[j - 1] * mut[j]
        kap[j] = gt[j] - (1.0 - mu[j] - nu[j]) * c1
        rho[j] = -nu[j] * c1
    # abscissae c_j and the implicit weights of W_s (W_j = W_0 + h sum_k coef[j, k] F_I(W_k))
    c = np.zeros(s + 1)
    c[1] = c1
    coef = np.zeros((s + 1, s + 1))
    coef[1, 1] = c1
    for j in range(2, s + 1):
        c[j] = mu[j] * c[j - 1] + nu[j] * c[j - 2] + mut[j] + gt[j]
        coef[j] = mu[j] * coef[j - 1] + nu[j] * coef[j - 2]
        coef[j, 0] += kap[j]
        coef[j, j - 2] += rho[j]
        coef[j, j] += c1
    delta = (0.5 - float(coef[s] @ c)) / c[s - 1]
    lam[s] += delta
    kap[s] -= delta
    return c1, mu, nu, mut, gt, kap, lam, rho


@lru_cache(maxsize=None)
def stability_bound(s):
    """``beta(s)``: the method is stable for ``h lambda`` in ``[0, beta(s)]``."""
    w0 = 1.0 + DAMPING / s ** 2
    _, dt, ddt = _chebyshev(s, w0)
    return (1.0 + w0) / (dt[s] / ddt[s])


def stages_for(h_rate):
    """The fewest stages (at least 2) whose stability bound covers ``h * lambda_max``."""
    if not math.isfinite(h_rate) or h_rate < 0:
        raise ParameterError("h * lambda_max", h_rate, "a finite number >= 0")
    s = max(2, math.ceil(math.sqrt(h_rate / 0.65)) - 1)
    while stability_bound(s) < h_rate:
        s += 1
        if s > MAX_STAGES:
            raise ParameterError("h * lambda_max", h_rate,
                                 f"at most {stability_bound(MAX_STAGES):.4g} (RKC2 with "
                                 f"{MAX_STAGES} stages); use a smaller dt")
    return s


@njit(cache=True)
def stage_combination(prev2, y0, prev, f, f0, nu, c_y0, mu, c_f, c_f0):
    """``Y_j`` of the recursion into ``prev2`` (which holds ``Y_{j-2}`` on entry), in one
    pass: ``nu Y_{j-2} + c_y0 y0 + mu Y_{j-1} + c_f F(Y_{j-1}) + c_f0 F(y0)``, added in
    that order (``c_y0 = 1 - mu_j - nu_j``, ``c_f = mu~_j h``, ``c_f0 = gamma~_j h``)."""
    a = prev2.reshape(-1)
    b = y0.reshape(-1)
    p = prev.reshape(-1)
    g = f.reshape(-1)
    g0 = f0.reshape(-1)
    for i in range(a.shape[0]):
        a[i] = (((a[i] * nu + c_y0 * b[i]) + mu * p[i]) + c_f * g[i]) + c_f0 * g0[i]


def imex_rkc_step(y0, h, s, explicit, implicit, solve):
    """One step of the IMEX RKC2 of :func:`imex_coefficients` for ``dy/dt = F_E(y) + F_I(y)``
    from ``y0``: ``explicit(y)`` and ``implicit(y)`` return ``F_E(y)`` and ``F_I(y)``,
    ``solve(r, c)`` the ``W`` with ``W = r + c F_I(W)``.  Returns ``y1`` (a new array)::

        W_1 = W_0 + c1 h F_E(W_0) + c1 h F_I(W_1)
        W_j = (1 - mu_j - nu_j) W_0 + mu_j W_{j-1} + nu_j W_{j-2} + mut_j h F_E(W_{j-1})
              + gt_j h F_E(W_0) + h (kap_j F_I(W_0) + lam_j F_I(W_{j-1}) + rho_j F_I(W_{j-2}))
              + c1 h F_I(W_j),      j = 2 .. s

    The plain reference of the world's implicit-contact move
    (:func:`chemotaxis.batch.move.rkc_move`)."""
    c1, mu, nu, mut, gt, kap, lam, rho = imex_coefficients(s)
    fe0 = explicit(y0)
    fi0 = implicit(y0)
    prev2, prev = y0, solve(y0 + c1 * h * fe0, c1 * h)
    fi2, fi1 = fi0, implicit(prev)
    for j in range(2, s + 1):
        r = ((1.0 - mu[j] - nu[j]) * y0 + mu[j] * prev + nu[j] * prev2
             + mut[j] * h * explicit(prev) + gt[j] * h * fe0
             + h * (kap[j] * fi0 + lam[j] * fi1 + rho[j] * fi2))
        new = solve(r, c1 * h)
        prev2, prev = prev, new
        fi2, fi1 = fi1, implicit(new)
    return prev


def rkc_step(y0, f0, h, s, evaluate):
    """One RKC2 step of ``dy/dt = F(y)`` from ``y0`` with ``f0 = F(y0)``; ``evaluate(y)``
    returns ``F(y)`` (it may return a buffer it reuses).  Returns ``y1`` (a new array).

    The plain reference of the world's move (:meth:`chemotaxis.steppers.rkc_move.RKCMove.advance`
    runs the same recursion on the gels' stacked arrays)."""
    mut1, mu, nu, mut, gt = coefficients(s)
    prev2 = y0
    prev = y0 + mut1 * h * f0
    for j in range(2, s + 1):
        f = evaluate(prev)
        new = ((1.0 - mu[j] - nu[j]) * y0 + mu[j] * prev + nu[j] * prev2
               + mut[j] * h * f + gt[j] * h * f0)
        prev2, prev = prev, new
    return prev
