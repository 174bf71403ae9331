"""Extending a finished ensemble to a later end time.

Every replica of a world scene keeps its final state next to its file
(``<replica>.nc.final.checkpoint``, :func:`chemotaxis.output.checkpoint.final_state_path`), and
its manifest entry says so (``final_state``) together with the end time it reached
(``end_time``).  Asked for a later end time, the runner resumes each done replica from
that state (:func:`experiments.runs.run.run_scene` with ``resume=True``); the replica's file
is rewritten atomically with its whole record, the same bits as one long run of its
seed, and its final state is renewed.  An ensemble is never shortened, and one whose
replicas kept no final state (run before final states were kept, with
``keep_final_state=False``, a lone-gel scene, or a compacted results folder) is refused
as a whole before anything is touched: its replicas can only be run again.
"""

from __future__ import annotations

from pathlib import Path

from gel_errors import ParameterError

TOLERANCE = 1e-9
"""End times closer than this (T0) are the same end."""


def ensemble_end(manifest: dict, scene_end: float) -> float:
    """The end time the ensemble of ``manifest`` was run to: its ``end_time``; for a
    manifest written before that key, its ``t_end``, else the scene's (``scene_end``)."""
    for key in ("end_time", "t_end"):
        if manifest.get(key) is not None:
            return float(manifest[key])
    return float(scene_end)


def replica_end(entry: dict, end: float) -> float:
    """The end time a done replica reached (entries before ``end_time``: the ensemble's)."""
    return float(entry.get("end_time", end))


def has_final_state(out_dir, entry: dict) -> bool:
    """Whether the replica of ``entry`` can be continued: its final state (or a
    checkpoint of an extension that was stopped) is next to its file."""
    from chemotaxis.output.checkpoint import checkpoint_path, final_state_path

    out = Path(out_dir) / entry["file"]
    return final_state_path(out).is_file() or checkpoint_path(out).is_file()


def require_later_end(new_end: float, old_end: float, out_dir) -> None:
    """Refuse an end time before the one the ensemble in ``out_dir`` already reached."""
    if new_end < old_end - TOLERANCE:
        raise ParameterError(
            "--t-end", new_end,
            f"a time >= {old_end:g}, the end this ensemble in {out_dir} already reached "
            "(an ensemble is extended, never shortened; choose another --out for a "
            "shorter one)")


def require_final_states(out_dir, manifest: dict, seeds, new_end: float,
                         world_scene: bool) -> None:
    """Refuse to extend ``seeds`` (done replicas that end before ``new_end``) when any of
    them kept no final state, naming them and saying what to do."""
    missing = [s for s in seeds if not has_final_state(out_dir, manifest["seeds"][str(s)])]
    if not missing:
        return
    why = ("a lone-gel scene keeps no state to continue from" if not world_scene else
           "they were run before final states were kept, with keep_final_state=False "
           "(--no-final-state), or the folder was compacted")
    raise ParameterError(
        "--t-end", new_end,
        f"the end this ensemble already reached, or final states to extend from: "
        f"{len(missing)} of its done replicas ({_seed_list(missing)}) keep no final "
        f"state (<replica>.nc.final.checkpoint) in {out_dir}: {why}.  To reach "
        f"t = {new_end:g}, rerun the ensemble into a new folder (--out NEW --t-end "
        f"{new_end:g}); its replicas then keep their final states")


def _seed_list(seeds) -> str:
    seeds = sorted(seeds)
    if len(seeds) > 1 and seeds == list(range(seeds[0], seeds[-1] + 1)):
        return f"seeds {seeds[0]}-{seeds[-1]}"
    shown = ", ".join(str(s) for s in seeds[:8])
    return ("seed " if len(seeds) == 1 else "seeds ") + shown + (" ..." if len(seeds) > 8 else "")
