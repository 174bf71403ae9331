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

import importlib
import importlib.abc
import importlib.util
import sys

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


class _Moved(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Imports an old module name as the module that holds it now (the same object).

    First on ``sys.meta_path``, so that no other copy of the package (an editable install
    of another work tree) answers an old name with an old file; it answers nothing else."""

    def find_spec(self, name, path=None, target=None):
        return importlib.util.spec_from_loader(name, self) if name in MOVED else None

    def create_module(self, spec):
        module = importlib.import_module(MOVED[spec.name])
        self._spec = module.__spec__  # the import machinery sets the old name's spec
        return module

    def exec_module(self, module):
        module.__spec__ = self._spec


if not any(isinstance(finder, _Moved) for finder in sys.meta_path):
    sys.meta_path.insert(0, _Moved())
