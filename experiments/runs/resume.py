"""What a checkpoint must share with the command that resumes it.

A checkpoint stores the identity of its run: the scene name, the scene as run (the
TOML with every override applied) and the seed.  ``--resume`` continues only a run
with the same identity; anything else is refused as bad input, since continuing the
checkpoint's world under another scene's name would mislabel the result.  Only the
end time may differ: a larger ``t_end`` extends the run, and the output says so.
"""

from __future__ import annotations

import copy

from gel_errors import ParameterError


def run_identity(name: str, scene: dict, seed: int) -> dict:
    """The identity of a run: everything but ``run.t_end`` decides its trajectory."""
    scene = copy.deepcopy(scene)
    scene.get("run", {}).pop("t_end", None)
    return {"scene": name, "values": scene, "seed": int(seed)}


def _differences(old: dict, new: dict, prefix="") -> list[str]:
    keys = sorted(set(old) | set(new))
    out = []
    for key in keys:
        a, b = old.get(key), new.get(key)
        if isinstance(a, dict) and isinstance(b, dict):
            out += _differences(a, b, f"{prefix}{key}.")
        elif a != b:
            out.append(f"{prefix}{key} {a!r} -> {b!r}")
    return out


def require_same_run(checkpoint, stored: dict | None, asked: dict) -> None:
    """Refuse to resume ``checkpoint`` (stored identity) with another run's identity."""
    if stored == asked:
        return
    if stored is None:
        diff = ["the checkpoint records no run identity"]
    else:
        diff = [f"{k} {stored[k]!r} -> {asked[k]!r}" for k in ("scene", "seed")
                if stored[k] != asked[k]]
        diff += _differences(stored["values"], asked["values"])
    raise ParameterError(
        "--resume", str(checkpoint),
        "the scene, overrides and seed of the run that wrote the checkpoint (differs: "
        + "; ".join(diff[:4]) + (" ..." if len(diff) > 4 else "")
        + "); remove the checkpoint or choose another --out to start afresh")


def require_reachable_end(t_end: float, time_now: float) -> None:
    if t_end < time_now - 1e-9:
        raise ParameterError("--t-end", t_end,
                             f"a time >= {time_now:.6g}, the checkpoint's time, to resume")
