"""The gels' exchange with the solution grid and with each other, and the grid's
occupancy with the hand-over of u, as parts of a world.

:class:`WorldExchange` is a base of :class:`chemotaxis.world.World` (its methods are the
world's): :meth:`WorldExchange.exchange` runs the stacked exchange of every surface face
(:func:`chemotaxis.batch.exchange.batch_exchange`, docs/model.md, "Exchange between gels
and solution") and the direct exchange between touching gels;
:meth:`WorldExchange.update_occupancy` labels the cells inside the gels' surfaces and
hands u over where a surface crossed a cell centre (docs/model.md, "Occupancy and
hand-over").
"""

from __future__ import annotations

import time as _time

import numpy as np

from chemotaxis.batch.exchange import batch_direct_exchange
from chemotaxis.occupancy import cells_inside_surfaces
from chemotaxis.world.labels import relabel


class WorldExchange:
    """The exchange and occupancy of :class:`chemotaxis.world.World` (a base of it,
    holding no state)."""

    def update_occupancy(self, handover=True):
        """Occupancy of the grid from the current surfaces, with the hand-over of u.

        The labels change only at the cells the gels covered or uncovered
        (:func:`chemotaxis.world.labels.relabel`), and so does the grid's mask
        (:meth:`SolutionGrid.mark_cells`); the first call sets the whole mask.
        """
        grid = self.grid
        nx, ny, nz = grid.shape
        stacked = self._batch.node_positions
        new_cells, new_start = cells_inside_surfaces(stacked, self._node_start,
                                                     self._all_triangles, self._triangle_start,
                                                     grid.h, nx, ny, nz)
        old_cells = self._occupied_cells
        if old_cells is None:
            old_cells = np.concatenate([s.occupied for s in self.slots])
            old_start = np.concatenate(
                [[0], np.cumsum([s.occupied.size for s in self.slots])]).astype(np.int64)
        else:
            old_start = self._occupied_start
        covered = np.empty(new_cells.size, dtype=np.bool_)
        uncovered = np.empty(old_cells.size, dtype=np.bool_)
        n_covered, n_uncovered = relabel(self.labels, old_cells, old_start, new_cells,
                                         new_start, covered, uncovered)
        changed = bool(n_covered.any() or n_uncovered.any())
        if handover:
            if changed:  # most steps move no surface across a cell centre
                self._batch.handover(new_cells, new_start, covered, old_cells, old_start,
                                     uncovered, grid.u.reshape(-1), grid.h, grid.shape,
                                     self._cell_volume)
                grid.mark_cells(new_cells[covered], old_cells[uncovered])
        else:
            grid.set_occupancy((self.labels >= 0).reshape(grid.shape))
        self._occupied_cells, self._occupied_start = new_cells, new_start
        self.work["occupancy_cells"] = new_cells.size + old_cells.size
        for gi, s in enumerate(self.slots):
            s.occupied = new_cells[new_start[gi]:new_start[gi + 1]]

    def exchange(self, spread=True, stencils=True):
        """Every gel's probes and fluxes, then (unless ``spread`` is false) every gel's
        spread to the grid, and the direct exchange between touching gels.  ``stencils``
        false reuses the last call's probes (nodes and occupancy unchanged since)."""
        t = _time.perf_counter()
        grid = self.grid
        u_flat = grid.u.reshape(-1)
        batch = self._batch
        # the direct exchange touches neither the grid nor the fluxes, so it may come after
        scans = 0
        if batch.exchange(self.labels, grid.h, grid.shape, u_flat, self.dt,
                          1.0 / self._cell_volume, spread, stencils, grid.diffusivity):
            scans = self._direct_exchange()
        self.work["exchange_cells"] = batch.exchange_cells
        self.work["direct_exchange_scans"] = scans
        self.timers["exchange"] += _time.perf_counter() - t

    def _direct_exchange(self):
        """Blocked faces whose probe lies in another gel exchange with its nearest element
        (:func:`chemotaxis.batch.exchange.batch_direct_exchange`, one compiled pass, with
        the conductance times the world's ``direct_exchange``; the numpy reference is
        :func:`chemotaxis.reference.direct_exchange_reference`); returns the element
        centres it measured."""
        b = self._batch
        return batch_direct_exchange(b.face_start, b.element_start, b.surface_faces, b.status,
                                     b.probe_cell, self.labels, b.node_positions, b.element_nodes,
                                     b.element_centroid, b.element_phi, b.face_area_vectors, b.ut,
                                     b.direct, float(self.direct_exchange))
