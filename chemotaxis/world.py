"""The multi-gel world: gels on a frictionless floor in a box of solution.

:class:`World` holds the gels, the solution grid (every world has one; a lone gel in a
fixed bath runs with :class:`gels.stepping.SingleGelStepper`), the contact model
(optional: one gel needs none) and the light, owns the clock and advances everything
together.  The default step (``coupling="symmetric"``) is the palindrome
``M(dt/2) C(dt) M(dt/2)`` of :meth:`World._step_symmetric`: the node move by RKC2 in two
halves around the occupancy update and the chemistry by the IMEX scheme ARS(2,2,2),
second order with moving gels (docs/model.md, "Coupled step").  The earlier steps
(``"heun"``, ``"euler"``) run, in one step of length dt:

1. mechanics state of every gel at ``r_n``: contact forces, then one fused pass
   (geometry, pressure, node velocities with the floor constraint);
2. checks on that state (finite, phi in (0, 1), no inverted element, no overlap,
   u > -q a^2);
3. the explicit part: exchange of every surface face with the solution grid (probes,
   weights) and with touching gels, applied to both sides (:mod:`chemotaxis.exchange`),
   the transport in each gel and the solution step (diffusion + reaction), by Heun's
   method (``coupling="heun"``, :meth:`World._explicit_heun`) or one forward-Euler stage
   (``"euler"``); then the BZ reaction in each gel over dt (docs/model.md, "Coupled
   step");
4. node move, in sub-steps when the mechanical or contact limit is below dt,
   contact forces refreshed at each sub-step;
5. occupancy of the grid from the new surfaces, with the hand-over of u from
   covered cells to gels and from gels to uncovered cells;
6. the activator budget of the step.

Step 1 of the next step is computed at the end of this one, right after the move
(positions and the catalyst are final then, so it is the same state), and serves the
hand-over of step 5 too: the gels are measured once per step.  Code that changes
what the mechanics reads between steps (node positions, W, gel parameters such as a
temperature) must call :meth:`World.invalidate_state` before the next step; so must code
that writes into the grid's u in place (the budget's pass over u at the end of a step
also answers the next step's check for a finite u; assigning ``grid.u = ...`` is seen).
The gels' arrays are views into the stacks of :mod:`chemotaxis.batch`: one compiled
call per part serves all gels, a lone gel being a batch of one.  A world holds plain BZ
gels without filaments in a box of solution; a lone gel of another kind, or one in a
fixed bath, runs with :class:`gels.stepping.SingleGelStepper`.
The checks of step 2 are compiled yes/no passes (:mod:`chemotaxis.state_checks`);
only a failing state runs the Python checks that build the error.
"""

from __future__ import annotations

import math
import time as _time
from contextlib import contextmanager

import numba
import numpy as np

from chemotaxis.batch import GelBatch, require_batchable
from chemotaxis.exchange import STATUS_BLOCKED, direct_conductance
from chemotaxis.labels import relabel
from chemotaxis.occupancy import cells_inside_surfaces, nearest_points
from chemotaxis.contact_geometry import boxes_near
from chemotaxis.state_checks import all_finite, overlap_free
from gels.checks import check_mechanics
from gels.constitutive import mobility
from gel_errors import ParameterError, StabilityError, require_finite
from gels.mesh import FACE_NODES, surface_triangles
from gels.rkc import coefficients as rkc_coefficients, stages_for
from gels.rkc import stage_combination as rkc_stage_combination
from gels.simulation import Callback, Simulation, steps_of
from gels.surface import PrescribedSurface
from gels.threads import (PARALLEL_MIN_CELLS, PARALLEL_MIN_ELEMENTS, ThreadChooser,
                          outer_threads, threads_for)


COUPLINGS = ("euler", "heun", "symmetric")
#: the most a node may move in one RKC2 step of the symmetric step's node move (L0; a
#: half step that moved a collapsing 8^3 gel's nodes by 0.8 L0 inverted an element)
MAX_NODE_MOVE = 0.5
MAX_MOVE_PARTS = 1000
#: L0 added to the reach a move's nodes can close, before the contact's rate is left out
#: of the move's stage count (:meth:`World._contact_rate_in_move`)
NEAR_GUARD = 0.1
#: simulated time between two limit estimates of the symmetric step (500 steps of 0.025)
LIMIT_INTERVAL = 12.5
#: ARS(2,2,2): gamma = 1 - 1/sqrt(2), delta = 1 - 1/(2 gamma)
ARS_GAMMA = 1.0 - 1.0 / math.sqrt(2.0)
ARS_DELTA = 1.0 - 1.0 / (2.0 * ARS_GAMMA)


class GelSlot:
    """Per-gel work arrays of the world (stencils, fluxes, occupancy)."""

    def __init__(self, gel):
        self.gel = gel
        mesh = gel.mesh
        ns = mesh.surface_faces.shape[0]
        self.triangles = surface_triangles(mesh)
        self.surface_nodes = np.unique(self.triangles)
        self.cells = np.zeros((ns, 8), dtype=np.int64)
        self.weights = np.zeros((ns, 8))
        self.conductance = np.zeros(ns)
        self.solvent_rate = np.zeros(ns)
        self.probe_cell = np.zeros(ns, dtype=np.int64)
        self.status = np.zeros(ns, dtype=np.int64)
        self.ut = np.zeros(mesh.n_elements)
        self.occupied = np.zeros(0, dtype=np.int64)
        self.extra_force = np.zeros((mesh.n_nodes, 3))
        self.direct = np.zeros(mesh.n_elements)


class World:
    """Gels on the floor of a box of solution.

    Parameters
    ----------
    gels : list of :class:`gels.Gel` with the plain BZ chemistry and no filaments (their
        bottom layer at z = 0)
    grid : :class:`solution_field.SolutionGrid`, the box of solution
    contact : :class:`chemotaxis.contact.Contact` or None
    dt : time step
    mechanics_substeps : int >= 1 or "auto" (the "heun" and "euler" steps; the symmetric
        step's RKC2 move takes its own stages)
    safety : fraction of the mechanical limit used by "auto" sub-cycling, and of the RKC2
        stability interval the symmetric step's move may fill
    check_every, limit_every : cadence of the checks and of the limit estimates (steps;
        default every 12.5 T0 with the symmetric step, 500 steps otherwise)
    coupling : "symmetric" (default; :meth:`_step_symmetric`), "heun" or "euler" (the
        earlier first-order steps; see :meth:`_step`)
    adaptive_threads : in :meth:`run`, time the batched steps on one thread and on all of
        numba's threads now and then and use the faster (:class:`gels.threads.ThreadChooser`;
        results do not depend on it); false keeps small gels on one thread
    """

    #: a world pickled before the coupling option existed ran the one-stage step, and
    #: continues with it; the Heun work arrays are made on first use
    coupling = "euler"
    _heun_U = _heun_inflow = None
    _rkc_work = _imex_work = None
    _gel_rate = _contact_rate_bound = _well_rate_bound = 0.0  # the move's rates (refresh_limits)
    #: elements whose implicit reaction stage did not converge (the symmetric step)
    implicit_unconverged = 0
    #: diagnostics of the order study (``studies.order_study``): ``hold_nodes`` keeps every
    #: node where it is (no move, so no hand-over either); ``hold_occupancy`` lets the
    #: nodes move but keeps the cells' owners (no hand-over)
    hold_nodes = False
    hold_occupancy = False

    def __init__(self, gels, grid, contact=None, dt=0.02, mechanics_substeps="auto",
                 safety=0.5, check_every=1, limit_every=None, adaptive_threads=True,
                 coupling="symmetric"):
        if not gels:
            raise ParameterError("gels", gels, "at least one gel")
        require_batchable(gels)
        if grid is None:
            raise ParameterError("grid", grid, "a SolutionGrid (a lone gel in a fixed bath runs "
                                 "with gels.stepping.SingleGelStepper)")
        self.gels = list(gels)
        self.grid = grid
        self.contact = contact if len(self.gels) > 1 else None  # one gel: no contact search
        self.dt = require_finite("dt", dt)
        if self.dt <= 0:
            raise ParameterError("dt", dt, "dt > 0")
        if mechanics_substeps != "auto" and (isinstance(mechanics_substeps, bool)
                                             or int(mechanics_substeps) != mechanics_substeps
                                             or mechanics_substeps < 1):
            raise ParameterError("mechanics_substeps", mechanics_substeps,
                                 "an integer >= 1 or 'auto'")
        self.mechanics_substeps = mechanics_substeps
        if coupling not in COUPLINGS:
            raise ParameterError("coupling", coupling, f"one of {', '.join(COUPLINGS)}")
        self.coupling = coupling
        self.safety = float(safety)
        self.check_every = int(check_every)
        if limit_every is None:
            # the symmetric step refreshes its limits on a clock: its RKC2 move takes its
            # stage count from them, and a long dt would otherwise refresh them rarely
            limit_every = (max(1, round(LIMIT_INTERVAL / self.dt)) if coupling == "symmetric"
                           else 500)
        self.limit_every = int(limit_every)
        self.adaptive_threads = bool(adaptive_threads)
        self.slots = [GelSlot(g) for g in self.gels]
        counts = [g.mesh.n_nodes for g in self.gels]
        self._node_start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        self._all_triangles = np.ascontiguousarray(
            np.concatenate([s.triangles for s in self.slots]), dtype=np.int64)
        self._triangle_start = np.concatenate(
            [[0], np.cumsum([s.triangles.shape[0] for s in self.slots])]).astype(np.int64)
        self._state_current = False  # velocities and contact forces of the current nodes
        self._occupied_cells = self._occupied_start = None  # labelled cells per gel (CSR)
        self._grid_finite_at = None  # (step, u assignments) the last budget pass answered
        self._grid_finite = False
        self._threads_held = False  # inside stepping(): its thread block holds for every step
        self._largest_elements = max(g.mesh.n_elements for g in self.gels)
        self._chooser = None
        #: items the last step visited, by part (the scaling test checks they grow linearly
        #: with elements plus cells): labelled cells old and new, stencil cells of the
        #: exchange, surface nodes and triangles of the gel pairs the contact searched
        self.work = {"occupancy_cells": 0, "exchange_cells": 0, "contact_items": 0}
        for g in self.gels:
            g.fix_floor = True
        for slot in self.slots:
            chem = slot.gel.chemistry
            chem.surface = PrescribedSurface(slot.gel.mesh.surface_faces.shape[0])
            chem.source_rate = slot.direct
        self.labels = -np.ones(int(np.prod(grid.shape)), dtype=np.int64)
        self._cell_volume = grid.h ** 3
        self._check_grid_holds_gels()
        self._batch = GelBatch(self.slots)
        self.update_occupancy(handover=False)
        self.step_count = 0
        self.time = 0.0
        self.n_sub = 1
        self.limits = {}
        self.binding_limit = None
        self.max_substeps_used = 1
        self.budget = {"gels": self.amount_in_gels(), "solution": self.amount_in_solution(),
                       "reaction_gels": 0.0, "reaction_solution": 0.0, "wall_loss": 0.0,
                       "residual": 0.0, "max_step_residual": 0.0}
        self.timers = {"gels": 0.0, "solution": 0.0, "exchange": 0.0, "contact": 0.0}

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_batch"] = None  # views do not survive pickling: rebuilt from the gels' arrays
        state["_threads_held"] = False  # a checkpoint is written inside run()
        state.pop("_heun_U", None)  # work arrays, remade on first use
        state.pop("_heun_inflow", None)
        state.pop("_rkc_work", None)
        state.pop("_imex_work", None)
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._batch = GelBatch(self.slots)

    # -- amounts ---------------------------------------------------------------------
    def amount_in_gels(self) -> float:
        return self._batch.amount_in_gels()

    def amount_in_solution(self) -> float:
        return self.grid.total_amount()

    # -- geometry of the box -----------------------------------------------------------
    def _check_grid_holds_gels(self, margin=1.0):
        h = self.grid.h
        size = np.array(self.grid.shape) * h
        for gi, g in enumerate(self.gels):
            lo = g.node_positions.min(axis=0)
            hi = g.node_positions.max(axis=0)
            if (lo[:2] < margin).any() or (hi[:2] > size[:2] - margin).any() or hi[2] > size[2] - margin:
                raise ParameterError(
                    "box", f"grid {tuple(size.tolist())} (shape {self.grid.shape}, h {h})",
                    f"a box holding gel {gi} (spans {lo.round(3).tolist()} to "
                    f"{hi.round(3).tolist()}) with a margin of {margin} on every side but the floor")

    # -- occupancy and hand-over ----------------------------------------------------------
    def update_occupancy(self, handover=True):
        """Occupancy of the grid from the current surfaces, with the hand-over of u.

        The labels change only at the cells the gels covered or uncovered
        (:func:`chemotaxis.labels.relabel`), and so does the grid's mask
        (:meth:`SolutionGrid.mark_cells`); the first call sets the whole mask.
        """
        grid = self.grid
        nx, ny, nz = grid.shape
        stacked = self._batch.node_positions
        new_cells, new_start = cells_inside_surfaces(stacked, self._node_start,
                                                     self._all_triangles, self._triangle_start,
                                                     grid.h, nx, ny, nz)
        old_cells = self._occupied_cells
        if old_cells is None:
            old_cells = np.concatenate([s.occupied for s in self.slots])
            old_start = np.concatenate(
                [[0], np.cumsum([s.occupied.size for s in self.slots])]).astype(np.int64)
        else:
            old_start = self._occupied_start
        covered = np.empty(new_cells.size, dtype=np.bool_)
        uncovered = np.empty(old_cells.size, dtype=np.bool_)
        n_covered, n_uncovered = relabel(self.labels, old_cells, old_start, new_cells,
                                         new_start, covered, uncovered)
        changed = bool(n_covered.any() or n_uncovered.any())
        if handover:
            if changed:  # most steps move no surface across a cell centre
                self._batch.handover(new_cells, new_start, covered, old_cells, old_start,
                                     uncovered, grid.u.reshape(-1), grid.h, grid.shape,
                                     self._cell_volume)
                grid.mark_cells(new_cells[covered], old_cells[uncovered])
        else:
            grid.set_occupancy((self.labels >= 0).reshape(grid.shape))
        self._occupied_cells, self._occupied_start = new_cells, new_start
        self.work["occupancy_cells"] = new_cells.size + old_cells.size
        for gi, s in enumerate(self.slots):
            s.occupied = new_cells[new_start[gi]:new_start[gi + 1]]

    # -- exchange ---------------------------------------------------------------------------
    def exchange(self, spread=True, stencils=True):
        """Every gel's probes and fluxes, then (unless ``spread`` is false) every gel's
        spread to the grid, and the direct exchange between touching gels.  ``stencils``
        false reuses the last call's probes (nodes and occupancy unchanged since)."""
        t = _time.perf_counter()
        grid = self.grid
        u_flat = grid.u.reshape(-1)
        batch = self._batch
        # the direct exchange touches neither the grid nor the fluxes, so it may come after
        if batch.exchange(self.labels, grid.h, grid.shape, u_flat, self.dt,
                          1.0 / self._cell_volume, spread, stencils):
            self._direct_exchange()
        self.work["exchange_cells"] = batch.exchange_cells
        self.timers["exchange"] += _time.perf_counter() - t

    def _direct_exchange(self):
        """Blocked faces whose probe lies in another gel exchange with its nearest element."""
        for gi, s in enumerate(self.slots):
            blocked = np.flatnonzero((s.status == STATUS_BLOCKED) & (s.probe_cell >= 0))
            if not blocked.size:
                continue
            owners = self.labels[s.probe_cell[blocked]]
            for face, other in zip(blocked, owners):
                if other < 0 or other == gi:
                    continue
                a = self.gels[gi]
                b = self.gels[other]
                m, f = a.mesh.surface_faces[face]
                face_centre = a.node_positions[a.mesh.element_nodes[m][FACE_NODES[f]]].mean(axis=0)
                probe = 2.0 * face_centre - a.element_centroid[m]
                mb = int(nearest_points(b.element_centroid, probe[None, :])[0])
                g = direct_conductance(a.element_phi[m], b.element_phi[mb],
                                       a.face_area_vectors[m, f], a.element_centroid[m],
                                       b.element_centroid[mb])
                q = g * (self.slots[other].ut[mb] - s.ut[m])
                s.direct[m] += q
                self.slots[other].direct[mb] -= q

    # -- limits --------------------------------------------------------------------------------
    def refresh_limits(self):
        limits = {}
        rates = self._batch.mechanical_rates(self.contact is not None)
        limits["mechanics"] = min(np.inf if r == 0.0 else 2.0 / r for r in rates)
        contact_rate = 0.0
        self._contact_rate_bound = 0.0
        if self.contact is not None:
            # an upper bound over the nodes: the mobility of the stiffest element
            mob = max(float(np.max(mobility(g.element_phi, g.params.lambda0, g.params.phi0)))
                      for g in self.gels)
            self._contact_rate_bound = self.contact.rate(mob)
            self._well_rate_bound = self.contact.well_rate(mob)
            if self._near_contact():
                limits["contact"] = self.contact.dt_limit(mob)
                contact_rate = self._contact_rate_bound
        for gi, s in enumerate(self.slots):
            for name, lim in s.gel.chemistry.dt_limits(s.gel).items():
                limits[name] = min(lim, limits.get(name, math.inf))
                if self.dt > lim:
                    raise StabilityError(f"dt_above_{name}_limit", where=f"gel {gi}",
                                         step=self.step_count, time=self.time, value=self.dt,
                                         limit=f"dt <= {lim:.4g}", hint=f"use dt <= {lim:.4g}")
        lim = self.grid.dt_limit()
        limits["solution"] = lim
        if self.dt > lim:
            raise StabilityError("dt_above_solution_limit", where="solution grid",
                                 step=self.step_count, time=self.time, value=self.dt,
                                 limit=f"dt <= {lim:.4g}",
                                 hint=f"use dt <= {lim:.4g} or a coarser grid")
        # the rates of the gel and of the contact springs add on a node in contact
        move_limit = 2.0 / (2.0 / limits["mechanics"] + contact_rate)
        self._gel_rate = 2.0 / limits["mechanics"]
        if self.coupling == "symmetric":
            pass  # the RKC2 move takes as many stages as its rate asks (_move_rkc)
        elif self.mechanics_substeps == "auto":
            self.n_sub = max(1, math.ceil(self.dt / (self.safety * move_limit)))
        else:
            self.n_sub = int(self.mechanics_substeps)
            if self.dt / self.n_sub > move_limit:
                raise StabilityError("dt_above_mechanical_limit", where="world",
                                     step=self.step_count, time=self.time, value=self.dt,
                                     limit=f"dt / substeps <= {move_limit:.4g}",
                                     hint="more mechanics_substeps or mechanics_substeps='auto'")
        self.max_substeps_used = max(self.max_substeps_used, self.n_sub)
        self.limits = limits
        self.binding_limit = min(limits, key=limits.get)

    def _near_contact(self, reach=2.0):
        """True if two gels, or a gel and a side wall, are within ``reach`` contact cutoffs
        (plus one unit of travel) of touching, by their bounding boxes.  Gels move well
        under a unit between two limit refreshes, so far-apart gels do not pay the contact
        stiffness in their step."""
        wall, pair = self._boxes_near(reach)
        return wall or pair

    def _boxes_near(self, reach=2.0):
        margin = reach * self.contact.cutoff + 1.0
        size = self.contact.box
        wall, pair = boxes_near(self._batch.node_positions, self._node_start, margin,
                                float(size[0]), float(size[1]))
        return bool(wall), bool(pair)

    def _contact_rate_in_move(self, travel):
        """The contact's share of the rate of a move in which no node travels more than
        ``travel``, from the contact forces of the current nodes.

        Two surfaces close by at most ``2 travel``.  Where the contact search of the current
        nodes reached that far (``Contact.reach >= cutoff + 2 travel + NEAR_GUARD``, true
        with an adhesive well), the nearest node-surface distance it found decides: the
        repulsive core's rate (``Contact.rate``) is charged only if that distance is below
        ``cutoff + 2 travel + NEAR_GUARD``, else only the well's (``Contact.well_rate``),
        when the gels' boxes are near.  Otherwise, and for the side walls, the bounding
        boxes decide, as before (:meth:`_near_contact`).  Measured in
        ``studies.bench_checkpoint``: gels that breathe in a gathered square have boxes
        near in most half moves but their surfaces within reach in only part of them."""
        c = self.contact
        wall, pair = self._boxes_near()
        if wall:
            return self._contact_rate_bound
        if not pair:
            return 0.0
        needed = c.cutoff + 2.0 * travel + NEAR_GUARD
        nearest = c.last_nearest
        if nearest is None or c.reach < needed or nearest < needed:
            return self._contact_rate_bound
        return self._well_rate_bound

    # -- stepping ------------------------------------------------------------------------------
    def _mechanics_state(self, kind="full"):
        """Contact forces and node velocities of the current nodes and W.

        ``kind``: ``"full"`` also measures the geometry (:meth:`GelBatch.velocity`);
        ``"forces"`` only the velocities (:meth:`GelBatch.forces_only`), for the RKC2 stages
        and the parts of a move, where nothing reads the geometry before the next full
        pass; ``"pressure"`` after a change of W at the nodes of the last full pass (the
        chemistry's stages): the contact forces of those nodes stand, and the velocities
        come from the stored W-free parts (:meth:`GelBatch.pressure_only`)."""
        t0 = _time.perf_counter()
        b = self._batch
        if self.contact is not None and kind != "pressure":
            self.contact.forces(b.node_positions, b.node_start, b.triangles, b.triangle_start,
                                b.surface_nodes, b.surface_node_start, b.extra_force)
            self.work["contact_items"] = self.contact.last_close_work
        t1 = _time.perf_counter()
        if kind == "full":
            b.velocity(self.contact is not None)
        elif kind == "forces":
            b.forces_only(self.contact is not None)
        else:
            b.pressure_only(self.contact is not None)
        if self.hold_nodes:  # held in place: at rest, so no solvent flows either
            b.node_velocity[:] = 0.0
        t2 = _time.perf_counter()
        self.timers["contact"] += t1 - t0
        self.timers["gels"] += t2 - t1

    def invalidate_state(self):
        """Recompute the mechanics state at the next step (after an outside change)."""
        self._state_current = False
        self._grid_finite_at = None

    def check(self):
        """The stop checks on the current state; one compiled pass each when it passes.

        :mod:`chemotaxis.state_checks` answers yes or no; only a failing state runs the
        Python checks, which raise the detailed error (the same one, in the same order).
        """
        if not self._state_passes():
            self._check_detailed()

    def _state_passes(self):
        for g in self.gels:
            g.ensure_geometry()
        if not self._batch.state_ok():
            return False
        if self.contact is not None:
            lx, ly, lz = (float(x) for x in self.contact.box)
            if not overlap_free(self._batch.node_positions, self._node_start, self._all_triangles,
                                self._triangle_start, lx, ly, lz, 1e-9):
                return False
        if self._grid_finite_at == (self.step_count,
                                                       self.grid.u_assignments):
            return self._grid_finite  # the budget of the last step looked at this same u
        return bool(all_finite(self.grid.u.reshape(-1)))

    def _check_detailed(self):
        for gi, s in enumerate(self.slots):
            check_mechanics(s.gel, step=self.step_count, time=self.time, label=f"gel {gi}")
            s.gel.chemistry.check(s.gel, step=self.step_count, time=self.time, label=f"gel {gi}")
        if self.contact is not None:
            from chemotaxis.contact_geometry import check_no_overlap
            check_no_overlap([s.gel.node_positions for s in self.slots],
                             [s.triangles for s in self.slots], self.contact.box,
                             step=self.step_count, time=self.time)
        if not np.isfinite(self.grid.u).all():
            bad = int(np.flatnonzero(~np.isfinite(self.grid.u.reshape(-1)))[0])
            raise StabilityError("non_finite", where=f"solution cell {bad}", step=self.step_count,
                                 time=self.time, value="NaN or inf", limit="finite",
                                 hint="reduce dt")

    def step(self):
        """One step of the world (see the module docstring).

        The gel-side kernels run on one thread unless a gel is large
        (:mod:`gels.threads`); the grid step uses all threads only for a large grid.
        """
        if self._threads_held:  # inside run(): its block holds them
            self._step()
            return
        with threads_for(self._largest_gel()):
            self._step()

    def _largest_gel(self):
        return self._largest_elements  # the gels of a world are fixed; their meshes too

    def _step(self):
        _t = _time
        batch = self._batch
        # the state at the current nodes: left by the last step (it moved the nodes and
        # computed it for the occupancy update), or computed here on the first step
        if self._state_current:
            self._batch.sync()  # arrays or parameter sets replaced from outside
        else:
            self._batch.revalidate()  # and the flags, after invalidate_state
            self._mechanics_state()
        if self.step_count % self.limit_every == 0:
            self.refresh_limits()  # leaves the state of the current nodes as it found it
        if self.step_count % self.check_every == 0:
            self.check()
        before = self.budget["gels"] + self.budget["solution"]  # the totals after the last step
        parts_before = self.timers["exchange"] + self.timers["solution"]
        if self.coupling == "symmetric":
            self._step_symmetric(before, parts_before)
            return
        t0 = _t.perf_counter()
        if self.coupling == "heun":
            self._explicit_heun()
            reaction_gels = batch.chemistry(self.dt, self.time, transport=False)
        else:  # forward Euler: the transport and the reaction in one call
            self.exchange()
            reaction_gels = batch.chemistry(self.dt, self.time)
            self._solution_step()
        t3 = _t.perf_counter()
        h = self.dt / self.n_sub
        for sub in range(0 if self.hold_nodes else self.n_sub):
            if sub > 0:
                self._mechanics_state("forces")
            batch.move(h)
        self._state_current = False
        t4 = _t.perf_counter()
        # the next step's mechanics state (positions and W are final for this step): its
        # geometry serves the hand-over below, so the gels are not measured twice
        self._mechanics_state()
        self._state_current = True
        t4b = _t.perf_counter()
        if not (self.hold_nodes or self.hold_occupancy):
            self.update_occupancy()
        t5 = _t.perf_counter()
        # exchange() and _solution_step() add their own times; "gels" gets the rest
        timers = self.timers
        timers["gels"] += (t4 - t0) - (timers["exchange"] + timers["solution"] - parts_before)
        timers["exchange"] += t5 - t4b
        self._account(before, reaction_gels)
        self.step_count += 1
        self.time = self.step_count * self.dt

    def _step_symmetric(self, before, parts_before):
        """The symmetric composition ``M(dt/2) C(dt) M(dt/2)`` (docs/model.md, "Coupled
        step"): the node move M by RKC2 (:func:`gels.rkc.rkc_step`) and the chemistry C at
        the frozen geometry of the mid-point by ARS(2,2,2) (:meth:`_chemistry_imex`), each
        second order, in a palindrome, so the step is second order; the hand-over runs at
        the mid-point, between the two halves of the move, where C then finds the labels of
        its geometry.

        On entry and on exit the mechanics state (geometry and node velocities) of the
        current nodes and W is computed: the next step's first half starts from it."""
        _t = _time
        half = 0.5 * self.dt
        timers = self.timers
        # the parts add their own times (mechanics state: gels and contact; exchange;
        # solution); "gels" gets the rest of the step, the occupancy goes to "exchange"
        own_before = timers["gels"] + timers["contact"] + parts_before
        t0 = _t.perf_counter()
        self._move_rkc(half)
        self._mechanics_state()
        t1 = _t.perf_counter()
        if not (self.hold_nodes or self.hold_occupancy):
            self.update_occupancy()
        t2 = _t.perf_counter()
        reaction_gels = self._chemistry_imex()
        self._mechanics_state("pressure")  # the velocities of the new W start the second half
        self._move_rkc(half)
        self._mechanics_state()
        self._state_current = True
        t3 = _t.perf_counter()
        own = (timers["gels"] + timers["contact"] + timers["exchange"] + timers["solution"]
               - own_before)
        timers["gels"] += (t3 - t0) - (t2 - t1) - own
        timers["exchange"] += t2 - t1
        self._account(before, reaction_gels)
        self.step_count += 1
        self.time = self.step_count * self.dt

    def _chemistry_imex(self):
        """The chemistry over dt at frozen geometry by the IMEX scheme ARS(2,2,2) (Ascher,
        Ruuth and Spiteri, Appl. Numer. Math. 25, 151, 1997; docs/model.md, "Coupled
        step"): the exchange, the gel transport and the solution step T explicit, the
        gels' reaction R implicit, with ``gamma = 1 - 1/sqrt(2)``, ``delta = 1 - 1/(2 gamma)``::

            Y2 = y + gamma dt T(y) + gamma dt R(Y2)
            y1 = y + dt (delta T(y) + (1 - delta) T(Y2)) + dt ((1 - gamma) R(Y2) + gamma R(y1))

        Second order, L-stable in R and stiffly accurate, so the fast reaction does not
        split from the transport.  Each T conserves the total amount (the exchange
        moves the same flux out of one side and into the other), so the step's change of
        the total is the reaction's increments plus the solution's reaction and wall loss
        (the budget, :meth:`_account`).  Returns the reaction's change of U in the gels."""
        batch, grid, dt = self._batch, self.grid, self.dt
        gamma, delta = ARS_GAMMA, ARS_DELTA
        U0, W0, T1, rho_U, rho_W = self._work_arrays("_imex_work", 5, batch.U.shape)
        np.copyto(U0, batch.U)
        np.copyto(W0, batch.W)
        # stage 1: T at y_n, over gamma dt, then the implicit reaction
        self.exchange(spread=False)
        batch.chemistry(gamma * dt, self.time, reaction=False)
        np.copyto(T1, batch.rate)
        inflow1 = batch.inflow.copy()
        grid.start_stages()
        self._solution_step(gamma * dt)
        batch.spread(grid.u.reshape(-1), gamma * dt, 1.0 / self._cell_volume)
        grid.next_stage()
        unconverged = batch.implicit_reaction(gamma * dt, self.time + gamma * dt, rho_U, rho_W)
        react = (1.0 - gamma) / gamma * float(rho_U.sum())
        # stage 2: T at Y2, then the explicit sum and the implicit reaction at t + dt.  The
        # nodes and the occupancy stay put, but the node velocities (the solvent's flow
        # in the transport and through the surface) follow W: they are evaluated at Y2
        # (the nodes have not moved since the last full pass: its geometry stands)
        self._mechanics_state("pressure")
        self.exchange(spread=False)
        U = batch.U
        np.multiply(T1, delta * dt, out=U)
        U += U0
        U += ((1.0 - gamma) / gamma) * rho_U
        np.multiply(rho_W, (1.0 - gamma) / gamma, out=batch.W)
        batch.W += W0
        batch.chemistry((1.0 - delta) * dt, self.time, reaction=False)
        self._solution_step(dt)
        batch.spread(grid.u.reshape(-1), dt, 1.0 / self._cell_volume)
        grid.finish_stages(delta / gamma, 1.0 - delta)
        unconverged += batch.implicit_reaction(gamma * dt, self.time + dt, rho_U, rho_W)
        react += float(rho_U.sum())
        self.implicit_unconverged += unconverged
        for g, a, b in zip(self.gels, inflow1.tolist(), batch.inflow.tolist()):
            g.chemistry.last_surface_inflow = delta / gamma * a + b
        return react

    def _work_arrays(self, name, count, shape):
        """``count`` work arrays of ``shape`` kept in the attribute ``name`` (remade when
        the shape differs; left out of checkpoints)."""
        arrays = getattr(self, name)
        if arrays is None or arrays[0].shape != shape:
            arrays = tuple(np.empty(shape) for _ in range(count))
            setattr(self, name, arrays)
        return arrays

    def _move_rkc(self, h):
        """The node move over ``h`` by RKC2 from the current positions and velocities
        (computed on entry), in as many parts as keep each node's travel per part within
        ``MAX_NODE_MOVE``, each part with the fewest stages whose stability interval covers
        ``h_part lambda / safety``, ``lambda`` the mechanical rate of the last limit estimate
        plus the contact's when gels are near.  Leaves the geometry stale.  The recursion
        is :func:`gels.rkc.rkc_step`'s, on the stacked arrays."""
        if self.hold_nodes:
            return
        b = self._batch
        # the gels' own rate from the last estimate; the contact's whenever two gels or a
        # gel and a wall are near now (a contact that starts between two estimates must
        # not find the move with too few stages: measured, an overlap stop otherwise)
        # a gel that collapses moves its nodes by up to 20 L0/T0: the move is cut into parts
        # that each move a node by at most MAX_NODE_MOVE (the stability bound is linear;
        # measured, an 8^3 gel's element inverted in one half step of 0.0625 moving 0.8 L0)
        travel = float(np.abs(b.node_velocity).max()) * h
        parts = (min(MAX_MOVE_PARTS, max(1, math.ceil(travel / MAX_NODE_MOVE)))
                 if math.isfinite(travel) else 1)  # not finite: the next check stops the run
        h /= parts
        rate = self._gel_rate
        if self._contact_rate_bound:
            # per part: a node travels at most travel / parts (the velocities of the start)
            rate += (self._contact_rate_bound if parts > 1
                     else self._contact_rate_in_move(travel))
        s = stages_for(h * rate / self.safety)
        self.n_sub = s * parts
        self.max_substeps_used = max(self.max_substeps_used, s * parts)
        for part in range(parts):
            if part > 0:
                self._mechanics_state("forces")
            self._rkc_step(h, s)

    def _rkc_step(self, h, s):
        """One RKC2 step of the nodes over ``h`` in ``s`` stages from the current
        positions and velocities."""
        b = self._batch
        mut1, mu, nu, mut, gt = rkc_coefficients(s)
        r = b.node_positions
        y0, f0, prev2, prev = self._work_arrays("_rkc_work", 4, b.node_positions.shape)
        np.copyto(y0, r)
        np.copyto(f0, b.node_velocity)
        np.copyto(prev2, y0)
        np.multiply(f0, mut1 * h, out=prev)
        prev += y0
        for j in range(2, s + 1):
            b.set_positions(prev)
            self._mechanics_state("forces")
            f = b.node_velocity
            # Y_j into prev2 (it holds Y_{j-2}, read once here)
            rkc_stage_combination(prev2, y0, prev, f, f0, nu[j], 1.0 - mu[j] - nu[j], mu[j],
                                  mut[j] * h, gt[j] * h)
            prev, prev2 = prev2, prev
        b.set_positions(prev)

    def _solution_step(self, dt=None):
        t = _time.perf_counter()
        dt = self.dt if dt is None else dt
        cells = self.grid.u.size
        if (cells >= PARALLEL_MIN_CELLS) == (self._largest_gel() >= PARALLEL_MIN_ELEMENTS):
            # the grid wants the thread count the gels' block already set
            self.grid.step(dt, step_index=self.step_count, time=self.time)
        else:
            with threads_for(cells, PARALLEL_MIN_CELLS):
                self.grid.step(dt, step_index=self.step_count, time=self.time)
        self.timers["solution"] += _time.perf_counter() - t

    def _explicit_heun(self):
        """The explicit part of the step (exchange, transport in the gels, solution step)
        by Heun's method: two forward-Euler stages from the same state, then the mean of
        the start and the second stage's result, for the gels' U and the grid's u alike
        (docs/model.md, "Coupled step").  Each stage conserves the total amount, so the
        mean does; the surface inflow, wall loss and solution reaction of the step are the
        means of the stages'."""
        batch = self._batch
        start = self._heun_U
        if start is None:  # a world's elements are fixed: one allocation
            start = self._heun_U = np.empty_like(batch.U)
            self._heun_inflow = np.empty_like(batch.inflow)
        np.copyto(start, batch.U)
        self.grid.start_heun()
        for stage in range(2):
            # each stage is one forward-Euler step of the whole explicit part from the
            # stage's start: the fluxes and the solution step both read that state, and the
            # fluxes reach the grid after its step (spread first, the solution step would
            # diffuse the deposit within the stage, an O(dt^2) term per step that makes
            # the mean first order: measured in tests/test_coupling_order.py)
            # the nodes and the occupancy stay put over the explicit part: the second
            # stage reuses the first stage's probes, weights and conductances
            self.exchange(spread=False, stencils=stage == 0)
            batch.chemistry(self.dt, self.time, reaction=False)
            self._solution_step()
            batch.spread(self.grid.u.reshape(-1), self.dt, 1.0 / self._cell_volume)
            if stage == 0:
                np.copyto(self._heun_inflow, batch.inflow)
        U = batch.U
        np.add(U, start, out=U)
        U *= 0.5
        self.grid.finish_heun()
        for g, a, b in zip(self.gels, self._heun_inflow.tolist(), batch.inflow.tolist()):
            g.chemistry.last_surface_inflow = 0.5 * (a + b)

    def _account(self, before, reaction_gels):
        b = self.budget
        gels_amount = self.amount_in_gels()
        # the next step's check of a finite u reads this pass's answer
        sol_amount, self._grid_finite = self.grid.total_amount_and_finite()
        self._grid_finite_at = (self.step_count + 1, self.grid.u_assignments)
        reaction_sol = self.grid.last_reaction_amount
        wall = self.grid.last_wall_loss
        residual = (gels_amount + sol_amount) - before - reaction_gels - reaction_sol + wall
        b["gels"] = gels_amount
        b["solution"] = sol_amount
        b["reaction_gels"] += reaction_gels
        b["reaction_solution"] += reaction_sol
        b["wall_loss"] += wall
        b["residual"] += residual
        scale = max(abs(gels_amount) + abs(sol_amount), 1e-300)
        b["max_step_residual"] = max(b["max_step_residual"], abs(residual) / scale)

    def run(self, t_end, record_every=None, recorder=None, every=None, stop=None):
        """Step until ``t_end`` (absolute time, so a restored world continues); a shorthand
        for :class:`gels.simulation.Simulation`.

        ``recorder(world)`` runs at t = 0 and every ``record_every``; ``every`` is an
        optional ``(n_steps, callback)`` pair (checkpoints), called after recording and
        not at the end.  ``stop()``, when given, is asked after every whole step (and its
        recording and checkpoint); a true answer ends the run there, in a consistent state.
        """
        callbacks = []
        if recorder is not None:
            callbacks.append(Callback(recorder, steps_of(record_every, self.dt)))
        if every is not None:
            callbacks.append(Callback(every[1], every[0], at_start=False, at_stop=False,
                                      geometry=False))
        return Simulation(self, t_end, callbacks, stop=stop).run()

    # -- the model protocol of gels.simulation ----------------------------------
    @contextmanager
    def stepping(self):
        """One thread block for a stretch of steps (setting the count per step costs
        microseconds); yields the function that advances one whole step, choosing the
        thread count between steps when :meth:`_thread_chooser` gives a chooser."""
        with threads_for(self._largest_gel()):
            self._threads_held = True
            chooser = self._thread_chooser()
            current = [numba.get_num_threads()]

            def advance():
                if chooser is None:
                    self.step()
                    return
                n = chooser.threads()
                if n != current[0]:
                    numba.set_num_threads(n)
                    current[0] = n
                plain = self.step_count % self.limit_every != 0  # no limit estimate
                t = _time.perf_counter()
                self.step()
                chooser.record(_time.perf_counter() - t, plain)

            try:
                yield advance
            finally:
                self._threads_held = False

    def ensure_geometry(self):
        for g in self.gels:
            g.ensure_geometry()

    def finish(self):
        """Nothing to do when a run ends (each step ran its checks on schedule)."""

    def _thread_chooser(self):
        """A :class:`gels.threads.ThreadChooser` for a world whose gels got one thread
        while the user has more (inside :meth:`run`'s block), else None."""
        most = outer_threads()
        if not self.adaptive_threads or most <= 1 \
                or numba.get_num_threads() != 1:
            return None
        chooser = self._chooser
        if chooser is None or chooser.most != most:
            chooser = self._chooser = ThreadChooser(most)
        return chooser
