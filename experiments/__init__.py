"""Scenes (TOML files shipped in ``experiments/scenes``), single runs, the ensemble runner
and the ``chemotaxis`` command line, grouped by concern:

* :mod:`experiments.scenes`: reading a scene, its keys (declared once), the chemistry
  tables, the world builder and the key reference;
* :mod:`experiments.runs`: one run, lone gel or world, its checks, resume, stopping,
  progress and wall-time estimate;
* :mod:`experiments.ensembles`: the runner, the folder, a replica, the cluster, the
  extension, the progress line and the replicas' status;
* :mod:`experiments.files`: file safety (the lock, the output's path, its room);
* :mod:`experiments.cli`: the command line.

The studies and benchmarks live in :mod:`studies`.  The modules of the flat layout before
issue 31 still import under their old names (:data:`MOVED`), as the new modules.
"""

from __future__ import annotations

from gel_errors.moved import answer_old_names

#: old module name -> the module that holds it now (issue 31)
MOVED = {
    "experiments.scene_keys": "experiments.scenes.keys",
    "experiments.scene_key_docs": "experiments.scenes.key_docs",
    "experiments.scene_chemistry": "experiments.scenes.chemistry",
    "experiments.world_scene": "experiments.scenes.world",
    "experiments.run": "experiments.runs.run",
    "experiments.run_common": "experiments.runs.common",
    "experiments.run_checks": "experiments.runs.checks",
    "experiments.single_gel": "experiments.runs.lone_gel",
    "experiments.world_run": "experiments.runs.world",
    "experiments.resume": "experiments.runs.resume",
    "experiments.stopping": "experiments.runs.stopping",
    "experiments.progress": "experiments.runs.progress",
    "experiments.wall_estimate": "experiments.runs.wall_estimate",
    "experiments.ensemble": "experiments.ensembles.runner",
    "experiments.ensemble_folder": "experiments.ensembles.folder",
    "experiments.ensemble_replica": "experiments.ensembles.replica",
    "experiments.ensemble_cluster": "experiments.ensembles.cluster",
    "experiments.ensemble_extension": "experiments.ensembles.extension",
    "experiments.ensemble_progress": "experiments.ensembles.progress",
    "experiments.replica_status": "experiments.ensembles.status",
    "experiments.file_lock": "experiments.files",
    "experiments.folder_lock": "experiments.files",
    "experiments.output_lock": "experiments.files",
    "experiments.output_path": "experiments.files",
    "experiments.output_size": "experiments.files",
}

answer_old_names(MOVED)
