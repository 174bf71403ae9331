"""A single gel in a bath (no solution grid): build it from a scene, run, record.

The recording and the dataset are those of every run (:mod:`chemotaxis.output.recording`):
the same time series as a world's for its one gel (a ``gel`` dimension of length 1),
the u budget when the chemistry carries u, and the chemistry's own series.
"""

from __future__ import annotations

import time as _time

from experiments.scenes.chemistry import build_chemistry, gel_params
from experiments.scenes.keys import FilamentKeys, LoneGel, LoneRun, LoneScene
from gels import Gel, box_mesh
from gel_errors import StabilityError
from gel_errors.keys import dotted, read_table
from gels.simulation import Simulation, steps_of
from gels.stepping import SingleGelStepper

def build_filaments(table, mesh, stretch: float):
    """Filaments from a scene's ``[filaments]`` table (see :mod:`gels.filaments`).

    ``columns`` lists lattice ``[i, j]`` of the node columns they occupy; ``delta``
    is a number or "equilibrium" (the default: the start lattice spacing, so the
    start state is at rest).
    """
    from gels.filaments import Filaments, column_chains  # noqa: PLC0415
    keys = read_table(FilamentKeys, table, "filaments")
    delta = stretch if keys.delta == "equilibrium" else keys.delta
    return Filaments(column_chains(mesh, keys.columns), kb=keys.kb, ka=keys.ka, delta=delta,
                     tip_length=keys.tip_length, theta0=keys.theta0)


def build_gel(scene: dict, seed=None) -> Gel:
    """The gel of a lone-gel scene; every table is read by its declaration
    (:mod:`experiments.scenes.keys`)."""
    top = read_table(LoneScene, scene, "scene")
    gel_table = read_table(LoneGel, top.gel, "gel")
    params = gel_params(gel_table.params, "gel.params")
    mesh = box_mesh(gel_table.shape)
    stretch = gel_table.stretch
    if stretch == "equilibrium":
        from gels.equilibrium import equilibrium_stretch
        stretch = equilibrium_stretch(params)
    chemistry = build_chemistry(top.chemistry, seed)
    floor = gel_table.floor
    filaments = None
    if top.filaments is not None:
        filaments = build_filaments(top.filaments, mesh, float(stretch))
    return Gel(mesh, params, chemistry, stretch=float(stretch),
               origin=tuple(gel_table.origin),
               fix_floor=floor is True, anchor_bottom=floor == "anchored", filaments=filaments)


def run_single_gel(scene: dict, *, seed=None, scene_name="", scene_text="", overrides=(),
                   progress=None, stop=None, before_run=None):
    """Run a lone-gel scene; return ``(dataset, groups, error)``.

    The dataset has the layout of every run (:mod:`chemotaxis.output.recording`, one gel);
    ``groups`` holds the netCDF group ``snapshots`` when ``run.snapshot_every`` asks for
    it; ``error`` is the :class:`StabilityError` that stopped the run, or None; the
    dataset holds everything recorded up to the stop either way.  ``progress(stepper)``
    is called at every record; ``stop()`` is asked after every whole step (see
    :class:`gels.simulation.Simulation`).  ``before_run(stepper, make_recorder,
    simulation)``, when given, is called once everything is built, before the first step.
    """
    from chemotaxis.output.recording import RunRecorder
    from experiments.runs.common import run_attributes

    run = read_table(LoneRun, scene.get("run", {}), "run")
    gel = build_gel(scene, seed)
    with dotted("run", LoneRun):
        stepper = SingleGelStepper(gel, run.dt, mechanics_substeps=run.mechanics_substeps,
                                   check_every=run.check_every, limit_every=run.limit_every,
                                   limit_phi_change=run.limit_phi_change or None)

    def make_recorder():
        return RunRecorder(stepper, snapshot_every=run.snapshot_every)

    recorder = make_recorder()
    simulation = Simulation(stepper, run.t_end, stop=stop)
    record_every = steps_of(run.record_every, stepper.dt)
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
