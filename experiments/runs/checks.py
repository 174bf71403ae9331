"""Checks on the arguments of a run that would otherwise do nothing or something odd.

A run must take at least one step, record on a positive interval and checkpoint on a
positive interval of a world scene; the seed must be one the output can store.
Each check raises :class:`~gel_errors.ParameterError` naming the value and the range.
"""

from __future__ import annotations

from experiments.scenes.keys import WorldRun
from gel_errors import ParameterError, require_finite
from gel_errors.keys import declared

SEED_LIMIT = 2 ** 63


def check_seed(seed) -> int:
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < SEED_LIMIT:
        raise ParameterError("--seed", seed, "an integer 0 <= seed < 2**63")
    return seed


def check_checkpoint_every(value, world_scene: bool):
    if value is None:
        return None
    if not world_scene:
        raise ParameterError("--checkpoint-every", value,
                             "only with a world scene (one with a [box]); a lone gel has no "
                             "checkpoints")
    value = require_finite("--checkpoint-every", value)
    if value <= 0:
        raise ParameterError("--checkpoint-every", value, "a time > 0 (T0)")
    return value


def check_run_times(run: dict, default_dt: float, default_t_end: float) -> int:
    """Check ``dt``, ``t_end``, ``record_every`` and ``frame_every`` of a ``[run]`` table
    by their declarations (:class:`experiments.scenes.keys.RunTimes`) and that the run
    takes a step; return the number of steps, at least one."""
    keys = declared(WorldRun)
    dt = keys["dt"].check("run.dt", run.get("dt", default_dt))
    t_end = keys["t_end"].check("run.t_end", run.get("t_end", default_t_end))
    steps = round(t_end / dt)
    if steps < 1:
        raise ParameterError("run.dt", dt, f"a time step <= t_end = {t_end:g}, so that the run "
                             "takes at least one step")
    check_interval(run, "record_every")
    check_interval(run, "frame_every")
    return steps


def check_interval(run: dict, key: str) -> float | None:
    """``run[key]`` as a finite interval > 0 (T0), or None when it is not set."""
    value = run.get(key)
    return None if value is None else declared(WorldRun)[key].check(f"run.{key}", value)
