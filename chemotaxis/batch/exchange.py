"""The stacked exchange of every gel's surface faces with the solution grid.

One compiled call per exchange for all gels of a world (:meth:`chemotaxis.batch.GelBatch.exchange`),
each gel's faces by the per-face functions of :mod:`chemotaxis.exchange` that a lone
gel uses too (docs/model.md, "Exchange between gels and solution").
"""

from __future__ import annotations

from numba import njit, prange

from chemotaxis.exchange import (STATUS_BLOCKED, direct_conductance, probe_stencils,
                                 solution_fluxes, spread_to_grid)
from chemotaxis.occupancy import nearest_element
from gels.transport import face_probe_point


@njit(cache=True, parallel=True)
def batch_exchange(face_start, element_start, U, element_volume, node_positions, element_nodes,
                   element_centroid, element_phi, face_area_vectors, node_velocity,
                   surface_faces, labels, h, nx, ny, nz, u_flat, advect, ut, cells, weights,
                   conductance, solvent_rate, probe_cell, status, flux, direct, dt,
                   inv_cell_volume, spread=True, stencils=True, diffusivity=1.0):
    """One gel's side of the exchange for every gel: the solvent concentration
    ``ut = U / (V (1 - phi))``, ``direct`` zeroed, :func:`chemotaxis.exchange.probe_stencils`
    and :func:`chemotaxis.exchange.solution_fluxes`; then every gel's
    :func:`chemotaxis.exchange.spread_to_grid`, in gel order.

    Stacked arrays in one numbering (``surface_faces`` rows hold stacked element
    indices; gel g's faces are rows ``face_start[g]:face_start[g+1]``); ``advect`` is
    per gel.
    Returns the number of faces that exchange directly with another gel.  ``spread``
    false leaves the grid untouched (the Heun coupling spreads the fluxes after the
    solution step, :meth:`GelBatch.spread`).  ``stencils`` false keeps the stencils,
    conductances, solvent rates and statuses of the last call and recomputes only ``ut``
    and the fluxes: right when neither the nodes, their velocities nor the occupancy have
    changed since (the second stage of the Heun coupling), and then the same numbers.
    ``diffusivity`` is the solution's ``D`` (the faces' conductance, :func:`probe_stencils`).

    Equation: docs/model.md, "Exchange between gels and solution".
    """
    n_direct = 0
    for g in prange(face_start.shape[0] - 1):
        for m in range(element_start[g], element_start[g + 1]):
            ut[m] = U[m] / (element_volume[m] * (1.0 - element_phi[m]))
            direct[m] = 0.0
        s0 = face_start[g]
        s1 = face_start[g + 1]
        if stencils:
            probe_stencils(node_positions, element_nodes, element_centroid, element_phi,
                           face_area_vectors, node_velocity, surface_faces[s0:s1], labels, h,
                           nx, ny, nz, cells[s0:s1], weights[s0:s1], conductance[s0:s1],
                           solvent_rate[s0:s1], probe_cell[s0:s1], status[s0:s1],
                           diffusivity)
        solution_fluxes(u_flat, cells[s0:s1], weights[s0:s1], status[s0:s1],
                        conductance[s0:s1], solvent_rate[s0:s1], ut, surface_faces[s0:s1],
                        advect[g], flux[s0:s1])
        for s in range(s0, s1):
            if status[s] == STATUS_BLOCKED and probe_cell[s] >= 0:
                owner = labels[probe_cell[s]]
                if owner >= 0 and owner != g:
                    n_direct += 1
    if spread:  # serial: faces of different gels may share cells
        spread_to_grid(cells, weights, status, flux, dt, inv_cell_volume, u_flat)
    return n_direct


@njit(cache=True)
def batch_direct_exchange(face_start, element_start, surface_faces, status, probe_cell, labels,
                          node_positions, element_nodes, element_centroid, element_phi,
                          face_area_vectors, ut, direct, scale=1.0):
    """The direct exchange between touching gels, for every gel, in gel and face order: a
    blocked face of gel g whose probe (the mirror of its element's centre in the face) lies
    in a cell of another gel exchanges ``q = G (ut_b - ut_a)`` with that gel's element
    nearest to the probe (:func:`gels.transport.face_probe_point`), ``G`` the interior-rule
    conductance of :func:`chemotaxis.exchange.direct_conductance` (0 when the face looks
    away) times ``scale`` (the scene's ``chemistry.direct_exchange``; 1 is the interior
    rule, bit for bit), added to ``direct`` of one and taken from the other (docs/model.md,
    "Exchange between gels and solution").  Stacked arrays in one numbering; serial, so the order of
    the sums is fixed.  The numpy reference is
    :func:`chemotaxis.reference.direct_exchange_reference` (tested equal to round-off).
    Returns the element centres it measured (``World.work["direct_exchange_scans"]``: each
    direct face scans the elements of the gel it meets, so the work grows with the direct
    faces, each gel's own, not with the number of gels)."""
    scans = 0
    for g in range(face_start.shape[0] - 1):
        for s in range(face_start[g], face_start[g + 1]):
            if status[s] != STATUS_BLOCKED or probe_cell[s] < 0:
                continue
            other = labels[probe_cell[s]]
            if other < 0 or other == g:
                continue
            m = surface_faces[s, 0]
            f = surface_faces[s, 1]
            px, py, pz = face_probe_point(node_positions, element_nodes, element_centroid, m,
                                          f)
            mb = nearest_element(element_centroid, element_start[other],
                                 element_start[other + 1], px, py, pz)
            scans += element_start[other + 1] - element_start[other]
            cond = scale * direct_conductance(
                element_phi[m], element_phi[mb], face_area_vectors[m, f, 0],
                face_area_vectors[m, f, 1], face_area_vectors[m, f, 2],
                element_centroid[mb, 0] - element_centroid[m, 0],
                element_centroid[mb, 1] - element_centroid[m, 1],
                element_centroid[mb, 2] - element_centroid[m, 2])
            if cond == 0.0:
                continue
            q = cond * (ut[mb] - ut[m])
            direct[m] += q
            direct[mb] -= q
    return scans
