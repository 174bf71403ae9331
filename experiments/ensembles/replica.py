"""One replica of an ensemble, as it runs in a dask worker.

:func:`run_replica` runs :func:`experiments.run.run_scene` for one seed into its file
and returns the seed's manifest entry; it never raises for a failure of the replica (a
numerical stop or any exception becomes a ``"failed"`` entry), so one replica never
stops the others.  A replica with a checkpoint of a stopped attempt, or a final state
(:mod:`experiments.ensemble_extension`), continues from it; otherwise a stale partial
file of an earlier attempt is removed first.  Numba runs one thread per replica, and
:func:`align_numba_environment` keeps a worker's environment from killing the replica
on its first compilation.  A done replica's entry lists the segments of its run: which
version and commit of the code made each part of it, the first run and every resume or
extension (:mod:`experiments.provenance`).
"""

from __future__ import annotations

import os
import time as _time
import traceback
from pathlib import Path

from experiments import provenance
from experiments.ensembles.folder import now
from experiments.ensembles.status import StatusWriter, status_path
from gel_errors import StabilityError


def align_numba_environment() -> None:
    """Make ``NUMBA_NUM_THREADS`` in this process's environment say what numba read.

    numba reads the variable when it is imported and launches its thread pool with that
    count, but its compiler reads the environment again (``reload_config``) at every
    compilation and refuses a different count once the pool runs.  A dask worker gets its
    environment (``env=``) only after it has imported the parent's main module, which
    imports numba, so the two disagree and the first cache miss in a worker (a cold cache,
    another CPU, a cache rewritten by another process) kills the replica.  Setting the
    variable to numba's own value makes every reload agree; the thread count actually
    used is then limited with ``numba.set_num_threads``.
    """
    import numba

    os.environ["NUMBA_NUM_THREADS"] = str(numba.config.NUMBA_NUM_THREADS)


def run_replica(scene, seed, overrides, out, t_end, checkpoint_every=None,
                 replica_setup=None, keep_final=False) -> dict:
    """Run one replica in a worker; return its manifest entry (never raises for a replica
    failure: a numerical stop or any exception becomes a ``"failed"`` entry).

    ``replica_setup(seed)``, when given, runs in this worker process just before the
    replica starts (see :func:`experiments.ensemble.run_ensemble`)."""
    import numba

    align_numba_environment()
    if numba.get_num_threads() != 1:
        numba.set_num_threads(1)
    from experiments.runs.run import run_scene

    from chemotaxis.output.checkpoint import final_state_path
    from experiments.runs.run import resume_source

    out = Path(out)
    source = resume_source(out)  # a checkpoint of a stopped attempt, else a final state
    if source is None:
        out.unlink(missing_ok=True)  # a stale partial file of an earlier attempt
    if replica_setup is not None:
        replica_setup(seed)
    start = _time.perf_counter()
    entry = {"file": out.name, "started": now(), "host": os.uname().nodename, "pid": os.getpid(),
             "numba_threads": numba.get_num_threads()}
    status = StatusWriter(status_path(out.parent, seed), seed)
    extra = {"checkpoint_every": checkpoint_every} if checkpoint_every else {}
    if keep_final:
        extra["keep_final_state"] = True
    if source is not None or checkpoint_every:
        extra["resume"] = True
        entry["resumed_from_checkpoint"] = source is not None
        if source is not None:
            entry["resumed_from"] = source.name
    try:
        with status:  # the status file goes when the replica ends, however it ends
            ds, _ = run_scene(scene, seed=seed, overrides=list(overrides), out=out, t_end=t_end,
                              quiet=True, observer=status, **extra)
    except StabilityError as err:
        entry.update(state="failed", error_type=type(err).__name__, error=str(err),
                     check=err.check, stop_reason=_partial_stop_reason(out, err))
        if out.exists():
            entry["partial_file"] = out.name
    except Exception as err:  # noqa: BLE001 - a crash of one replica must not stop the others
        entry.update(state="failed", error_type=type(err).__name__, error=str(err),
                     traceback="".join(traceback.format_exception(err)[-12:]))
        if out.exists():
            entry["partial_file"] = out.name
    else:
        final = final_state_path(out)
        entry.update(state="done", stop_reason=str(ds.attrs.get("stop_reason", "")),
                     sim_wall_time_s=float(ds.attrs.get("wall_time_s", float("nan"))),
                     steps=int(ds.attrs.get("steps", -1)), end_time=float(t_end),
                     final_state=final.name if final.is_file() else None,
                     segments=(provenance.from_attributes(ds.attrs)  # a world run's own
                               or [provenance.segment(0.0, t_end, entry["started"])]))
        outcome = _classify(ds)
        if outcome is not None:
            entry["outcome"] = outcome
    entry["wall_time_s"] = _time.perf_counter() - start
    entry["finished"] = now()
    return entry


def _partial_stop_reason(out: Path, err: StabilityError) -> str:
    if out.exists():
        try:
            import xarray as xr
            with xr.open_dataset(out) as ds:
                return str(ds.attrs.get("stop_reason", err))
        except Exception:  # noqa: BLE001 - the reason is informative only
            pass
    return f"stopped by a failed check: {err}"


def _classify(ds) -> str | None:
    """The outcome of a finished replica by :func:`analysis.outcomes.classify`, or None."""
    try:
        from analysis.outcomes import classify
        return str(classify(ds).outcome)
    except Exception:  # noqa: BLE001 - optional: the tally is informative only
        return None
