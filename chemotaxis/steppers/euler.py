"""The one-stage step of a world (``coupling="euler"``): the exchange, the transport and
the reaction in one forward-Euler stage, the solution step, then the sub-stepped move of
:class:`chemotaxis.steppers.split.SplitStepper`.  First order (tests/test_coupling_order.py);
a world pickled before the coupling option existed continues with it.
"""

from __future__ import annotations

from chemotaxis.steppers.split import SplitStepper


class EulerStepper(SplitStepper):
    name = "euler"

    def chemistry(self, world) -> float:
        world.exchange()
        reaction_gels = world._batch.chemistry(world.dt, world.time)
        world._solution_step()
        return reaction_gels
