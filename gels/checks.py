"""Stability checks of a gel's mechanical state (docs/model.md, "Checks").

Each check raises :class:`gel_errors.StabilityError` naming the check, the gel,
the worst element or node, the value, the limit, and what to change.  They read
the derived geometry, which they refresh if the nodes moved since.

The mechanical time-step limit: the explicit node update ``r += dt M F`` is
stable while ``dt < 2 / lambda_max`` with ``lambda_max`` the largest magnitude
eigenvalue of the Jacobian of ``r -> M F(r)`` (docs/model.md, "Time-step limits").
It is estimated by power iteration on central-difference Jacobian-vector
products, started from the lattice checkerboard (the stiffest spring mode) plus
noise; the test suite compares it with a dense eigen-decomposition.
"""

from __future__ import annotations

import numpy as np

from gel_errors import StabilityError


def check_mechanics(gel, *, step=None, time=None, label="gel 0") -> None:
    """Non-finite positions, inverted elements, phi outside (0, 1)."""
    gel.ensure_geometry()
    pos = gel.node_positions
    if not np.isfinite(pos).all():
        bad = int(np.flatnonzero(~np.isfinite(pos).all(axis=1))[0])
        raise StabilityError("non_finite_positions", where=f"{label} node {bad}", step=step,
                             time=time, value=pos[bad].tolist(), limit="finite",
                             hint="reduce dt (the mechanics or the chemistry went unstable)")
    det = gel.element_min_jacobian
    m = int(np.argmin(det))
    if not det[m] > 0.0:
        raise StabilityError("inverted_element", where=f"{label} element {m}", step=step,
                             time=time, value=float(det[m]), limit="corner Jacobian > 0",
                             hint="reduce dt or the forces that crush the element")
    phi = gel.element_phi
    lo, hi = int(np.argmin(phi)), int(np.argmax(phi))
    if not phi[lo] > 0.0:
        raise StabilityError("phi_range", where=f"{label} element {lo}", step=step, time=time,
                             value=float(phi[lo]), limit="0 < phi < 1", hint="reduce dt")
    if not phi[hi] < 1.0:
        raise StabilityError("phi_range", where=f"{label} element {hi}", step=step, time=time,
                             value=float(phi[hi]), limit="0 < phi < 1",
                             hint="reduce dt or the shrinking drive (chi*, light, temperature)")


def start_vector(gel, seed=0):
    """Unit start vector of the power iteration: the lattice checkerboard (the stiffest
    spring mode) plus seeded noise, zero where the floor holds the nodes."""
    lat = gel.mesh.reference_positions.astype(np.int64).sum(axis=1)
    rng = np.random.default_rng(seed)
    vec = np.repeat(np.where(lat % 2 == 0, 1.0, -1.0)[:, None], 3, axis=1)
    vec = vec * np.array([1.0, 0.9, 0.8]) + 0.1 * rng.standard_normal(vec.shape)
    if getattr(gel, "anchor_bottom", False):
        vec[gel.mesh.bottom_nodes] = 0.0
    elif gel.fix_floor:
        vec[gel.mesh.bottom_nodes, 2] = 0.0
    vec /= np.linalg.norm(vec)
    return vec


def mechanical_rates(positions, node_start, vectors, evaluate, iterations=60,
                     restore=None) -> list:
    """Estimates of ``lambda_max`` (1/time) of the Jacobian of ``r -> dr/dt`` for several
    gels at once, by power iteration in lockstep (docs/model.md, "Time-step limits").

    Gel g's nodes are rows ``node_start[g]:node_start[g+1]`` of ``positions``, its start
    vector ``vectors[g]``; ``evaluate()`` computes the node velocities of the current
    ``positions`` (written in place here) and returns them.  Each product ``J v`` is a
    forward difference ``(F(r + h v) - F(r)) / h`` with step 1e-6 from the velocities of
    the unperturbed positions, one evaluation per iteration (a central difference costs two
    and gives the same estimate to 1e-6 of it, ``tests/test_batch_mechanics.py``); a gel whose iteration has stopped sits at its own
    positions and is ignored.  On return ``positions`` hold their values again and
    ``restore()`` (default ``evaluate``) has been called on them (the caller's state is
    current).
    """
    pos0 = positions.copy()
    vecs = list(vectors)
    n = len(vecs)
    rates = [0.0] * n
    active = [True] * n
    h = 1e-6
    try:
        v0 = evaluate().copy()
        for _ in range(iterations):
            if not any(active):
                break
            for i in range(n):
                a, b = node_start[i], node_start[i + 1]
                positions[a:b] = pos0[a:b] + h * vecs[i] if active[i] else pos0[a:b]
            v = evaluate()
            for i in range(n):
                if not active[i]:
                    continue
                a, b = node_start[i], node_start[i + 1]
                jv = (v[a:b] - v0[a:b]) / h
                norm = np.linalg.norm(jv)
                if norm == 0.0:
                    active[i] = False
                    continue
                rates[i] = float(norm)
                vecs[i] = jv / norm
    finally:
        positions[...] = pos0
        (restore or evaluate)()
    return rates


def mechanical_rate(gel, extra_force=None, iterations=60, seed=0) -> float:
    """:func:`mechanical_rates` of one gel (a batch of one)."""
    return mechanical_rates(gel.node_positions, (0, gel.mesh.n_nodes), [start_vector(gel, seed)],
                            lambda: gel.compute_velocity(extra_force), iterations)[0]


def mechanical_dt_limit(gel, extra_force=None) -> float:
    """Largest stable explicit step ``2 / lambda_max`` for the current state."""
    rate = mechanical_rate(gel, extra_force)
    return np.inf if rate == 0.0 else 2.0 / rate


def check_dt(dt, limit, *, check="dt_above_mechanical_limit", label="gel 0", step=None,
             time=None, hint=None) -> None:
    if dt > limit:
        raise StabilityError(check, where=label, step=step, time=time, value=dt,
                             limit=f"dt <= {limit:.4g}",
                             hint=hint or f"use dt <= {limit:.4g} or let the mechanics sub-cycle")
