"""One run of a scene, from Python or the command line, written to one netCDF file.

:func:`run_scene` loads a scene (name or path) with overrides, checks every argument
and that the output can be written, builds a lone gel (no ``[box]``: no solution grid)
or a world, steps it to ``t_end`` while recording, and writes the dataset atomically.
SIGINT and SIGTERM stop the run between two whole steps (:mod:`experiments.stopping`);
then, as after a failed stability check, everything recorded so far is written with
``stop_reason`` saying why, and the run raises (:class:`~experiments.stopping.RunInterrupted`
or the :class:`~gel_errors.StabilityError`), so the command line exits non-zero.

One writer per output: the run holds ``<out>.lock`` (:mod:`experiments.output_lock`)
from before it builds anything to its end, and writes without replacing a file that
appeared meanwhile (it keeps its result under a free name and says so).  Before the
first step it estimates the output's size against the free space
(:mod:`experiments.output_size`) and starts timing its first steps
(:mod:`experiments.wall_estimate`).  A write that fails raises
:class:`~gel_errors.WriteError` saying what was kept: the checkpoint, or nothing.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from chemotaxis.output import standard_attributes, write_dataset
from experiments.output_lock import output_lock
from experiments.output_path import check_output_path
from experiments.output_size import check_room, estimate_bytes, record_counts
from experiments.progress import Progress
from experiments.run_checks import check_checkpoint_every, check_run_times, check_seed
from experiments.scenes import load_scene
from experiments.stopping import RunInterrupted, StopSignals, signal_name
from experiments.wall_estimate import WallEstimate
from gel_errors import ParameterError, StabilityError, WriteError
from gels.simulation import steps_of


def run_scene(scene_name=None, *, seed=0, overrides=(), out=None, t_end=None, quiet=True,
              checkpoint_every=None, resume=False, force=False, observer=None,
              check_space=True, keep_final_state=False):
    """Run a scene and write its dataset; return ``(dataset, path)``.

    An existing output file is refused unless ``force`` (or it is the partial file of
    the checkpoint being resumed).  World scenes only: with ``checkpoint_every``
    (simulated time) the full state is saved next to the output as
    ``<out>.checkpoint`` on that schedule and when a signal stops the run;
    ``resume=True`` continues from that checkpoint when it exists, bit-identically to
    an uninterrupted run, provided scene, overrides and seed are the checkpoint's (a
    larger ``t_end`` extends the run).  The checkpoint is removed when the run
    reaches ``t_end``, unless ``keep_final_state``: then the state at ``t_end`` is kept
    as ``<out>.final.checkpoint``, and a later ``resume=True`` with a larger ``t_end``
    continues from it (when no ``<out>.checkpoint`` is newer), rewrites ``out`` with the
    whole record, bit-identical to one long run, and keeps the new final state.
    ``observer``, if given, is called with ``(t, t_end)`` at every
    record, even when ``quiet`` (an ensemble replica's status file).  ``check_space=False``
    skips the comparison of the estimated output size with the free space.  Another live
    run on ``out`` is refused; a file that appears at ``out`` during the run is left
    alone and the result goes to ``NAME-2.nc`` (the path returned says where).
    """
    from experiments.world_scene import is_world_scene

    seed = check_seed(seed)
    overrides = list(overrides)
    if t_end is not None:
        overrides.append(f"run.t_end={t_end!r}")
    name, scene, text = load_scene(scene_name, overrides)
    world_scene = is_world_scene(scene)
    checkpoint_every = check_checkpoint_every(checkpoint_every, world_scene)
    for flag, value in (("--resume", resume), ("keep_final_state", keep_final_state)):
        if value and not world_scene:
            raise ParameterError(flag, True, "only with a world scene (one with a [box]); a "
                                 "lone gel has no checkpoints")
    check_run_times(scene.get("run", {}), 0.02 if world_scene else 0.1, 100.0)
    out = Path(out or f"runs/{name}-seed{seed}.nc")
    source = resume_source(out) if resume else None
    check_output_path(out, force=force or source is not None)
    about = {"name": name, "scene": scene, "text": text, "overrides": overrides, "seed": seed,
             "replace": force or source is not None, "check_space": check_space,
             "quiet": quiet}
    with output_lock(out):
        if not world_scene:
            return _run_lone_gel(about, out, quiet, observer)
        from experiments.world_run import run_world
        return run_world(about, out, quiet, checkpoint_every, source, observer,
                         keep_final_state)


def resume_source(out) -> Path | None:
    """The state a resumed run on ``out`` continues from: ``<out>.checkpoint`` (a run
    that stopped), else ``<out>.final.checkpoint`` (a finished run that kept its final
    state), else None (the run starts afresh)."""
    from chemotaxis.checkpoint import checkpoint_path, final_state_path

    for path in (checkpoint_path(out), final_state_path(out)):
        if path.exists():
            return path
    return None


def before_first_step(about, out, model, make_recorder, simulation, run) -> None:
    """Refuse an output that will not fit (unless told not to check), then time the
    first steps for the wall-time estimate."""
    t_end = float(run.get("t_end", 100.0))
    if about["check_space"]:
        counts = record_counts(run, model.dt, t_end, steps_of(run.get("record_every", 1.0),
                                                              model.dt))
        check_room(out, estimate_bytes(model, make_recorder, counts))
    simulation.add(WallEstimate(simulation.stop_step, announce=not about["quiet"]), 1,
                   at_start=False, geometry=False)


def write_result(ds, out, groups, about, checkpoint=None, world=True) -> Path:
    """Write the run's dataset (:func:`chemotaxis.output.write_dataset`); return the path
    used.  A failed write raises :class:`WriteError` saying what was kept."""
    try:
        path = write_dataset(ds, out, groups, replace=about["replace"])
    except WriteError as err:
        raise WriteError(err.path, err.reason, kept_text(checkpoint, world)) from err
    if path != Path(out):
        print(f"chemotaxis: {out} appeared while this run computed (another process wrote "
              f"it); it is left as it is and this run's result is kept as {path}",
              file=sys.stderr)
    return path


def kept_text(checkpoint, world: bool) -> str:
    if checkpoint is not None and Path(checkpoint).exists():
        return (f"the run's state is kept in {checkpoint}: to write the output elsewhere "
                f"without computing again, move it to OTHER.checkpoint and run the same "
                f"command with --resume --out OTHER")
    why = ("it was asked for no checkpoint (--checkpoint-every T keeps the state for this)"
           if world else "a lone gel has no checkpoints")
    return f"the result of this run is lost: it was held in memory only, and {why}"


def _run_lone_gel(about, out, quiet, observer=None):
    from experiments.single_gel import run_single_gel

    run = about["scene"].get("run", {})
    progress = Progress(run.get("t_end", 100.0), not quiet, observer=observer)

    def before_run(stepper, make_recorder, simulation):
        before_first_step(about, out, stepper, make_recorder, simulation, run)

    with StopSignals() as signals:  # a signal while writing waits for the file
        ds, groups, error = run_single_gel(about["scene"], seed=about["seed"],
                                           scene_name=about["name"], scene_text=about["text"],
                                           overrides=about["overrides"],
                                           progress=lambda s: progress(s.time),
                                           stop=signals.requested, before_run=before_run)
        progress.close()
        signum = signals.signum if error is None else None
        if signum is not None:
            ds.attrs["stop_reason"] = stop_reason_for(signum, ds.attrs["steps"] * ds.attrs["dt"])
        out = write_result(ds, out, groups, about, world=False)
    finish(ds, out, error, signum)
    return ds, out


def stop_reason_for(signum: int, time: float) -> str:
    return f"interrupted ({signal_name(signum)}) at t = {time:.6g}"


def finish(ds, out, error, signum, checkpoint=None) -> None:
    """After the output is written: raise what stopped the run, if anything did."""
    if error is not None:
        raise error
    if signum is not None:
        raise RunInterrupted(signum, ds.attrs["stop_reason"], out, checkpoint)


def seed_attributes(seed) -> dict:
    """The seed and its SeedSequence entropy and spawn key (-1 and empty without a seed)."""
    if seed is None:
        return {"seed": -1, "seed_entropy": "", "seed_spawn_key": ""}
    seq = np.random.SeedSequence(seed)
    return {"seed": int(seed), "seed_entropy": str(seq.entropy),
            "seed_spawn_key": str(tuple(seq.spawn_key))}


def run_attributes(model, about, wall, stop_reason, extra=None) -> dict:
    """The attributes of a run's dataset, for a lone gel and a world alike (README,
    "Output"); a world adds its timers and grid, a chemistry its own ``attributes()``."""
    scene, gels = about["scene"], model.gels
    chem = gels[0].chemistry
    values = dict(
        scene=about["name"], scene_toml=about["text"],
        scene_overrides=" ".join(about["overrides"]), **seed_attributes(about["seed"]),
        chemistry=chem.name, integrator=getattr(chem, "integrator", "none"), dt=model.dt,
        steps=model.step_count, wall_time_s=wall, stop_reason=stop_reason,
        dt_limits=", ".join(f"{k} {v:.4g}" for k, v in model.limits.items()),
        binding_limit=model.binding_limit or "none",
        max_mechanics_substeps=model.max_substeps_used, n_gels=len(gels),
        n_elements=sum(g.mesh.n_elements for g in gels),
        fallback_elements=sum(getattr(g.chemistry, "fallback_elements", 0) for g in gels),
        time_scale_s=getattr(chem, "time_scale_s", None),
        length_scale_m=getattr(chem, "length_scale_m", None))
    if model.grid is not None:
        values.update(timers_s=", ".join(f"{k} {v:.3f}" for k, v in model.timers.items()),
                      grid_shape=str(model.grid.shape), grid_h=model.grid.h)
    chem_attributes = getattr(chem, "attributes", None)
    if chem_attributes is not None:
        values.update(chem_attributes())
    values.update(extra or {})
    return standard_attributes(scene.get("title", about["name"]), **values)
