"""The light's answer of a turning ring (analysis.light_response, chemotaxis table light)."""

import numpy as np
import pytest

from analysis.light_response import (STEADY_ANSWERS, STILL_RATE, TURNING_RATE, answer,
                                     answer_counts, assembled_through, light_response,
                                     lit_windows, steady_answer)
from analysis.synthetic import bz_like_wave, run_dataset
from gel_errors import ParameterError

from experiments.tables import run
main = lambda argv: run(["light", *argv])  # noqa: E731 (chemotaxis table light)


T_ON = 6000.0
CORNERS = np.array([[-1.0, -1.0], [1.0, -1.0], [-1.0, 1.0], [1.0, 1.0]])


def _ring(rate_before, rate_after, t_end=10000.0, dt=4.0, seed=0):
    """Four gels on a square of half side 6 turning at ``rate_before`` rad per 1000 T0 up
    to T_ON and at ``rate_after`` from then on (the angle continuous)."""
    return _segments(rate_before, [(T_ON, rate_after)], t_end=t_end, dt=dt, seed=seed)


def _segments(rate_before, segments, t_end=10000.0, dt=4.0, seed=0, gaps=None):
    """The square of :func:`_ring` turning at ``rate_before`` rad per 1000 T0 up to T_ON and
    then at each ``(t_from, rate)`` of ``segments`` (the first from T_ON) from ``t_from``
    on: the angle is the exact integral of that piecewise constant rate.

    ``gaps``: None records no surface gaps (the ring's assembly cannot be read); a number
    ``t_apart`` records every pair 0.4 L0 apart (touching) until ``t_apart`` and gel 0 2.0 L0
    from every other gel after it (the square broken, as point 1's seed 16 under the half
    light); ``inf`` keeps it touching throughout."""
    assert segments[0][0] == T_ON
    t = np.arange(0.0, t_end + 0.5 * dt, dt)
    starts = [0.0] + [a for a, _ in segments]
    rates = [rate_before] + [r for _, r in segments]
    ends = starts[1:] + [np.inf]
    angle = sum(r * np.clip(np.minimum(t, b) - a, 0.0, None)
                for a, b, r in zip(starts, ends, rates)) / 1000.0
    c, s = np.cos(angle)[:, None], np.sin(angle)[:, None]
    xy = 6.0 * np.stack([c * CORNERS[:, 0] - s * CORNERS[:, 1],
                         s * CORNERS[:, 0] + c * CORNERS[:, 1]], axis=-1) + 22.0
    mean_v = bz_like_wave(2 * np.pi * t[:, None] / 40.0 - np.array([0.0, 0.5, 1.5, 1.0]) * np.pi)
    surface_gap = None
    if gaps is not None:
        surface_gap = np.full((t.size, 4, 4), 0.4)
        surface_gap[:, np.arange(4), np.arange(4)] = np.nan
        late = t >= gaps
        surface_gap[late, 0, 1:] = surface_gap[late, 1:, 0] = 2.0
    ds = run_dataset(t, xy, mean_v=mean_v, surface_gap=surface_gap)
    ds.attrs["seed"] = seed
    return ds


@pytest.mark.parametrize("before, after, expected", [
    (0.3, 0.0, "stopped"), (0.3, 0.05, "slowed"), (0.3, 0.2, "kept"), (-0.3, 0.2, "reversed"),
    (0.0, -0.3, "started"), (0.05, 0.0, "still")])
def test_the_answer_reads_the_rates_against_the_assembly_rules_thresholds(before, after,
                                                                           expected):
    assert TURNING_RATE == pytest.approx(0.125) and STILL_RATE == pytest.approx(0.025)
    assert answer(before, after) == expected


@pytest.mark.parametrize("before, after, expected", [
    (0.3, 0.0, "stopped"), (0.3, 0.3, "kept"), (0.3, -0.3, "reversed"), (-0.4, 0.06, "slowed")])
def test_a_synthetic_ring_gives_its_rates_and_answer(before, after, expected):
    r = light_response(_ring(before, after), T_ON)
    assert r.rate_before == pytest.approx(before, abs=1e-9)
    assert r.rate_after == pytest.approx(after, abs=1e-9)
    assert r.answer == expected and r.t_end == 10000.0


def test_a_light_without_records_around_it_is_refused_naming_t_on():
    with pytest.raises(ParameterError, match="t_on"):
        light_response(_ring(0.3, 0.0, t_end=6500.0), T_ON)
    with pytest.raises(ParameterError, match="t_on"):
        light_response(_ring(0.3, 0.0), 1000.0)


def test_counts_and_the_table_of_a_dark_and_a_lit_folder(tmp_path, capsys):
    dark, lit = tmp_path / "dark", tmp_path / "lit"
    for folder, afters in ((dark, (0.3, -0.3, 0.3, 0.3)), (lit, (0.0, 0.0, 0.3))):
        folder.mkdir()  # seed 3 has no lit twin: it does not count
        for seed, (before, after) in enumerate(zip((0.3, -0.3, 0.3, 0.3), afters)):
            _ring(before, after, seed=seed).to_netcdf(folder / f"ring-seed{seed:04d}.nc")
    main([str(dark), str(lit), "--t-on", str(T_ON)])
    text = capsys.readouterr().out
    assert "| 1 | not_assembled | -0.300 | -0.300 | kept |" in text
    assert "0.000 | stopped | not_assembled |" in text
    assert "Over the 3 seeds finished in every folder." in text
    assert "| dark | 0 | 0 | 3 | 0 | 0 | 0 | 2 / 1" in text
    assert "| lit | 2 | 0 | 1 | 0 | 0 | 0 | 1 / 0" in text
    assert "the 3 rings that turned before the light: stopped or slowed 2 lit, 0 dark; 2 seeds" in text
    assert "McNemar exact p = 0.5" in text
    counts = answer_counts([light_response(_ring(0.3, 0.0), T_ON)])
    assert counts["stopped"] == 1 and sum(counts.values()) == 1


def test_two_sets_of_rings_pool_their_pairs(tmp_path, capsys):
    """A second set lit at another time (here 4000 T0): its own table, then the pairs of
    both sets together; 2 + 2 rings stopped lit, none dark: McNemar p = 2 / 2^4."""
    folders = {}
    for name, t_on, afters in (("dark", T_ON, (0.3, -0.3)), ("lit", T_ON, (0.0, 0.0)),
                               ("dark8", 4000.0, (0.3, 0.3)), ("lit8", 4000.0, (0.0, 0.0))):
        folders[name] = tmp_path / name
        folders[name].mkdir()
        for seed, after in enumerate(afters):
            ring = _ring(0.3, after, seed=seed)
            if t_on != T_ON:  # the same ring, its light 2000 T0 earlier
                ring = _ring(0.3, after, t_end=8000.0, seed=seed).assign_coords(
                    time=lambda d: d.time - 2000.0).sel(time=slice(0, None))
            ring.to_netcdf(folders[name] / f"ring-seed{seed:04d}.nc")
    main([str(folders["dark"]), str(folders["lit"]), "--t-on", str(T_ON),
          "--and", "4000", str(folders["dark8"]), str(folders["lit8"])])
    text = capsys.readouterr().out
    assert "## The light from t = 4000 T0" in text
    assert ("- lit + lit8: the 4 rings that turned before the light: stopped or slowed 4 lit, "
            "0 dark; 4 seeds only lit, 0 only dark, McNemar exact p = 0.125") in text
    assert main([str(folders["dark"]), str(folders["lit"]), "--t-on", str(T_ON),
                 "--and", "4000", str(folders["dark8"])]) == 2
    assert "--and: got 1 folders, allowed 2" in capsys.readouterr().err


# ----------------------------------------------------------------------------- the steady rule

def test_a_slow_steady_reversal_is_reversed_by_the_steady_rule_and_slowed_by_the_old():
    """-0.35 before, +0.08 rad per 1000 T0 over the lit span (seed 16's figures): below the
    turning rate, so the old answer says slowed; steady in 8 of 8 blocks above the still
    rate, so the steady rule says reversed."""
    r = light_response(_segments(-0.35, [(T_ON, 0.08)]), T_ON)
    assert r.answer == "slowed"
    assert r.rate_lit == pytest.approx(0.08, abs=1e-9)
    assert (r.same_sign, r.n_blocks, r.steady) == (8, 8, "reversed")


def test_a_reversal_that_dies_away_is_a_transient_not_a_reversal():
    """Turned back at +0.1 rad per 1000 T0 for the first 1500 T0 of the light (3 of the 8
    blocks), then still: the span turns by more than the still rate, but not steadily:
    unsteady (the old answer: stopped).  Turned back for 1500 T0, then the old way again at
    the old rate: unsteady too (the old answer: kept)."""
    dies = light_response(_segments(-0.35, [(T_ON, 0.1), (T_ON + 1500.0, 0.0)]), T_ON)
    assert dies.rate_lit > STILL_RATE and dies.same_sign == 3
    assert (dies.answer, dies.steady) == ("stopped", "unsteady")
    back = light_response(_segments(-0.35, [(T_ON, 0.1), (T_ON + 1500.0, -0.35)]), T_ON)
    assert back.rate_lit < -STILL_RATE and back.same_sign == 5
    assert (back.answer, back.steady) == ("kept", "unsteady")


def test_a_stopped_ring_and_a_kept_ring_by_the_steady_rule():
    stopped = light_response(_segments(0.35, [(T_ON, 0.01)]), T_ON)
    assert (stopped.answer, stopped.steady) == ("stopped", "stopped")
    kept = light_response(_segments(0.35, [(T_ON, 0.3)]), T_ON)
    assert (kept.answer, kept.steady, kept.same_sign) == ("kept", "kept", 8)
    # steady but slow the same way: the old answer says slowed, the steady rule kept
    slow = light_response(_segments(0.35, [(T_ON, 0.06)]), T_ON)
    assert (slow.answer, slow.steady) == ("slowed", "kept")
    started = light_response(_segments(0.0, [(T_ON, -0.05)]), T_ON)
    assert (started.answer, started.steady) == ("still", "started")


def test_the_reversal_must_hold_in_seven_of_eight_blocks():
    """Reversed in the last 6 of 8 blocks (the first two still turning the old way at a
    rate that keeps the span's sign positive): 6 < 7, unsteady; in the last 7: reversed."""
    block = 4000.0 / 8
    six = light_response(_segments(-0.35, [(T_ON, -0.01), (T_ON + 2 * block, 0.08)]), T_ON)
    seven = light_response(_segments(-0.35, [(T_ON, -0.01), (T_ON + block, 0.08)]), T_ON)
    assert six.same_sign == 6 and six.steady == "unsteady"
    assert seven.same_sign == 7 and seven.steady == "reversed"


def test_the_lit_span_can_end_before_the_record_and_bad_input_is_refused():
    ds = _segments(-0.35, [(T_ON, 0.08), (8000.0, -0.35)])
    assert light_response(ds, T_ON).steady != "reversed"
    assert light_response(ds, T_ON, t_off=8000.0).steady == "reversed"
    with pytest.raises(ParameterError, match="t_off"):
        light_response(ds, T_ON, t_off=6500.0)
    with pytest.raises(ParameterError, match="same_sign_blocks"):
        light_response(ds, T_ON, same_sign_blocks=9)
    with pytest.raises(ParameterError, match="n_blocks"):
        light_response(ds, T_ON, n_blocks=0)
    with pytest.raises(ParameterError, match="rate"):
        steady_answer(float("nan"), 0.1, 8)


def test_the_table_prints_the_steady_rule_beside_the_old_answers(tmp_path, capsys):
    dark, lit = tmp_path / "dark", tmp_path / "lit"
    for folder, after in ((dark, -0.35), (lit, 0.08)):
        folder.mkdir()
        _segments(-0.35, [(T_ON, after)]).to_netcdf(folder / "ring-seed0000.nc")
    main([str(dark), str(lit), "--t-on", str(T_ON)])
    text = capsys.readouterr().out
    assert ("| 0 | -0.350 | -0.350 | 8/8 | - | kept | kept | kept | +0.080 | 8/8 | - | reversed | "
            "reversed | slowed |") in text
    assert "| lit | 1 | 0 | 0 | 0 | 0 | 0 | 0 | 0 |" in text
    assert "reversed (steady rule) 1 lit, 0 dark; 1 seeds only lit, 0 only dark" in text


# ------------------------------------------------------- the steady rule and the assembly

def test_a_steady_reversal_of_a_ring_that_stays_assembled_is_reversed():
    """Seed 16's rates with every pair touching through the lit span: assembled in 4 of 4
    windows of 1000 T0, and reversed."""
    r = light_response(_segments(-0.35, [(T_ON, 0.08)], gaps=np.inf), T_ON)
    assert (r.assembled_windows, r.n_windows, r.assembled) == (4, 4, True)
    assert r.lit_touch == 1.0
    assert (r.steady, r.turn_alone, r.answer) == ("reversed", "reversed", "slowed")


def test_the_same_turn_with_the_ring_broken_came_apart():
    """The same turn, gel 0 2 L0 from the others from 500 T0 after the light (as seed 16):
    not one window assembled, so the ring came apart; the turn alone and the old answer stay
    beside it.  Broken only in the last window, it still did not stay assembled."""
    r = light_response(_segments(-0.35, [(T_ON, 0.08)], gaps=T_ON + 500.0), T_ON)
    assert (r.assembled_windows, r.n_windows, r.assembled) == (0, 4, False)
    assert r.lit_touch == 0.0
    assert (r.steady, r.turn_alone, r.answer) == ("came_apart", "reversed", "slowed")
    late = light_response(_segments(-0.35, [(T_ON, 0.08)], gaps=9400.0), T_ON)
    assert (late.assembled_windows, late.steady) == (3, "came_apart")
    kept = light_response(_segments(0.35, [(T_ON, 0.3)], gaps=T_ON + 500.0), T_ON)
    assert (kept.steady, kept.turn_alone) == ("came_apart", "kept")
    kept = light_response(_segments(0.35, [(T_ON, 0.3)], gaps=np.inf), T_ON)
    assert kept.steady == "kept"


def test_stopped_and_still_rings_do_not_need_to_hold_together_and_a_drift_is_no_start():
    stopped = light_response(_segments(0.35, [(T_ON, 0.01)], gaps=T_ON + 500.0), T_ON)
    assert stopped.steady == "stopped"
    drift = light_response(_segments(0.0, [(T_ON, -0.05)], gaps=0.0), T_ON)
    assert (drift.steady, drift.turn_alone) == ("drifted", "started")
    start = light_response(_segments(0.0, [(T_ON, -0.05)], gaps=np.inf), T_ON)
    assert start.steady == "started"


def test_the_lit_windows_and_the_assembly_test_read_each_window_on_its_own():
    assert list(lit_windows(6000.0, 10000.0)) == [6000.0, 7000.0, 8000.0, 9000.0, 10000.0]
    assert list(lit_windows(4000.0, 7000.0)) == [4000.0, 5000.0, 6000.0, 7000.0]
    assert list(lit_windows(4000.0, 4600.0)) == [4000.0, 4600.0]
    ds = _segments(-0.35, [(T_ON, 0.08)], gaps=7000.0)  # apart in the last 3 windows
    assert assembled_through(ds, T_ON, 10000.0)[:2] == (1, 4)
    assert assembled_through(ds, T_ON, 10000.0, window=2000.0)[:2] == (0, 2)  # half apart
    assert assembled_through(_segments(-0.35, [(T_ON, 0.08)]), T_ON, 10000.0)[0] == -1
    with pytest.raises(ParameterError, match="window"):
        assembled_through(ds, T_ON, 10000.0, window=0.0)
    with pytest.raises(ParameterError, match="assembled"):
        steady_answer(-0.35, 0.08, 8, assembled="yes")
    assert steady_answer(-0.35, 0.08, 8, assembled=False) == "came_apart"
    assert "came_apart" in STEADY_ANSWERS and "drifted" in STEADY_ANSWERS


def test_the_table_counts_a_ring_that_came_apart_apart_from_the_reversals(tmp_path, capsys):
    dark, lit = tmp_path / "dark", tmp_path / "lit"
    dark.mkdir()
    lit.mkdir()
    for seed in range(2):
        _segments(-0.35, [(T_ON, -0.35)], seed=seed, gaps=np.inf).to_netcdf(
            dark / f"ring-seed{seed:04d}.nc")
    # seed 0 turns back and holds together, seed 1 turns back and comes apart
    _segments(-0.35, [(T_ON, 0.08)], seed=0, gaps=np.inf).to_netcdf(lit / "ring-seed0000.nc")
    _segments(-0.35, [(T_ON, 0.08)], seed=1, gaps=T_ON + 500.0).to_netcdf(
        lit / "ring-seed0001.nc")
    main([str(dark), str(lit), "--t-on", str(T_ON)])
    text = capsys.readouterr().out
    assert "| 1 | -0.350 | -0.350 | 8/8 | 4/4 | kept | kept | kept | +0.080 | 8/8 | 0/4 | " \
           "came_apart | reversed | slowed |" in text
    assert "| 0 | -0.350 | -0.350 | 8/8 | 4/4 | kept | kept | kept | +0.080 | 8/8 | 4/4 | " \
           "reversed | reversed | slowed |" in text
    assert "| lit | 1 | 0 | 1 | 0 | 0 | 0 | 0 | 0 |" in text
    assert "reversed (steady rule) 1 lit, 0 dark; 1 seeds only lit, 0 only dark" in text
