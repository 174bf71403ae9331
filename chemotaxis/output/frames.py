"""Movie frames of a world run: what a top view needs, at a finer cadence than snapshots.

With ``[run] frame_every`` (T0) the recorder keeps, at the first record at or after each
multiple of ``frame_every``, the floor layer of the solution's u (float32) and the x, y
of each gel's footprint outline: the perimeter of its bottom node layer, counter-clockwise
seen from above.  Frames therefore come at most once per record (``record_every``).
They go into the netCDF group ``frames``: ``u_floor(frame_time, x, y)``,
``outline_x`` and ``outline_y(frame_time, gel, outline_node)`` (float32, NaN padded for
gels of different sizes).  A frame of a 44 x 44 floor with four 6 x 6 footprints takes
about 8 kB, so one frame per 2 T0 over 10^4 T0 is 40 MB.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from chemotaxis.output.writer import dimensionless, scaled


def footprint_ring(mesh) -> np.ndarray:
    """Node indices of the perimeter of the bottom layer, counter-clockwise from above."""
    lattice = np.rint(mesh.reference_positions).astype(np.int64)
    bottom = mesh.bottom_nodes
    i, j = lattice[bottom, 0], lattice[bottom, 1]
    edge = (i == i.min()) | (i == i.max()) | (j == j.min()) | (j == j.max())
    ring = bottom[edge]
    centre = lattice[bottom, :2].mean(axis=0)
    offset = lattice[ring, :2] - centre
    return ring[np.argsort(np.arctan2(offset[:, 1], offset[:, 0]), kind="stable")]


class FrameRecorder:
    """Collects movie frames on their own schedule; called by the world recorder."""

    def __init__(self, world, every: float):
        self.every = float(every)
        self.rings = [footprint_ring(g.mesh) for g in world.gels]
        self.rows = []
        self._next = 0.0

    def __call__(self, world):
        if world.time < self._next - 1e-9:
            return
        floor = None if world.grid is None else world.grid.u[:, :, 0].astype(np.float32)
        outlines = [g.node_positions[ring, :2].astype(np.float32)
                    for g, ring in zip(world.gels, self.rings)]
        self.rows.append((world.time, floor, outlines))
        while self._next <= world.time + 1e-9:
            self._next += self.every

    def dataset(self, grid) -> xr.Dataset:
        n_gel = len(self.rings)
        width = max(r.size for r in self.rings)
        outline = np.full((len(self.rows), n_gel, width, 2), np.nan, dtype=np.float32)
        for k, (_, _, rings) in enumerate(self.rows):
            for g, xy in enumerate(rings):
                outline[k, g, :xy.shape[0]] = xy
        dims = ("frame_time", "gel", "outline_node")
        data = {"outline_x": (dims, outline[..., 0], scaled("L0", "footprint outline x")),
                "outline_y": (dims, outline[..., 1], scaled("L0", "footprint outline y"))}
        coords = {"frame_time": ("frame_time", np.array([r[0] for r in self.rows]),
                                 scaled("T0", "frame time")),
                  "gel": np.arange(n_gel)}
        if grid is not None:
            xc, yc, _ = grid.cell_centres()
            data["u_floor"] = (("frame_time", "x", "y"), np.array([r[1] for r in self.rows]),
                               dimensionless("u in the floor layer"))
            coords.update({"x": ("x", xc, scaled("L0", "cell centre x")),
                           "y": ("y", yc, scaled("L0", "cell centre y"))})
        return xr.Dataset(data, coords=coords,
                          attrs={"frame_every": self.every,
                                 "outline": "perimeter of the bottom node layer, ccw from above"})
