"""A single gel in a bath (no solution grid): build it from a scene, run, record.

Recorded over time: total volume, mean phi (phi0 n_elements / V), the range of
element phi, the gel centre, and whatever the chemistry reports (for BZ: mean u
and v per unit volume).  The dataset follows the run-output layout of the
project (a ``gel`` dimension of length 1 so multi-gel tools read it too).
"""

from __future__ import annotations

import time as _time

import numpy as np
import xarray as xr

from chemotaxis.output import dimensionless, scaled, standard_attributes
from experiments.scene_chemistry import build_chemistry
from experiments.scenes import require_keys
from gels import Gel, GelParams, box_mesh
from experiments.world_scene import number_list
from gel_errors import ParameterError, StabilityError, require_finite
from gels.simulation import Simulation, steps_of
from gels.stepping import SingleGelStepper

RUN_KEYS = {"dt", "t_end", "record_every", "mechanics_substeps", "check_every", "limit_every",
            "limit_phi_change",
            "snapshot_every"}


FILAMENT_KEYS = {"columns", "kb", "ka", "delta", "tip_length", "theta0"}


def build_filaments(table, mesh, stretch: float):
    """Filaments from a scene's ``[filaments]`` table (see :mod:`gels.filaments`).

    ``columns`` lists lattice ``[i, j]`` of the node columns they occupy; ``delta``
    is a number or "equilibrium" (the default: the start lattice spacing, so the
    start state is at rest).
    """
    from gels.filaments import Filaments, column_chains  # noqa: PLC0415
    require_keys(table, FILAMENT_KEYS, "filaments")
    for key in ("columns", "kb", "ka", "tip_length"):
        if key not in table:
            raise ParameterError(f"filaments.{key}", None, "required")
    delta = table.get("delta", "equilibrium")
    if delta == "equilibrium":
        delta = stretch
    elif isinstance(delta, str):
        raise ParameterError("filaments.delta", delta, "a number > 0 or 'equilibrium'")
    return Filaments(column_chains(mesh, table["columns"]), kb=table["kb"], ka=table["ka"],
                     delta=delta, tip_length=table["tip_length"],
                     theta0=table.get("theta0", float(np.pi)))


def build_gel(scene: dict, seed=None) -> Gel:
    gel_table = scene.get("gel", {})
    require_keys(gel_table, {"shape", "stretch", "params", "origin", "floor"}, "gel")
    params = GelParams.from_mapping(gel_table.get("params", {}))
    mesh = box_mesh(tuple(gel_table.get("shape", (8, 8, 8))))
    stretch = gel_table.get("stretch", 1.0)
    if stretch == "equilibrium":
        from gels.equilibrium import equilibrium_stretch
        stretch = equilibrium_stretch(params)
    elif isinstance(stretch, str):
        raise ParameterError("gel.stretch", stretch, "a number > 0 or 'equilibrium'")
    stretch = require_finite("gel.stretch", stretch)
    if stretch <= 0:
        raise ParameterError("gel.stretch", stretch, "a number > 0 or 'equilibrium'")
    origin = number_list(gel_table.get("origin", [0.0, 0.0, 0.0]), "gel.origin", 3)
    chemistry = build_chemistry(scene.get("chemistry", {}), seed)
    floor = gel_table.get("floor", False)
    if not (isinstance(floor, bool) or floor == "anchored"):
        raise ParameterError("gel.floor", floor,
                             "true (bottom layer slides on a frictionless floor), false, or "
                             "'anchored' (bottom layer bonded to the substrate)")
    filaments = None
    if "filaments" in scene:
        filaments = build_filaments(scene["filaments"], mesh, float(stretch))
    return Gel(mesh, params, chemistry, stretch=float(stretch),
               origin=tuple(origin),
               fix_floor=floor is True, anchor_bottom=floor == "anchored", filaments=filaments)


def run_single_gel(scene: dict, *, seed=None, scene_name="", scene_text="", overrides=(),
                   progress=None, stop=None):
    """Run a lone-gel scene; return ``(dataset, groups, error)``.

    ``groups`` holds the netCDF group ``snapshots`` (node positions, element phi and
    the chemistry's element fields every ``run.snapshot_every``) when asked for;
    ``error`` is the :class:`StabilityError` that stopped the run, or None; the dataset
    holds everything recorded up to the stop either way.  ``stop()`` is asked after
    every whole step (see :meth:`gels.stepping.SingleGelStepper.run`).
    """
    run = dict(scene.get("run", {}))
    require_keys(run, RUN_KEYS, "run")
    gel = build_gel(scene, seed)
    stepper = SingleGelStepper(gel, run.get("dt", 0.1),
                               mechanics_substeps=run.get("mechanics_substeps", 1),
                               check_every=run.get("check_every", 1),
                               limit_every=run.get("limit_every", 200),
                               limit_phi_change=run.get("limit_phi_change") or None)
    rows: dict[str, list] = {"time": [], "volume": [], "mean_phi": [], "min_phi": [],
                             "max_phi": [], "centroid": []}
    chem_record = getattr(gel.chemistry, "record", None)
    snapshot_every = run.get("snapshot_every")
    snaps = []

    def element_fields():
        chem = gel.chemistry
        if getattr(chem, "U", None) is not None:
            return {"element_u": chem.U / gel.element_volume, "element_v": chem.W / gel.element_volume}
        if getattr(chem, "c", None) is not None:
            return {"element_c": chem.c.copy()}
        return {}

    def recorder(s):
        if snapshot_every and s.time >= len(snaps) * snapshot_every - 1e-9:
            snaps.append((s.time, gel.node_positions.copy(), gel.element_phi.copy(),
                          element_fields()))
        rows["time"].append(s.time)
        rows["volume"].append(gel.volume)
        rows["mean_phi"].append(gel.mean_phi())
        rows["min_phi"].append(float(gel.element_phi.min()))
        rows["max_phi"].append(float(gel.element_phi.max()))
        rows["centroid"].append(gel.centroid)
        if chem_record is not None:
            for key, value in chem_record(gel).items():
                rows.setdefault(key, []).append(value)

    start = _time.perf_counter()
    stop_reason = "t_end reached"
    error = None
    try:
        simulation = Simulation(stepper, run.get("t_end", 100.0), stop=stop)
        record_every = steps_of(run.get("record_every", 1.0), stepper.dt)
        simulation.add(recorder, record_every)
        if progress is not None:
            simulation.add(progress, record_every, geometry=False)
        simulation.run()
    except StabilityError as err:
        stop_reason = f"stopped by a failed check at t = {stepper.time:.6g}: {err}"
        error = err
    wall = _time.perf_counter() - start

    time = np.asarray(rows.pop("time"))
    centroid = np.asarray(rows.pop("centroid"))
    in_model_units = {"volume": "L0^3", "tip_height": "L0", "tip_height_min": "L0",
                      "tip_height_max": "L0", "thickness": "L0"}

    def attributes(key):
        long_name = key.replace("_", " ")
        if key == "temperature":
            return {"units": "K", "long_name": long_name}
        if key in in_model_units:
            return scaled(in_model_units[key], long_name)
        return dimensionless(long_name)

    data = {key: (("time", "gel"), np.asarray(values, dtype=float)[:, None], attributes(key))
            for key, values in rows.items()}
    data["centroid"] = (("time", "gel", "axis"), centroid[:, None, :],
                        scaled("L0", "volume-weighted gel centre"))
    ds = xr.Dataset(
        data,
        coords={"time": ("time", time, scaled("T0", "time")),
                "gel": [0], "axis": ["x", "y", "z"]},
        attrs=standard_attributes(
            f"{scene.get('title', scene_name)}",
            scene=scene_name, scene_toml=scene_text,
            scene_overrides=" ".join(overrides) if overrides else "",
            chemistry=gel.chemistry.name,
            integrator=getattr(gel.chemistry, "integrator", "none"),
            dt=stepper.dt, steps=stepper.step_count, wall_time_s=wall,
            stop_reason=stop_reason, max_mechanics_substeps=stepper.max_substeps_used,
            dt_limits=", ".join(f"{k} {v:.4g}" for k, v in stepper.limits.items()),
            binding_limit=stepper.binding_limit or "none",
            fallback_elements=getattr(gel.chemistry, "fallback_elements", 0),
            n_elements=gel.mesh.n_elements,
            seed=-1 if seed is None else int(seed),
            time_scale_s=getattr(gel.chemistry, "time_scale_s", None),
            length_scale_m=getattr(gel.chemistry, "length_scale_m", None),
        ),
    )
    chem_attributes = getattr(gel.chemistry, "attributes", None)
    if chem_attributes is not None:
        ds.attrs.update(chem_attributes())
    groups = {}
    if snaps:
        data = {"node_positions": (("snap_time", "node", "axis"), np.array([s[1] for s in snaps])),
                "element_phi": (("snap_time", "element"), np.array([s[2] for s in snaps])),
                "element_centroid_lattice": (("element", "axis"), gel.mesh.element_lattice)}
        for key in snaps[0][3]:
            data[key] = (("snap_time", "element"), np.array([s[3][key] for s in snaps]))
        for key in data:
            data[key] = data[key] + ((scaled("L0", "node positions") if key == "node_positions"
                                      else dimensionless(key.replace("_", " "))),)
        groups["snapshots"] = xr.Dataset(data, coords={
            "snap_time": ("snap_time", [s[0] for s in snaps], scaled("T0", "snapshot time")),
            "axis": ["x", "y", "z"]})
        groups["snapshots"]["element_nodes"] = (("element", "corner"), gel.mesh.element_nodes,
                                                dimensionless("node indices of each element"))
    return ds, groups, error
