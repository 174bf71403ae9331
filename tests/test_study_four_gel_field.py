"""The four-gel field study's phase-mode rule on synthetic oscillations."""

import numpy as np
import pytest

from analysis.synthetic import bz_like_wave
from studies.science.four_gel_field import phase_mode


def _signals(lags_cycles, period=40.0):
    t = np.arange(0.0, 800.0, 0.5)
    phase = 2 * np.pi * (t[:, None] / period - np.asarray(lags_cycles)[None, :])
    return t, bz_like_wave(phase)


@pytest.mark.parametrize("lags, mode", [
    ([0.0, 0.02, -0.03, 0.01], "in_phase"),
    ([0.0, 0.5, 0.5, 0.0], "checkerboard"),      # side neighbours 1, 2 half a cycle off
    ([0.0, 0.25, 0.75, 0.5], "mixed"),           # a wave around the square
])
def test_phase_mode_names_the_pattern(lags, mode):
    t, v = _signals(lags)
    found, phases = phase_mode(t, v)
    assert found == mode
    # phases of gels 1-3 against gel 0, in cycles: a later firing is a positive lag here,
    # so the measured phase is minus the lag, wrapped to (-0.5, 0.5]
    expected = [((-lag + 0.5) % 1.0) - 0.5 for lag in lags[1:]]
    assert np.allclose(np.abs(phases), np.abs(expected), atol=0.01)
