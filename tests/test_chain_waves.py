"""Waves along a cluster of gels in a line (analysis.chain_waves), on synthetic rows whose
gels fire with known lags: a wave from one end, from the middle outward, from the ends
inward, all in phase, and a row turned on the floor."""

import numpy as np
import pytest

from analysis.chain_waves import IN_PHASE_FRACTION, chain_wave, classify_lags, long_axis_order
from analysis.synthetic import breathing_gels

PERIOD = 40.0
PITCH = 10.9


def _row(lags_t0, angle=0.0, t_end=1200.0):
    """Eight gels in a line PITCH apart, turned by ``angle``, gel g firing ``lags_t0[g]`` T0
    after gel 0 (the gels listed in a shuffled order, so the order comes from positions)."""
    t = np.arange(0.0, t_end + 0.5, 0.5)
    s = np.arange(8) * PITCH
    xy0 = np.stack([20.0 + s * np.cos(angle), 30.0 + s * np.sin(angle)], axis=-1)
    perm = np.array([3, 0, 6, 1, 7, 2, 5, 4])         # gel j sits at place perm[j]
    xy = np.repeat(xy0[perm][None], t.size, axis=0)
    lags = 2 * np.pi * np.asarray(lags_t0, dtype=float)[perm] / PERIOD
    return breathing_gels(t, xy, lags=lags, period=PERIOD), perm


def _along(perm):
    """The gels in order of their places."""
    return [int(j) for j in np.argsort(perm)]


def test_a_wave_from_one_end_travels_and_has_its_speed():
    ds, perm = _row(np.arange(8) * 2.5)
    w = chain_wave(ds, range(8))
    assert w.order == _along(perm)
    assert w.verdict == "travelling" and w.source == w.order[0]
    np.testing.assert_allclose(w.lags, 2.5, atol=0.05)
    assert w.period == pytest.approx(PERIOD, rel=1e-3)
    assert w.wave_speed == pytest.approx(PITCH / 2.5, rel=0.02)
    assert w.firing_order == w.order


def test_the_reversed_wave_starts_at_the_other_end():
    ds, perm = _row(-np.arange(8) * 2.5 + 20.0)
    w = chain_wave(ds, range(8))
    assert w.verdict == "travelling" and w.source == w.order[-1]
    assert w.firing_order == w.order[::-1]


def test_a_pacemaker_inside_sends_waves_outward_and_a_turned_row_reads_the_same():
    lags = 3.0 * np.abs(np.arange(8) - 3)              # place 3 fires first
    for angle in (0.0, 2.0):
        ds, perm = _row(lags, angle=angle)
        w = chain_wave(ds, range(8))
        assert w.verdict == "outward"
        assert w.source == _along(perm)[3] or w.source == _along(perm)[4]
        np.testing.assert_allclose(np.abs(w.lags), 3.0, atol=0.05)


def test_ends_first_is_inward_and_gels_together_are_in_phase():
    ds, _ = _row(3.0 * (3.5 - np.abs(np.arange(8) - 3.5)))
    assert chain_wave(ds, range(8)).verdict == "inward"
    ds, _ = _row(np.zeros(8))
    w = chain_wave(ds, range(8))
    assert w.verdict == "in phase" and w.source is None
    np.testing.assert_allclose(w.lags, 0.0, atol=0.05)


def test_the_thresholds_of_the_verdict():
    tau = PERIOD / IN_PHASE_FRACTION
    assert classify_lags([0.9 * tau] * 7, PERIOD) == ("in phase", None)
    # one sign, but fewer than half beyond tau: not a wave through the cluster
    assert classify_lags([1.2 * tau, 0.5 * tau, 0.5 * tau, 0.5 * tau], PERIOD)[0] == "irregular"
    assert classify_lags([1.2 * tau, 1.2 * tau, 0.5 * tau, 0.5 * tau], PERIOD) == ("travelling", 0)
    assert classify_lags([-2 * tau, 2 * tau, -2 * tau], PERIOD)[0] == "irregular"
    assert classify_lags([1.0, np.nan], PERIOD)[0] == "irregular"
    # two gels firing together at the pacemaker: one pair in phase at the change of sign
    assert classify_lags([-2 * tau, -2 * tau, 0.0, 2 * tau], PERIOD) == ("outward", 2)
    assert classify_lags([-2 * tau, 0.0, 0.0, 2 * tau], PERIOD)[0] == "irregular"
    assert classify_lags([2 * tau, 0.0, -2 * tau], PERIOD) == ("inward", None)


def test_the_long_axis_reads_a_row_end_to_end():
    xy = np.array([[5.0, 0.0], [0.0, 0.1], [10.0, -0.1], [15.0, 0.0]])
    assert list(long_axis_order(xy)) == [1, 0, 2, 3]
    assert list(long_axis_order(xy[:, ::-1])) == [1, 0, 2, 3]   # a column, bottom first


def test_the_campaign_table_says_whether_waves_run_along_a_row(tmp_path, capsys):
    from analysis.chain_waves import is_chain
    from experiments.tables import run
    assert is_chain([0, 1, 2], [(0, 1, 1.0), (1, 2, 1.0)])
    assert not is_chain([0, 1, 2, 3], [(0, 1, 1.0), (1, 2, 1.0), (1, 3, 1.0)])   # a branch
    assert not is_chain([0, 1, 2], [(0, 1, 1.0), (1, 2, 1.0), (0, 2, 1.0)])      # a loop
    folder = tmp_path / "row"
    folder.mkdir()
    ds, perm = _row(np.arange(8) * 2.5, t_end=2000.0)
    ds.attrs["seed"] = 0
    ds.to_netcdf(folder / "eight-seed0000.nc")
    run(["campaign", str(folder)])
    out = capsys.readouterr().out
    first = _along(perm)[0]
    assert f"- seed 0: cluster of 8: travelling from gel {first}" in out
    # and the stages of gathering: this row is one cluster from the first window on
    stages = out[out.index("stages of gathering"):].splitlines()
    assert "| seed 0 | 0 | 1000 | - | 1000 | 1000 | True | 2 of 2 |" in stages
