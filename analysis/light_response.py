"""How a turning ring answers a light switched on during its run (issue 29, item 6).

A lit replica and its dark twin are the same run, bit for bit, up to the time ``t_on`` the
light goes on (:class:`gels.light.SwitchedLight`).  For one replica the ring's **turn rate**
over an interval is the least-squares slope of its rotation angle (the same turn as the
assembly rule's, :func:`analysis.assembly.turn_angle`, per 1000 T0; + is counter-clockwise
seen from above), read

* **before**: over ``[t_on - before, t_on]`` (``before`` = :data:`BEFORE` = 2000 T0), where
  the dark and the lit run agree;
* **after**: over ``[t_on + settle, t_end]`` (``settle`` = :data:`SETTLE` = 1000 T0 left for
  the light to act).

With the assembly rule's thresholds per 2000 T0 (:data:`analysis.assembly.PINWHEEL_TURN`
= 0.25 rad turning, :data:`analysis.assembly.STILL_TURN` = 0.05 rad still) taken as rates,
the ring before the light is **turning** (more than 0.125 rad per 1000 T0) or not, and its
answer after it (:func:`answer`) is

* **stopped**: turning before, less than 0.025 rad per 1000 T0 after;
* **kept**: turning after with the sign it had before;
* **reversed**: turning after with the opposite sign;
* **slowed**: turning before, between the two thresholds after (neither still nor
  turning);
* **started** / **still**: not turning before, and turning / not turning after.

The dark twin's answer is the control: what the ring does over the same span on its own.
Reads datasets only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import xarray as xr

from analysis.assembly import PINWHEEL_TURN, STILL_TURN, TURN_SPAN, turn_angle
from analysis.dataset import check_positive, require_replica, times
from analysis.rotation import rotation_angle
from gel_errors import ParameterError

#: the span read before the light goes on, and the span left for it to act (T0)
BEFORE = 2000.0
SETTLE = 1000.0
#: the turn rates (rad per 1000 T0) above which a ring turns and below which it is still
TURNING_RATE = PINWHEEL_TURN * 1000.0 / TURN_SPAN
STILL_RATE = STILL_TURN * 1000.0 / TURN_SPAN
ANSWERS = ("stopped", "slowed", "kept", "reversed", "started", "still")


@dataclass(frozen=True)
class LightResponse:
    """The ring's turn rates (rad per 1000 T0) before and after ``t_on`` and its answer."""
    rate_before: float
    rate_after: float
    answer: str
    t_on: float
    t_end: float


def turn_rate(t: np.ndarray, theta: np.ndarray, a: float, b: float) -> float:
    """The ring's turn over ``[a, b]`` per 1000 T0 (NaN with fewer than three records)."""
    return turn_angle(t, theta, a, b) * 1000.0 / (b - a)


def answer(rate_before: float, rate_after: float) -> str:
    """The answer of a ring that turned at ``rate_before`` and turns at ``rate_after``
    (module docstring)."""
    if not (np.isfinite(rate_before) and np.isfinite(rate_after)):
        raise ParameterError("rate", (rate_before, rate_after), "finite turn rates")
    turning_before = abs(rate_before) > TURNING_RATE
    turning_after = abs(rate_after) > TURNING_RATE
    if not turning_before:
        return "started" if turning_after else "still"
    if turning_after:
        return "kept" if np.sign(rate_after) == np.sign(rate_before) else "reversed"
    return "stopped" if abs(rate_after) < STILL_RATE else "slowed"


def light_response(ds: xr.Dataset, t_on: float, before: float = BEFORE,
                   settle: float = SETTLE) -> LightResponse:
    """:class:`LightResponse` of one replica whose light goes on at ``t_on`` (T0)."""
    ds = require_replica(ds)
    before = check_positive("before", before)
    settle = check_positive("settle", settle)
    t = times(ds)
    t_end = float(t[-1])
    if not (t[0] <= t_on - before and t_on + settle < t_end):
        raise ParameterError("t_on", t_on, f"a time with {before:g} T0 of records before it "
                             f"and more than {settle:g} T0 after it (records "
                             f"{t[0]:g}-{t_end:g} T0)")
    theta = rotation_angle(ds).values
    rb = turn_rate(t, theta, t_on - before, t_on)
    ra = turn_rate(t, theta, t_on + settle, t_end)
    return LightResponse(rb, ra, answer(rb, ra), float(t_on), t_end)


def answer_counts(responses) -> dict:
    """``{answer: count}`` over :data:`ANSWERS`."""
    out = {a: 0 for a in ANSWERS}
    for r in responses:
        out[r.answer] += 1
    return out
