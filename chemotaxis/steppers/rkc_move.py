"""The node move of the symmetric step by RKC2, on the stacked arrays of a world.

The recursion is :func:`gels.rkc.rkc_step`'s (Verwer, Hundsdorfer and Sommeijer, Numer.
Math. 88, 315, 1998; docs/model.md, "Coupled step"), with the world's force-only
mechanics pass as the right-hand side at each stage.
"""

from __future__ import annotations

import math

import numpy as np

from chemotaxis.steppers.base import work_arrays
from gels.rkc import coefficients as rkc_coefficients, stages_for
from gels.rkc import stage_combination as rkc_stage_combination

#: the most a node may move in one RKC2 step of the symmetric step's node move (L0; a
#: half step that moved a collapsing 8^3 gel's nodes by 0.8 L0 inverted an element)
MAX_NODE_MOVE = 0.5
MAX_MOVE_PARTS = 1000


class RKCMove:
    """The node move over a time ``h`` by RKC2 from the current positions and velocities."""

    _work = None  # y0, f0 and the two last stages (made on first use)

    def advance(self, world, h):
        """The node move over ``h`` from the current positions and velocities (computed on
        entry), in as many parts as keep each node's travel per part within
        ``MAX_NODE_MOVE``, each part with the fewest stages whose stability interval covers
        ``h_part lambda / safety``, ``lambda`` the mechanical rate of the last limit
        estimate plus the contact's when gels are near
        (:meth:`chemotaxis.world.World._contact_rate_in_move`).  Leaves the geometry
        stale."""
        if world.hold_nodes:
            return
        b = world._batch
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
        rate = world._gel_rate
        if world._contact_rate_bound:
            # per part: a node travels at most travel / parts (the velocities of the start)
            rate += (world._contact_rate_bound if parts > 1
                     else world._contact_rate_in_move(travel))
        s = stages_for(h * rate / world.safety)
        world.n_sub = s * parts
        world.max_substeps_used = max(world.max_substeps_used, s * parts)
        for part in range(parts):
            if part > 0:
                world._mechanics_state("forces")
            self.rkc_step(world, h, s)

    def rkc_step(self, world, h, s):
        """One RKC2 step of the nodes over ``h`` in ``s`` stages from the current
        positions and velocities."""
        b = world._batch
        mut1, mu, nu, mut, gt = rkc_coefficients(s)
        r = b.node_positions
        y0, f0, prev2, prev = work_arrays(self, "_work", 4, b.node_positions.shape)
        np.copyto(y0, r)
        np.copyto(f0, b.node_velocity)
        np.copyto(prev2, y0)
        np.multiply(f0, mut1 * h, out=prev)
        prev += y0
        for j in range(2, s + 1):
            b.set_positions(prev)
            world._mechanics_state("forces")
            f = b.node_velocity
            # Y_j into prev2 (it holds Y_{j-2}, read once here)
            rkc_stage_combination(prev2, y0, prev, f, f0, nu[j], 1.0 - mu[j] - nu[j], mu[j],
                                  mut[j] * h, gt[j] * h)
            prev, prev2 = prev2, prev
        b.set_positions(prev)
