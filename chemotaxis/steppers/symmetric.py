"""The symmetric step of a world (``coupling="symmetric"``, the default).

The palindrome ``M(dt/2) C(dt) M(dt/2)`` (docs/model.md, "Coupled step"): the node move M
by RKC2 (:class:`chemotaxis.steppers.rkc_move.RKCMove`) and the chemistry C at the frozen
geometry of the mid-point by ARS(2,2,2) (:class:`chemotaxis.steppers.imex.ImexChemistry`),
each second order, in a palindrome, so the step is second order.
"""

from __future__ import annotations

import time as _time

from chemotaxis.steppers.base import Stepper
from chemotaxis.steppers.imex import ImexChemistry
from chemotaxis.steppers.rkc_move import RKCMove

#: simulated time between two limit estimates of the symmetric step (500 steps of 0.025)
LIMIT_INTERVAL = 12.5


class SymmetricStepper(Stepper):
    name = "symmetric"

    def __init__(self):
        self.move = RKCMove()
        self.chemistry = ImexChemistry()

    @classmethod
    def default_limit_every(cls, dt) -> int:
        # the symmetric step refreshes its limits on a clock: its RKC2 move takes its
        # stage count from them, and a long dt would otherwise refresh them rarely
        return max(1, round(LIMIT_INTERVAL / dt))

    def step(self, world, before, parts_before) -> None:
        """One step: the hand-over runs at the mid-point, between the two halves of the
        move, where C then finds the labels of its geometry.

        On entry and on exit the mechanics state (geometry and node velocities) of the
        current nodes and W is computed: the next step's first half starts from it."""
        _t = _time
        half = 0.5 * world.dt
        timers = world.timers
        # the parts add their own times (mechanics state: gels and contact; exchange;
        # solution); "gels" gets the rest of the step, the occupancy goes to "exchange"
        own_before = timers["gels"] + timers["contact"] + parts_before
        t0 = _t.perf_counter()
        self.move.advance(world, half)
        world._mechanics_state()
        t1 = _t.perf_counter()
        if not (world.hold_nodes or world.hold_occupancy):
            world.update_occupancy()
        t2 = _t.perf_counter()
        reaction_gels = self.chemistry.advance(world)
        world._mechanics_state("pressure")  # the velocities of the new W start the second half
        self.move.advance(world, half)
        world._mechanics_state()
        world._state_current = True
        t3 = _t.perf_counter()
        own = (timers["gels"] + timers["contact"] + timers["exchange"] + timers["solution"]
               - own_before)
        timers["gels"] += (t3 - t0) - (t2 - t1) - own
        timers["exchange"] += t2 - t1
        self.tick(world, before, reaction_gels)
