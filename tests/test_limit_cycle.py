"""The local Oregonator's limit cycle and the random-phase start of world scenes."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from experiments.scenes import load_scene
from experiments.scenes.world import build_world
from gels.bz_params import BZParams
from gel_errors import ParameterError
from gels.limit_cycle import limit_cycle, oregonator_rates

PHI = 0.0685  # the default gel's passive equilibrium


def test_cycle_returns_to_its_start_after_one_period():
    params = BZParams()
    cycle = limit_cycle(PHI, params)
    a = 1.0 - PHI
    for phase in (0.1, 0.55):
        y0 = cycle.state_at(phase)
        sol = solve_ivp(lambda t, y: oregonator_rates(y[0], y[1], a, params),
                        (0.0, cycle.period), y0, method="LSODA", rtol=1e-10, atol=1e-13)
        # an attracting cycle: after one period the orbit is back to within the
        # interpolation error of the stored samples (2000 per period)
        assert sol.y[:, -1] == pytest.approx(y0, rel=2e-2, abs=1e-4)


def test_phase_zero_is_the_upward_crossing_of_mean_v():
    cycle = limit_cycle(PHI)
    level = cycle.v.mean()
    assert cycle.v[0] == pytest.approx(level, rel=1e-3)
    assert cycle.v[5] > cycle.v[0]


def test_no_cycle_is_a_parameter_error():
    # a large bromide term (light) is not available here; a huge f damps the oscillation
    with pytest.raises(ParameterError, match="phi"):
        limit_cycle(PHI, BZParams(f=5.0))
    with pytest.raises(ParameterError, match="0 < phi < 1"):
        limit_cycle(1.2)


def _start(seed, start):
    _, scene, _ = load_scene("four-square", [f'chemistry.start="{start}"'])
    world, _ = build_world(scene, seed)
    return world


def test_random_phase_start_is_seeded_and_keeps_the_element_noise():
    a, b, c = _start(3, "random_phase"), _start(3, "random_phase"), _start(4, "random_phase")
    steady = _start(3, "steady_state")
    mean_u = [[g.chemistry.U.sum() / g.element_volume.sum() for g in w.gels] for w in (a, b, c)]
    assert mean_u[0] == mean_u[1]                   # same seed, same start
    assert mean_u[0] != mean_u[2]                   # another seed, other phases
    assert len(set(np.round(mean_u[0], 12))) == 4   # each gel at its own phase
    for ga, gs in zip(a.gels, steady.gels):         # the same relative noise per element
        ra = ga.chemistry.U / ga.chemistry.U.mean()
        rs = gs.chemistry.U / gs.chemistry.U.mean()
        assert ra == pytest.approx(rs, rel=1e-12)


def test_unknown_start_is_refused():
    with pytest.raises(ParameterError, match="chemistry.start"):
        _start(0, "sideways")
