"""One run of a scene, from Python or the command line, written to one netCDF file.

:func:`run_scene` loads a scene (name or path) with overrides, checks every argument
and that the output can be written, builds a lone gel (no ``[box]``: no solution grid)
or a world, steps it to ``t_end`` while recording, and writes the dataset atomically.
SIGINT and SIGTERM stop the run between two whole steps (:mod:`experiments.runs.stopping`);
then, as after a failed stability check, everything recorded so far is written with
``stop_reason`` saying why, and the run raises (:class:`~experiments.runs.stopping.RunInterrupted`
or the :class:`~gel_errors.StabilityError`), so the command line exits non-zero.

One writer per output: the run holds ``<out>.lock`` (:mod:`experiments.files`)
from before it builds anything to its end, and writes without replacing a file that
appeared meanwhile (it keeps its result under a free name and says so).  Before the
first step it estimates the output's size against the free space
(:mod:`experiments.files`) and starts timing its first steps
(:mod:`experiments.runs.wall_estimate`).  A write that fails raises
:class:`~gel_errors.WriteError` saying what was kept: the checkpoint, or nothing.
"""

from __future__ import annotations

from pathlib import Path

from experiments.files import output_lock
from experiments.files import check_output_path
from experiments.runs.progress import Progress
from experiments.runs.checks import check_checkpoint_every, check_run_times, check_seed
from experiments.runs.common import before_first_step, finish, stop_reason_for, write_result
from experiments.scenes import load_scene
from experiments.runs.stopping import StopSignals
from gel_errors import ParameterError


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
    from experiments.scenes.world import is_world_scene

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
        from experiments.runs.world import run_world
        return run_world(about, out, quiet, checkpoint_every, source, observer,
                         keep_final_state)


def resume_source(out) -> Path | None:
    """The state a resumed run on ``out`` continues from: ``<out>.checkpoint`` (a run
    that stopped), else ``<out>.final.checkpoint`` (a finished run that kept its final
    state), else None (the run starts afresh)."""
    from chemotaxis.output.checkpoint import checkpoint_path, final_state_path

    for path in (checkpoint_path(out), final_state_path(out)):
        if path.exists():
            return path
    return None


def _run_lone_gel(about, out, quiet, observer=None):
    from experiments.runs.lone_gel import run_single_gel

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
