"""The run loop of every model, a lone gel or a world: the clock, the stop time and
callbacks on schedules.

:class:`Simulation` steps a model until its ``step_count`` reaches the step of
``stop_time``, an absolute time (a model restored at t = 40 and asked to stop at 100
runs 60 more), and after every whole step calls each due :class:`Callback`: recording,
progress, checkpoints, or anything else on a schedule of steps.  ``stop()``, when
given, is asked after the callbacks of every step; a true answer ends the loop there, in
a consistent state.  The limit refresh (the time-step limits re-estimated every
``limit_every`` steps) belongs to the model's step, which knows when its state allows it.

A model has ``dt``, ``time`` and ``step_count`` and three methods:

* ``stepping()``: a context manager around the whole loop that yields the function
  advancing one whole step (a world holds one thread block there and picks its thread
  count between steps);
* ``ensure_geometry()``: brings the geometry up to date before a callback reads it;
* ``finish()``: runs once when the loop ends without an error (a lone gel checks its
  final state).

:class:`gels.stepping.SingleGelStepper` and :class:`chemotaxis.world.World` are the two
models; their ``run`` methods are shorthands for a Simulation.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from gel_errors import ParameterError, require_finite


def steps_of(interval, dt: float) -> int:
    """An interval of simulated time as a whole number of steps of ``dt`` (at least one;
    None means every step)."""
    return max(1, int(round((interval or dt) / dt)))


@dataclass
class Callback:
    """``function(model)`` every ``every`` steps.

    at_start : also before the first step of a model that has not stepped yet
    at_stop : also after the step that reaches the stop time
    geometry : bring the model's geometry up to date first (what a recorder reads)
    """

    function: Callable
    every: int = 1
    at_start: bool = True
    at_stop: bool = True
    geometry: bool = True

    def __post_init__(self):
        if isinstance(self.every, bool) or int(self.every) != self.every or self.every < 1:
            raise ParameterError("every", self.every, "a whole number of steps >= 1")
        self.every = int(self.every)

    def __call__(self, model) -> None:
        if self.geometry:
            model.ensure_geometry()
        self.function(model)


class Simulation:
    """Steps ``model`` to the absolute time ``stop_time`` with ``callbacks``.

    The stop time is rounded to a whole step: the loop ends when
    ``step_count == round(stop_time / dt)``.
    """

    def __init__(self, model, stop_time, callbacks=(), stop=None):
        stop_time = require_finite("t_end", stop_time)
        if stop_time < 0.0:
            raise ParameterError("t_end", stop_time, "t_end >= 0 (an absolute time, T0)")
        self.model = model
        self.stop_time = stop_time
        self.stop_step = int(round(stop_time / model.dt))
        self.callbacks = list(callbacks)
        self.stop = stop

    def add(self, function, every=1, **options) -> Callback:
        """Add ``function(model)`` on a schedule of ``every`` steps (see :class:`Callback`)."""
        callback = Callback(function, every, **options)
        self.callbacks.append(callback)
        return callback

    def run(self):
        """Step to the stop time (or until ``stop()``); return the model."""
        model = self.model
        if model.step_count == 0:
            for callback in self.callbacks:
                if callback.at_start:
                    callback(model)
        with model.stepping() as advance:
            while model.step_count < self.stop_step:
                advance()
                n = model.step_count
                for callback in self.callbacks:
                    if n % callback.every == 0 and (callback.at_stop or n < self.stop_step):
                        callback(model)
                if self.stop is not None and self.stop():
                    break
        model.finish()
        return model
