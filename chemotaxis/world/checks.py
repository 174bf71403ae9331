"""The stop checks of a world on its current state (docs/model.md, "Time-step limits and
checks"): finite, phi in (0, 1), no inverted element, no overlap, u > -q a^2.

:class:`WorldChecks` is a part of :class:`chemotaxis.world.World` (its methods are the
world's).  The checks are compiled yes/no passes (:mod:`chemotaxis.batch.state_checks`,
:func:`chemotaxis.batch.checks.batch_state_ok`); only a failing state runs the Python
checks that build the error.
"""

from __future__ import annotations

import numpy as np

from chemotaxis.batch.state_checks import all_finite, overlap_free
from gel_errors import StabilityError
from gels.checks import check_mechanics


class WorldChecks:
    """The checks of :class:`chemotaxis.world.World` (a base of it, holding no state)."""

    def check(self):
        """The stop checks on the current state; one compiled pass each when it passes.

        :mod:`chemotaxis.batch.state_checks` answers yes or no; only a failing state runs the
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
            from chemotaxis.contact.geometry import check_no_overlap
            check_no_overlap([s.gel.node_positions for s in self.slots],
                             [s.triangles for s in self.slots], self.contact.box,
                             step=self.step_count, time=self.time)
        if not np.isfinite(self.grid.u).all():
            bad = int(np.flatnonzero(~np.isfinite(self.grid.u.reshape(-1)))[0])
            raise StabilityError("non_finite", where=f"solution cell {bad}", step=self.step_count,
                                 time=self.time, value="NaN or inf", limit="finite",
                                 hint="reduce dt")
