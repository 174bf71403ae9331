"""The assembly rule for breathing gels (analysis.assembly) on synthetic squares that
breathe, turn steadily, turn unsteadily, hold still and drift apart."""

from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from analysis.assembly import (AssemblyRule, block_turns, closest_per_cycle, classify_assembly,
                               cycle_edges, make_rule, mean_period, same_sign_count)
from analysis.synthetic import bz_like_wave, run_dataset
from gel_errors import ParameterError

PERIOD = 40.0
T_END = 3000.0
DT = 2.0
#: gel positions: corners of a square; counter-clockwise order is 0, 1, 3, 2
CORNERS = np.array([[-1.0, -1.0], [1.0, -1.0], [-1.0, 1.0], [1.0, 1.0]])
SIDES = [(0, 1), (0, 2), (1, 3), (2, 3)]
#: phase lags rising counter-clockwise: the wave circles ccw, and the mean of mean_v over
#: the four gels is flat (its first three harmonics cancel)
CCW_LAGS = np.array([0.0, 0.5, 1.5, 1.0]) * np.pi


def _square(theta=None, *, gap_mean=1.5, gap_swing=1.0, missed=None, drift=0.0,
            lags=CCW_LAGS, t_end=T_END):
    """Four breathing gels on a square of half side 8 turned by ``theta(t)`` (rad).  Every
    side's surface gap is ``gap_mean + drift * t + gap_swing * cos(2 pi t / PERIOD)``: its
    least at mid-cycle, below 1 L0 once per cycle for the defaults.  ``missed``: {pair:
    cycle indices} counted from t_end - 1000 in which that side stays 2 L0 further apart.
    The diagonals are 10 L0 further apart than the sides."""
    t = np.arange(0.0, t_end + 0.5 * DT, DT)
    angle = np.zeros_like(t) if theta is None else theta(t)
    c, s = np.cos(angle)[:, None], np.sin(angle)[:, None]
    xy = 8.0 * np.stack([c * CORNERS[:, 0] - s * CORNERS[:, 1],
                         s * CORNERS[:, 0] + c * CORNERS[:, 1]], axis=-1) + 30.0
    side = gap_mean + drift * t + gap_swing * np.cos(2 * np.pi * t / PERIOD)
    gaps = np.repeat((side + 10.0)[:, None, None], 4, axis=1).repeat(4, axis=2)
    cycle = np.floor((t - (t_end - 1000.0)) / PERIOD).astype(int)
    for i, j in SIDES:
        pair = side.copy()
        for k in (missed or {}).get((i, j), ()):
            pair[cycle == k] += 2.0
        gaps[:, i, j] = gaps[:, j, i] = pair
    gaps[:, np.arange(4), np.arange(4)] = np.nan
    mean_v = bz_like_wave(2 * np.pi * t[:, None] / PERIOD - lags[None, :])
    return run_dataset(t, xy, mean_v=mean_v, surface_gap=gaps)


def _steady(total):
    """Theta turning at a constant rate, by ``total`` rad over the last 2000 T0."""
    return lambda t: total * t / 2000.0


def _blocks(signs, per_block=0.1):
    """Theta over the last 2000 T0 turning by ``per_block`` rad in each 250 T0 block with the
    given signs (still before it)."""
    def theta(t):
        out = np.zeros_like(t)
        edges = T_END - 2000.0 + 250.0 * np.arange(9)
        level = 0.0
        for k, sign in enumerate(signs):
            inside = (t > edges[k]) & (t <= edges[k + 1])
            out[inside] = level + sign * per_block * (t[inside] - edges[k]) / 250.0
            level += sign * per_block
            out[t > edges[k + 1]] = level
        return out
    return theta


def _fitted(theta):
    """The least-squares slope of ``theta`` over the last 2000 T0 times 2000 T0."""
    t = np.arange(T_END - 2000.0, T_END + 0.5 * DT, DT)
    return np.polyfit(t, theta(t), 1)[0] * 2000.0


def test_the_cycle_is_the_gels_own_period_not_the_beat_of_their_mean():
    ds = _square()
    mean = ds["mean_v"].mean("gel").values
    assert np.ptp(mean) < 0.01 * np.ptp(ds["mean_v"].values)   # the ring's mean barely beats
    period, per_gel = mean_period(ds.sel(time=slice(2000, None)))
    assert period == pytest.approx(PERIOD, rel=1e-6)
    np.testing.assert_allclose(per_gel, PERIOD, rtol=1e-6)
    v = classify_assembly(ds)
    assert v.n_cycles == 25 and v.period == pytest.approx(PERIOD, rel=1e-6)
    assert v.frequency == pytest.approx(1.0 / PERIOD, rel=1e-6)


def test_cycle_edges_count_whole_cycles_back_from_the_end():
    np.testing.assert_allclose(cycle_edges(2000.0, 3000.0, 300.0), [2100, 2400, 2700, 3000])
    assert cycle_edges(2000.0, 3000.0, 1200.0).size == 0
    assert cycle_edges(2000.0, 3000.0, float("nan")).size == 0
    t = np.arange(0.0, 10.5, 1.0)
    gaps = np.arange(11.0)[:, None] * np.array([1.0, -1.0])[None, :]
    closest = closest_per_cycle(t, gaps, np.array([0.0, 5.0, 10.0]))
    np.testing.assert_array_equal(closest, [[0.0, -4.0], [5.0, -10.0]])   # last cycle closed


def test_a_breathing_square_that_touches_once_per_cycle_and_holds_still_is_still():
    ds = _square()
    # the gap is below 1 L0 for only a third of each cycle: the record rule misses it
    v = classify_assembly(ds)
    assert v.record_touch == pytest.approx(1 / 3, abs=0.03)
    assert v.cycle_touch == 1.0 and v.all_pairs_touch == 1.0
    assert v.worst_approach == pytest.approx(0.5, abs=1e-6)
    assert v.assembled and abs(v.turn) < 1e-9
    assert v.cls == "still" and v.group == "still" and v.letter == "S"
    assert v.chirality == "none" and v.wave == "ccw"


def test_a_square_that_touches_in_80_percent_of_cycles_is_assembled_and_in_68_it_is_not():
    five = {(0, 1): [0, 5, 10, 15, 20]}                  # misses 5 of 25 cycles: 0.80
    v = classify_assembly(_square(missed=five))
    assert v.cycle_touch == pytest.approx(0.8) and v.assembled and v.cls == "still"
    eight = {(2, 3): [0, 3, 6, 10, 13, 16, 20, 23]}      # misses 8 of 25: 0.68
    v = classify_assembly(_square(missed=eight))
    assert v.cycle_touch == pytest.approx(0.68)
    assert not v.assembled and v.cls == "not_assembled" and v.group == "other"
    # the other three sides still touch in every cycle
    assert sorted(v.pair_fractions) == pytest.approx([0.68, 1.0, 1.0, 1.0])


def test_each_pair_is_judged_on_its_own_cycles():
    # two sides each miss a different 4 of 25 cycles: each pair 0.84, every pair in the
    # same cycle only 17 of 25
    missed = {(0, 1): [0, 2, 4, 6], (1, 3): [1, 3, 5, 7]}
    v = classify_assembly(_square(missed=missed))
    assert v.cycle_touch == pytest.approx(0.84) and v.all_pairs_touch == pytest.approx(0.68)
    assert v.assembled


def test_a_steadily_turning_square_is_a_pinwheel_with_its_chirality_and_wave():
    cw = classify_assembly(_square(_steady(-0.7)))        # 0.35 rad per 1000 T0, clockwise
    assert cw.turn == pytest.approx(-0.7, rel=1e-6) and cw.same_sign == 8
    assert cw.cls == "pinwheel" and cw.chirality == "cw"
    assert cw.wave == "ccw" and cw.wave_opposite_rotation is True
    ccw = classify_assembly(_square(_steady(0.3)))
    assert ccw.cls == "pinwheel" and ccw.chirality == "ccw"
    assert ccw.wave_opposite_rotation is False


def test_turning_by_0_25_rad_or_less_is_not_a_pinwheel_and_between_the_thresholds_unsteady():
    assert classify_assembly(_square(_steady(0.24))).cls == "assembled_unsteady"
    assert classify_assembly(_square(_steady(0.1))).cls == "assembled_unsteady"
    assert classify_assembly(_square(_steady(0.049))).cls == "still"
    assert classify_assembly(_square(_steady(0.24)), pinwheel_turn=0.2).cls == "pinwheel"


def test_seven_of_eight_same_sign_blocks_make_a_pinwheel_six_do_not():
    signs7 = [1, 1, 1, -1, 1, 1, 1, 1]
    seven = classify_assembly(_square(_blocks(signs7)))
    assert seven.same_sign == 7 and seven.turn == pytest.approx(_fitted(_blocks(signs7)))
    assert seven.turn > 0.25 and seven.cls == "pinwheel"
    signs6 = [1, -1, 1, 1, -1, 1, 1, 1]
    six = classify_assembly(_square(_blocks(signs6)))
    assert six.same_sign == 6 and six.turn == pytest.approx(_fitted(_blocks(signs6)))
    assert six.turn > 0.25       # turns far enough, but not steadily
    assert six.cls == "assembled_unsteady"
    np.testing.assert_allclose(six.blocks, 0.1 * np.array([1, -1, 1, 1, -1, 1, 1, 1]), atol=1e-9)
    assert classify_assembly(_square(_blocks([1, -1, 1, 1, -1, 1, 1, 1])),
                             same_sign_blocks=6).cls == "pinwheel"


def test_a_square_drifting_apart_is_not_assembled_even_when_it_turns():
    # the gap's least rises from 0.5 L0 to 1.7 over the run: touching early, not late
    v = classify_assembly(_square(_steady(-0.7), drift=4e-4))
    assert v.cycle_touch == 0.0 and not v.assembled
    assert v.cls == "not_assembled" and v.chirality == "none"
    early = classify_assembly(_square(_steady(-0.7), drift=4e-4), t_end=1000.0)
    assert early.t_end == 1000.0 and early.cycle_touch == 1.0
    assert early.span == (0.0, 1000.0)          # the run is shorter than the span
    assert early.cls == "pinwheel"              # 0.35 rad in 1000 T0


def test_the_turn_is_the_fitted_slope_over_the_span_and_blocks_follow_it():
    t = np.arange(0.0, 2001.0, 2.0)
    theta = 1e-4 * t + 0.01 * np.sin(2 * np.pi * t / PERIOD)   # breathing wobble
    blocks = block_turns(t, theta, 0.0, 2000.0, 8)
    assert blocks.shape == (8,) and np.all(blocks > 0)
    assert same_sign_count(blocks, 0.2) == 8 and same_sign_count(blocks, -0.2) == 0
    assert same_sign_count(blocks, 0.0) == 0 and same_sign_count(blocks, np.nan) == 0


def test_without_surface_gaps_or_oscillation_nothing_is_assembled():
    ds = _square().drop_vars("surface_gap")
    v = classify_assembly(ds)
    assert v.cls == "not_assembled" and "surface_gap" in v.note
    flat = _square().assign(mean_v=(("time", "gel"), np.full((1501, 4), 0.17)))
    v = classify_assembly(flat)
    assert v.cls == "not_assembled" and "oscillates" in v.note


@pytest.mark.parametrize("name, value", [
    ("window", -1.0), ("window", float("nan")), ("contact_gap", 0.0),
    ("assembled_fraction", 0.0), ("assembled_fraction", 1.5), ("turn_span", "long"),
    ("n_blocks", 0), ("n_blocks", 2.5), ("same_sign_blocks", 9), ("same_sign_blocks", 0),
    ("pinwheel_turn", -0.1), ("still_turn", 0.3), ("still_turn", 0.0)])
def test_a_bad_threshold_raises_a_parameter_error_naming_it(name, value):
    with pytest.raises(ParameterError) as err:
        make_rule(**{name: value})
    assert err.value.name == name
    assert "allowed" in str(err.value)


def test_an_unknown_threshold_is_refused_and_defaults_are_the_issues():
    with pytest.raises(ParameterError) as err:
        make_rule(windw=500.0)
    assert err.value.name == "rule"
    rule = AssemblyRule()
    assert (rule.window, rule.contact_gap, rule.assembled_fraction, rule.turn_span,
            rule.n_blocks, rule.same_sign_blocks, rule.pinwheel_turn,
            rule.still_turn) == (1000.0, 1.0, 0.8, 2000.0, 8, 7, 0.25, 0.05)


ADHESION = (Path(__file__).resolve().parents[1] / "results" / "four-gel-n8" / "screen-adhesion1e-4"
            / "four-square-random-phase-n8-seed0000.nc")


@pytest.mark.skipif(not ADHESION.exists(), reason="the screen's adhesion point is not kept")
def test_the_screens_adhesion_point_reads_as_the_issue_says():
    # issue 29: every pair touches in 20 of 20 cycles, worst pair's closest approach 0.48 L0
    with xr.open_dataset(ADHESION) as ds:
        v = classify_assembly(ds.load())
    assert v.n_cycles == 20 and v.cycle_touch == 1.0
    assert v.worst_approach == pytest.approx(0.48, abs=0.005)
    assert v.cls == "still"


def test_cycle_clusters_bond_pairs_that_touch_in_80_percent_of_cycles():
    from analysis.assembly import cycle_clusters
    assert cycle_clusters(_square()) == [4]
    # one side misses 8 of 25 cycles: still one cluster through the other three sides
    assert cycle_clusters(_square(missed={(2, 3): [0, 3, 6, 10, 13, 16, 20, 23]})) == [4]
    # two sides of gel 3 miss: gel 3 is alone
    gone = {(2, 3): [0, 3, 6, 10, 13, 16, 20, 23], (1, 3): [1, 4, 7, 11, 14, 17, 21, 24]}
    assert cycle_clusters(_square(missed=gone)) == [3, 1]
    assert cycle_clusters(_square(drift=4e-4)) == [1, 1, 1, 1]
