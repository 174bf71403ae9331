"""The BZ reaction in 0-D: many steps inside numba (:func:`integrate_reaction`, for the
tests and studies) and scipy's Radau as the reference (:func:`radau_reference_0d`)."""

from __future__ import annotations

import numpy as np
from numba import njit

from gel_errors import ParameterError
from gels.bz_params import BZParams
from gels.bz_reaction.steps import SCHEME_IDS, explicit_euler_reaction, rosenbrock_reaction

_EMPTY = np.zeros(0, dtype=np.float64)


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
    made here; call :func:`~gels.bz_reaction.checks.check_reaction_state` on the result.
    """
    if scheme not in SCHEME_IDS:
        raise ParameterError("scheme", scheme, "one of " + ", ".join(SCHEME_IDS))
    if record_every < 1:
        raise ParameterError("record_every", record_every, "an integer >= 1")
    light_arr = _EMPTY if light is None else np.ascontiguousarray(light, dtype=np.float64)
    return _integrate(u, v, np.ascontiguousarray(phi, dtype=np.float64), light_arr,
                      float(dt), int(n_steps), params.eps, params.q, params.f,
                      SCHEME_IDS[scheme], int(record_every))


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
