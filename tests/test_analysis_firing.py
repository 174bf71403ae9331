"""Firing times around a ring (analysis.firing, chemotaxis table firing): lags, the splay test
and the split of the period, on synthetic rings whose answers are known."""

import numpy as np
import pytest

from analysis.firing import (SPLAY_TOLERANCE, firing_pattern, gel_events, pair_lags,
                             ring_order, summarise, trough_time)
from analysis.synthetic import bz_like_wave, run_dataset, square_layout
from gel_errors import ParameterError

PERIOD = 1000.0 / 24.0          # 41.67 T0, the pinwheels' period
# square_layout runs row by row: gels 0 (-,-), 1 (+,-), 2 (-,+), 3 (+,+); counter-clockwise
# about the centre they come as 0, 1, 3, 2
CCW = [0, 1, 3, 2]


def _ring(step_lags, *, dt=0.5, t_end=1200.0, period=PERIOD, wave=bz_like_wave,
          positions=None):
    """Four still gels whose v is ``wave`` of phase 2 pi t / period, gel CCW[k] firing
    ``sum(step_lags[:k])`` periods after gel CCW[0]."""
    t = np.arange(0.0, t_end + 0.5 * dt, dt)
    delay = np.zeros(4)
    for k in range(1, 4):
        delay[CCW[k]] = delay[CCW[k - 1]] + step_lags[k - 1]
    phase = 2 * np.pi * (t[:, None] / period - delay[None, :])
    xy = square_layout() if positions is None else positions
    return run_dataset(t, np.broadcast_to(xy, (t.size, 4, 2)), mean_v=wave(phase))


def _crossing_error_bound(h, period=PERIOD):
    """Largest error of a midpoint crossing of bz_like_wave placed by linear interpolation
    between records h apart: h^2 / 8 max|v''| / |v'| at the crossing."""
    phase = np.linspace(-np.pi, np.pi, 200001)
    v = bz_like_wave(phase)
    w = 2 * np.pi / period
    dv = np.gradient(v, phase) * w
    d2v = np.gradient(np.gradient(v, phase), phase) * w * w
    level = 0.5 * (v.min() + v.max())
    k = np.flatnonzero((v[:-1] < level) & (v[1:] >= level))[0]
    return h * h / 8.0 * np.abs(d2v).max() / abs(dv[k])


def test_a_counter_clockwise_splay_ring_has_quarter_period_lags():
    p = firing_pattern(_ring([0.25, 0.25, 0.25]))
    assert p.period == pytest.approx(PERIOD, rel=1e-4)
    assert p.order == CCW
    assert p.lags == pytest.approx([PERIOD / 4] * 4, abs=0.02)
    assert (p.winding, p.wave, p.splay) == (1, "ccw", True)
    assert p.forward_lag == pytest.approx(PERIOD / 4, abs=0.02)
    assert p.lag_ratio == pytest.approx(1.0, abs=1e-3)
    assert p.splay_deviation < 1e-2
    # the time to fire after the neighbour fires is the upstream neighbour's lag
    assert p.latency[0] == pytest.approx(PERIOD / 4, abs=0.02)


def test_a_clockwise_splay_ring_winds_the_other_way():
    p = firing_pattern(_ring([-0.25, -0.25, -0.25]))
    assert p.lags == pytest.approx([-PERIOD / 4] * 4, abs=0.02)
    assert (p.winding, p.wave, p.splay) == (-1, "cw", True)
    assert p.forward_lag == pytest.approx(PERIOD / 4, abs=0.02)
    assert p.latency[0] == pytest.approx(PERIOD / 4, abs=0.02)


def test_an_in_phase_ring_has_no_lag_no_wave_and_no_latency():
    p = firing_pattern(_ring([0.0, 0.0, 0.0]))
    assert p.lags == pytest.approx([0.0] * 4, abs=1e-9)
    assert (p.winding, p.wave, p.splay) == (0, "none", False)
    assert p.lag_ratio == pytest.approx(0.0, abs=1e-9)
    assert p.splay_deviation == pytest.approx(1.0, abs=1e-9)
    assert p.latency[0] == pytest.approx(0.0, abs=1e-9)


def test_one_gel_leading_an_in_phase_ring():
    """Gel CCW[0] fires 2 T0 before the three others: its two neighbours fire 2 T0 after
    it, the gel opposite with them; the leader's latency is 0."""
    lead = 2.0 / PERIOD
    p = firing_pattern(_ring([lead, 0.0, 0.0]))
    assert p.lags == pytest.approx([2.0, 0.0, 0.0, -2.0], abs=0.02)
    assert p.winding == 0 and not p.splay
    # latencies 0 (leader), 2, 2 (its neighbours) and 0 (opposite: its neighbours fire with it)
    assert p.latency[0] == pytest.approx(1.0, abs=0.02)


def test_lags_that_wind_once_but_are_unequal_are_not_a_splay_state():
    """0.1, 0.4, 0.1, 0.4 periods: the four lags still add up to one period (lag times four
    equals the period by construction), but they are not equal."""
    p = firing_pattern(_ring([0.1, 0.4, 0.1]))
    assert p.winding == 1
    assert p.lag_ratio == pytest.approx(1.0, abs=1e-3)
    assert p.splay_deviation == pytest.approx(0.6, abs=1e-3)
    assert p.splay_deviation > SPLAY_TOLERANCE and not p.splay


def test_neighbours_half_a_period_apart_are_not_a_splay_state():
    """The diagonals in phase, neighbours half a period apart (on four gels, two waves round
    the ring look like this): every pair is at least a quarter period off a splay lag (more
    when the nearest partner falls on the side against the wave)."""
    p = firing_pattern(_ring([0.5, 0.5, 0.5]))
    assert np.abs(p.lags) == pytest.approx([PERIOD / 2] * 4, abs=0.02)
    assert p.splay_deviation >= 1.0 - 1e-2 and not p.splay


def test_the_ring_is_ordered_by_position_not_by_gel_number():
    """The same ccw splay wave on gels numbered in another order gives the same lags."""
    perm = np.array([3, 1, 0, 2])
    a = firing_pattern(_ring([0.25, 0.25, 0.25]))
    ds = _ring([0.25, 0.25, 0.25])
    b = firing_pattern(ds.isel(gel=perm).assign_coords(gel=np.arange(4)))
    assert ring_order(ds.isel(gel=perm)).tolist() == [int(np.flatnonzero(perm == g)[0])
                                                      for g in CCW]
    assert (b.winding, b.splay) == (a.winding, a.splay)
    assert b.lags == pytest.approx(a.lags, abs=1e-9)


def test_records_eight_t0_apart_keep_the_lag_within_the_interpolation_bound():
    """Every 16th record of a 0.5 T0 ring (8 T0 apart, as the compact copies): each firing
    moves by at most the linear interpolation bound, so each lag, and the pair's mean and
    spread, by at most twice it; the sampling shows in the spread over the firings, which
    the fine records do not have."""
    fine = firing_pattern(_ring([0.25, 0.25, 0.25]))
    coarse = firing_pattern(_ring([0.25, 0.25, 0.25]).isel(time=slice(0, None, 16)))
    bound = 2 * _crossing_error_bound(8.0)
    assert coarse.spacing == 8.0
    assert (coarse.winding, coarse.splay) == (1, True)
    assert np.max(np.abs(np.subtract(coarse.lags, fine.lags))) <= bound
    assert max(fine.lag_sds) < 1e-3 < min(coarse.lag_sds) and max(coarse.lag_sds) <= bound


def _exp_cos(kappa):
    """v = exp(kappa cos(phase - pi)) / e^kappa: its trough at phase 0 (mod 2 pi), a known
    midpoint crossing, and log v an exact cosine."""
    def wave(phase):
        return np.exp(kappa * np.cos(phase - np.pi)) * np.exp(-kappa) * 0.3
    return wave


def test_the_split_of_the_period_matches_a_signal_with_known_crossings_and_trough():
    """For v = A exp(kappa cos theta) (theta = phase - pi): firing at theta = -arccos(c), fall
    at +arccos(c), trough at theta = pi, with c = ln(cosh kappa) / kappa."""
    kappa, period = 3.0, 40.0
    c = np.log(np.cosh(kappa)) / kappa
    refractory = (np.pi + np.arccos(c)) / (2 * np.pi) * period
    excited = 2 * np.arccos(c) / (2 * np.pi) * period
    ds = _ring([0.25, 0.25, 0.25], dt=0.25, period=period, wave=_exp_cos(kappa))
    p = firing_pattern(ds)
    assert p.splay and p.period == pytest.approx(period, rel=1e-4)
    assert p.refractory[0] == pytest.approx(refractory, abs=0.02)
    assert p.excited[0] == pytest.approx(excited, abs=0.02)
    assert p.build_up[0] == pytest.approx(period - refractory, abs=0.02)
    assert p.refractory[0] + p.build_up[0] == pytest.approx(p.cycle[0], abs=1e-9)
    # the upstream neighbour fires a quarter period before the gel: the onset comes
    # R - 3 P / 4 after it
    assert p.onset_offset[0] == pytest.approx(refractory - 0.75 * period, abs=0.02)


def test_the_trough_is_the_vertex_of_log_v_whatever_the_sampling():
    t = np.arange(0.0, 40.0, 8.0)
    for t0 in (15.0, 17.3, 19.9):
        v = np.exp(0.01 * (t - t0) ** 2) * 1e-3
        assert trough_time(t, v, 0.0, 40.0) == pytest.approx(t0, abs=1e-9)
    assert np.isnan(trough_time(t, np.ones_like(t), 100.0, 200.0))


def test_pair_lags_keep_only_partners_within_half_a_period():
    """The firing at 80 has no partner within 20 T0 (the nearest, at 50, is 30 away)."""
    lags = pair_lags(np.array([0.0, 40.0, 80.0]), np.array([10.0, 50.0]), 40.0)
    assert lags.tolist() == [10.0, 10.0]


def test_a_gel_that_does_not_oscillate_gives_an_empty_pattern():
    ds = _ring([0.25, 0.25, 0.25])
    v = ds["mean_v"].values.copy()
    v[:, 2] = 0.1
    ds["mean_v"] = (("time", "gel"), v)
    p = firing_pattern(ds)
    assert np.isnan(p.period) and not p.splay and "does not oscillate" in p.note
    assert np.isnan(gel_events(ds["time"].values, v[:, 2]).period)


def test_bad_input_is_refused_naming_the_parameter():
    ds = _ring([0.25, 0.25, 0.25])
    with pytest.raises(ParameterError, match="window"):
        firing_pattern(ds, window=0.0)
    with pytest.raises(ParameterError, match="t_end"):
        firing_pattern(ds, t_end=5000.0)
    with pytest.raises(ParameterError, match="ring of at least 3"):
        firing_pattern(ds.isel(gel=[0, 1]))
    with pytest.raises(ParameterError, match="mean_v"):
        firing_pattern(ds.drop_vars("mean_v"))


def test_the_summary_over_rings_counts_the_splay_states():
    rings = [firing_pattern(_ring(lags)) for lags in
             ([0.25, 0.25, 0.25], [-0.25, -0.25, -0.25], [0.0, 0.0, 0.0])]
    s = summarise(rings)
    assert s["splay"] == (2, 3)
    mean, sd, lo, hi, n = s["forward_lag"]
    assert n == 3 and lo == pytest.approx(0.0, abs=1e-9)
    assert hi == pytest.approx(PERIOD / 4, abs=0.02)
    assert mean == pytest.approx(PERIOD / 6, abs=0.02) and sd > 0


def test_the_table_command_reads_a_folder(tmp_path, capsys):
    from experiments.tables import run
    main = lambda argv: run(["firing", *argv])  # noqa: E731 (chemotaxis table firing)
    for seed, lags in enumerate(([0.25, 0.25, 0.25], [0.0, 0.0, 0.0])):
        ds = _ring(lags, dt=4.0)
        ds.attrs["seed"] = seed
        ds.to_netcdf(tmp_path / f"ring-seed{seed:04d}.nc")
    main([str(tmp_path), "--every", "2"])
    out = capsys.readouterr().out
    assert "records every 8 T0" in out
    rows = [line for line in out.splitlines() if line.startswith(("| 0 |", "| 1 |"))]
    assert "| ccw |" in rows[0] and "| yes |" in rows[0]
    assert "| none |" in rows[1] and "| no |" in rows[1]
    with pytest.raises(ParameterError, match="offset"):
        main([str(tmp_path), "--every", "2", "--offset", "2"])


def test_the_activator_check_reads_u_at_the_troughs_of_v():
    """u the same exp-cos wave as v, 3 T0 ahead of it and half as large: u is lowest 3 T0
    before v, and at v's trough u / v = 0.5 exp(kappa (1 - cos(2 pi 3 / P)))."""
    from analysis.firing import activator_check
    kappa, period, ahead = 3.0, 40.0, 3.0
    ds = _ring([0.25, 0.25, 0.25], dt=0.25, period=period, wave=_exp_cos(kappa))
    u = 0.5 * _ring([0.25, 0.25, 0.25], dt=0.25, period=period, wave=_exp_cos(kappa))[
        "mean_v"].shift(time=-int(ahead / 0.25)).values
    ds["mean_u"] = (("time", "gel"), u)
    c = activator_check(ds.isel(time=slice(0, -int(ahead / 0.25))))
    assert c.n_cycles > 80
    assert c.u_lead[0] == pytest.approx(ahead, abs=0.02)
    expected = 0.5 * np.exp(kappa * (1.0 - np.cos(2 * np.pi * ahead / period)))
    assert c.u_over_v[0] == pytest.approx(expected, rel=1e-3)
    with pytest.raises(ParameterError, match="mean_u"):
        activator_check(ds.drop_vars("mean_u"))


def test_onset_delays_read_every_cycle_of_the_whole_run():
    """The exp-cos ring of known refractory, read in windows of 200 T0: every cycle's R is
    the analytic one, and the windows together hold nearly every cycle of the run."""
    from analysis.firing import onset_delays
    kappa, period = 3.0, 40.0
    c = np.log(np.cosh(kappa)) / kappa
    refractory = (np.pi + np.arccos(c)) / (2 * np.pi) * period
    d = onset_delays(_ring([0.25, 0.25, 0.25], dt=0.25, period=period, wave=_exp_cos(kappa)),
                     window=200.0)
    assert d.shape[1] == 4 and set(d[:, 3]) == {0.0, 1.0, 2.0, 3.0}
    assert np.abs(d[:, 0] - refractory).max() < 0.02
    assert np.abs(d[:, 1] - period).max() < 0.02
    # 6 windows of 200 T0, each holding 4 or 3 whole cycles per gel
    assert 4 * 6 * 3 <= len(d) <= 4 * 6 * 4
    with pytest.raises(ParameterError, match="window"):
        onset_delays(_ring([0.0, 0.0, 0.0]), window=-1.0)
