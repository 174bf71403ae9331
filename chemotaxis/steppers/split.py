"""The first-order steps of a world: the chemistry over dt, then a sub-stepped node move.

In one step of length dt (docs/model.md, "Coupled step"): the explicit part (the
exchange, the transport in each gel, the solution step) and the BZ reaction, by the
scheme of the subclass; then the node move by forward Euler in ``World.n_sub`` sub-steps
(more when the mechanical or contact limit is below dt), the contact forces refreshed at
each; then the next step's mechanics state, whose geometry serves the occupancy update
and its hand-over.
"""

from __future__ import annotations

import math
import time as _time

from chemotaxis.steppers.base import Stepper
from gel_errors import StabilityError


class SplitStepper(Stepper):
    """The chemistry, then the move: the frame of :mod:`chemotaxis.steppers.heun` and
    :mod:`chemotaxis.steppers.euler`, which give :meth:`chemistry`."""

    def chemistry(self, world) -> float:
        """The exchange, transport, solution step and reaction over dt; returns the
        reaction's change of U in the gels."""
        raise NotImplementedError

    def choose_substeps(self, world, move_limit) -> None:
        """Sub-steps of the move: as many as keep each within ``safety`` times the
        move's stable step (``mechanics_substeps="auto"``), or the number given."""
        if world.mechanics_substeps == "auto":
            world.n_sub = max(1, math.ceil(world.dt / (world.safety * move_limit)))
        else:
            world.n_sub = int(world.mechanics_substeps)
            if world.dt / world.n_sub > move_limit:
                raise StabilityError("dt_above_mechanical_limit", where="world",
                                     step=world.step_count, time=world.time, value=world.dt,
                                     limit=f"dt / substeps <= {move_limit:.4g}",
                                     hint="more mechanics_substeps or mechanics_substeps='auto'")

    def step(self, world, before, parts_before) -> None:
        _t = _time
        batch = world._batch
        t0 = _t.perf_counter()
        reaction_gels = self.chemistry(world)
        h = world.dt / world.n_sub
        for sub in range(0 if world.hold_nodes else world.n_sub):
            if sub > 0:
                world._mechanics_state("forces")
            batch.move(h)
        world._state_current = False
        t4 = _t.perf_counter()
        # the next step's mechanics state (positions and W are final for this step): its
        # geometry serves the hand-over below, so the gels are not measured twice
        world._mechanics_state()
        world._state_current = True
        t4b = _t.perf_counter()
        if not (world.hold_nodes or world.hold_occupancy):
            world.update_occupancy()
        t5 = _t.perf_counter()
        # exchange() and _solution_step() add their own times; "gels" gets the rest
        timers = world.timers
        timers["gels"] += (t4 - t0) - (timers["exchange"] + timers["solution"] - parts_before)
        timers["exchange"] += t5 - t4b
        self.tick(world, before, reaction_gels)
