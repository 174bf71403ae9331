"""The ranges of a step's keys, declared once (:class:`gel_errors.ranges.Range`): the
lone-gel stepper (:class:`gels.stepping.SingleGelStepper`) and the world
(:class:`chemotaxis.world.World`) check their arguments with them, and the scene's
``[run]`` keys (:mod:`experiments.scenes.keys`) are declared with them, so the refusal of
a bad value and the key reference page give the same words."""

from __future__ import annotations

from gel_errors.ranges import Range

#: the time step (T0)
DT = Range("dt", low=0.0, low_open=True, unit="T0")
#: sub-steps of the node move per step, or chosen from the mechanical limit
MECHANICS_SUBSTEPS = Range(low=1, integer=True, words=("auto",))
#: how often the state is checked, and the limits re-estimated (steps)
CHECK_EVERY = Range(low=1, integer=True)
LIMIT_EVERY = Range(low=1, integer=True)
#: re-estimate the limits whenever an element's phi moved this much (None: off)
LIMIT_PHI_CHANGE = Range("limit_phi_change", low=0.0, high=1.0, low_open=True,
                         high_open=True, suffix=", or none (off)")
#: the fraction of the mechanical limit a step uses
SAFETY = Range("safety", low=0.0, high=1.0, low_open=True)
