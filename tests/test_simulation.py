"""The one run loop (gels.simulation): absolute stop time, callbacks on schedules, stop()."""

from contextlib import contextmanager

import numpy as np
import pytest

from gel_errors import ParameterError
from gels import Gel, box_mesh
from gels.simulation import Callback, Simulation, steps_of
from gels.stepping import SingleGelStepper


class Clock:
    """A model that only counts steps, and logs what the loop did to it."""

    def __init__(self, dt=0.5):
        self.dt, self.step_count, self.time, self.log = dt, 0, 0.0, []

    @contextmanager
    def stepping(self):
        self.log.append("begin")
        yield self._advance
        self.log.append("end")

    def _advance(self):
        self.step_count += 1
        self.time = self.step_count * self.dt

    def ensure_geometry(self):
        self.log.append("geometry")

    def finish(self):
        self.log.append("finish")


def test_callbacks_run_on_their_schedules_and_the_stop_time_is_absolute():
    clock = Clock()
    seen = {"record": [], "checkpoint": []}
    sim = Simulation(clock, 3.0)
    sim.add(lambda m: seen["record"].append(m.time), steps_of(1.0, clock.dt))
    sim.add(lambda m: seen["checkpoint"].append(m.time), 3, at_start=False, at_stop=False,
            geometry=False)
    sim.run()
    assert seen == {"record": [0.0, 1.0, 2.0, 3.0], "checkpoint": [1.5]}
    assert clock.log.count("geometry") == 4 and clock.log[-2:] == ["end", "finish"]
    Simulation(clock, 5.0, [Callback(lambda m: seen["record"].append(m.time), 2)]).run()
    assert seen["record"][4:] == [4.0, 5.0]  # continued from t = 3, no second start record
    Simulation(clock, 2.0).run()  # already past: no step
    assert clock.step_count == 10


def test_stop_ends_the_loop_after_the_callbacks_of_that_step():
    clock = Clock()
    times = []
    Simulation(clock, 10.0, [Callback(lambda m: times.append(m.time))],
               stop=lambda: clock.step_count == 3).run()
    assert times == [0.0, 0.5, 1.0, 1.5] and clock.log[-1] == "finish"


@pytest.mark.parametrize("bad", [-1.0, float("nan"), "soon"])
def test_a_bad_stop_time_names_t_end(bad):
    with pytest.raises(ParameterError, match="t_end"):
        Simulation(Clock(), bad)


@pytest.mark.parametrize("every", [0, 1.5, True])
def test_a_bad_schedule_names_every(every):
    with pytest.raises(ParameterError, match="every"):
        Callback(print, every)


def test_a_lone_gel_run_in_two_parts_equals_one_run_to_the_same_time():
    def gel():
        g = Gel(box_mesh((3, 3, 3)), stretch=1.4)
        return g, SingleGelStepper(g, 0.1, mechanics_substeps="auto")

    g1, s1 = gel()
    s1.run(6.0)
    g2, s2 = gel()
    s2.run(2.5)
    s2.run(6.0)
    assert s2.step_count == s1.step_count == 60
    np.testing.assert_array_equal(g1.node_positions, g2.node_positions)
