"""The node move of the symmetric step by RKC2, on the stacked arrays of a world.

The recursion is :func:`gels.rkc.rkc_step`'s (Verwer, Hundsdorfer and Sommeijer, Numer.
Math. 88, 315, 1998; docs/model.md, "Coupled step"), with the world's force-only
mechanics pass as the right-hand side at each stage.  A move is one compiled call
(:func:`chemotaxis.batch.move.rkc_move`: every stage with its contact forces from the
contact's neighbour list and the stage combination).  When the contact's repulsive core
can act during the move, the core is implicit (the IMEX RKC2 of
:func:`gels.rkc.imex_coefficients`), and the stage count covers the gels' own rate and
the adhesive well's only (docs/numerics.md, "The contact's stiffness out of the stage
count").  :meth:`RKCMove.rkc_step` and :meth:`RKCMove.imex_step` are the Python
references of the two (tested against the kernel).
"""

from __future__ import annotations

import math

import numpy as np

from chemotaxis.batch.move import IMPLICIT_FAILED, N_COUNTS, rkc_move
from chemotaxis.contact.neighbour_list import empty_list
from chemotaxis.steppers.base import work_arrays
from gels.rkc import coefficients as rkc_coefficients, imex_coefficients, stages_for
from gels.rkc import imex_rkc_step
from gels.rkc import stage_combination as rkc_stage_combination

#: the most a node may move in one RKC2 step of the symmetric step's node move (L0; a
#: half step that moved a collapsing 8^3 gel's nodes by 0.8 L0 inverted an element)
MAX_NODE_MOVE = 0.5
MAX_MOVE_PARTS = 1000
#: with the core implicit, the explicit part keeps ``(M(r) - D) F_core``, the change of a
#: node's mobility over the move times the contact's forces: its rate is charged as this
#: fraction per L0 of a part's largest node travel times the contact's (measured on the
#: settled 8^3 square: mobilities changed by at most 0.57 % over a half move whose nodes
#: moved at most 0.039 L0, 0.15 per L0; this charges 0.25)
MOBILITY_CHANGE_PER_TRAVEL = 0.25

_NO_FORCE = np.zeros((0, 3))
_NO_TRIANGLES = np.zeros((0, 3), dtype=np.int64)
_NO_INDEX = np.zeros(1, dtype=np.int64)
_EMPTY = np.zeros(0)


class RKCMove:
    """The node move over a time ``h`` by RKC2 from the current positions and velocities."""

    _work = None  # the kernel's thirteen work arrays (made on first use)
    _nl = None  # the neighbour list of a world without contact (empty, made on first use)
    #: treat the contact's repulsive core implicitly when it can act (false: the explicit
    #: move, its stages covering the contact's rate too, as before issue 40)
    implicit_contact = True
    #: counts of the compiled moves (:data:`chemotaxis.batch.move.N_COUNTS`; made on first
    #: use): mechanics passes, contact evaluations, list builds, Newton and CG iterations,
    #: rounds, accepted jumps, failed implicit moves, the largest accepted residual, stages
    counts = None
    #: moves by kind: explicit, implicit, implicit that fell back to explicit
    moves = None

    def advance(self, world, h):
        """The node move over ``h`` from the current positions and velocities (computed on
        entry), in as many parts as keep each node's travel per part within
        ``MAX_NODE_MOVE``, each part with the fewest stages whose stability interval covers
        ``h_part lambda / safety``, ``lambda`` the mechanical rate of the last limit
        estimate plus the contact's when gels are near
        (:meth:`chemotaxis.world.World._contact_rate_in_move`), or, with the core
        implicit, plus the adhesive well's only.  Leaves the geometry stale."""
        if world.hold_nodes:
            return
        b = world._batch
        # a gel that collapses moves its nodes by up to 20 L0/T0: the move is cut into parts
        # that each move a node by at most MAX_NODE_MOVE (the stability bound is linear;
        # measured, an 8^3 gel's element inverted in one half step of 0.0625 moving 0.8 L0)
        travel = float(np.abs(b.node_velocity).max()) * h
        parts = (min(MAX_MOVE_PARTS, max(1, math.ceil(travel / MAX_NODE_MOVE)))
                 if math.isfinite(travel) else 1)  # not finite: the next check stops the run
        h /= parts
        rate = world._gel_rate
        implicit = False
        if world._contact_rate_bound:
            # the contact's rate whenever two gels or a gel and a wall are near now (a contact
            # that starts between two estimates must not find the move with too few stages:
            # measured, an overlap stop otherwise); per part a node travels at most
            # travel / parts (the velocities of the start)
            contact_rate = (world._contact_rate_bound if parts > 1
                            else world._contact_rate_in_move(travel))
            if self.implicit_contact and contact_rate == world._contact_rate_bound:
                implicit = True  # the core is implicit: the stages see the well alone
                change = min(1.0, MOBILITY_CHANGE_PER_TRAVEL * travel / parts)
                rate += world._well_rate_bound + change * world._contact_rate_bound
            else:
                rate += contact_rate
        s = stages_for(h * rate / world.safety)
        moves = self.moves if self.moves is not None else [0, 0, 0]
        self.moves = moves
        if implicit and self._run(world, h, parts, s, True) == IMPLICIT_FAILED:
            moves[2] += 1  # the explicit move with the contact's full rate instead
            implicit = False
            s = stages_for(h * (world._gel_rate + world._contact_rate_bound) / world.safety)
        if not implicit:
            self._run(world, h, parts, s, False)
        moves[1 if implicit else 0] += 1
        world.n_sub = s * parts
        world.max_substeps_used = max(world.max_substeps_used, s * parts)

    def _run(self, world, h, parts, s, implicit):
        """:func:`chemotaxis.batch.move.rkc_move` on the world's arrays; returns its status."""
        b = world._batch
        shape = b.node_positions.shape
        work = work_arrays(self, "_work", 13, shape)
        if self.counts is None:
            self.counts = np.zeros(N_COUNTS)
        mech = _mech_of(b)
        contact = world.contact
        start_core, start_assign, given = _NO_FORCE, _NO_INDEX[:0], False
        if contact is not None:
            topology = (b.node_start, b.triangles, b.triangle_start, b.surface_nodes,
                        b.surface_node_start)
            con = contact.kernel_args(*topology)
            nl = contact.neighbour_list(*topology)
            extra = b.extra_force
            if implicit:
                start_core, start_assign, given = contact.start_state(b.node_positions,
                                                                      topology)
        else:
            con = (b.node_start, _NO_TRIANGLES, _NO_INDEX, _NO_INDEX[:0], _NO_INDEX, 0.5, 0.0,
                   0.0, 1.0, False, False, np.zeros(3), 0.5, 0.25)
            if self._nl is None:
                self._nl = empty_list()
            nl = self._nl
            extra = _NO_FORCE
        if implicit:
            coef = imex_coefficients(s)
            coef = (np.array([coef[0]]),) + tuple(coef[1:])
        else:
            mut1, mu, nu, mut, gt = rkc_coefficients(s)
            coef = (np.array([mut1]), mu, nu, mut, gt, _EMPTY, _EMPTY, _EMPTY)
        nl, status, assign, stats = rkc_move(
            mech, con, nl, b.node_positions, b.node_velocity, extra, float(h), int(parts),
            int(s), coef, bool(implicit), work, self.counts, start_core, start_assign,
            bool(given))
        if contact is not None:
            if implicit and status != IMPLICIT_FAILED:
                # its last evaluation was at the final nodes: the full pass after the move
                # takes its forces (Contact.forces)
                contact.remember_move(b.node_positions, extra, work[11], assign, stats, nl)
            else:
                contact.keep_list(nl)
        b.positions_changed()
        return status

    # -- the Python references of the kernel ---------------------------------------------
    def rkc_step(self, world, h, s):
        """One RKC2 step of the nodes over ``h`` in ``s`` stages from the current
        positions and velocities, stage by stage from Python (the kernel's reference)."""
        b = world._batch
        mut1, mu, nu, mut, gt = rkc_coefficients(s)
        r = b.node_positions
        y0, f0, prev2, prev = (np.empty(r.shape) for _ in range(4))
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

    def imex_step(self, world, h, s, solve=None):
        """One IMEX RKC2 step of the nodes with the contact's core implicit, in numpy
        (:func:`gels.rkc.imex_rkc_step`; the kernel's reference): ``F_I = D F_core`` from
        the brute-force contact of :func:`chemotaxis.reference.reference_forces` without
        the well, ``F_E = v - F_I`` from the world's force-only pass, and ``solve`` the
        stage equation (default :func:`chemotaxis.reference.implicit_stage_reference`)."""
        from chemotaxis.reference import core_forces_reference, implicit_stage_reference
        from chemotaxis.batch.move import move_mobility
        b = world._batch
        mob = np.empty(b.node_positions.shape)
        move_mobility(_mech_of(b), mob)

        def implicit(y):
            return mob * core_forces_reference(world, y)

        def explicit(y):
            b.set_positions(y)
            world._mechanics_state("forces")
            return b.node_velocity - implicit(y)

        if solve is None:
            def solve(r, c):
                return implicit_stage_reference(world, r, c, mob)
        y0 = b.node_positions.copy()
        y1 = imex_rkc_step(y0, h, s, explicit, implicit, solve)
        b.set_positions(y1)


def _mech_of(b):
    """The arrays of the batch's mechanics pass, in the order the kernel takes them."""
    b.ensure_work()
    return (b.node_start, b.element_start, b.element_nodes, b.W, b.pi_factor, b.chi0, b.chi1,
            b.c0v0, b.phi0, b.lambda0, b.node_element_start, b.floor_mode, b.face_area_vectors,
            b.element_volume, b.element_centroid, b.element_phi, b.element_pressure,
            b.element_min_jacobian, b.corner_f1, b.corner_faces, b.node_force, b.node_phi,
            b.node_element, b.guard_k, b.guard_j)
