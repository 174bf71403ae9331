"""A single gel in a bath (no solution grid): build it from a scene, run, record.

The recording and the dataset are those of every run (:mod:`chemotaxis.recording`):
the same time series as a world's for its one gel (a ``gel`` dimension of length 1),
the u budget when the chemistry carries u, and the chemistry's own series.
"""

from __future__ import annotations

import time as _time

import numpy as np

from experiments.scene_chemistry import build_chemistry, gel_params
from experiments.scenes import require_keys
from gels import Gel, box_mesh
from experiments.world_scene import number_list
from gel_errors import ParameterError, StabilityError, require_finite
from gels.simulation import Simulation, steps_of
from gels.stepping import SingleGelStepper

RUN_KEYS = {"dt", "t_end", "record_every", "mechanics_substeps", "check_every", "limit_every",
            "limit_phi_change",
            "snapshot_every"}


#: the top-level keys of a lone-gel scene (a world scene's are in experiments.world_scene)
SCENE_KEYS = {"title", "description", "gel", "chemistry", "filaments", "run"}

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
    require_keys(scene, SCENE_KEYS, "scene")
    gel_table = scene.get("gel", {})
    require_keys(gel_table, {"shape", "stretch", "params", "origin", "floor"}, "gel")
    params = gel_params(gel_table.get("params", {}), "gel.params")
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
                   progress=None, stop=None, before_run=None):
    """Run a lone-gel scene; return ``(dataset, groups, error)``.

    The dataset has the layout of every run (:mod:`chemotaxis.recording`, one gel);
    ``groups`` holds the netCDF group ``snapshots`` when ``run.snapshot_every`` asks for
    it; ``error`` is the :class:`StabilityError` that stopped the run, or None; the
    dataset holds everything recorded up to the stop either way.  ``progress(stepper)``
    is called at every record; ``stop()`` is asked after every whole step (see
    :class:`gels.simulation.Simulation`).  ``before_run(stepper, make_recorder,
    simulation)``, when given, is called once everything is built, before the first step.
    """
    from chemotaxis.recording import RunRecorder
    from experiments.run_common import run_attributes

    run = dict(scene.get("run", {}))
    require_keys(run, RUN_KEYS, "run")
    gel = build_gel(scene, seed)
    stepper = SingleGelStepper(gel, run.get("dt", 0.1),
                               mechanics_substeps=run.get("mechanics_substeps", 1),
                               check_every=run.get("check_every", 1),
                               limit_every=run.get("limit_every", 200),
                               limit_phi_change=run.get("limit_phi_change") or None)
    def make_recorder():
        return RunRecorder(stepper, snapshot_every=run.get("snapshot_every"))

    recorder = make_recorder()
    simulation = Simulation(stepper, run.get("t_end", 100.0), stop=stop)
    record_every = steps_of(run.get("record_every", 1.0), stepper.dt)
    simulation.add(recorder, record_every)
    if progress is not None:
        simulation.add(progress, record_every, geometry=False)
    if before_run is not None:
        before_run(stepper, make_recorder, simulation)
    start = _time.perf_counter()
    stop_reason = "t_end reached"
    error = None
    try:
        simulation.run()
    except StabilityError as err:
        stop_reason = f"stopped by a failed check at t = {stepper.time:.6g}: {err}"
        error = err
    about = {"name": scene_name, "scene": scene, "text": scene_text,
             "overrides": list(overrides), "seed": seed}
    attrs = run_attributes(stepper, about, _time.perf_counter() - start, stop_reason)
    ds, groups = recorder.datasets(attrs)
    return ds, groups, error
