"""One run of a scene, lone gel or world: :mod:`experiments.runs.run` (the entry,
:func:`~experiments.runs.run.run_scene`), the checks of its arguments
(:mod:`~experiments.runs.checks`), what both run loops share
(:mod:`~experiments.runs.common`), the lone gel (:mod:`~experiments.runs.lone_gel`) and
the world (:mod:`~experiments.runs.world`), resume (:mod:`~experiments.runs.resume`),
stopping on a signal (:mod:`~experiments.runs.stopping`), the progress line
(:mod:`~experiments.runs.progress`) and the wall-time estimate
(:mod:`~experiments.runs.wall_estimate`)."""
