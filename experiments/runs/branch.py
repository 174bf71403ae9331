"""Branching a run from another run's saved state: a perturbation switched on later.

A run of scene B may start from a saved state of a run of scene A at time ``t_b`` (A's
final state or a checkpoint) instead of from t = 0, when B's trajectory up to ``t_b`` is
A's bit for bit.  This module allows exactly the one case where that is known, and checks
it: the same seed and the same scene as run (every key, every override), except a
``[light]`` that B has, A has not, and B switches on at ``light.t_on >= t_b`` (the labels
``title`` and ``description`` may differ too).  Before
``t_on`` a switched light is dark, and a dark light changes no bit of a run
(``tests/test_light_switch.py``); after ``t_b`` both runs step the same state the same way.
Any other difference is refused, naming it.  With no difference at all the branch is a
copy of A that runs on in another file.

One more difference is allowed, and it is not a bit-for-bit one: B may switch on the
corner guard (``[gel.params] corner_guard > 0``, docs/model.md "Corner guard") that A ran
without, with A's ``[gel]`` otherwise the same.  The guard acts only on a corner whose
Jacobian is below its threshold, so B repeats A up to ``t_b`` unless a corner of A went
below it before ``t_b``.  A's records do not say whether one did, so the branch is a
model change at ``t_b``: the run's ``branched_from`` names it ("corner guard on from
t = t_b").  It is what lets a replica stopped by a folding corner go on from its last
checkpoint (issue 38; :func:`experiments.ensembles.branch.branch_replicas`).

Issue 29, item 6 lights a gel of a turning square from 6000 T0: branched from the dark
ensemble at 6000 T0, each lit replica of 10^4 T0 runs 4000 T0 instead of 10^4.

The branch is written as the new run's checkpoint (:mod:`chemotaxis.output.checkpoint`): the
source's world with B's light attached to every gel B lights, the record so far, the
segments of code that made it, and B's identity.  The run then resumes from it like any
stopped run; its output and later checkpoints say where it branched from (the attribute
``branched_from``).  Its ``wall_time_s`` includes the source's wall time up to ``t_b``.
"""

from __future__ import annotations

import math
from pathlib import Path

from gel_errors import ParameterError

BRANCHABLE = ("light",)
"""The scene tables a branch may add: a light that is still dark at the branch time."""

LABELS = ("title", "description")
"""Top-level scene keys that name a run and change nothing in it: they may differ."""

TOLERANCE = 1e-9
"""Times closer than this (T0) are the same time."""

GUARD_KEYS = ("corner_guard", "corner_guard_below")
"""The ``[gel.params]`` keys of the corner guard, which a branch may switch on."""


def guard_switched_on(old: dict | None, new: dict | None) -> bool:
    """Whether the ``[gel]`` table ``new`` is ``old`` with the corner guard switched on:
    ``old`` has no guard (or ``corner_guard = 0``), ``new`` has ``corner_guard > 0``, and
    every other key is the same."""
    old, new = dict(old or {}), dict(new or {})
    old_p, new_p = dict(old.pop("params", {}) or {}), dict(new.pop("params", {}) or {})
    if old != new or old_p.get("corner_guard", 0.0) != 0.0:
        return False
    strip = lambda p: {k: v for k, v in p.items() if k not in GUARD_KEYS}  # noqa: E731
    guard = new_p.get("corner_guard", 0.0)
    return (strip(old_p) == strip(new_p) and isinstance(guard, (int, float))
            and not isinstance(guard, bool) and guard > 0.0)


def branch_problems(source: dict, target: dict, t_branch: float) -> list[str]:
    """Why a run of identity ``target`` cannot start from a state at ``t_branch`` of the
    run of identity ``source`` (:func:`experiments.runs.resume.run_identity`); empty
    when it can."""
    problems = []
    if source.get("seed") != target.get("seed"):
        problems.append(f"seed {source.get('seed')!r} -> {target.get('seed')!r}")
    old, new = source.get("values", {}), target.get("values", {})
    for key in sorted(set(old) | set(new)):
        if old.get(key) == new.get(key) or key in LABELS:
            continue
        if key == "gel" and guard_switched_on(old.get(key), new.get(key)):
            continue
        if key not in BRANCHABLE:
            problems.append(f"[{key}] differs")
        elif key in old:
            problems.append(f"the source already has a [{key}] (it cannot be changed)")
        else:
            t_on = new[key].get("t_on", 0.0)
            if not isinstance(t_on, (int, float)) or not math.isfinite(t_on) \
                    or t_on < t_branch - TOLERANCE:
                problems.append(f"light.t_on = {t_on!r} is before the branch time "
                                f"{t_branch:g} (it must be >= {t_branch:g})")
    return problems


def branch_checkpoint(source, name: str, scene: dict, seed: int, out) -> Path:
    """Write the checkpoint from which the run of ``scene`` (named ``name``, as run, with
    its ``run.t_end``) and ``seed`` into ``out`` continues the saved state ``source``;
    return its path.  :class:`~gel_errors.ParameterError` (``--branch-from``) when the
    two runs differ in more than :func:`branch_problems` allows."""
    from chemotaxis.output.checkpoint import checkpoint_path, load_checkpoint, save_checkpoint
    from experiments.runs.resume import run_identity
    from experiments.scenes.world import build_world

    world, recorder, meta = load_checkpoint(source)
    target = run_identity(name, scene, seed)
    stored = meta.get("identity")
    problems = (["the state records no run identity"] if stored is None
                else branch_problems(stored, target, world.time))
    if problems:
        raise ParameterError(
            "--branch-from", str(source),
            f"a saved state of a run that the run of {name!r} (seed {seed}) repeats bit for "
            f"bit up to t = {world.time:g}: the same seed and scene, except a [light] switched "
            f"on at t_on >= {world.time:g} (differs: " + "; ".join(problems) + ")")
    t_end = float(scene.get("run", {}).get("t_end", 100.0))
    if t_end < world.time - TOLERANCE:
        raise ParameterError("--t-end", t_end, f"a time >= {world.time:g}, the time of the "
                             f"state it branches from ({source})")
    lit, _ = build_world(scene, seed)
    guarded = stored is not None and guard_switched_on(stored["values"].get("gel"),
                                                       target["values"].get("gel"))
    for gel, like in zip(world.gels, lit.gels):
        gel.chemistry.set_light(like.chemistry.light)
        if guarded:
            gel.params = gel.params.replace(
                **{k: getattr(like.params, k) for k in GUARD_KEYS})  # the next step re-reads
    where = f"{Path(source).resolve()} at t = {world.time:g}"
    if guarded:
        where += f", corner guard on from t = {world.time:g}"
    branched = dict(meta, identity=target, run=dict(scene.get("run", {})),
                    branched_from=where)
    return save_checkpoint(checkpoint_path(out), world, recorder, branched)
