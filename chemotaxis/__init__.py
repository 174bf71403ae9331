"""The multi-gel world: gels and the solution field coupled (exchange of u, floor, contact,
light), the clock, time-step limits, checks and recording, grouped by concern:

* :mod:`chemotaxis.world`: the world's state (:class:`chemotaxis.world.World`), its limits,
  checks, exchange with the grid and occupancy labels;
* :mod:`chemotaxis.steppers`: the time steppers that compose the world's parts into a step;
* :mod:`chemotaxis.batch`: the batched kernels, one compiled call per part for all the
  gels of a world (mechanics, chemistry, exchange, hand-over, checks, the RKC2 move) and
  the choice of their thread count;
* :mod:`chemotaxis.contact`: the contact model, its neighbour list (search), surface
  geometry and kernels;
* :mod:`chemotaxis.output`: every run's recording, snapshots, movie frames, surface gaps,
  the dataset writer and checkpoints.

At the top stay the kernels that several folders share: :mod:`chemotaxis.exchange` (the
per-face exchange with the grid), :mod:`chemotaxis.occupancy` (cells inside a surface),
and the numpy references of the tests (:mod:`chemotaxis.reference`).

The modules of the flat layout before issue 41 still import under their old names
(:data:`MOVED`), as the new modules; the four whose names are now folders
(``chemotaxis.batch``, ``contact``, ``world``, ``output``) are the folders, which offer the
old module's names (:data:`PACKAGED`), so old imports and checkpoints pickled with the old
names load.
"""

from __future__ import annotations

from gel_errors.moved import answer_old_names

#: old module name -> the module that holds it now (issue 41)
MOVED = {
    "chemotaxis.batch_checks": "chemotaxis.batch.checks",
    "chemotaxis.batch_chemistry": "chemotaxis.batch.chemistry",
    "chemotaxis.batch_exchange": "chemotaxis.batch.exchange",
    "chemotaxis.batch_handover": "chemotaxis.batch.handover",
    "chemotaxis.batch_mechanics": "chemotaxis.batch.mechanics",
    "chemotaxis.move_kernel": "chemotaxis.batch.move",
    "chemotaxis.state_checks": "chemotaxis.batch.state_checks",
    "chemotaxis.contact_geometry": "chemotaxis.contact.geometry",
    "chemotaxis.contact_kernels": "chemotaxis.contact.kernels",
    "chemotaxis.contact_list": "chemotaxis.contact.neighbour_list",
    "chemotaxis.world_checks": "chemotaxis.world.checks",
    "chemotaxis.world_exchange": "chemotaxis.world.exchange",
    "chemotaxis.world_limits": "chemotaxis.world.limits",
    "chemotaxis.labels": "chemotaxis.world.labels",
    "chemotaxis.recording": "chemotaxis.output.recording",
    "chemotaxis.snapshots": "chemotaxis.output.snapshots",
    "chemotaxis.frames": "chemotaxis.output.frames",
    "chemotaxis.checkpoint": "chemotaxis.output.checkpoint",
    "chemotaxis.surface_gap": "chemotaxis.output.surface_gap",
}

#: old module whose name is now a folder -> the module that holds its code now; the
#: folder offers the old module's public names (issue 41)
PACKAGED = {
    "chemotaxis.batch": "chemotaxis.batch.gel_batch",
    "chemotaxis.contact": "chemotaxis.contact.model",
    "chemotaxis.world": "chemotaxis.world.state",
    "chemotaxis.output": "chemotaxis.output.writer",
}

answer_old_names(MOVED)
