"""All the gels of a world in one compiled call per step and part.

Every world runs through :class:`GelBatch`, a lone gel in a world being a batch of one.
It stacks the arrays of all gels (node positions and velocities, the derived geometry,
U and W, contact forces, the exchange stencils) and rebinds each gel's, chemistry's and
world slot's arrays as *views* into the stacks, so every gel keeps its own arrays and API
(the recorder, the detailed checks and the limits read them), while the world calls one
kernel per part for all gels, each in a module of its own:
:func:`chemotaxis.batch.mechanics.batch_mechanics` (geometry, pressure, F1 + F2 + contact,
mobility and the floor; full, force-only or pressure-only),
:func:`chemotaxis.batch.exchange.batch_exchange` (probes, fluxes, spread to the grid),
:func:`chemotaxis.batch.chemistry.batch_chemistry` (transport and reaction with the budget
terms) and :func:`chemotaxis.batch.chemistry.batch_implicit_reaction`,
:func:`chemotaxis.batch.handover.batch_handover`, :func:`chemotaxis.batch.checks.batch_state_ok`
and :func:`chemotaxis.batch.checks.gel_amounts` (all importable from here too), and the
power iterations of the mechanical limits in lockstep (:func:`gels.checks.mechanical_rates`).

The topology is renumbered once into the stacks (element nodes, incidence, face
neighbours, surface rows point into the stacked arrays).  Each batch kernel loops over
the gels and, within a gel, calls the per-element (per-node, per-face) functions that
the lone gel uses too (the block formulas of :mod:`gels.element_block`,
:func:`gels.transport.transport_one`,
:func:`gels.bz_reaction.react_element`, :func:`chemotaxis.exchange.probe_stencils`,
:func:`chemotaxis.exchange.solution_fluxes`), so every formula is written once.  The
kernels with a loop over gels run it in parallel (``prange``; each gel's arrays are
written by one thread only, the integer counts are exact, the spread to the grid is
serial), so they give the same bits on any thread count (tested); :meth:`World.stepping`
picks one or all threads by timing (:class:`chemotaxis.batch.threads.ThreadChooser`).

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

from chemotaxis.batch.chemistry import batch_chemistry, batch_implicit_reaction
from chemotaxis.batch.checks import batch_state_ok, gel_amounts
from chemotaxis.batch.exchange import batch_exchange
from chemotaxis.batch.handover import batch_handover
from chemotaxis.batch.mechanics import FORCES, FULL, PRESSURE, batch_mechanics
from chemotaxis.exchange import spread_to_grid
from gels.bz import BZChemistry
from gels.checks import mechanical_rates, start_vector
from gel_errors import ParameterError

#: the stacked kernels, importable from here as before the split
__all__ = ["GelBatch", "require_batchable", "batch_chemistry", "batch_implicit_reaction",
           "batch_state_ok", "gel_amounts", "batch_exchange", "batch_handover",
           "FLOOR_FREE", "FLOOR_Z", "FLOOR_ANCHORED"]

FLOOR_FREE, FLOOR_Z, FLOOR_ANCHORED = 0, 1, 2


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
        self.guard_k = np.array([g.params.corner_guard for g in gels], dtype=np.float64)
        self.guard_j = np.array([g.params.corner_guard_below for g in gels], dtype=np.float64)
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
        (:func:`chemotaxis.batch.mechanics.batch_mechanics`)."""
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

    def ensure_work(self):
        """Make the mechanics pass's work arrays (after a restore, or new)."""
        n, e = int(self.node_start[-1]), int(self.element_start[-1])
        if self.node_force is None or self.node_force.shape[0] != n:  # restored, or new
            self.node_force = np.zeros((n, 3))
            self.node_phi = np.zeros(n)
        if self.corner_f1 is None or self.corner_f1.shape[0] != e:
            self.corner_f1 = np.zeros((e, 8, 3))
            self.corner_faces = np.zeros((e, 8, 3))

    def _mechanics(self, with_extra, kind):
        self.ensure_work()
        batch_mechanics(self.node_start, self.element_start, self.node_positions,
                        self.element_nodes, self.W, self.pi_factor, 2, self.chi0, self.chi1,
                        self.c0v0, self.phi0, self.lambda0, self.node_element_start,
                        self.extra_force if with_extra else _NO_FORCE, self.floor_mode, kind,
                        self.face_area_vectors, self.element_volume, self.element_centroid,
                        self.element_phi, self.element_pressure, self.element_min_jacobian,
                        self.corner_f1, self.corner_faces, self.node_force, self.node_phi,
                        self.node_velocity, self.guard_k, self.guard_j)

    def mechanical_rates(self, with_extra, seed=0):
        """:func:`gels.checks.mechanical_rates` of every gel, one force-only pass per
        evaluation; leaves the full state (:meth:`velocity`) of the current positions."""
        def evaluate():
            self.forces_only(with_extra)
            return self.node_velocity
        return mechanical_rates(self.node_positions, self.node_start,
                                [start_vector(g, seed) for g in self.gels], evaluate,
                                restore=lambda: self.velocity(with_extra))

    def move(self, h):
        """``r += h v`` for every gel (:meth:`gels.Gel.move_nodes`)."""
        self.node_positions += h * self.node_velocity
        self._parts_current = False
        for g in self.gels:
            g.geometry_current = False

    def set_positions(self, positions):
        """Copy ``positions`` into every gel's nodes (their geometry goes stale)."""
        np.copyto(self.node_positions, positions)
        self.positions_changed()

    def positions_changed(self):
        """The nodes were moved in place (a compiled move): their geometry goes stale."""
        self._parts_current = False
        for g in self.gels:
            g.geometry_current = False

    def state_ok(self) -> bool:
        return bool(batch_state_ok(self.node_positions, self.element_min_jacobian,
                                   self.element_phi, self.U, self.W, self.element_volume,
                                   self.element_start, self.q))

    def exchange(self, labels, h, shape, u_flat, dt, inv_cell_volume, spread=True,
                 stencils=True, diffusivity=1.0) -> int:
        """Every gel's probes (unless ``stencils`` is false: the last call's, see
        :func:`batch_exchange`), fluxes and (unless ``spread`` is false) spread to the
        grid; returns the number of faces that exchange directly with another gel.
        ``diffusivity`` is the solution's ``D``."""
        nx, ny, nz = shape
        return int(batch_exchange(self.face_start, self.element_start, self.U,
                                  self.element_volume, self.node_positions, self.element_nodes,
                                  self.element_centroid, self.element_phi,
                                  self.face_area_vectors, self.node_velocity,
                                  self.surface_faces, labels, h, nx, ny, nz, u_flat,
                                  self.advect, self.ut, self.cells, self.weights,
                                  self.conductance, self.solvent_rate, self.probe_cell,
                                  self.status, self.flux, self.direct, dt, inv_cell_volume,
                                  spread, stencils, float(diffusivity)))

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

