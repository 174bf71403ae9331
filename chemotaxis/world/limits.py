"""The step limits of a world and the rates its node move is charged.

:class:`WorldLimits` is a part of :class:`chemotaxis.world.World` (its methods are the
world's): the stable steps of the mechanics, the contact, every gel's chemistry and the
solution grid (docs/model.md, "Time-step limits and checks"), refreshed on the world's
schedule, and the contact's share of the rate of a node move
(:meth:`WorldLimits._contact_rate_in_move`), which the RKC2 move of
:mod:`chemotaxis.steppers.rkc_move` reads for its stage count.
"""

from __future__ import annotations

import math

import numpy as np

from chemotaxis.contact.geometry import boxes_near
from gel_errors import StabilityError
from gels.constitutive import mobility

#: L0 added to the reach a move's nodes can close, before the contact's rate is left out
#: of the move's stage count (:meth:`WorldLimits._contact_rate_in_move`)
NEAR_GUARD = 0.1


class WorldLimits:
    """The limits of :class:`chemotaxis.world.World` (a base of it, holding no state)."""

    def refresh_limits(self):
        """Estimate every limit now (``limits``, ``binding_limit``), the rates of the node
        move and the stepper's sub-steps; a dt above a chemistry's or the grid's limit
        raises :class:`gel_errors.StabilityError` naming it."""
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
        scale = self.surface_scale()
        for gi, s in enumerate(self.slots):
            for name, lim in s.gel.chemistry.dt_limits(s.gel, surface_scale=scale).items():
                limits[name] = min(lim, limits.get(name, math.inf))
                if self.dt > lim:
                    why = ("" if scale == 1.0 or name != "transport" else
                           f" (the bound counts the surface faces {scale:.3g} times the bath "
                           "rule: box.diffusivity and chemistry.direct_exchange)")
                    raise StabilityError(f"dt_above_{name}_limit", where=f"gel {gi}",
                                         step=self.step_count, time=self.time, value=self.dt,
                                         limit=f"dt <= {lim:.4g}",
                                         hint=f"use dt <= {lim:.4g}{why}")
        lim = self.grid.dt_limit()
        limits["solution"] = lim
        self.solution_substeps = self.stepper.solution_substeps(self, lim)
        # the rates of the gel and of the contact springs add on a node in contact
        move_limit = 2.0 / (2.0 / limits["mechanics"] + contact_rate)
        self._gel_rate = 2.0 / limits["mechanics"]
        self.stepper.choose_substeps(self, move_limit)
        self.max_substeps_used = max(self.max_substeps_used, self.n_sub)
        self.limits = limits
        self.binding_limit = min(limits, key=limits.get)

    def surface_scale(self) -> float:
        """How many times the transport bound's bath rule
        (:func:`gels.transport.transport_rate_bound`) a surface face may conduct: towards the
        solution the mean of the two sides' diffusivities over the bath rule's,
        ``((1 - phi) + D) / (2 - phi)``, which grows with phi when ``D > 1`` (taken at the
        largest phi of any element now); towards a touching gel the direct exchange's
        factor.  1 when neither exceeds the model's (the bound as before, bit for bit)."""
        scale = max(1.0, self.direct_exchange)
        d = self.grid.diffusivity
        if d > 1.0:
            phi = max(float(np.max(g.element_phi)) for g in self.gels)
            scale = max(scale, (1.0 - phi + d) / (2.0 - phi))
        return scale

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
        ``studies.bench.checkpoint``: gels that breathe in a gathered square have boxes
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
