"""All the gels of a world in one compiled call per step and part.

A world of many small gels spent as much time in per-gel Python glue (one kernel
call per gel and part, the floor constraint, the sums of the budget) as in the
kernels.  :class:`GelBatch` stacks the arrays of all gels (node positions and
velocities, the derived geometry, U and W, contact forces, the exchange stencils)
and rebinds each gel's, chemistry's and world slot's arrays as *views* into the
stacks, so every gel keeps its own arrays and API (a lone gel's kernels, the limits,
the recorder and the checks still work on them), while the world calls one kernel
per part for all gels: :func:`batch_velocity` (geometry, pressure, F1 + F2 +
contact, mobility and the floor), :func:`batch_exchange` (probes, fluxes, spread to
the grid), :func:`batch_chemistry` (transport and reaction with the budget terms),
:func:`batch_handover`, :func:`batch_state_ok`, :func:`gel_amounts`, and the power
iterations of the mechanical limits in lockstep (:meth:`GelBatch.mechanical_rates`).

The topology is renumbered once into the stacks (element nodes, incidence, face
neighbours, surface rows point into the stacked arrays).  Each batch kernel loops over
the gels and, within a gel, runs the per-element (or per-node, per-face) code of the
single-gel kernels (:func:`gels.element_kernel.element_range`, :func:`gels.mechanics.gather_one`,
:func:`gels.transport._transport_one`, :func:`chemotaxis.exchange.probe_stencils` and
:func:`chemotaxis.exchange.solution_fluxes`, the reaction of
:func:`gels.bz_reaction.reaction_on_amounts`), so results are bitwise those of the
per-gel calls (tested).  The sums of U that the budget takes
are :func:`numpy_sum`, numpy's pairwise summation order, so they equal ``U.sum()``
bitwise (tested against numpy).  The kernels with a loop over gels run it in parallel
(``prange``; each gel's arrays are written by one thread only, the integer counts are
exact, the spread to the grid is serial), so they give the same bits on any thread
count (tested); :meth:`World.run` picks one or all threads by timing
(:class:`gels.threads.ThreadChooser`).

Only worlds whose gels all have the plain BZ chemistry and no filaments are batched
(others take the per-gel path); the chemistry batch also needs a solution grid and
no light.  The world calls :meth:`GelBatch.sync` at the start of every step: state
arrays (node positions, U, W) or parameter sets (``gel.params``, the chemistry's
``params``) replaced from outside since the last step are taken over (values copied into
new stacks), as the per-gel calls read them anew; the flags (floor, transport,
reaction, advection) are read again after :meth:`World.invalidate_state`.
Knows arrays, gels and chemistries; nothing about the grid as an object.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from chemotaxis.exchange import (STATUS_BLOCKED, probe_stencils, solution_fluxes,
                                 spread_to_grid)
from gels.bz import BZChemistry
from chemotaxis.state_checks import mechanics_ok
from gels.bz_reaction import _ros2_safe_1, _rates1, amounts_state_ok
from gels.element_kernel import element_range
from gels.mechanics import gather_one
from gels.transport import _transport_one

FLOOR_FREE, FLOOR_Z, FLOOR_ANCHORED = 0, 1, 2


# -- kernels -------------------------------------------------------------------------

@njit(cache=True)
def _pairwise(a, lo, n):
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    if n <= 128:
        r0 = a[lo]
        r1 = a[lo + 1]
        r2 = a[lo + 2]
        r3 = a[lo + 3]
        r4 = a[lo + 4]
        r5 = a[lo + 5]
        r6 = a[lo + 6]
        r7 = a[lo + 7]
        i = 8
        stop = n - (n % 8)
        while i < stop:
            j = lo + i
            r0 += a[j]
            r1 += a[j + 1]
            r2 += a[j + 2]
            r3 += a[j + 3]
            r4 += a[j + 4]
            r5 += a[j + 5]
            r6 += a[j + 6]
            r7 += a[j + 7]
            i += 8
        res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
        while i < n:
            res += a[lo + i]
            i += 1
        return res
    n2 = n // 2
    n2 -= n2 % 8
    return _pairwise(a, lo, n2) + _pairwise(a, lo + n2, n - n2)


@njit(cache=True)
def numpy_sum(values, lo, hi):
    """``values[lo:hi].sum()`` in numpy's order (pairwise, blocks of 8 below 128 items).

    Bitwise equal to numpy's sum of a contiguous float64 array (tested on many sizes).
    """
    return 0.0 + _pairwise(values, lo, hi - lo)


@njit(cache=True)
def gel_amounts(amount, element_start):
    """``sum(U_g.sum() for g in gels)``: per-gel numpy sums added in gel order."""
    total = 0.0
    for g in range(element_start.shape[0] - 1):
        total += numpy_sum(amount, element_start[g], element_start[g + 1])
    return total


@njit(cache=True, parallel=True)
def batch_velocity(node_start, element_start, node_positions, element_nodes, W, pi_factor,
                   pi_power, chi0, chi1, c0v0, phi0, lambda0, node_element_start, node_element,
                   node_element_local, extra_force, floor_mode, face_area_vectors,
                   element_volume, element_centroid, element_phi, element_pressure,
                   element_min_jacobian, node_contrib, node_velocity):
    """:meth:`gels.Gel.compute_velocity` of every gel (BZ interaction, no filaments).

    Stacked arrays in one numbering: nodes of gel g in rows
    ``node_start[g]:node_start[g+1]``, elements in ``element_start[g]:...``;
    ``element_nodes`` and the CSR incidence point into the stacks.
    ``pi_c = W * pi_factor[g]`` with power ``pi_power`` (``chi* W / phi0`` and 2 for BZ).
    ``extra_force (N, 3)`` or ``(0, 3)``; ``floor_mode`` per node: 0 free, 1 zero z
    velocity, 2 anchored.
    """
    has_extra = extra_force.shape[0] > 0
    for g in prange(node_start.shape[0] - 1):
        element_range(node_positions, element_nodes, element_start[g], element_start[g + 1],
                      W, pi_factor[g], pi_power, chi0[g], chi1[g], c0v0[g], phi0[g],
                      face_area_vectors, element_volume, element_centroid, element_phi,
                      element_pressure, element_min_jacobian, node_contrib)
        for n in range(node_start[g], node_start[g + 1]):
            gather_one(node_element_start, node_element, node_element_local, node_contrib,
                       element_phi, extra_force, has_extra, True, lambda0[g], phi0[g],
                       node_velocity, n)
            mode = floor_mode[n]
            if mode == 2:
                node_velocity[n, 0] = 0.0
                node_velocity[n, 1] = 0.0
                node_velocity[n, 2] = 0.0
            elif mode == 1:
                node_velocity[n, 2] = 0.0


@njit(cache=True)
def batch_state_ok(node_positions, element_min_jacobian, element_phi, U, W, element_volume,
                   element_start, q):
    """True when every gel passes :func:`chemotaxis.state_checks.mechanics_ok` and its
    chemistry's :func:`gels.bz_reaction.amounts_state_ok` (``q`` per gel)."""
    if not mechanics_ok(node_positions, element_min_jacobian, element_phi):
        return False
    for g in range(element_start.shape[0] - 1):
        s, e = element_start[g], element_start[g + 1]
        if not amounts_state_ok(U[s:e], W[s:e], element_volume[s:e], element_phi[s:e], q[g]):
            return False
    return True


@njit(cache=True, parallel=True)
def batch_exchange(face_start, element_start, U, element_volume, node_positions, element_nodes,
                   element_centroid, element_phi, face_area_vectors, node_velocity,
                   surface_faces, labels, h, nx, ny, nz, u_flat, advect, ut, cells, weights,
                   conductance, solvent_rate, probe_cell, status, flux, direct, dt,
                   inv_cell_volume):
    """:func:`chemotaxis.exchange.gel_exchange` of every gel, then every gel's
    :func:`chemotaxis.exchange.spread_to_grid`, in gel order (the world's order).

    Stacked arrays in one numbering (``surface_faces`` rows hold stacked element
    indices; gel g's faces are rows ``face_start[g]:face_start[g+1]``); ``advect`` is
    the same for all gels.
    Returns the number of faces that exchange directly with another gel.
    """
    n_direct = 0
    for g in prange(face_start.shape[0] - 1):
        for m in range(element_start[g], element_start[g + 1]):
            ut[m] = U[m] / (element_volume[m] * (1.0 - element_phi[m]))
            direct[m] = 0.0
        s0 = face_start[g]
        s1 = face_start[g + 1]
        probe_stencils(node_positions, element_nodes, element_centroid, element_phi,
                       face_area_vectors, node_velocity, surface_faces[s0:s1], labels, h, nx,
                       ny, nz, cells[s0:s1], weights[s0:s1], conductance[s0:s1],
                       solvent_rate[s0:s1], probe_cell[s0:s1], status[s0:s1])
        solution_fluxes(u_flat, cells[s0:s1], weights[s0:s1], status[s0:s1],
                        conductance[s0:s1], solvent_rate[s0:s1], ut, surface_faces[s0:s1],
                        advect, flux[s0:s1])
        for s in range(s0, s1):
            if status[s] == STATUS_BLOCKED and probe_cell[s] >= 0:
                owner = labels[probe_cell[s]]
                if owner >= 0 and owner != g:
                    n_direct += 1
    # serial: faces of different gels may share cells
    spread_to_grid(cells, weights, status, flux, dt, inv_cell_volume, u_flat)
    return n_direct


@njit(cache=True, parallel=True, error_model="numpy")
def batch_chemistry(element_start, face_start, U, W, element_volume, element_phi,
                    element_centroid, face_area_vectors, face_neighbor, surface_index,
                    element_nodes, node_velocity, flux, direct, ut, transport, advect,
                    reaction, eps, q, f, scheme, dt, rate, inflow, reaction_change, fallback):
    """:meth:`gels.bz.BZChemistry.step` of every gel (dark, surface flux ``flux`` and
    source ``direct`` set by the exchange, ``ut`` the solvent concentration it computed
    from the same U).  Stacked arrays in one numbering (``face_neighbor``,
    ``surface_index`` and ``element_nodes`` point into the stacks).

    Per gel: transport with the source and the explicit update (as
    :func:`gels.transport.transport_update`), ``inflow[g] = dt * sum(flux_g)``, the
    reaction on the amounts (as :func:`gels.bz_reaction.reaction_on_amounts`) and
    ``reaction_change[g]`` (sum of U after minus before, numpy's sums),
    ``fallback[g]`` the elements that sub-stepped.
    """
    for g in prange(element_start.shape[0] - 1):
        e0 = element_start[g]
        e1 = element_start[g + 1]
        s0 = face_start[g]
        s1 = face_start[g + 1]
        inflow[g] = 0.0
        if transport[g]:
            adv = advect[g]
            for m in range(e0, e1):
                acc = _transport_one(ut, element_phi, element_centroid, face_area_vectors,
                                     face_neighbor, surface_index, element_nodes,
                                     node_velocity, flux, adv, m)
                acc += direct[m]
                rate[m] = acc
                U[m] += dt * acc
            inflow[g] = dt * numpy_sum(flux, s0, s1)
        fallback[g] = 0
        if reaction[g]:
            before = numpy_sum(U, e0, e1)
            sid = scheme[g]
            eg = eps[g]
            qg = q[g]
            fg = f[g]
            n_fb = 0
            for i in range(e0, e1):
                vol = element_volume[i]
                u = U[i] / vol
                v = W[i] / vol
                if sid == 0:
                    ru, rv = _rates1(u, v, 1.0 - element_phi[i], 0.0, eg, qg, fg)
                    u += dt * ru
                    v += dt * rv
                else:
                    u, v, ns = _ros2_safe_1(u, v, 1.0 - element_phi[i], 0.0, dt, eg, qg, fg)
                    if ns > 1:
                        n_fb += 1
                U[i] = u * vol
                W[i] = v * vol
            fallback[g] = n_fb
            reaction_change[g] = numpy_sum(U, e0, e1) - before


@njit(cache=True, inline="always")
def _np_minimum(a, b):
    """``np.minimum`` of two floats (NaN propagates)."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a <= b else b


@njit(cache=True, inline="always")
def _np_maximum(a, b):
    """``np.maximum`` of two floats (NaN propagates)."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a >= b else b


@njit(cache=True)
def _nearest_element(element_centroid, e0, e1, x, y, z):
    """:func:`chemotaxis.occupancy.nearest_points` of one point among elements e0:e1."""
    best = np.inf
    arg = 0
    for m in range(e1 - e0):
        dx = element_centroid[e0 + m, 0] - x
        dy = element_centroid[e0 + m, 1] - y
        dz = element_centroid[e0 + m, 2] - z
        d = dx * dx + dy * dy + dz * dz
        if d < best:
            best = d
            arg = m
    return e0 + arg


@njit(cache=True)
def batch_handover(element_start, U, element_volume, element_phi, element_centroid,
                   new_cells, new_start, covered, old_cells, old_start, uncovered, u_flat, h,
                   ny, nz, cell_volume):
    """The world's hand-over of u (:meth:`chemotaxis.world.World._handover`) for every gel.

    Per gel, in gel order: each covered cell (``new_cells`` where ``covered``) gives its
    amount ``u h^3`` to the nearest element and is emptied; then each uncovered cell
    (``old_cells`` where ``uncovered``) receives from its nearest element
    ``min(ut h^3, U / (2 k))`` (at least 0; ``k`` the uncovered cells that element
    serves), all amounts taken from the U after the covered cells' gifts.  The same
    operations in the same order as the numpy form, so bitwise equal.
    """
    for g in range(element_start.shape[0] - 1):
        e0 = element_start[g]
        e1 = element_start[g + 1]
        for i in range(new_start[g], new_start[g + 1]):
            if covered[i]:
                c = new_cells[i]
                ci, rem = divmod(c, ny * nz)
                cj, ck = divmod(rem, nz)
                m = _nearest_element(element_centroid, e0, e1, (ci + 0.5) * h,
                                     (cj + 0.5) * h, (ck + 0.5) * h)
                U[m] += u_flat[c] * cell_volume
                u_flat[c] = 0.0
        a = old_start[g]
        b = old_start[g + 1]
        n_un = 0
        for i in range(a, b):
            if uncovered[i]:
                n_un += 1
        if n_un == 0:
            continue
        elem = np.empty(n_un, dtype=np.int64)
        cells = np.empty(n_un, dtype=np.int64)
        counts = np.zeros(e1 - e0, dtype=np.int64)
        j = 0
        for i in range(a, b):
            if uncovered[i]:
                c = old_cells[i]
                ci, rem = divmod(c, ny * nz)
                cj, ck = divmod(rem, nz)
                m = _nearest_element(element_centroid, e0, e1, (ci + 0.5) * h,
                                     (cj + 0.5) * h, (ck + 0.5) * h)
                elem[j] = m
                cells[j] = c
                counts[m - e0] += 1
                j += 1
        amount = np.empty(n_un)
        for j in range(n_un):
            m = elem[j]
            ut = U[m] / (element_volume[m] * (1.0 - element_phi[m]))
            x = _np_minimum(ut * cell_volume, 0.5 * U[m] / counts[m - e0])
            amount[j] = _np_maximum(x, 0.0)
        for j in range(n_un):
            U[elem[j]] -= amount[j]
            u_flat[cells[j]] = amount[j] / cell_volume


# -- the batch -----------------------------------------------------------------------

def _offsets(counts):
    return np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)


def batchable(gels) -> bool:
    """True when every gel can go through :func:`batch_velocity` (plain BZ, no filaments)."""
    return all(g.filaments is None and type(g.chemistry) is BZChemistry
               and g.chemistry.W is not None for g in gels)


class GelBatch:
    """Stacked arrays of a world's gels, with the gels' arrays as views into them.

    ``slots`` are the world's per-gel work records (:class:`chemotaxis.world._GelSlot`);
    their contact forces and exchange arrays are stacked too.
    """

    def __init__(self, slots, with_grid, with_chemistry):
        self.slots = list(slots)
        gels = [s.gel for s in self.slots]
        self.gels = gels
        meshes = [g.mesh for g in gels]
        self.node_start = _offsets([m.n_nodes for m in meshes])
        self.element_start = _offsets([m.n_elements for m in meshes])
        self.face_start = _offsets([m.surface_faces.shape[0] for m in meshes])
        ns, es, fs = self.node_start, self.element_start, self.face_start

        def stacked(parts):
            return np.ascontiguousarray(np.concatenate(parts), dtype=np.int64)

        def shifted(a, by):  # -1 (none) stays -1
            a = np.asarray(a, dtype=np.int64)
            return np.where(a >= 0, a + by, a)

        # one numbering for all gels: indices point into the stacks
        self.element_nodes = stacked([m.element_nodes + ns[i] for i, m in enumerate(meshes)])
        incidence = _offsets([m.node_element.size for m in meshes])
        self.node_element_start = stacked(
            [m.node_element_start[:-1] + incidence[i] for i, m in enumerate(meshes)]
            + [incidence[-1:]])
        self.node_element = stacked([m.node_element + es[i] for i, m in enumerate(meshes)])
        self.node_element_local = stacked([m.node_element_local for m in meshes])
        self.face_neighbor = stacked([shifted(m.face_neighbor, es[i])
                                      for i, m in enumerate(meshes)])
        self.surface_index = stacked([shifted(m.surface_index, fs[i])
                                      for i, m in enumerate(meshes)])
        faces = [np.asarray(m.surface_faces, dtype=np.int64).copy() for m in meshes]
        for i, f in enumerate(faces):
            f[:, 0] += es[i]
        self.surface_faces = stacked(faces)
        self.with_grid = bool(with_grid)
        self.with_chemistry = bool(with_chemistry) and self.with_grid
        self.rate = np.zeros(int(self.element_start[-1]))
        n = len(gels)
        self.inflow = np.zeros(n)
        self.reaction_change = np.zeros(n)
        self.fallback = np.zeros(n, dtype=np.int64)
        self.exchange_cells = sum(s.cells.size for s in self.slots)
        self.triangles = stacked([s.triangles for s in self.slots])
        self.triangle_start = _offsets([s.triangles.shape[0] for s in self.slots])
        self.surface_nodes = stacked([s.surface_nodes for s in self.slots])
        self.surface_node_start = _offsets([s.surface_nodes.size for s in self.slots])
        self._stack()

    # the arrays stacked: (owner getter, attribute, which start array)
    _GEL = ("node_positions", "node_velocity"), ("face_area_vectors", "element_volume",
                                                "element_centroid", "element_phi",
                                                "element_pressure", "element_min_jacobian",
                                                "node_contrib")
    _SLOT_FACES = ("cells", "weights", "conductance", "solvent_rate", "probe_cell", "status")

    def _stack_attr(self, owners, attr, start):
        stacked = np.ascontiguousarray(np.concatenate([getattr(o, attr) for o in owners]))
        for i, o in enumerate(owners):
            setattr(o, attr, stacked[start[i]:start[i + 1]])
        return stacked

    def _stack(self):
        """Copy the current arrays into new stacks and rebind every owner to its view."""
        gels, slots = self.gels, self.slots
        chems = [g.chemistry for g in gels]
        ns, es, fs = self.node_start, self.element_start, self.face_start
        self.node_positions = self._stack_attr(gels, "node_positions", ns)
        self.node_velocity = self._stack_attr(gels, "node_velocity", ns)
        for attr in self._GEL[1]:
            setattr(self, attr, self._stack_attr(gels, attr, es))
        self.U = self._stack_attr(chems, "U", es)
        self.W = self._stack_attr(chems, "W", es)
        self.extra_force = self._stack_attr(slots, "extra_force", ns)
        if self.with_grid:
            self.ut = self._stack_attr(slots, "ut", es)
            self.direct = self._stack_attr(slots, "direct", es)
            for s in slots:
                s.gel.chemistry.source_rate = s.direct
            for attr in self._SLOT_FACES:
                setattr(self, attr, self._stack_attr(slots, attr, fs))
            surfaces = [c.surface for c in chems]
            self.flux = self._stack_attr(surfaces, "flux", fs)
        self.refresh_parameters()

    def refresh_parameters(self):
        """Per-gel parameters and flags, read from the gels now."""
        gels = self.gels
        self._bound = [(g, g.chemistry, g.node_positions, g.chemistry.U, g.chemistry.W, g.params,
                        g.chemistry.params) for g in gels]
        self.chi0 = np.array([g.params.chi0 for g in gels], dtype=np.float64)
        self.chi1 = np.array([g.params.chi1 for g in gels], dtype=np.float64)
        self.c0v0 = np.array([g.params.c0v0 for g in gels], dtype=np.float64)
        self.phi0 = np.array([g.params.phi0 for g in gels], dtype=np.float64)
        self.lambda0 = np.array([g.params.lambda0 for g in gels], dtype=np.float64)
        self.pi_factor = np.array([g.chemistry.params.chi_star / g.params.phi0 for g in gels],
                                  dtype=np.float64)
        self.q = np.array([g.chemistry.params.q for g in gels], dtype=np.float64)
        self.eps = np.array([g.chemistry.params.eps for g in gels], dtype=np.float64)
        self.f = np.array([g.chemistry.params.f for g in gels], dtype=np.float64)
        self.scheme = np.array([g.chemistry._scheme_id for g in gels], dtype=np.int64)
        self.transport = np.array([g.chemistry.transport for g in gels], dtype=np.bool_)
        self.reaction = np.array([g.chemistry.reaction for g in gels], dtype=np.bool_)
        self.advect = np.array([g.chemistry.advection for g in gels], dtype=np.bool_)
        self._uniform_advection = bool(self.advect.all() or not self.advect.any())
        mode = np.zeros(int(self.node_start[-1]), dtype=np.int64)
        for i, g in enumerate(gels):
            bottom = self.node_start[i] + g.mesh.bottom_nodes
            if g.anchor_bottom:
                mode[bottom] = FLOOR_ANCHORED
            elif g.fix_floor:
                mode[bottom] = FLOOR_Z
        self.floor_mode = mode

    def still_bound(self) -> bool:
        """True when no gel's state arrays or parameters were replaced since last read."""
        for g, chem, pos, u, w, params, chem_params in self._bound:
            if (g.node_positions is not pos or chem.U is not u or chem.W is not w
                    or g.params is not params or chem.params is not chem_params):
                return False
        return True

    def sync(self):
        """Take over arrays or parameter sets replaced since the last step."""
        if not self.still_bound():
            self.revalidate()

    def revalidate(self):
        """After an outside change: restack if arrays were rebound, re-read the parameters."""
        rebound = not self.still_bound() or any(
            g.element_volume.base is not self.element_volume
            or g.node_velocity.base is not self.node_velocity for g in self.gels)
        if rebound:
            self._stack()
        else:
            self.refresh_parameters()

    # -- the parts of a step -------------------------------------------------------------
    def velocity(self, with_extra):
        """Every gel's :meth:`gels.Gel.compute_velocity`."""
        batch_velocity(self.node_start, self.element_start, self.node_positions, self.element_nodes, self.W,
                       self.pi_factor, 2, self.chi0, self.chi1, self.c0v0, self.phi0,
                       self.lambda0, self.node_element_start, self.node_element,
                       self.node_element_local,
                       self.extra_force if with_extra else _NO_FORCE, self.floor_mode,
                       self.face_area_vectors, self.element_volume, self.element_centroid,
                       self.element_phi, self.element_pressure, self.element_min_jacobian,
                       self.node_contrib, self.node_velocity)
        for g in self.gels:
            g.geometry_current = True

    def mechanical_rates(self, with_extra, iterations=60, seed=0):
        """:func:`gels.checks.mechanical_rate` of every gel, the power iterations in
        lockstep with one batched velocity per evaluation (bitwise the per-gel rates:
        each gel's vectors see the same operations; a gel whose iteration stopped is
        evaluated at its own positions and ignored).  Leaves the velocities of the
        current positions computed, as the per-gel form does."""
        from gels.checks import start_vector
        gels = self.gels
        ns = self.node_start
        pos0 = self.node_positions.copy()
        vecs = [start_vector(g, seed) for g in gels]
        rates = [0.0] * len(gels)
        active = [True] * len(gels)
        h = 1e-6
        try:
            for _ in range(iterations):
                if not any(active):
                    break
                for sign in (1.0, -1.0):
                    for i, g in enumerate(gels):
                        a, b = ns[i], ns[i + 1]
                        self.node_positions[a:b] = (pos0[a:b] + h * vecs[i] if sign > 0
                                                    else pos0[a:b] - h * vecs[i]) \
                            if active[i] else pos0[a:b]
                    self.velocity(with_extra)
                    if sign > 0:
                        vp = self.node_velocity.copy()
                vm = self.node_velocity
                for i in range(len(gels)):
                    if not active[i]:
                        continue
                    a, b = ns[i], ns[i + 1]
                    jv = (vp[a:b] - vm[a:b]) / (2.0 * h)
                    norm = np.linalg.norm(jv)
                    if norm == 0.0:
                        active[i] = False
                        continue
                    rates[i] = norm
                    vecs[i] = jv / norm
        finally:
            self.node_positions[...] = pos0
            self.velocity(with_extra)
        return [float(r) for r in rates]

    def move(self, h):
        """``r += h v`` for every gel (:meth:`gels.Gel.move_nodes`)."""
        self.node_positions += h * self.node_velocity
        for g in self.gels:
            g.geometry_current = False

    def state_ok(self) -> bool:
        return bool(batch_state_ok(self.node_positions, self.element_min_jacobian,
                                   self.element_phi, self.U, self.W, self.element_volume,
                                   self.element_start, self.q))

    def exchange(self, labels, h, shape, u_flat, dt, inv_cell_volume) -> int:
        nx, ny, nz = shape
        if not self._uniform_advection:
            return None  # gels that differ in advection: the caller takes the per-gel path
        return int(batch_exchange(self.face_start, self.element_start, self.U,
                                  self.element_volume, self.node_positions, self.element_nodes,
                                  self.element_centroid, self.element_phi,
                                  self.face_area_vectors, self.node_velocity,
                                  self.surface_faces, labels, h, nx, ny, nz, u_flat,
                                  bool(self.advect[0]), self.ut, self.cells, self.weights,
                                  self.conductance, self.solvent_rate, self.probe_cell,
                                  self.status, self.flux, self.direct, dt, inv_cell_volume))

    def chemistry(self, dt) -> float:
        """Every gel's chemistry step; returns the reaction's change of U summed over gels
        (the world's ``reaction_gels``) and sets each chemistry's step attributes."""
        batch_chemistry(self.element_start, self.face_start, self.U, self.W,
                        self.element_volume, self.element_phi, self.element_centroid,
                        self.face_area_vectors, self.face_neighbor, self.surface_index,
                        self.element_nodes, self.node_velocity, self.flux, self.direct,
                        self.ut, self.transport, self.advect, self.reaction, self.eps,
                        self.q, self.f, self.scheme, dt, self.rate, self.inflow,
                        self.reaction_change, self.fallback)
        total = 0.0
        inflow = self.inflow.tolist()
        change = self.reaction_change.tolist()
        fallback = self.fallback.tolist()
        reaction = self.reaction.tolist()
        for i, g in enumerate(self.gels):
            chem = g.chemistry
            chem.last_surface_inflow = inflow[i]
            if reaction[i]:
                chem.fallback_elements += fallback[i]
                chem.last_reaction_change = change[i]
            total += chem.last_reaction_change
        return total

    def handover(self, new_cells, new_start, covered, old_cells, old_start, uncovered, u_flat,
                 h, shape, cell_volume):
        batch_handover(self.element_start, self.U, self.element_volume, self.element_phi,
                       self.element_centroid, new_cells, new_start, covered, old_cells,
                       old_start, uncovered, u_flat, h, shape[1], shape[2], cell_volume)

    def amount_in_gels(self) -> float:
        return float(gel_amounts(self.U, self.element_start))


_NO_FORCE = np.zeros((0, 3), dtype=np.float64)

