"""Where the replicas of an ensemble run, and the numba cache they load.

By default a ``LocalCluster`` of ``workers`` (2) processes with one thread each, numba
limited to one thread per worker (``NUMBA_NUM_THREADS=1`` in the worker environment, and
``numba.set_num_threads(1)`` at the start of each task for workers started elsewhere; each
task first makes the environment agree with the count numba was imported with, see
:func:`experiments.ensembles.replica.align_numba_environment`).  The folder is locked for the whole run
(:mod:`experiments.files`): a second runner on it is refused, naming the holder.
Before any worker starts, a tiny replica (two time steps) runs in the calling process so
the on-disk numba cache exists and workers load kernels instead of compiling them.  A
script that calls :func:`experiments.ensembles.runner.run_ensemble` with the local cluster must guard its entry point
with ``if __name__ == "__main__":`` (worker processes are spawned and import the script).

With ``scheduler="tcp://host:8786"`` (``--scheduler``) the replicas go to an existing dask
scheduler instead (a ``distributed.Client`` or a cluster object is accepted too, from
Python).  The workers must see the same file system as ``out_dir`` and have this project
installed.  Start the scheduler with ``DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES=0``
so a replica that kills its worker is reported instead of retried.

On SLURM with dask-jobqueue (not a dependency of this project; ``pip install
dask-jobqueue``), in a script or notebook on the login node::

    from dask_jobqueue import SLURMCluster
    from experiments.ensembles.runner import run_ensemble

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
replica on it is submitted again to another worker and continues from its last checkpoint
(up to ``--max-resumes`` times, see :mod:`experiments.ensemble`).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from gel_errors import ParameterError, StabilityError

CONNECT_TIMEOUT_S = 10.0
"""How long to wait for a ``--scheduler`` to answer before refusing it."""


def connect(scheduler, workers):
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


def warm_numba_cache(scene, overrides, seed) -> None:
    """Run two time steps of the scene in this process so the numba cache is on disk.

    A bad scene or override raises its ParameterError here, before any worker starts; a
    numerical stop is left for the replicas to report.
    """
    from experiments.runs.run import run_scene
    from experiments.scenes import load_scene

    _, scene_dict, _ = load_scene(scene, overrides)
    dt = float(scene_dict.get("run", {}).get("dt", 0.1))
    with tempfile.TemporaryDirectory(prefix="chemotaxis-warm-") as tmp:
        try:
            run_scene(scene, seed=seed, overrides=list(overrides), t_end=2 * dt,
                      out=Path(tmp) / "warm.nc", quiet=True)
        except StabilityError:
            pass
