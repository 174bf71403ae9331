"""An ensemble branched from another ensemble's final states (``--branch-from DIR``).

Every replica of the new ensemble that has nothing in its folder yet (no file, no
checkpoint, no final state) starts from the final state of the same seed in ``DIR``
instead of from t = 0, by :func:`experiments.runs.branch.branch_checkpoint`, which checks
that the new replica repeats the old one bit for bit up to that time (the same scene and
seed, except a ``[light]`` switched on no earlier).  The replica then runs as one resumed
from a checkpoint; a rerun of the folder, with or without ``--branch-from``, resumes it
the same way.  A seed that already ran or started in the new folder is left alone.

A seed that failed in ``DIR`` (a check stopped it) branches from its last checkpoint, the
state before the failure; with a corner guard switched on (:mod:`experiments.runs.branch`)
this is how a replica stopped by a folding corner goes on.

Every seed is checked for a usable state in ``DIR`` before any branch is written.  The
manifest records the source folder (``branched_from``) and each branched seed's entry the
file, state and time it branched from (``branched_from``).
"""

from __future__ import annotations

from pathlib import Path

from experiments.ensembles.folder import read_manifest, replica_file_name, seed_entry
from gel_errors import ParameterError


def _source_state(source_dir: Path, source_manifest: dict, seed: int) -> tuple[Path, dict]:
    from chemotaxis.output.checkpoint import checkpoint_path
    entry = seed_entry(source_manifest, seed)
    if entry is not None and entry.get("state") == "done" and entry.get("final_state"):
        path = source_dir / entry["final_state"]
        if path.is_file():
            return path, entry
    if entry is not None and entry.get("state") == "failed" and entry.get("file"):
        path = checkpoint_path(source_dir / entry["file"])
        if path.is_file():
            return path, entry
    raise ParameterError(
        "--branch-from", str(source_dir),
        f"an ensemble folder whose replica of seed {seed} is done and kept its final state, "
        f"or failed after a checkpoint (seed {seed} is "
        + ("not in it" if entry is None else
           f"{entry.get('state')}, final state {entry.get('final_state') or 'not kept'}")
        + ")")


def branch_replicas(source_dir, out_dir, name: str, scene: dict, seeds, manifest: dict) -> dict:
    """Write the branch checkpoint of every seed of ``seeds`` with nothing in ``out_dir``
    (replicas of ``name``, the scene as run ``scene``); return ``{seed: where from}`` for
    the seeds branched (for their manifest entries) and name the source in ``manifest``."""
    from experiments.runs.branch import branch_checkpoint
    from experiments.runs.run import resume_source

    source_dir, out_dir = Path(source_dir), Path(out_dir)
    source_manifest = read_manifest(source_dir) if source_dir.is_dir() else None
    if source_manifest is None:
        raise ParameterError("--branch-from", str(source_dir),
                             "an ensemble folder (one with manifest.json)")
    if source_dir.resolve() == out_dir.resolve():
        raise ParameterError("--branch-from", str(source_dir), "another folder than --out")
    new = []
    for s in seeds:
        out = out_dir / replica_file_name(name, s)
        if not out.exists() and resume_source(out) is None:
            new.append((s, out) + _source_state(source_dir, source_manifest, s))
    branched = {}
    for s, out, state, entry in new:
        branch_checkpoint(state, name, scene, s, out)
        branched[s] = {"file": entry["file"], "state": state.name,
                       "t": float(entry.get("end_time", float("nan")))}
    if branched:
        manifest.setdefault("branched_from", str(source_dir.resolve()))
    return branched
