"""Ensembles of replicas: the runner (:mod:`experiments.ensembles.runner`), what a folder
holds (:mod:`~experiments.ensembles.folder`), one replica in its worker
(:mod:`~experiments.ensembles.replica`), where replicas run
(:mod:`~experiments.ensembles.cluster`), extending a finished ensemble
(:mod:`~experiments.ensembles.extension`), the progress line
(:mod:`~experiments.ensembles.progress`) and the replicas' status files
(:mod:`~experiments.ensembles.status`)."""
