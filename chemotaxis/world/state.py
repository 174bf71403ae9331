"""The multi-gel world: gels on a frictionless floor in a box of solution.

:class:`World` holds the gels, the solution grid (every world has one; a lone gel in a
fixed bath runs with :class:`gels.stepping.SingleGelStepper`), the contact model
(optional: one gel needs none) and the light, owns the clock and the state, and offers
the parts of a step:

- the mechanics state of the current nodes (:meth:`World._mechanics_state`: contact
  forces, then one fused pass of geometry, pressure and node velocities with the floor
  constraint);
- the exchange of every surface face with the solution grid and with touching gels
  (:meth:`World.exchange`) and the occupancy of the grid from the surfaces with the
  hand-over of u (:meth:`World.update_occupancy`), both in :mod:`chemotaxis.world.exchange`;
- the solution step (:meth:`World._solution_step`);
- the limits (:meth:`World.refresh_limits`, :meth:`World._contact_rate_in_move`;
  :mod:`chemotaxis.world.limits`);
- the checks (:meth:`World.check`: finite, phi in (0, 1), no inverted element, no
  overlap, u > -q a^2; :mod:`chemotaxis.world.checks`);
- the activator budget of a step (:meth:`World._account`);
- the chemistry rates, the implicit reaction and the node move of the batch
  (:class:`chemotaxis.batch.GelBatch`).

A time stepper of :mod:`chemotaxis.steppers` composes those parts into one step, the one
``World.coupling`` names: ``"symmetric"`` (the default, ``M(dt/2) C(dt) M(dt/2)``: the
node move by RKC2 around the chemistry by ARS(2,2,2), second order with moving gels),
``"heun"`` or ``"euler"`` (the earlier first-order steps; docs/model.md, "Coupled step").
:meth:`World.step` brings the mechanics state up to date, refreshes the limits and runs
the checks on their schedules, then hands over to the stepper.

Each step ends with the mechanics state of its final nodes and W (it serves the
hand-over and the next step's start: the gels are measured once per step).  Code that
changes what the mechanics reads between steps (node positions, W, gel parameters such
as a temperature) must call :meth:`World.invalidate_state` before the next step; so must
code that writes into the grid's u in place (the budget's pass over u at the end of a
step also answers the next step's check for a finite u; assigning ``grid.u = ...`` is
seen).  The gels' arrays are views into the stacks of :mod:`chemotaxis.batch`: one
compiled call per part serves all gels, a lone gel being a batch of one.  A world holds
plain BZ gels without filaments in a box of solution; a lone gel of another kind, or one
in a fixed bath, runs with :class:`gels.stepping.SingleGelStepper`.  The checks are
compiled yes/no passes (:mod:`chemotaxis.batch.state_checks`); only a failing state runs the
Python checks that build the error.
"""

from __future__ import annotations

import time as _time
from contextlib import contextmanager

import numba
import numpy as np

from chemotaxis.batch.gel_batch import GelBatch, require_batchable
from chemotaxis.batch.threads import ThreadChooser
from chemotaxis.exchange import validate_direct_exchange
from chemotaxis.steppers import COUPLINGS, stepper_for
from chemotaxis.world.checks import WorldChecks
from chemotaxis.world.exchange import WorldExchange
from chemotaxis.world.limits import WorldLimits
from gel_errors import ParameterError
from gels.mesh import surface_triangles
from gels.simulation import Callback, Simulation, steps_of
from gels.step_ranges import CHECK_EVERY, DT, LIMIT_EVERY, MECHANICS_SUBSTEPS
from gels.surface import PrescribedSurface
from gels.threads import PARALLEL_MIN_CELLS, PARALLEL_MIN_ELEMENTS, outer_threads, threads_for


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


class World(WorldExchange, WorldLimits, WorldChecks):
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
    coupling : the time stepper, "symmetric" (default), "heun" or "euler" (the earlier
        first-order steps; :mod:`chemotaxis.steppers`)
    adaptive_threads : in :meth:`run`, time the batched steps on one thread and on all of
        numba's threads now and then and use the faster
        (:class:`chemotaxis.batch.threads.ThreadChooser`; results do not depend on it); false
        keeps small gels on one thread
    direct_exchange : the factor on the conductance of the direct exchange between touching
        gels (:data:`chemotaxis.exchange.DIRECT_EXCHANGE_RANGE`; 1, the default, is the
        interior rule, bit for bit; docs/model.md, "Exchange between gels and solution")
    """

    #: a world pickled before the coupling option existed ran the one-stage step, and
    #: continues with it
    coupling = "euler"
    _stepper = None  # the stepper of ``coupling`` (:attr:`stepper`; not pickled)
    _gel_rate = _contact_rate_bound = _well_rate_bound = 0.0  # the move's rates (refresh_limits)
    #: elements whose implicit reaction stage did not converge (the symmetric step)
    implicit_unconverged = 0
    #: diagnostics of the order study (``studies.numerics.order_study``): ``hold_nodes`` keeps every
    #: node where it is (no move, so no hand-over either); ``hold_occupancy`` lets the
    #: nodes move but keeps the cells' owners (no hand-over)
    hold_nodes = False
    hold_occupancy = False
    #: the solution grid's sub-steps per step (:meth:`refresh_limits`; 0: one grid step
    #: per stage, the dt within the grid's explicit limit), and a count that tests and
    #: studies may force on the symmetric step (None: chosen from the limit)
    solution_substeps = 0
    force_solution_substeps = None
    #: the direct exchange's factor; a world pickled before it existed ran with 1
    direct_exchange = 1.0

    def __init__(self, gels, grid, contact=None, dt=0.02, mechanics_substeps="auto",
                 safety=0.5, check_every=1, limit_every=None, adaptive_threads=True,
                 coupling="symmetric", direct_exchange=1.0):
        if not gels:
            raise ParameterError("gels", gels, "at least one gel")
        require_batchable(gels)
        if grid is None:
            raise ParameterError("grid", grid, "a SolutionGrid (a lone gel in a fixed bath runs "
                                 "with gels.stepping.SingleGelStepper)")
        self.gels = list(gels)
        self.grid = grid
        self.contact = contact if len(self.gels) > 1 else None  # one gel: no contact search
        self.dt = DT.check(dt)
        MECHANICS_SUBSTEPS.check(mechanics_substeps, "mechanics_substeps")
        self.mechanics_substeps = mechanics_substeps
        if coupling not in COUPLINGS:
            raise ParameterError("coupling", coupling, f"one of {', '.join(COUPLINGS)}")
        self.coupling = coupling
        self.direct_exchange = validate_direct_exchange(direct_exchange)
        self.safety = float(safety)
        self.check_every = CHECK_EVERY.check(check_every, "check_every")
        if limit_every is None:
            limit_every = self.stepper.default_limit_every(self.dt)
        self.limit_every = LIMIT_EVERY.check(limit_every, "limit_every")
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
        #: exchange, surface nodes and triangles of the gel pairs the contact searched, the
        #: gel-box tests of the contact's last broad phase, the element centres the direct
        #: exchange measured
        self.work = {"occupancy_cells": 0, "exchange_cells": 0, "contact_items": 0,
                     "contact_pair_tests": 0, "direct_exchange_scans": 0}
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
        state.pop("_stepper", None)  # work arrays only, remade on first use
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._batch = GelBatch(self.slots)

    @property
    def stepper(self):
        """The time stepper that ``coupling`` names (:mod:`chemotaxis.steppers`), made on
        first use and again when ``coupling`` changes."""
        stepper = self._stepper
        if stepper is None or stepper.name != self.coupling:
            stepper = self._stepper = stepper_for(self.coupling)
        return stepper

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
            self.work["contact_pair_tests"] = self.contact.last_pair_tests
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
        """What every step does before its stepper (:attr:`stepper`) advances it."""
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
        self.stepper.step(self, before, parts_before)

    def _solution_step(self, dt=None):
        """The solution grid's step (or stage) over ``dt`` (default the world's)."""
        dt = self.dt if dt is None else dt
        self._solution_call(self.grid.step, dt)

    def _solution_call(self, method, *args):
        """``method(*args)`` of the grid (a step, or a sub-cycled stage), on the thread
        count its cells want, timed as the solution's."""
        t = _time.perf_counter()
        cells = self.grid.u.size
        where = {"step_index": self.step_count, "time": self.time}
        if (cells >= PARALLEL_MIN_CELLS) == (self._largest_gel() >= PARALLEL_MIN_ELEMENTS):
            # the grid wants the thread count the gels' block already set
            method(*args, **where)
        else:
            with threads_for(cells, PARALLEL_MIN_CELLS):
                method(*args, **where)
        self.timers["solution"] += _time.perf_counter() - t

    def _account(self, before, reaction_gels):
        """The activator budget of the step that just ran: ``before`` the total after the
        last step, ``reaction_gels`` the gels' reaction change in this one."""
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
        """A :class:`chemotaxis.batch.threads.ThreadChooser` for a world whose gels got one thread
        while the user has more (inside :meth:`run`'s block), else None."""
        most = outer_threads()
        if not self.adaptive_threads or most <= 1 \
                or numba.get_num_threads() != 1:
            return None
        chooser = self._chooser
        if chooser is None or chooser.most != most:
            chooser = self._chooser = ThreadChooser(most)
        return chooser
