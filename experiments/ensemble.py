"""Ensembles of seeded replicas of one scene on dask.distributed, resumable, with a manifest.

:func:`run_ensemble` runs :func:`experiments.run.run_scene` once per seed, one netCDF file
per replica (``DIR/{scene}-seed{s:04d}.nc``, written atomically by the run itself), and
keeps ``DIR/manifest.json`` (rewritten atomically after every change) with each seed's
state:

* ``"running"``: submitted and not yet reported (a run killed with the parent leaves
  these; the next run reruns them);
* ``"done"``: the file, the wall time, the stop reason and, when :mod:`analysis` can
  classify it, the outcome;
* ``"failed"``: the error type and message; for a numerical stop also the check name and
  the stop reason (the partial file the run wrote is kept, named in ``partial_file``,
  but it is not a result).

Re-running the same command resumes: seeds marked done whose file exists are skipped,
failed ones are retried only with ``retry_failed=True`` (``--retry-failed``), everything
else runs.  A replica that fails (a numerical check, any exception, a worker that dies
under it) is recorded and never stops the others; results are recorded as each replica
finishes (``distributed.as_completed``), so nothing finished is lost.  A killed worker's
task is not retried by dask (``distributed.scheduler.allowed-failures = 0``) and at most
one replica is in flight per worker thread, so a dying worker takes only its own replica
with it.  :func:`open_ensemble` opens the finished replicas as one lazy (dask-backed)
dataset with a ``seed`` dimension; it reads only files the manifest marks done, never a
temporary ``.*.tmp`` file.

While a replica runs it keeps a tiny status file, ``DIR/.status/seedNNNN.json``, with its
simulated time (:mod:`experiments.replica_status`); the progress line rereads these every
``POLL_S`` seconds and names each running replica's time (``seed 3 t=2400/10000``).  The
runner clears the folder when it starts and ends, so a killed runner's files never count.

With ``checkpoint_every`` (``--checkpoint-every``, world scenes) each replica saves its
full state next to its file on that schedule, and a rerun replica (killed, stopped, or
left running) continues from its last checkpoint, bit-identically.  Replicas of world
scenes keep their final state (``keep_final_state``), and a later ``t_end`` on a finished
folder extends them (:mod:`experiments.ensemble_extension`); without ``t_end`` a folder
runs to its own end time.

Seeds: the replica for integer seed ``s`` draws its initial noise from
``numpy.random.SeedSequence(s)`` (inside the run); the manifest records that root entropy
(``SeedSequence(s).entropy == s``) and spawn key for every seed.

Where it runs
-------------
By default a ``LocalCluster`` of ``workers`` (2) processes with one thread each, numba
limited to one thread per worker (``NUMBA_NUM_THREADS=1`` in the worker environment, and
``numba.set_num_threads(1)`` at the start of each task for workers started elsewhere; each
task first makes the environment agree with the count numba was imported with, see
:func:`align_numba_environment`).  The folder is locked for the whole run
(:mod:`experiments.folder_lock`): a second runner on it is refused, naming the holder.
Before any worker starts, a tiny replica (two time steps) runs in the calling process so
the on-disk numba cache exists and workers load kernels instead of compiling them.  A
script that calls :func:`run_ensemble` with the local cluster must guard its entry point
with ``if __name__ == "__main__":`` (worker processes are spawned and import the script).

With ``scheduler="tcp://host:8786"`` (``--scheduler``) the replicas go to an existing dask
scheduler instead (a ``distributed.Client`` or a cluster object is accepted too, from
Python).  The workers must see the same file system as ``out_dir`` and have this project
installed.  Start the scheduler with ``DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES=0``
so a replica that kills its worker is reported instead of retried.

On SLURM with dask-jobqueue (not a dependency of this project; ``pip install
dask-jobqueue``), in a script or notebook on the login node::

    from dask_jobqueue import SLURMCluster
    from experiments.ensemble import run_ensemble

    if __name__ == "__main__":
        cluster = SLURMCluster(queue="normal", cores=1, processes=1, memory="2GB",
                               walltime="04:00:00",
                               job_script_prologue=["export NUMBA_NUM_THREADS=1"],
                               scheduler_options={"dashboard_address": ":0"})
        cluster.scale(jobs=32)                  # 32 single-core workers
        run_ensemble("four-square", "0:256", "runs/four-square",
                     scheduler=cluster.scheduler_address)

or keep the cluster running (``print(cluster.scheduler_address)``) and submit from the
command line: ``chemotaxis ensemble four-square --seeds 0:256 --out runs/four-square
--scheduler tcp://10.0.0.5:8786``.  A job that hits its wall time kills its worker; the
replica on it is marked failed and ``--retry-failed`` reruns it.

Knows about scenes and runs (through :func:`experiments.run.run_scene`) and dask; the
simulation packages know nothing about it.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import sys
import tempfile
import time as _time
import traceback
import uuid
from collections import Counter, deque
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from chemotaxis.output import atomic_target
from experiments.progress import Heartbeat
from experiments.folder_lock import folder_lock
from experiments.replica_status import (StatusWriter, clear_statuses, read_statuses,
                                        remove_status, running_text, status_path, work_done)
from gel_errors import ParameterError, StabilityError, require_finite

MANIFEST_NAME = "manifest.json"
CONNECT_TIMEOUT_S = 10.0
"""How long to wait for a ``--scheduler`` to answer before refusing it."""
MANIFEST_VERSION = 1
POLL_S = 1.0
"""How often the progress line rereads the running replicas' status files (wall seconds)."""
#: seed states in the manifest
STATES = ("running", "done", "failed")


# --------------------------------------------------------------------------- arguments

def parse_seeds(seeds) -> list[int]:
    """Seeds as a sorted list of distinct non-negative ints.

    Accepts a list (or other iterable) of ints, one int, or a string: ``"start:stop"``
    (stop excluded, as in Python), ``"start:stop:step"``, ``"a,b,c"`` or ``"7"``.
    """
    allowed = ("non-negative integer seeds: a list, 'start:stop' (stop excluded), "
               "'start:stop:step' or 'a,b,c'")
    if isinstance(seeds, str):
        text = seeds.strip()
        try:
            if ":" in text:
                parts = [int(p) for p in text.split(":")]
                if len(parts) not in (2, 3) or (len(parts) == 3 and parts[2] <= 0):
                    raise ValueError
                values = list(range(*parts))
            else:
                values = [int(p) for p in text.split(",")]
        except ValueError:
            raise ParameterError("seeds", seeds, allowed) from None
    elif isinstance(seeds, (int, np.integer)) and not isinstance(seeds, bool):
        values = [int(seeds)]
    else:
        try:
            values = list(seeds)
        except TypeError:
            raise ParameterError("seeds", seeds, allowed) from None
        if not all(isinstance(s, (int, np.integer)) and not isinstance(s, bool) for s in values):
            raise ParameterError("seeds", seeds, allowed)
        values = [int(s) for s in values]
    if not values:
        raise ParameterError("seeds", seeds, allowed + " (at least one seed)")
    if min(values) < 0:
        raise ParameterError("seeds", seeds, allowed)
    if len(set(values)) != len(values):
        raise ParameterError("seeds", seeds, allowed + " (each seed once)")
    return sorted(values)


def replica_file_name(scene_name: str, seed: int) -> str:
    return f"{scene_name}-seed{seed:04d}.nc"


# --------------------------------------------------------------------------- manifest

def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


def manifest_path(out_dir) -> Path:
    return Path(out_dir) / MANIFEST_NAME


def read_manifest(out_dir) -> dict | None:
    """The manifest of an ensemble folder, or None if it has none."""
    path = manifest_path(out_dir)
    if not path.exists():
        return None
    with open(path) as fh:
        return json.load(fh)


def write_manifest(out_dir, manifest: dict) -> Path:
    """Write the manifest atomically (temporary file in the folder, then ``os.replace``)."""
    path = manifest_path(out_dir)
    ordered = {**manifest,
               "seeds": {k: manifest["seeds"][k] for k in sorted(manifest["seeds"], key=int)}}
    with atomic_target(path) as tmp, open(tmp, "w") as fh:
        json.dump(ordered, fh, indent=1)
        fh.write("\n")
        fh.flush()
        os.fsync(fh.fileno())
    return path


def _seed_entry(manifest: dict, seed: int) -> dict | None:
    return manifest["seeds"].get(str(seed))


def finished_seeds(out_dir, manifest: dict | None = None) -> list[int]:
    """Seeds marked done whose file exists, sorted."""
    manifest = manifest if manifest is not None else read_manifest(out_dir)
    if manifest is None:
        return []
    out = []
    for key, entry in manifest["seeds"].items():
        if entry.get("state") == "done" and (Path(out_dir) / entry["file"]).is_file():
            out.append(int(key))
    return sorted(out)


# --------------------------------------------------------------------------- the task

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


def _run_replica(scene, seed, overrides, out, t_end, checkpoint_every=None,
                 replica_setup=None, keep_final=False) -> dict:
    """Run one replica in a worker; return its manifest entry (never raises for a replica
    failure: a numerical stop or any exception becomes a ``"failed"`` entry).

    ``replica_setup(seed)``, when given, runs in this worker process just before the
    replica starts (see :func:`run_ensemble`)."""
    import numba

    align_numba_environment()
    if numba.get_num_threads() != 1:
        numba.set_num_threads(1)
    from experiments.run import run_scene

    from chemotaxis.checkpoint import final_state_path
    from experiments.run import resume_source

    out = Path(out)
    source = resume_source(out)  # a checkpoint of a stopped attempt, else a final state
    if source is None:
        out.unlink(missing_ok=True)  # a stale partial file of an earlier attempt
    if replica_setup is not None:
        replica_setup(seed)
    start = _time.perf_counter()
    entry = {"file": out.name, "started": _now(), "host": os.uname().nodename, "pid": os.getpid(),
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
                     final_state=final.name if final.is_file() else None)
        outcome = _classify(ds)
        if outcome is not None:
            entry["outcome"] = outcome
    entry["wall_time_s"] = _time.perf_counter() - start
    entry["finished"] = _now()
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


# --------------------------------------------------------------------------- the runner

@dataclass
class EnsembleResult:
    """What :func:`run_ensemble` did and where the files are."""

    out_dir: Path
    scene: str
    seeds: list[int]
    manifest: dict
    ran: list[int] = field(default_factory=list)       # replicas run this time
    skipped: list[int] = field(default_factory=list)   # already done before
    extended: list[int] = field(default_factory=list)  # done before, continued to t_end
    wall_time_s: float = 0.0
    workers: int = 0
    scheduler_address: str = ""

    @property
    def manifest_path(self) -> Path:
        return manifest_path(self.out_dir)

    def state(self, seed: int) -> str:
        entry = _seed_entry(self.manifest, seed)
        return "missing" if entry is None else entry["state"]

    @property
    def done(self) -> list[int]:
        return [s for s in self.seeds if self.state(s) == "done"]

    @property
    def failed(self) -> dict[int, dict]:
        return {s: _seed_entry(self.manifest, s) for s in self.seeds if self.state(s) == "failed"}

    @property
    def files(self) -> list[Path]:
        return [self.out_dir / _seed_entry(self.manifest, s)["file"] for s in self.done]

    @property
    def outcomes(self) -> Counter:
        return Counter(_seed_entry(self.manifest, s).get("outcome", "unclassified")
                       for s in self.done)

    def tally(self) -> str:
        counts = Counter(self.state(s) for s in self.seeds)
        return _tally_line(counts, self.outcomes, len(self.seeds))


def _tally_line(counts: Counter, outcomes: Counter, total: int) -> str:
    line = (f"{counts.get('done', 0)}/{total} done, {counts.get('failed', 0)} failed, "
            f"{counts.get('running', 0)} running")
    if outcomes:
        line += " | " + ", ".join(f"{k} {v}" for k, v in sorted(outcomes.items()))
    return line


class _ProgressLine:
    """One line over replicas on stderr, naming each running replica's simulated time.

    On a terminal the line is redrawn in place at every call (each finished replica and
    each poll of the status files).  Elsewhere a line is printed for each finished
    replica, and between them only each time another ``heartbeat_percent`` of the total
    simulated work (finished replicas plus the running ones' ``t / t_end``) is done.
    """

    def __init__(self, total, enabled, *, heartbeat_percent=5.0, stream=None):
        self.total = total
        self.enabled = enabled
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.start = _time.perf_counter()
        self.heartbeat = Heartbeat(heartbeat_percent)

    def __call__(self, counts: Counter, outcomes: Counter, event: str = "",
                 running: dict | None = None):
        if not self.enabled:
            return
        running = running or {}
        finished = counts.get("done", 0) + counts.get("failed", 0)
        frac = min((finished + work_done(running)) / self.total, 1.0) if self.total else 1.0
        bar = "#" * int(20 * frac)
        elapsed = _time.perf_counter() - self.start
        text = f"  [{bar:<20s}] {_tally_line(counts, outcomes, self.total)}, {elapsed:.0f} s"
        if running:
            text += f" | {running_text(running)}"
        if self.tty:
            self.stream.write("\r" + text + " \x1b[K")
        elif self.heartbeat.due(frac) or event:
            self.stream.write(text + (f" ({event})" if event else "") + "\n")
        else:
            return
        self.stream.flush()

    def close(self):
        if self.enabled and self.tty:
            self.stream.write("\n")
            self.stream.flush()


def _finished_within(ac, timeout: float) -> list:
    """The futures of ``ac`` that have finished, waiting up to ``timeout`` s for one
    (an empty list when none finished by then)."""
    deadline = _time.monotonic() + timeout
    while not ac.has_ready() and _time.monotonic() < deadline:
        _time.sleep(0.05)
    return ac.next_batch(block=False)


def _warm_numba_cache(scene, overrides, seed) -> None:
    """Run two time steps of the scene in this process so the numba cache is on disk.

    A bad scene or override raises its ParameterError here, before any worker starts; a
    numerical stop is left for the replicas to report.
    """
    from experiments.run import run_scene
    from experiments.scenes import load_scene

    _, scene_dict, _ = load_scene(scene, overrides)
    dt = float(scene_dict.get("run", {}).get("dt", 0.1))
    with tempfile.TemporaryDirectory(prefix="chemotaxis-warm-") as tmp:
        try:
            run_scene(scene, seed=seed, overrides=list(overrides), t_end=2 * dt,
                      out=Path(tmp) / "warm.nc", quiet=True)
        except StabilityError:
            pass


def _remove_stale_temporaries(out_dir: Path, names) -> None:
    """Remove temporary files left by writers that died (``.NAME.*.tmp``)."""
    for name in names:
        for tmp in out_dir.glob(f".{name}.*.tmp"):
            try:
                tmp.unlink()
            except FileNotFoundError:
                pass


def _check_same_ensemble(manifest: dict, config: dict, out_dir: Path) -> None:
    """Refuse a folder holding another scene or other overrides (the end time may grow,
    see :mod:`experiments.ensemble_extension`)."""
    old = {k: manifest.get(k) for k in config}
    if old != config:
        raise ParameterError(
            "out", str(out_dir),
            f"an empty folder or one holding the same ensemble; it holds {old}, "
            f"asked for {config}")


def _connect(scheduler, workers):
    """Return (client, cluster we started or None, client is ours, workers asked for)."""
    import dask
    from distributed import Client, LocalCluster

    if scheduler is None:
        n = 2 if workers is None else workers
        with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                   env={"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"},
                                   dashboard_address=None)
            client = Client(cluster)
        return client, cluster, True, n
    if isinstance(scheduler, Client):
        return scheduler, None, False, 0
    address = getattr(scheduler, "scheduler_address", scheduler)
    allowed = "a dask scheduler address such as tcp://host:8786, a Client or a cluster"
    if not isinstance(address, str) or "://" not in address:
        raise ParameterError("scheduler", scheduler, allowed)
    try:
        client = Client(address, timeout=CONNECT_TIMEOUT_S)
    except (OSError, ValueError) as err:  # refused, unreachable, timed out, malformed
        raise ParameterError("scheduler", address, f"{allowed} that answers within "
                             f"{CONNECT_TIMEOUT_S:g} s ({type(err).__name__}: "
                             f"{' '.join(str(err).split())[:160]})") from None
    return client, None, True, 0


def run_ensemble(scene, seeds, out_dir, *, overrides=(), t_end=None, workers=None,
                 scheduler=None, retry_failed=False, progress=True, checkpoint_every=None,
                 replica_setup=None, keep_final_state=True) -> EnsembleResult:
    """Run the replicas of ``scene`` for ``seeds`` into ``out_dir``; resume what is there.

    Parameters
    ----------
    scene : shipped scene name or path to a .toml file
    seeds : list of ints, one int, or a string ``"start:stop"`` (stop excluded)
    out_dir : folder for the replica files and ``manifest.json``
    overrides : ``key=value`` scene overrides for every replica
    t_end : end time (T0) for every replica (default: the scene's); on a folder whose
        replicas are done, a later one extends them (see
        :mod:`experiments.ensemble_extension`), an earlier one is refused
    workers : worker processes of the local cluster (default 2; not with ``scheduler``)
    scheduler : address of an existing dask scheduler (``tcp://...``), a ``Client`` or a
        cluster object; default: start a local cluster
    retry_failed : rerun seeds marked failed (default: keep them as failed)
    progress : one progress line on stderr
    checkpoint_every : world scenes: save each replica's full state every this much
        simulated time (T0); a replica rerun after a kill or a stop continues from its
        last checkpoint (bit-identical, see :func:`experiments.run.run_scene`)
    replica_setup : a picklable callable, run as ``replica_setup(seed)`` in the worker
        process just before each replica (not before the warm-up run in this process);
        for per-replica instrumentation such as logging or profiling.  It must be
        importable by the workers (a module-level function or class instance).  The test
        suite uses it to kill a worker in the middle of a replica.
    keep_final_state : world scenes: keep each replica's state at its end next to its
        file (``<replica>.nc.final.checkpoint``), so that a later ``t_end`` can extend it

    Returns an :class:`EnsembleResult`; every seed's state is in ``result.manifest``.
    Bad arguments raise :class:`~gel_errors.ParameterError`; a failing replica does not
    raise (it is recorded as failed).
    """
    from experiments.output_path import check_writable_folder
    from experiments.run_checks import check_run_times
    from experiments.scenes import load_scene
    from experiments.world_scene import is_world_scene

    seed_list = parse_seeds(seeds)
    if workers is not None:
        if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
            raise ParameterError("workers", workers, "an integer >= 1")
        if scheduler is not None:
            raise ParameterError("workers", workers,
                                 "not with a scheduler (the scheduler's workers are used)")
    if replica_setup is not None and not callable(replica_setup):
        raise ParameterError("replica_setup", replica_setup,
                             "a callable taking the seed (run in each worker), or None")
    overrides = [str(o) for o in overrides]
    if t_end is not None:
        t_end = require_finite("t_end", t_end)
    if checkpoint_every is not None:
        checkpoint_every = require_finite("checkpoint_every", checkpoint_every)
        if checkpoint_every <= 0:
            raise ParameterError("checkpoint_every", checkpoint_every, "a time > 0 (T0)")
    name, scene_dict, scene_text = load_scene(  # ParameterError for a bad scene/override
        scene, overrides + ([f"run.t_end={t_end!r}"] if t_end is not None else []))
    world_scene = is_world_scene(scene_dict)
    check_run_times(scene_dict.get("run", {}), 0.02 if world_scene else 0.1, 100.0)
    ends = (float(scene_dict.get("run", {}).get("t_end", 100.0)),  # asked for, and the
            float(load_scene(scene, overrides)[1].get("run", {}).get("t_end", 100.0)))  # scene's
    keep_final_state = bool(keep_final_state) and world_scene
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise ParameterError("out", str(out_dir), "a folder (it is a file)")
    check_writable_folder("out", out_dir)

    remote = _connect(scheduler, None) if scheduler is not None else None  # before any folder
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        with folder_lock(out_dir):
            return _run_in_folder(scene, name, scene_text, seed_list, out_dir, overrides, t_end,
                                  workers, remote, retry_failed, progress, checkpoint_every,
                                  replica_setup, ends, keep_final_state, world_scene)
    finally:
        if remote is not None and remote[2]:
            remote[0].close()


def _run_in_folder(scene, name, scene_text, seed_list, out_dir, overrides, t_end, workers,
                   remote, retry_failed, progress, checkpoint_every, replica_setup, ends,
                   keep_final, world_scene):
    """The part of :func:`run_ensemble` that runs under the folder's lock."""
    from experiments import ensemble_extension as extension

    end, scene_end = ends
    config = {"scene": name, "overrides": overrides}
    manifest = read_manifest(out_dir)
    clear_statuses(out_dir)  # a killed runner's; we hold the lock, so no replica is ours yet
    if manifest is None:
        manifest = {"manifest_version": MANIFEST_VERSION, **config, "t_end": t_end,
                    "end_time": end, "scene_argument": str(scene), "scene_toml": scene_text,
                    "seed_sequence": "numpy.random.SeedSequence(seed) per replica; "
                                     "entropy == seed for integer seeds",
                    "created": _now(), "seeds": {}}
    else:
        _check_same_ensemble(manifest, config, out_dir)
        if t_end is None:  # without --t-end, a folder runs to its own end
            end = extension.ensemble_end(manifest, scene_end)
        extension.require_later_end(end, extension.ensemble_end(manifest, scene_end), out_dir)
    old_end = extension.ensemble_end(manifest, scene_end)

    to_run, skipped, extended = [], [], []
    for s in seed_list:
        entry = _seed_entry(manifest, s)
        if entry is None or entry["state"] == "running":
            to_run.append(s)
        elif entry["state"] == "done":
            if not (out_dir / entry["file"]).is_file():
                to_run.append(s)
            elif extension.replica_end(entry, old_end) < end - extension.TOLERANCE:
                extended.append(s)
            else:
                skipped.append(s)
        elif entry["state"] == "failed":
            if retry_failed:
                to_run.append(s)
        else:
            to_run.append(s)
    extension.require_final_states(out_dir, manifest, extended, end, world_scene)
    to_run = sorted(to_run + extended)
    result = EnsembleResult(out_dir=out_dir, scene=name, seeds=seed_list, manifest=manifest,
                            skipped=skipped, extended=extended)
    start = _time.perf_counter()
    if not to_run:  # everything done (or failed and not retried): touch nothing
        return result
    if end > old_end + extension.TOLERANCE:
        manifest.setdefault("extensions", []).append(
            {"from_end_time": old_end, "to_end_time": end, "at": _now()})
    if t_end is not None:
        manifest["t_end"] = t_end
    manifest["end_time"] = end

    _warm_numba_cache(scene, overrides, to_run[0])
    names = [replica_file_name(name, s) for s in to_run]
    _remove_stale_temporaries(out_dir, names)

    def counts_now():
        return Counter(manifest["seeds"][str(s)]["state"] for s in seed_list
                       if str(s) in manifest["seeds"])

    client, cluster, own_client, n_asked = remote or _connect(None, workers)
    bar = _ProgressLine(len(seed_list), progress)
    try:
        from distributed import as_completed

        if cluster is None:
            client.wait_for_workers(1)
        result.scheduler_address = client.scheduler.address
        pending = deque(to_run)
        keys: dict[str, int] = {}
        ac = as_completed()

        def slots() -> int:
            return max(1, sum(client.nthreads().values()))

        def submit_one():
            s = pending.popleft()
            out = out_dir / replica_file_name(name, s)
            seq = np.random.SeedSequence(s)
            previous = manifest["seeds"].get(str(s), {})
            manifest["seeds"][str(s)] = {
                "state": "running", "file": out.name, "seed": s, "entropy": int(seq.entropy),
                "spawn_key": list(seq.spawn_key), "attempt": previous.get("attempt", 0) + 1,
                "submitted": _now()}
            if s in extended:
                manifest["seeds"][str(s)]["extended_from"] = extension.replica_end(previous,
                                                                                  old_end)
            future = client.submit(_run_replica, scene, s, overrides, str(out), end,
                                   checkpoint_every, replica_setup, keep_final,
                                   key=f"{name}-seed{s:04d}-{uuid.uuid4().hex[:8]}",
                                   pure=False, retries=0)
            keys[future.key] = s
            ac.add(future)

        def running() -> dict:
            return read_statuses(out_dir, keys.values()) if progress else {}

        while pending and len(keys) < slots():
            submit_one()
        write_manifest(out_dir, manifest)
        bar(counts_now(), result.outcomes)

        while not ac.is_empty():
            finished = _finished_within(ac, POLL_S)
            if not finished:  # nothing finished: show where the running replicas are
                bar(counts_now(), result.outcomes, running=running())
            for future in finished:
                s = keys.pop(future.key)
                base = manifest["seeds"][str(s)]
                try:
                    if future.status == "cancelled":
                        raise RuntimeError("the task was cancelled (scheduler or client lost)")
                    entry = future.result()
                except Exception as err:  # noqa: BLE001 - killed worker, lost connection, ...
                    entry = {"state": "failed", "error_type": type(err).__name__,
                             "error": str(err), "finished": _now()}
                    _remove_stale_temporaries(out_dir, [base["file"]])
                remove_status(status_path(out_dir, s))  # left by a worker that died under it
                future.release()
                manifest["seeds"][str(s)] = {**base, **entry}
                result.ran.append(s)
                while pending and len(keys) < slots():
                    submit_one()
                write_manifest(out_dir, manifest)
                bar(counts_now(), result.outcomes, f"seed {s} {entry['state']}", running())
    finally:
        bar.close()
        result.workers = n_asked or len(client.nthreads())
        if own_client:
            client.close()
        if cluster is not None:
            cluster.close()
        clear_statuses(out_dir)  # after the workers are gone, so none writes one again
    result.wall_time_s = _time.perf_counter() - start
    return result


# --------------------------------------------------------------------------- reading

def open_ensemble(out_dir, **kwargs):
    """All finished replicas of an ensemble folder as one dataset with a ``seed`` dimension.

    Lazy (dask arrays, ``xarray.open_mfdataset``); only files the manifest marks done are
    opened, in seed order, and the ``seed`` coordinate comes from the manifest.  Attributes
    common to all replicas are kept.  Extra keyword arguments go to ``open_mfdataset``.
    """
    import xarray as xr

    out_dir = Path(out_dir)
    manifest = read_manifest(out_dir)
    if manifest is None:
        raise ParameterError("out_dir", str(out_dir), f"a folder holding an ensemble ({MANIFEST_NAME})")
    seeds = finished_seeds(out_dir, manifest)
    if not seeds:
        raise ParameterError("out_dir", str(out_dir), "a folder holding at least one finished replica")
    paths = [out_dir / manifest["seeds"][str(s)]["file"] for s in seeds]
    options = dict(combine="nested", concat_dim="seed", engine="netcdf4", data_vars="all",
                   coords="minimal", compat="override", join="outer",
                   combine_attrs="drop_conflicts", parallel=False)
    options.update(kwargs)
    ds = xr.open_mfdataset(paths, **options)
    ds = ds.assign_coords(seed=("seed", np.asarray(seeds, dtype=np.int64),
                                {"long_name": "root seed of the replica (SeedSequence entropy)"}))
    ds.attrs["ensemble_scene"] = manifest.get("scene", "")
    ds.attrs["ensemble_overrides"] = " ".join(manifest.get("overrides", []))
    return ds
