"""Recording a run, a lone gel or a world, into one dataset layout (docs/guide/output.md).

:class:`RunRecorder` is called on the recording schedule with the model (a
:class:`chemotaxis.world.World` or a :class:`gels.stepping.SingleGelStepper`: both have
``gels``, ``time``, ``grid`` (None for a lone gel) and ``budget`` (None when the gels
carry no u)).  Per record it keeps, for every gel:

* ``centroid(time, gel, axis)``, ``orientation(time, gel)`` (in-plane angle of the gel
  body, unwrapped, radians), ``mean_phi``, ``min_phi``, ``max_phi``, ``volume`` and
  ``min_corner_jacobian`` (the smallest corner Jacobian of the gel's elements, L0^3: how
  near an element is to folding, and whether the corner guard could have acted);
* whatever the chemistry's ``record`` reports (BZ: ``mean_u``, ``mean_v``,
  ``amount_u``, ``amount_v``; SP: ``mean_c``; thermal: ``temperature``, the tip
  heights, ...);
* ``surface_gap(time, gel, gel_other)`` (L0, NaN on the diagonal): the smallest
  node-to-surface distance between two gels (:mod:`chemotaxis.output.surface_gap`);

and, when the model keeps one, the activator budget over time (in gels, in solution,
cumulative reaction in gels and in the solution, cumulative loss at the walls, the
cumulative residual and the largest relative residual of one step).  Snapshots come at
a lower cadence (:mod:`chemotaxis.output.snapshots`; with a grid also the floor layer of the
solution ``snapshot_u_floor(snap_time, x, y)`` in the root group), and with
``frame_every`` the movie frames of :mod:`chemotaxis.output.frames` go into the group
``frames``.  :meth:`RunRecorder.datasets` builds the root dataset and its groups, which
:func:`chemotaxis.output.write_dataset` writes.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from chemotaxis.output.frames import FrameRecorder
from chemotaxis.output.snapshots import snapshot_group, take_snapshot
from chemotaxis.output.surface_gap import GelSurface, surface_gaps
from chemotaxis.output.writer import dimensionless, scaled

BUDGET_NAMES = {"gels": ("amount_u_in_gels", "amount of u in the gels"),
                "solution": ("amount_u_in_solution", "amount of u in the solution"),
                "reaction_gels": ("reaction_u_in_gels", "cumulative reaction of u in the gels"),
                "reaction_solution": ("reaction_u_in_solution",
                                      "cumulative reaction of u in the solution"),
                "wall_loss": ("u_lost_at_walls",
                              "cumulative u lost at the walls (a lone gel: to its bath)"),
                "residual": ("budget_residual", "cumulative residual of the u budget")}
BUDGET = tuple(BUDGET_NAMES) + ("max_step_residual",)

#: units (a model scale, "K", "rad", or None for a pure number) and long name of each
#: per-gel series; a chemistry's key not listed here is a pure number named after itself
SERIES = {"orientation": ("rad", "in-plane rotation of the gel body"),
          "mean_phi": (None, "mean polymer volume fraction"),
          "min_phi": (None, "smallest polymer volume fraction of an element"),
          "max_phi": (None, "largest polymer volume fraction of an element"),
          "volume": ("L0^3", "gel volume"),
          "min_corner_jacobian": ("L0^3", "smallest corner Jacobian of an element"),
          "mean_u": (None, "mean activator concentration u in the gel"),
          "mean_v": (None, "mean catalyst oxidation v in the gel"),
          "amount_u": ("L0^3", "amount of u in the gel"),
          "amount_v": ("L0^3", "amount of v in the gel"),
          "mean_c": (None, "mean fraction c of chromophores in the spiro form"),
          "temperature": ("K", "temperature"),
          "tip_height": ("L0", "mean height of the filament tips"),
          "tip_height_min": ("L0", "lowest filament tip"),
          "tip_height_max": ("L0", "highest filament tip"),
          "thickness": ("L0", "thickness of the gel layer")}


def series_attributes(name: str) -> dict:
    units, long_name = SERIES.get(name, (None, name.replace("_", " ")))
    if units is None:
        return dimensionless(long_name)
    if units in ("K", "rad"):
        return {"units": units, "long_name": long_name}
    return scaled(units, long_name)


def _orientation(positions, reference):
    """Least-squares in-plane rotation angle of ``positions`` relative to ``reference``."""
    p = positions[:, :2] - positions[:, :2].mean(axis=0)
    r = reference[:, :2] - reference[:, :2].mean(axis=0)
    return float(np.arctan2(np.sum(r[:, 0] * p[:, 1] - r[:, 1] * p[:, 0]),
                            np.sum(r[:, 0] * p[:, 0] + r[:, 1] * p[:, 1])))


class RunRecorder:
    """Records a model on the recording schedule (module docstring)."""

    def __init__(self, model, snapshot_every=None, frame_every=None):
        self.model = model
        self.snapshot_every = snapshot_every
        self.frames = FrameRecorder(model, frame_every) if frame_every else None
        self.reference = [g.node_positions.copy() for g in model.gels]
        self.rows = {k: [] for k in ("time", "centroid", "orientation", "mean_phi", "min_phi",
                                     "max_phi", "volume", "min_corner_jacobian")}
        self.budget_rows = {k: [] for k in BUDGET} if model.budget is not None else None
        self.gap_rows = []
        self.snapshots = []
        self._surfaces = [GelSurface(g.mesh) for g in model.gels]
        self._last_angle = [0.0] * len(model.gels)
        self._turns = [0.0] * len(model.gels)
        self._next_snapshot = 0.0

    def __call__(self, model):
        self.rows["time"].append(model.time)
        per_gel = {k: [] for k in ("centroid", "orientation", "mean_phi", "min_phi", "max_phi",
                                   "volume", "min_corner_jacobian")}
        for gi, g in enumerate(model.gels):
            per_gel["centroid"].append(g.centroid)
            per_gel["orientation"].append(self._unwrapped_angle(gi, g))
            per_gel["mean_phi"].append(g.mean_phi())
            per_gel["min_phi"].append(float(g.element_phi.min()))
            per_gel["max_phi"].append(float(g.element_phi.max()))
            per_gel["volume"].append(g.volume)
            per_gel["min_corner_jacobian"].append(float(g.element_min_jacobian.min()))
            for key, value in g.chemistry.record(g).items():
                per_gel.setdefault(key, []).append(value)
        for key, values in per_gel.items():
            if key not in self.rows:  # a series this recorder has not kept before: NaN
                self.rows[key] = [[np.nan] * len(values)] * (len(self.rows["time"]) - 1)
            self.rows[key].append(values)
        if self.budget_rows is not None:
            for key in BUDGET:
                self.budget_rows[key].append(model.budget[key])
        self.gap_rows.append(surface_gaps([g.node_positions for g in model.gels],
                                          self._surfaces))
        if self.snapshot_every and model.time >= self._next_snapshot - 1e-9:
            self.snapshots.append(take_snapshot(model.time, model.gels, model.grid))
            self._next_snapshot += self.snapshot_every
        if self.frames is not None:
            self.frames(model)

    def __setstate__(self, state):
        """Resume a recorder that a checkpoint of an earlier version pickled (the world
        recorder before lone gels shared it): what it did not keep is NaN before the
        resume."""
        if "world" in state:
            state["model"] = state.pop("world")
            n_records, n_gel = len(state["rows"]["time"]), len(state["reference"])
            state.setdefault("frames", None)
            if state.get("_surfaces") is None:
                state["_surfaces"] = [GelSurface(g.mesh) for g in state["model"].gels]
                state["gap_rows"] = []
            state["gap_rows"] = ([np.full((n_gel, n_gel), np.nan)]
                                 * (n_records - len(state["gap_rows"])) + state["gap_rows"])
            state["snapshots"] = [
                {"time": s["time"], "positions": s["positions"], "solution": s.get("solution"),
                 "fields": [{"element_u": u, "element_v": v, "element_phi": phi}
                            for u, v, phi in zip(s["u"], s["v"], s["phi"])]}
                for s in state["snapshots"]]
        self.__dict__.update(state)

    def _unwrapped_angle(self, gi, gel) -> float:
        angle = _orientation(gel.node_positions, self.reference[gi])
        jump = angle - self._last_angle[gi]
        if jump > np.pi:
            self._turns[gi] -= 2 * np.pi
        elif jump < -np.pi:
            self._turns[gi] += 2 * np.pi
        self._last_angle[gi] = angle
        return angle + self._turns[gi]

    def datasets(self, attrs):
        """``(root dataset, {group name: dataset})`` of everything recorded."""
        gels, grid = self.model.gels, self.model.grid
        n_gel = len(gels)
        time = np.asarray(self.rows["time"])
        data = {"centroid": (("time", "gel", "axis"), np.asarray(self.rows["centroid"]),
                             scaled("L0", "volume-weighted gel centre"))}
        for key, values in self.rows.items():
            if key not in ("time", "centroid"):
                data[key] = (("time", "gel"), np.asarray(values, dtype=float),
                             series_attributes(key))
        if self.budget_rows is not None:
            for key, (name, long_name) in BUDGET_NAMES.items():
                data[name] = (("time",), np.asarray(self.budget_rows[key]),
                              scaled("L0^3", long_name))
            data["budget_max_step_residual"] = (
                ("time",), np.asarray(self.budget_rows["max_step_residual"]),
                dimensionless("largest residual of one step relative to the amount of u"))
        data["surface_gap"] = (("time", "gel", "gel_other"),
                               np.asarray(self.gap_rows).reshape(time.size, n_gel, n_gel), dict(
            scaled("L0", "smallest node-to-surface distance between two gels"),
            comment="exact below 4 L0; beyond, the distance between bounding boxes"))
        coords = {"time": ("time", time, scaled("T0", "time")), "gel": np.arange(n_gel),
                  "axis": ["x", "y", "z"],
                  "gel_other": ("gel_other", np.arange(n_gel),
                                dimensionless("the other gel of the pair, a position along gel"))}
        groups = {}
        if self.frames is not None and self.frames.rows:
            groups["frames"] = self.frames.dataset(grid)
        if self.snapshots:
            snap_time = np.array([s["time"] for s in self.snapshots])
            if grid is not None:
                xc, yc, _ = grid.cell_centres()
                data["snapshot_u_floor"] = (("snap_time", "x", "y"),
                                            np.array([s["solution"][:, :, 0]
                                                      for s in self.snapshots]),
                                            dimensionless("u in the floor layer"))
                coords.update({"snap_time": ("snap_time", snap_time,
                                             scaled("T0", "snapshot time")),
                               "x": ("x", xc, scaled("L0", "cell centre x")),
                               "y": ("y", yc, scaled("L0", "cell centre y"))})
            groups["snapshots"] = snapshot_group(self.snapshots, gels, grid)
        return xr.Dataset(data, coords=coords, attrs=attrs), groups

