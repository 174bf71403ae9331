"""All the gels of a world in one compiled call per step and part.

Every world runs through :class:`GelBatch`, a lone gel in a world being a batch of one.
It stacks the arrays of all gels (node positions and velocities, the derived geometry,
U and W, contact forces, the exchange stencils) and rebinds each gel's, chemistry's and
world slot's arrays as *views* into the stacks, so every gel keeps its own arrays and API
(the recorder, the detailed checks and the limits read them), while the world calls one
kernel per part for all gels: :func:`chemotaxis.batch_mechanics.batch_mechanics` (geometry,
pressure, F1 + F2 + contact, mobility and the floor; full or force-only), :func:`batch_exchange` (probes, fluxes, spread to the
grid), :func:`batch_chemistry` (transport and reaction with the budget terms),
:func:`batch_handover`, :func:`batch_state_ok`, :func:`gel_amounts`, and the power
iterations of the mechanical limits in lockstep (:func:`gels.checks.mechanical_rates`).

The topology is renumbered once into the stacks (element nodes, incidence, face
neighbours, surface rows point into the stacked arrays).  Each batch kernel loops over
the gels and, within a gel, calls the per-element (per-node, per-face) functions that
the lone gel uses too (the pieces of :func:`gels.mechanics.element_one`,
:func:`gels.transport.transport_one`,
:func:`gels.bz_reaction.react_element`, :func:`chemotaxis.exchange.probe_stencils`,
:func:`chemotaxis.exchange.solution_fluxes`), so every formula is written once.  The
kernels with a loop over gels run it in parallel (``prange``; each gel's arrays are
written by one thread only, the integer counts are exact, the spread to the grid is
serial), so they give the same bits on any thread count (tested); :meth:`World.stepping`
picks one or all threads by timing (:class:`gels.threads.ThreadChooser`).

A world's gels have the plain BZ chemistry and no filaments (:func:`require_batchable`);
a lone gel of another kind runs with :class:`gels.stepping.SingleGelStepper`.  The world
calls :meth:`GelBatch.sync` at the start of every step: state arrays (node positions,
U, W) or parameter sets (``gel.params``, the chemistry's ``params``) replaced from
outside since the last step are taken over (values copied into new stacks); the flags
(floor, transport, reaction, advection) are read again after
:meth:`World.invalidate_state`.  Knows arrays, gels and chemistries; nothing about the
grid as an object.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from chemotaxis.batch_mechanics import FORCES, FULL, PRESSURE, batch_mechanics
from chemotaxis.exchange import (STATUS_BLOCKED, probe_stencils, solution_fluxes,
                                 spread_to_grid)
from gels.bz import BZChemistry
from chemotaxis.state_checks import mechanics_ok
from gels.checks import mechanical_rates, start_vector
from chemotaxis.occupancy import nearest_element
from gels.bz_reaction import IMPLICIT_MAX_ITER, amounts_state_ok, implicit_stage_1, react_element
from gel_errors import ParameterError
from gels.transport import transport_one

FLOOR_FREE, FLOOR_Z, FLOOR_ANCHORED = 0, 1, 2


# -- kernels -------------------------------------------------------------------------

@njit(cache=True)
def gel_amounts(amount, element_start):
    """``sum(U_g.sum() for g in gels)``: per-gel sums added in gel order."""
    total = 0.0
    for g in range(element_start.shape[0] - 1):
        total += amount[element_start[g]:element_start[g + 1]].sum()
    return total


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
                   inv_cell_volume, spread=True, stencils=True):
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
                           solvent_rate[s0:s1], probe_cell[s0:s1], status[s0:s1])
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


@njit(cache=True, parallel=True, error_model="numpy")
def batch_chemistry(element_start, face_start, U, W, element_volume, element_phi,
                    element_centroid, face_area_vectors, face_neighbor, surface_index,
                    element_nodes, node_velocity, flux, direct, ut, light, transport, advect,
                    reaction, eps, q, f, scheme, dt, rate, inflow, reaction_change, fallback,
                    do_transport=True, do_reaction=True):
    """:meth:`gels.bz.BZChemistry.step` of every gel: transport of u (docs/model.md,
    "Transport") and the reaction (R 10-13, "BZ reaction").

    ``do_transport`` / ``do_reaction`` false leave that part out for every gel (the Heun
    coupling, :meth:`chemotaxis.world.World._explicit_heun`, runs the transport in two stages and the
    reaction once); a part left out leaves its outputs (``inflow``, ``reaction_change``,
    ``fallback``) as they were.

    The surface flux ``flux`` and the source ``direct`` were set by the exchange, ``ut``
    is the solvent concentration it computed from the same U, ``light`` the Phi of every
    element (zero where dark).  Stacked arrays in one numbering (``face_neighbor``,
    ``surface_index`` and ``element_nodes`` point into the stacks).  Per gel:
    ``U += dt (transport + direct)``, ``inflow[g] = dt * sum(flux_g)``, the reaction of
    :func:`gels.bz_reaction.react_element`, ``reaction_change[g]`` (sum of U after minus
    before) and ``fallback[g]`` (the elements that sub-stepped).
    """
    for g in prange(element_start.shape[0] - 1):
        e0 = element_start[g]
        e1 = element_start[g + 1]
        if do_transport:
            inflow[g] = 0.0
        if transport[g] and do_transport:
            adv = advect[g]
            for m in range(e0, e1):
                acc = transport_one(ut, element_phi, element_centroid, face_area_vectors,
                                    face_neighbor, surface_index, element_nodes,
                                    node_velocity, flux, adv, m) + direct[m]
                rate[m] = acc
                U[m] += dt * acc
            inflow[g] = dt * flux[face_start[g]:face_start[g + 1]].sum()
        if not do_reaction:
            continue
        fallback[g] = 0
        if reaction[g]:
            before = U[e0:e1].sum()
            n_fb = 0
            for i in range(e0, e1):
                n_fb += react_element(U, W, element_volume, element_phi, light[i], i, dt,
                                      eps[g], q[g], f[g], scheme[g])
            fallback[g] = n_fb
            reaction_change[g] = U[e0:e1].sum() - before


@njit(cache=True, parallel=True, error_model="numpy")
def batch_implicit_reaction(element_start, U, W, element_volume, element_phi, light, reaction,
                            eps, q, f, c, rho_U, rho_W, unconverged):
    """An implicit reaction stage of the coupled step for every element of every reacting
    gel, in place on the amounts: ``Y - c V R(Y / V) = B``, B the amounts on entry
    (:func:`gels.bz_reaction.implicit_stage_1` at fixed volume and phi).  ``rho_U``,
    ``rho_W`` receive the increments ``Y - B`` (the reaction's part of the stage, which
    the budget counts); ``unconverged[g]`` the elements whose Newton iteration did not
    converge.  Elements of gels without reaction keep their amounts (increments 0)."""
    for g in prange(element_start.shape[0] - 1):
        e0 = element_start[g]
        e1 = element_start[g + 1]
        bad = 0
        for i in range(e0, e1):
            if not reaction[g]:
                rho_U[i] = 0.0
                rho_W[i] = 0.0
                continue
            vol = element_volume[i]
            u, v, it = implicit_stage_1(U[i] / vol, W[i] / vol, 1.0 - element_phi[i],
                                        light[i], c, eps[g], q[g], f[g])
            if it > IMPLICIT_MAX_ITER:
                bad += 1
            rho_U[i] = u * vol - U[i]
            rho_W[i] = v * vol - W[i]
            U[i] += rho_U[i]
            W[i] += rho_W[i]
        unconverged[g] = bad


@njit(cache=True)
def batch_handover(element_start, U, element_volume, element_phi, element_centroid,
                   new_cells, new_start, covered, old_cells, old_start, uncovered, u_flat, h,
                   ny, nz, cell_volume):
    """The world's hand-over of u between grid cells and gels, for every gel.

    Per gel, in gel order: each covered cell (``new_cells`` where ``covered``) gives its
    amount ``u h^3`` to the nearest element and is emptied; then each uncovered cell
    (``old_cells`` where ``uncovered``) receives from its nearest element
    ``min(ut h^3, U / (2 k))`` (at least 0; ``k`` the uncovered cells that element
    serves), all amounts taken from the U after the covered cells' gifts
    (docs/model.md, "Occupancy and hand-over"; the numpy oracle is
    :func:`chemotaxis.reference.handover_reference`).
    """
    for g in range(element_start.shape[0] - 1):
        e0 = element_start[g]
        e1 = element_start[g + 1]
        for i in range(new_start[g], new_start[g + 1]):
            if covered[i]:
                c = new_cells[i]
                ci, rem = divmod(c, ny * nz)
                cj, ck = divmod(rem, nz)
                m = nearest_element(element_centroid, e0, e1, (ci + 0.5) * h,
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
                m = nearest_element(element_centroid, e0, e1, (ci + 0.5) * h,
                                    (cj + 0.5) * h, (ck + 0.5) * h)
                elem[j] = m
                cells[j] = c
                counts[m - e0] += 1
                j += 1
        amount = np.empty(n_un)
        for j in range(n_un):
            m = elem[j]
            ut = U[m] / (element_volume[m] * (1.0 - element_phi[m]))
            amount[j] = max(min(ut * cell_volume, 0.5 * U[m] / counts[m - e0]), 0.0)
        for j in range(n_un):
            U[elem[j]] -= amount[j]
            u_flat[cells[j]] = amount[j] / cell_volume


# -- the batch -----------------------------------------------------------------------

def _offsets(counts):
    return np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)


def require_batchable(gels) -> None:
    """Refuse gels that the batch kernels cannot step (only plain BZ, no filaments)."""
    for i, g in enumerate(gels):
        if g.filaments is not None or type(g.chemistry) is not BZChemistry:
            raise ParameterError(f"gels[{i}]", f"{type(g.chemistry).__name__} gel"
                                 + (" with filaments" if g.filaments is not None else ""),
                                 "a plain BZ gel without filaments in a world (a lone gel of "
                                 "another kind runs with gels.stepping.SingleGelStepper)")


class GelBatch:
    """Stacked arrays of a world's gels, with the gels' arrays as views into them.

    ``slots`` are the world's per-gel work records (:class:`chemotaxis.world.GelSlot`);
    their contact forces and exchange arrays are stacked too.
    """

    # work arrays of the mechanics pass (made on first use, left out of checkpoints)
    node_force = node_phi = corner_f1 = corner_faces = None
    _parts_current = False  # corner_f1 / corner_faces belong to the current nodes

    def __init__(self, slots):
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
        self.light = np.zeros(int(self.element_start[-1]))  # Phi per element, zero where dark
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
        self.ut = self._stack_attr(slots, "ut", es)
        self.direct = self._stack_attr(slots, "direct", es)
        for s in slots:
            s.gel.chemistry.source_rate = s.direct
        for attr in self._SLOT_FACES:
            setattr(self, attr, self._stack_attr(slots, attr, fs))
        self.flux = self._stack_attr([c.surface for c in chems], "flux", fs)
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
        self.scheme = np.array([g.chemistry.scheme_id for g in gels], dtype=np.int64)
        self.transport = np.array([g.chemistry.transport for g in gels], dtype=np.bool_)
        self.reaction = np.array([g.chemistry.reaction for g in gels], dtype=np.bool_)
        self.advect = np.array([g.chemistry.advection for g in gels], dtype=np.bool_)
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
        """Every gel's :meth:`gels.Gel.compute_velocity` with the full geometry
        (:func:`chemotaxis.batch_mechanics.batch_mechanics`)."""
        self._mechanics(with_extra, FULL)
        self._parts_current = True
        for g in self.gels:
            g.geometry_current = True

    def forces_only(self, with_extra):
        """The node velocities of the current positions and W, force-only: the face
        vectors, centroids and corner Jacobians stay those of the last full pass
        (:meth:`velocity`), so the gels' geometry is marked stale."""
        self._mechanics(with_extra, FORCES)
        self._parts_current = False
        for g in self.gels:
            g.geometry_current = False

    def pressure_only(self, with_extra):
        """The node velocities after a change of W at the nodes of the last full pass
        (:meth:`velocity`), from its stored volumes and W-free corner forces: the same
        numbers as a full pass.  Without such a pass since the nodes last moved (or after
        a restore) it takes a full pass."""
        if not self._parts_current or self.corner_f1 is None:
            self.velocity(with_extra)
            return
        self._mechanics(with_extra, PRESSURE)

    def __getstate__(self):
        state = self.__dict__.copy()
        for name in self._WORK:  # work arrays, remade on first use
            state.pop(name, None)
        state.pop("_parts_current", None)
        return state

    _WORK = ("node_force", "node_phi", "corner_f1", "corner_faces")

    def _mechanics(self, with_extra, kind):
        n, e = int(self.node_start[-1]), int(self.element_start[-1])
        if self.node_force is None or self.node_force.shape[0] != n:  # restored, or new
            self.node_force = np.zeros((n, 3))
            self.node_phi = np.zeros(n)
        if self.corner_f1 is None or self.corner_f1.shape[0] != e:
            self.corner_f1 = np.zeros((e, 8, 3))
            self.corner_faces = np.zeros((e, 8, 3))
        batch_mechanics(self.node_start, self.element_start, self.node_positions,
                        self.element_nodes, self.W, self.pi_factor, 2, self.chi0, self.chi1,
                        self.c0v0, self.phi0, self.lambda0, self.node_element_start,
                        self.extra_force if with_extra else _NO_FORCE, self.floor_mode, kind,
                        self.face_area_vectors, self.element_volume, self.element_centroid,
                        self.element_phi, self.element_pressure, self.element_min_jacobian,
                        self.corner_f1, self.corner_faces, self.node_force, self.node_phi,
                        self.node_velocity)

    def mechanical_rates(self, with_extra, seed=0):
        """:func:`gels.checks.mechanical_rates` of every gel, one force-only pass per
        evaluation; leaves the full state (:meth:`velocity`) of the current positions."""
        def evaluate():
            self.forces_only(with_extra)
            return self.node_velocity
        rates = mechanical_rates(self.node_positions, self.node_start,
                                 [start_vector(g, seed) for g in self.gels], evaluate)
        self.velocity(with_extra)
        return rates

    def move(self, h):
        """``r += h v`` for every gel (:meth:`gels.Gel.move_nodes`)."""
        self.node_positions += h * self.node_velocity
        self._parts_current = False
        for g in self.gels:
            g.geometry_current = False

    def set_positions(self, positions):
        """Copy ``positions`` into every gel's nodes (their geometry goes stale)."""
        np.copyto(self.node_positions, positions)
        self._parts_current = False
        for g in self.gels:
            g.geometry_current = False

    def state_ok(self) -> bool:
        return bool(batch_state_ok(self.node_positions, self.element_min_jacobian,
                                   self.element_phi, self.U, self.W, self.element_volume,
                                   self.element_start, self.q))

    def exchange(self, labels, h, shape, u_flat, dt, inv_cell_volume, spread=True,
                 stencils=True) -> int:
        """Every gel's probes (unless ``stencils`` is false: the last call's, see
        :func:`batch_exchange`), fluxes and (unless ``spread`` is false) spread to the
        grid; returns the number of faces that exchange directly with another gel."""
        nx, ny, nz = shape
        return int(batch_exchange(self.face_start, self.element_start, self.U,
                                  self.element_volume, self.node_positions, self.element_nodes,
                                  self.element_centroid, self.element_phi,
                                  self.face_area_vectors, self.node_velocity,
                                  self.surface_faces, labels, h, nx, ny, nz, u_flat,
                                  self.advect, self.ut, self.cells, self.weights,
                                  self.conductance, self.solvent_rate, self.probe_cell,
                                  self.status, self.flux, self.direct, dt, inv_cell_volume,
                                  spread, stencils))

    def spread(self, u_flat, dt, inv_cell_volume) -> None:
        """Spread ``dt`` times the fluxes of the last exchange to the grid."""
        spread_to_grid(self.cells, self.weights, self.status, self.flux, dt, inv_cell_volume,
                       u_flat)

    def chemistry(self, dt, time, transport=True, reaction=True) -> float:
        """Every gel's chemistry step; returns the reaction's change of U summed over gels
        (the world's ``reaction_gels``) and sets each chemistry's step attributes.

        ``transport`` / ``reaction`` false leave that part out (see :func:`batch_chemistry`):
        without the transport ``last_surface_inflow`` stays, without the reaction the
        return is 0 and the reaction attributes stay."""
        es = self.element_start
        if reaction:
            for i, g in enumerate(self.gels):
                if g.chemistry.light is not None:
                    g.chemistry.light.evaluate(g.element_centroid, time,
                                               self.light[es[i]:es[i + 1]])
        batch_chemistry(self.element_start, self.face_start, self.U, self.W,
                        self.element_volume, self.element_phi, self.element_centroid,
                        self.face_area_vectors, self.face_neighbor, self.surface_index,
                        self.element_nodes, self.node_velocity, self.flux, self.direct,
                        self.ut, self.light, self.transport, self.advect, self.reaction, self.eps,
                        self.q, self.f, self.scheme, dt, self.rate, self.inflow,
                        self.reaction_change, self.fallback, transport, reaction)
        total = 0.0
        if transport:
            for g, amount in zip(self.gels, self.inflow.tolist()):
                g.chemistry.last_surface_inflow = amount
        if not reaction:
            return total
        change = self.reaction_change.tolist()
        fallback = self.fallback.tolist()
        reacting = self.reaction.tolist()
        for i, g in enumerate(self.gels):
            chem = g.chemistry
            if reacting[i]:
                chem.fallback_elements += fallback[i]
                chem.last_reaction_change = change[i]
            total += chem.last_reaction_change
        return total

    def implicit_reaction(self, c, time, rho_U, rho_W) -> int:
        """:func:`batch_implicit_reaction` with ``c = gamma dt``; the light at ``time``.
        Returns the number of elements whose Newton iteration did not converge."""
        es = self.element_start
        for i, g in enumerate(self.gels):
            if g.chemistry.light is not None:
                g.chemistry.light.evaluate(g.element_centroid, time,
                                           self.light[es[i]:es[i + 1]])
        batch_implicit_reaction(es, self.U, self.W, self.element_volume, self.element_phi,
                                self.light, self.reaction, self.eps, self.q, self.f, c,
                                rho_U, rho_W, self.fallback)
        return int(self.fallback.sum())

    def handover(self, new_cells, new_start, covered, old_cells, old_start, uncovered, u_flat,
                 h, shape, cell_volume):
        batch_handover(self.element_start, self.U, self.element_volume, self.element_phi,
                       self.element_centroid, new_cells, new_start, covered, old_cells,
                       old_start, uncovered, u_flat, h, shape[1], shape[2], cell_volume)

    def amount_in_gels(self) -> float:
        return float(gel_amounts(self.U, self.element_start))


_NO_FORCE = np.zeros((0, 3), dtype=np.float64)

