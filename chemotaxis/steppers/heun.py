"""The Heun step of a world (``coupling="heun"``; the committed results of issue 15).

The explicit part (exchange, transport in the gels, solution step) by Heun's method, then
the BZ reaction in each gel over dt, then the sub-stepped move of
:class:`chemotaxis.steppers.split.SplitStepper` (docs/model.md, "Coupled step").
"""

from __future__ import annotations

import numpy as np

from chemotaxis.steppers.split import SplitStepper


class HeunStepper(SplitStepper):
    name = "heun"
    _U = _inflow = None  # the start of the stages (made on first use)

    def chemistry(self, world) -> float:
        self.explicit_heun(world)
        return world._batch.chemistry(world.dt, world.time, transport=False)

    def explicit_heun(self, world) -> None:
        """The explicit part of the step (exchange, transport in the gels, solution step)
        by Heun's method: two forward-Euler stages from the same state, then the mean of
        the start and the second stage's result, for the gels' U and the grid's u alike
        (docs/model.md, "Coupled step").  Each stage conserves the total amount, so the
        mean does; the surface inflow, wall loss and solution reaction of the step are the
        means of the stages'."""
        batch = world._batch
        start = self._U
        if start is None or start.shape != batch.U.shape:  # one allocation per world
            start = self._U = np.empty_like(batch.U)
            self._inflow = np.empty_like(batch.inflow)
        np.copyto(start, batch.U)
        world.grid.start_heun()
        for stage in range(2):
            # each stage is one forward-Euler step of the whole explicit part from the
            # stage's start: the fluxes and the solution step both read that state, and the
            # fluxes reach the grid after its step (spread first, the solution step would
            # diffuse the deposit within the stage, an O(dt^2) term per step that makes
            # the mean first order: measured in tests/test_coupling_order.py)
            # the nodes and the occupancy stay put over the explicit part: the second
            # stage reuses the first stage's probes, weights and conductances
            world.exchange(spread=False, stencils=stage == 0)
            batch.chemistry(world.dt, world.time, reaction=False)
            world._solution_step()
            batch.spread(world.grid.u.reshape(-1), world.dt, 1.0 / world._cell_volume)
            if stage == 0:
                np.copyto(self._inflow, batch.inflow)
        U = batch.U
        np.add(U, start, out=U)
        U *= 0.5
        world.grid.finish_heun()
        for g, a, b in zip(world.gels, self._inflow.tolist(), batch.inflow.tolist()):
            g.chemistry.last_surface_inflow = 0.5 * (a + b)
