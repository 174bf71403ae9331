"""Plain numpy references of the gel kernels, for tests and for the benchmark.

Each function computes the same quantity as its compiled twin in
:mod:`gels.mechanics`, :mod:`gels.transport` or :mod:`gels.bz_reaction`, written for
readability with whole-array operations (scatter-adds via ``np.add.at``).  Also the
total free energy of a gel, which the relaxational dynamics must decrease.
"""

from __future__ import annotations

import math

import numpy as np

from gels.bz_reaction import FALLBACK_MAX_LEVEL, ROS2_GAMMA, bz_jacobian, light_array
from gels.constitutive import mobility, osmotic_pressure
from gels.mechanics import mixing_free_energy_density
from gels.mesh import FACE_NODES, NODE_FACES, PARTNERS


def element_geometry(node_positions, element_nodes):
    """Return face areas (ne, 6, 3), volumes (ne,), centres (ne, 3)."""
    corners = node_positions[element_nodes]  # (ne, 8, 3)
    face = corners[:, FACE_NODES, :]  # (ne, 6, 4, 3)
    d1 = face[:, :, 2] - face[:, :, 0]
    d2 = face[:, :, 3] - face[:, :, 1]
    areas = 0.5 * np.cross(d1, d2)
    centres = face.mean(axis=2) - corners[:, :1, :]
    volume = np.einsum("mfd,mfd->m", areas, centres) / 3.0
    return areas, volume, corners.mean(axis=1)


def gauss_volume(node_positions, element_nodes):
    """Volume as the 2x2x2 Gauss integral of det J of the trilinear map (exact)."""
    corners = node_positions[element_nodes]
    offsets = np.array([[l & 1, (l >> 1) & 1, (l >> 2) & 1] for l in range(8)], dtype=float)
    g = np.array([0.5 - 0.5 / np.sqrt(3.0), 0.5 + 0.5 / np.sqrt(3.0)])
    vol = np.zeros(corners.shape[0])
    for s in g:
        for t in g:
            for w in g:
                xi = np.array([s, t, w])
                # shape functions N_l and their derivatives on [0, 1]^3
                lin = np.where(offsets == 1, xi, 1.0 - xi)  # (8, 3)
                dlin = np.where(offsets == 1, 1.0, -1.0)
                grads = np.empty((8, 3))
                grads[:, 0] = dlin[:, 0] * lin[:, 1] * lin[:, 2]
                grads[:, 1] = lin[:, 0] * dlin[:, 1] * lin[:, 2]
                grads[:, 2] = lin[:, 0] * lin[:, 1] * dlin[:, 2]
                jac = np.einsum("mld,le->mde", corners, grads)
                vol += 0.125 * np.linalg.det(jac)
    return vol


def min_corner_jacobian(node_positions, element_nodes):
    corners = node_positions[element_nodes]
    dets = []
    for l in range(8):
        ex = corners[:, (l & 6) | 1] - corners[:, l & 6]
        ey = corners[:, (l & 5) | 2] - corners[:, l & 5]
        ez = corners[:, (l & 3) | 4] - corners[:, l & 3]
        dets.append(np.einsum("md,md->m", ex, np.cross(ey, ez)))
    return np.min(np.stack(dets, axis=1), axis=1)


def corner_jacobians(node_positions, element_nodes):
    """Every corner Jacobian ``(ne, 8)``: the triple product of the +x, +y, +z edges
    through the corner."""
    corners = node_positions[element_nodes]
    out = np.empty(corners.shape[:2])
    for l in range(8):
        ex = corners[:, (l & 6) | 1] - corners[:, l & 6]
        ey = corners[:, (l & 5) | 2] - corners[:, l & 5]
        ez = corners[:, (l & 3) | 4] - corners[:, l & 3]
        out[:, l] = np.einsum("md,md->m", ex, np.cross(ey, ez))
    return out


def corner_guard_energy(node_positions, element_nodes, kappa, j_min):
    """``(kappa / 2) sum over corners of max(0, j_min - J)^2`` (docs/model.md, "Corner
    guard")."""
    short = np.maximum(0.0, j_min - corner_jacobians(node_positions, element_nodes))
    return 0.5 * kappa * float(np.sum(short * short))


def corner_guard_forces(node_positions, element_nodes, kappa, j_min):
    """Minus the gradient of :func:`corner_guard_energy`, ``(n_nodes, 3)``, by scattering
    ``kappa (j_min - J) dJ/dr`` of every corner below ``j_min`` to its four nodes."""
    corners = node_positions[element_nodes]
    force = np.zeros(node_positions.shape)
    for l in range(8):
        ends = [((l & 6) | 1, l & 6), ((l & 5) | 2, l & 5), ((l & 3) | 4, l & 3)]
        e = [corners[:, hi] - corners[:, lo] for hi, lo in ends]
        grads = [np.cross(e[1], e[2]), np.cross(e[2], e[0]), np.cross(e[0], e[1])]
        jac = np.einsum("md,md->m", e[0], grads[0])
        c = kappa * np.maximum(0.0, j_min - jac)[:, None]
        for (hi, lo), g in zip(ends, grads):
            np.add.at(force, element_nodes[:, hi], c * g)
            np.add.at(force, element_nodes[:, lo], -c * g)
    return force


def element_pressure(phi, pi_int, chi0, chi1, c0v0, phi0):
    p = osmotic_pressure(phi, chi0, chi1, c0v0, phi0)
    return p + pi_int if pi_int is not None and np.size(pi_int) else p


def node_forces(node_positions, element_nodes, face_area_vectors, pressure, c0v0):
    """F1 and F2 by scattering each element's contributions to its nodes."""
    n_nodes = node_positions.shape[0]
    corners = node_positions[element_nodes]  # (ne, 8, 3)
    spring = (corners[:, PARTNERS, :] - corners[:, :, None, :]).sum(axis=2)  # (ne, 8, 3)
    f1 = np.zeros((n_nodes, 3))
    np.add.at(f1, element_nodes.ravel(), (c0v0 / 12.0) * spring.reshape(-1, 3))
    touch = face_area_vectors[:, NODE_FACES, :].sum(axis=2)  # (ne, 8, 3)
    f2 = np.zeros((n_nodes, 3))
    np.add.at(f2, element_nodes.ravel(), (0.25 * pressure[:, None, None] * touch).reshape(-1, 3))
    return f1, f2


def node_mobility(element_phi, element_nodes, n_nodes, lambda0, phi0):
    total = np.bincount(element_nodes.ravel(), weights=np.repeat(element_phi, 8), minlength=n_nodes)
    count = np.bincount(element_nodes.ravel(), minlength=n_nodes)
    return mobility(total / count, lambda0, phi0)


def elastic_energy(node_positions, element_nodes, c0v0):
    """Sum over elements of (c0v0/24) sum over the 16 partner pairs ``|r_p - r_q|^2``."""
    corners = node_positions[element_nodes]
    pairs = [(l, p) for l in range(8) for p in PARTNERS[l] if p > l]
    a = np.array([i for i, _ in pairs])
    b = np.array([j for _, j in pairs])
    d = corners[:, b] - corners[:, a]
    return (c0v0 / 24.0) * float(np.sum(d * d))


def free_energy(node_positions, element_nodes, params):
    """Total free energy (kT/v0 units, Delta = 1) of a passive gel.

    ``sum_m [V_m f(phi_m) - (c0v0/2) ln V_m] + E_elastic``: the mixing term gives the
    osmotic part of P, the ``ln V`` term the ``c0v0 phi/(2 phi0)`` part, the springs F1.
    """
    _, vol, _ = element_geometry(node_positions, element_nodes)
    phi = params.phi0 / vol
    mix = np.sum(vol * mixing_free_energy_density(phi, params.chi0, params.chi1))
    return float(mix - 0.5 * params.c0v0 * np.sum(np.log(vol))
                 + elastic_energy(node_positions, element_nodes, params.c0v0))


def transport_rate(amount, volume, phi, centroid, areas, face_neighbor, element_nodes,
                   node_velocity, surface_flux_by_face, advect=True):
    """dU/dt from transport, element by element in plain numpy (see gels.transport).

    ``surface_flux_by_face (ne, 6)`` holds the surface flux on surface faces (ignored
    elsewhere).
    """
    ut = amount / (volume * (1.0 - phi))
    rate = np.zeros(amount.shape[0])
    for m in range(amount.shape[0]):
        for f in range(6):
            nb = face_neighbor[m, f]
            a = areas[m, f]
            if nb < 0:
                rate[m] += surface_flux_by_face[m, f]
                continue
            d = centroid[nb] - centroid[m]
            g = (1.0 - 0.5 * (phi[m] + phi[nb])) * (a @ d) / (d @ d)
            rate[m] += g * (ut[nb] - ut[m])
            if advect:  # upwind solvent flux (see gels.transport)
                nodes = element_nodes[m, FACE_NODES[f]]
                w = 0.25 * np.sum(node_velocity[nodes] @ a)
                rate[m] += w * (ut[nb] if w > 0 else ut[m])
    return rate


# -- BZ reaction (docs/model.md, "BZ reaction") ------------------------------------

def bz_rates(u, v, phi, light, eps, q, f):
    """Reaction rates (F, eps G) of docs/model.md ("BZ reaction"), numpy reference.

    ``u``, ``v``, ``phi``: arrays of shape (n,) (or broadcastable scalars);
    ``light``: per-element Phi of shape (n,), a scalar, ``None`` or a length-0
    array (dark).  Returns ``(F, eps * G)``, each of shape (n,).
    """
    u = np.asarray(u, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    phi = np.asarray(phi, dtype=np.float64)
    light = light_array(light, np.broadcast(u, v, phi).shape or ())
    a = 1.0 - phi
    qa2 = q * a * a
    rate_u = a * a * u - u * u - a * (f * v + light) * (u - qa2) / (u + qa2)
    rate_v = eps * (a * a * u - a * v)
    return rate_u, rate_v


def explicit_euler_step_reference(u, v, phi, light, dt, eps, q, f):
    """One explicit Euler step of the reaction; returns new ``(u, v)`` arrays."""
    ru, rv = bz_rates(u, v, phi, light, eps, q, f)
    return u + dt * ru, v + dt * rv


def _solve_w(j_uu, j_uv, j_vu, j_vv, h, b_u, b_v):
    """Solve (I - gamma h J) k = b for the 2x2 blocks (Cramer's rule)."""
    g = ROS2_GAMMA * h
    m_uu = 1.0 - g * j_uu
    m_uv = -g * j_uv
    m_vu = -g * j_vu
    m_vv = 1.0 - g * j_vv
    det = m_uu * m_vv - m_uv * m_vu
    return (m_vv * b_u - m_uv * b_v) / det, (m_uu * b_v - m_vu * b_u) / det


def rosenbrock_step_reference(u, v, phi, light, dt, eps, q, f, return_stage=False):
    """One plain ROS2 step (no positivity fallback); returns new ``(u, v)``.

    ROS2 with the exact Jacobian J at the start of the step, W = I - gamma dt J::

        W k1 = R(y_n)
        W k2 = R(y_n + dt k1) - 2 k1
        y_{n+1} = y_n + dt (3/2 k1 + 1/2 k2)

    With ``return_stage`` also returns the stage value u_n + dt k1_u.
    """
    u = np.asarray(u, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    jac = bz_jacobian(u, v, phi, light, eps, q, f)
    r_u, r_v = bz_rates(u, v, phi, light, eps, q, f)
    k1_u, k1_v = _solve_w(*jac, dt, r_u, r_v)
    r2_u, r2_v = bz_rates(u + dt * k1_u, v + dt * k1_v, phi, light, eps, q, f)
    k2_u, k2_v = _solve_w(*jac, dt, r2_u - 2.0 * k1_u, r2_v - 2.0 * k1_v)
    u_new = u + dt * (1.5 * k1_u + 0.5 * k2_u)
    v_new = v + dt * (1.5 * k1_v + 0.5 * k2_v)
    if return_stage:
        return u_new, v_new, u + dt * k1_u
    return u_new, v_new


def rosenbrock_step_safe_reference(u, v, phi, light, dt, eps, q, f,
                                   max_level=FALLBACK_MAX_LEVEL):
    """ROS2 step with the positivity fallback, plain-Python reference.

    Per element, recursively: take the step of length h; if it is not safe
    (non-finite, or the final u or the stage u lands at or below q a^2 while
    decreasing, see ``_step_is_safe``) and the level is below ``max_level``, do the two halves
    instead.  Returns ``(u_new, v_new, n_fallback_elements)``.
    """
    u = np.atleast_1d(np.asarray(u, dtype=np.float64))
    v = np.atleast_1d(np.asarray(v, dtype=np.float64))
    phi = np.broadcast_to(np.asarray(phi, dtype=np.float64), u.shape)
    light = light_array(light, u.shape)
    u_new = np.empty_like(u)
    v_new = np.empty_like(v)
    n_fallback = 0

    def safe(u0, u1, v1, qa2):
        if not (math.isfinite(u1) and math.isfinite(v1)):
            return False
        return u1 > qa2 or u1 >= u0

    def advance(ui, vi, i, h, level):
        u1, v1, us = rosenbrock_step_reference(ui, vi, phi[i], light[i], h, eps, q, f,
                                               return_stage=True)
        u1, v1, us = float(u1), float(v1), float(us)
        qa2 = q * (1.0 - phi[i]) ** 2
        if (safe(ui, u1, v1, qa2) and safe(ui, us, v1, qa2)) or level >= max_level:
            return u1, v1, 1
        ui, vi, n_left = advance(ui, vi, i, 0.5 * h, level + 1)
        if not (math.isfinite(ui) and math.isfinite(vi)):
            return ui, vi, n_left
        ui, vi, n_right = advance(ui, vi, i, 0.5 * h, level + 1)
        return ui, vi, n_left + n_right

    for i in range(u.size):
        ui, vi = float(u[i]), float(v[i])
        if not (math.isfinite(ui) and math.isfinite(vi)):
            u1, v1 = rosenbrock_step_reference(ui, vi, phi[i], light[i], dt, eps, q, f)
            u_new[i], v_new[i] = u1, v1
            continue
        u_new[i], v_new[i], n_sub = advance(ui, vi, i, dt, 0)
        if n_sub > 1:
            n_fallback += 1
    return u_new, v_new, n_fallback


# -- filaments (docs/model.md, "Filaments") ----------------------------------------

def filament_forces_reference(positions, chains, kb, ka, theta0, delta) -> np.ndarray:
    """Plain numpy twin of :func:`filament_forces_kernel` (returns a new (nn, 3) array)."""
    pos = np.asarray(positions, dtype=np.float64)
    chains = np.asarray(chains)
    out = np.zeros_like(pos)
    p = pos[chains]
    d = p[:, 1:] - p[:, :-1]
    r = np.linalg.norm(d, axis=2, keepdims=True)
    fb = kb * (r - delta) * d / r  # force on the lower node of each bond
    np.add.at(out, chains[:, :-1], fb)
    np.add.at(out, chains[:, 1:], -fb)
    u = p[:, :-2] - p[:, 1:-1]
    w = p[:, 2:] - p[:, 1:-1]
    lu = np.linalg.norm(u, axis=2, keepdims=True)
    lw = np.linalg.norm(w, axis=2, keepdims=True)
    cos_t = (u * w).sum(axis=2, keepdims=True) / (lu * lw)
    pre = -ka * (cos_t - np.cos(theta0))
    fa = pre * (w / (lu * lw) - cos_t * u / lu**2)
    fc = pre * (u / (lu * lw) - cos_t * w / lw**2)
    np.add.at(out, chains[:, :-2], fa)
    np.add.at(out, chains[:, 2:], fc)
    np.add.at(out, chains[:, 1:-1], -(fa + fc))
    return out
