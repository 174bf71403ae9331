"""Running a world scene: build or resume, step with checkpoints, write the output.

Called by :func:`experiments.run.run_scene` once every argument is checked.  A resumed
run must have the identity (scene, overrides, seed) stored in its checkpoint
(:mod:`experiments.resume`); its end time comes from the command line, and when it
differs from the one the checkpoint was started with, the attribute ``t_end_changed``
says so.  A signal stops the loop between two whole steps, so the checkpoint saved
then continues exactly like an uninterrupted run.  With ``--checkpoint-every`` a run
that reaches its end saves a last checkpoint before it writes the netCDF file, so a
failed write (a full disk) loses no computing: ``--resume`` writes the output from it.
The checkpoint is removed once the output is written, or, when the run keeps its final
state, renamed to ``<out>.final.checkpoint``: a resumed run with a larger end time then
continues from there and writes the whole record again.  A run resumed from a final
state keeps its new one too, so the final state never falls behind the output.  Every
checkpoint and the output record which code made each part of the run
(:mod:`experiments.provenance`, the attribute ``segments``).  A run branched from another
run's state (:mod:`experiments.runs.branch`) resumes from the checkpoint the branch wrote;
the attribute ``branched_from`` says from where.
"""

from __future__ import annotations

import os
import sys
import time as _time

from experiments import provenance
from experiments.progress import Progress
from experiments.resume import require_reachable_end, require_same_run, run_identity
from experiments.run_common import (before_first_step, finish, run_attributes,
                                    stop_reason_for, write_result)
from experiments.run_checks import check_interval
from experiments.stopping import StopSignals
from gel_errors import StabilityError, WriteError
from gels.simulation import Simulation, steps_of


def _start(about, source, quiet):
    """``(world, recorder, run table, wall time before, extra attributes)``."""
    from chemotaxis.output.checkpoint import load_checkpoint
    from chemotaxis.output.recording import RunRecorder
    from experiments.world_scene import build_world

    identity = run_identity(about["name"], about["scene"], about["seed"])
    run = dict(about["scene"].get("run", {}))
    t_end = float(run.get("t_end", 100.0))
    if source is None:
        world, run = build_world(about["scene"], about["seed"])
        recorder = RunRecorder(world, snapshot_every=run.get("snapshot_every"),
                               frame_every=check_interval(run, "frame_every"))
        return world, recorder, dict(run, t_end=t_end), 0.0, {"_segments": None}, identity
    world, recorder, meta = load_checkpoint(source)
    require_same_run(source, meta.get("identity"), identity)
    require_reachable_end(t_end, world.time)
    first_end = float(meta["run"].get("t_end", 100.0))
    extra = {"resumed_at_t": world.time, "_segments": meta.get("segments")}
    if meta.get("branched_from"):  # (experiments.runs.branch) kept by every later save
        extra["branched_from"] = meta["branched_from"]
    if first_end != t_end:
        extra["t_end_changed"] = f"started with t_end = {first_end:g}, resumed to {t_end:g}"
    if not quiet:
        print(f"  resuming from {source} at t = {world.time:.6g}")
    return world, recorder, dict(meta["run"], t_end=t_end), meta["wall"], extra, identity


def run_world(about, out, quiet, checkpoint_every, source=None, observer=None,
              keep_final=False):
    """Step a world scene from ``source`` (a checkpoint) or afresh; keep the final state
    at ``<out>.final.checkpoint`` when ``keep_final`` or when resumed with one there."""
    from chemotaxis import checkpoint as ckpt_module

    ckpt = ckpt_module.checkpoint_path(out)
    final = ckpt_module.final_state_path(out)
    keep_final = keep_final or (source is not None and final.exists())
    from chemotaxis.output.recording import RunRecorder

    world, recorder, run, wall_before, extra, identity = _start(about, source, quiet)
    t_end = run["t_end"]
    earlier, t_first, started = extra.pop("_segments"), world.time, provenance.now()

    def segments(w):  # the code that made each part of the run, up to w.time
        return provenance.continued(earlier, t_first, w.time, started)

    def make_recorder():
        return RunRecorder(world, snapshot_every=run.get("snapshot_every"),
                           frame_every=check_interval(run, "frame_every"))

    progress = Progress(t_end, not quiet, start_time=world.time, observer=observer)
    start = _time.perf_counter()

    def save(w):
        ckpt_module.save_checkpoint(ckpt, w, recorder, {
            "run": run, "identity": identity, "segments": segments(w),
            "wall": wall_before + _time.perf_counter() - start,
            **({"branched_from": extra["branched_from"]} if "branched_from" in extra else {})})

    stop_reason, error, saved, signum = "t_end reached", None, None, None
    with StopSignals() as signals:  # a signal while writing waits for the file
        try:
            simulation = Simulation(world, t_end, stop=signals.requested)
            record_every = steps_of(run.get("record_every", 1.0), world.dt)
            simulation.add(recorder, record_every)
            simulation.add(lambda w: progress(w.time), record_every, geometry=False)
            if checkpoint_every:
                simulation.add(lambda w: _scheduled_checkpoint(save, w),
                               steps_of(checkpoint_every, world.dt), at_start=False,
                               at_stop=False, geometry=False)
            before_first_step(about, out, world, make_recorder, simulation, run)
            simulation.run()
        except StabilityError as err:
            stop_reason = f"stopped by a failed check at t = {world.time:.6g}: {err}"
            error = err
        finally:
            progress.close()
        if signals.signum is not None and error is None:
            signum = signals.signum
            stop_reason = stop_reason_for(signum, world.time)
        if (checkpoint_every or keep_final) and error is None:  # before the file that may fail
            saved = _final_checkpoint(save, world, ckpt)
        extra["segments"] = provenance.to_attribute(segments(world))
        attrs = run_attributes(world, about, wall_before + _time.perf_counter() - start,
                               stop_reason, extra)
        ds, groups = recorder.datasets(attrs)
        out = write_result(ds, out, groups, about, saved)
    if stop_reason == "t_end reached":  # only once the result is safely written
        _settle_end_state(ckpt, final, keep_final, saved is not None)
    finish(ds, out, error, signum, saved if signum is not None else None)
    return ds, out


def _settle_end_state(ckpt, final, keep: bool, saved: bool) -> None:
    """At the end: the last checkpoint becomes the final state (``keep`` and ``saved``)
    or goes.  A kept final state that could not be renewed stays (an older one is still
    a valid start: the run from it gives the same record); one that is not kept described
    a file now replaced and goes too."""
    if keep and saved:
        os.replace(ckpt, final)
        return
    ckpt.unlink(missing_ok=True)
    if not keep:
        final.unlink(missing_ok=True)


def _scheduled_checkpoint(save, world) -> None:
    """A checkpoint on the schedule; one that cannot be written (the last one stays) does
    not stop the run."""
    try:
        save(world)
    except WriteError as err:
        print(f"chemotaxis: {err}; the run goes on (the last checkpoint stays)",
              file=sys.stderr)


def _final_checkpoint(save, world, ckpt):
    """Save the last state; the checkpoint's path, or None when that write failed too
    (then the netCDF file is still tried: it is the smaller of the two)."""
    try:
        save(world)
    except WriteError as err:
        print(f"chemotaxis: {err}; trying the output file anyway", file=sys.stderr)
        return None
    return ckpt
