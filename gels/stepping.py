"""Time stepping of one gel on its own (in a bath, no solution grid).

One step of length ``dt``: one fused pass computes the geometry, pressure and
node velocities of the current state; the checks run on it; the chemistry
advances (reaction and transport, if any) with that geometry and those
velocities; then the mechanics moves the nodes with explicit Euler, in ``n_sub``
equal sub-steps when the mechanical limit is smaller than ``dt``.

``mechanics_substeps`` is an integer (1 = no sub-cycling: a dt above the
mechanical limit stops the run with ``dt_above_mechanical_limit``) or ``"auto"``
(sub-cycle with ``n_sub = ceil(dt / (safety * limit))``).  The limit is
re-estimated every ``limit_every`` steps because the stiffness changes as the gel
swells, and, with ``limit_phi_change`` set, also as soon as some element's phi has
changed by more than that fraction since the last estimate (a collapsing gel
stiffens within a few steps; the check costs one pass over the elements, each
estimate about 120 force evaluations).  In a scene's ``[run]`` table
``limit_phi_change = false`` (the default) leaves it off.  The chemistry's own
limits (``dt_limits``: transport, and the reaction for explicit Euler) are checked
at the same times; :attr:`SingleGelStepper.limits` holds them all and
:attr:`SingleGelStepper.binding_limit` names
the smallest.  When the chemistry carries u (BZ), each step also closes the u budget
(:attr:`SingleGelStepper.budget`, the world's keys: what the reaction made, what the bath took, the
residual).  The loop around the steps, with its stop time and callbacks, is
:class:`gels.simulation.Simulation`, the same for a lone gel and a world.
"""

from __future__ import annotations

import math
from contextlib import contextmanager

import numpy as np

from gels.checks import check_dt, check_mechanics, mechanical_dt_limit
from gels.simulation import Callback, Simulation, steps_of
from gels.step_ranges import (CHECK_EVERY, DT, LIMIT_EVERY, LIMIT_PHI_CHANGE, MECHANICS_SUBSTEPS,
                              SAFETY)
from gels.threads import threads_for


class SingleGelStepper:
    def __init__(self, gel, dt, *, mechanics_substeps=1, safety=0.5, check_every=1,
                 limit_every=200, limit_phi_change=None, label="gel 0"):
        self.gel = gel
        self.dt = DT.check(dt)
        self.mechanics_substeps = MECHANICS_SUBSTEPS.check(mechanics_substeps, "mechanics_substeps")
        self.safety = SAFETY.check(safety)
        self.check_every = CHECK_EVERY.check(check_every, "check_every")
        self.limit_every = LIMIT_EVERY.check(limit_every, "limit_every")
        if limit_phi_change is not None:
            limit_phi_change = LIMIT_PHI_CHANGE.check(limit_phi_change)
        self.limit_phi_change = limit_phi_change
        self._phi_at_limit = None
        self.limit_estimates = 0
        self.label = label
        self.step_count = 0
        self.time = 0.0
        self.n_sub = 1
        self.mechanical_limit = np.inf
        self.max_substeps_used = 1
        self.limits = {}
        self.binding_limit = None
        self.grid = None  # a lone gel has no solution grid
        u = getattr(gel.chemistry, "U", None)  # the amounts of u, when the chemistry has them
        self.budget = None if u is None else {
            "gels": float(u.sum()), "solution": 0.0, "reaction_gels": 0.0,
            "reaction_solution": 0.0, "wall_loss": 0.0, "residual": 0.0,
            "max_step_residual": 0.0}

    @property
    def gels(self) -> list:
        """The one gel, as a list (what a recorder of any run reads)."""
        return [self.gel]

    def _refresh_limit(self):
        """Re-estimate the limits; stop if dt exceeds a limit that cannot be sub-cycled."""
        self.mechanical_limit = mechanical_dt_limit(self.gel)
        self.limit_estimates += 1
        if self.limit_phi_change is not None:
            self._phi_at_limit = self.gel.element_phi.copy()
        limits = {"mechanics": self.mechanical_limit}
        for name, limit in self.gel.chemistry.dt_limits(self.gel).items():
            limits[name] = limit
            check_dt(self.dt, limit, check=f"dt_above_{name}_limit", label=self.label,
                     step=self.step_count, time=self.time,
                     hint=f"use dt <= {limit:.4g}"
                          + (" or the rosenbrock reaction scheme" if name == "reaction" else ""))
        self.limits = limits
        self.binding_limit = min(limits, key=limits.get)
        if self.mechanics_substeps == "auto":
            self.n_sub = max(1, math.ceil(self.dt / (self.safety * self.mechanical_limit)))
        else:
            self.n_sub = self.mechanics_substeps
            check_dt(self.dt / self.n_sub, self.mechanical_limit, label=self.label,
                     step=self.step_count, time=self.time,
                     hint=(f"use dt <= {self.n_sub * self.mechanical_limit:.4g}, more "
                           f"mechanics_substeps, or mechanics_substeps='auto'"))
        self.max_substeps_used = max(self.max_substeps_used, self.n_sub)

    def step(self) -> None:
        """Advance by dt: checks on the current state, chemistry, then mechanics; then the
        u budget of the step, when the chemistry carries u."""
        with threads_for(self.gel.mesh.n_elements):
            self._step()
        if self.budget is not None:
            self._account()

    def _account(self) -> None:
        """The u budget of a lone gel: what the reaction made and the bath took since the
        last step, against the change of the amount (the residual is round-off)."""
        b, chem = self.budget, self.gel.chemistry
        amount = float(chem.U.sum())
        reaction, inflow = chem.last_reaction_change, chem.last_surface_inflow
        residual = amount - b["gels"] - reaction - inflow
        b["gels"] = amount
        b["reaction_gels"] += reaction
        b["wall_loss"] -= inflow
        b["residual"] += residual
        b["max_step_residual"] = max(b["max_step_residual"], abs(residual) / max(abs(amount), 1e-300))

    def _step(self) -> None:
        gel = self.gel
        if self.step_count % self.limit_every == 0:
            self._refresh_limit()
        gel.compute_velocity()  # geometry, pressure and velocity at the start of the step
        if self._phi_at_limit is not None and self._phi_changed():
            self._refresh_limit()  # leaves the velocity of the current state computed
        if self.step_count % self.check_every == 0:
            self._check()
        gel.chemistry.step(gel, self.dt, self.time, step=self.step_count)
        h = self.dt / self.n_sub
        gel.move_nodes(h)
        for _ in range(self.n_sub - 1):
            gel.compute_velocity()
            gel.move_nodes(h)
        self.step_count += 1
        self.time = self.step_count * self.dt

    def _phi_changed(self) -> bool:
        phi, ref = self.gel.element_phi, self._phi_at_limit
        return bool(np.max(np.abs(phi - ref) / ref) > self.limit_phi_change)

    def _check(self) -> None:
        gel = self.gel
        check_mechanics(gel, step=self.step_count, time=self.time, label=self.label)
        gel.chemistry.check(gel, step=self.step_count, time=self.time, label=self.label)

    # -- the model protocol of gels.simulation ------------------------------
    @contextmanager
    def stepping(self):
        """A stretch of steps; each step holds its own thread block (:meth:`step`)."""
        yield self.step

    def ensure_geometry(self) -> None:
        self.gel.ensure_geometry()

    def finish(self) -> None:
        """The state the loop ends on is checked too."""
        self.gel.ensure_geometry()
        self._check()

    def run(self, t_end, record_every=None, recorder=None, stop=None):
        """Step to the absolute time ``t_end``; call ``recorder(stepper)`` at t = 0 and
        every ``record_every`` (a shorthand for :class:`gels.simulation.Simulation`).

        ``stop()``, when given, is asked after every whole step; a true answer ends the
        run there (the state is checked as at the end).
        """
        callbacks = []
        if recorder is not None:
            callbacks.append(Callback(recorder, steps_of(record_every, self.dt)))
        return Simulation(self, t_end, callbacks, stop=stop).run()
