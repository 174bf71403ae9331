"""Clusters of breathing gels, bonded over windows: synthetic rows and rings with known bonds."""

import numpy as np
import pytest

from analysis.breathing import bond_labels, clusters_over_time, pinwheels_per_run, window_clusters
from analysis.synthetic import run_dataset
from gel_errors import ParameterError


def _row(bonds_by_window, t_end=1500.0, duty=0.3, period=40.0, n=8):
    """Eight gels in a row; in window k (500 T0 each) the pairs in ``bonds_by_window[k]``
    touch (gap 0.5) for ``duty`` of each period, all others stay 3 L0 apart."""
    t = np.arange(0.0, t_end, 1.0)
    xy = np.stack([np.tile(16.0 * np.arange(n), (t.size, 1)), np.full((t.size, n), 15.0)], axis=-1)
    gap = np.full((t.size, n, n), 3.0)
    closed = (t % period) < duty * period
    for k, pairs in enumerate(bonds_by_window):
        rows = closed & (t >= 500.0 * k) & (t < 500.0 * (k + 1))
        for i, j in pairs:
            gap[rows, i, j] = gap[rows, j, i] = 0.5
    gap[:, np.arange(n), np.arange(n)] = np.nan
    return run_dataset(t, xy, surface_gap=gap)


PAIRS = [(0, 1), (2, 3), (5, 6)]
THREES = [(0, 1), (1, 2), (4, 5), (5, 6)]
CHAIN = [(i, i + 1) for i in range(7)]


def test_pairs_then_threes_then_one_cluster_window_by_window():
    ds = _row([PAIRS, THREES, CHAIN])
    ends, counts, largest = window_clusters(ds)
    np.testing.assert_array_equal(ends, [500.0, 1000.0, 1500.0])
    np.testing.assert_array_equal(counts, [3, 2, 1])
    np.testing.assert_array_equal(largest, [2, 3, 8])
    labels = bond_labels(ds)
    assert labels.sel(time=100.0).values.tolist() == [0, 0, 1, 1, 2, 3, 3, 4]
    text = clusters_over_time([ds], ["row"])
    lines = text.splitlines()
    assert lines[1].split()[1:] == ["500", "1000", "1500"]
    assert lines[2].split() == ["row", "3/2", "2/3", "1/8"]
    assert lines[3].split()[2:] == ["3.00", "2.00", "1.00"]


def test_a_pair_touching_too_rarely_is_not_bonded():
    # touching for 5 % of each cycle, under the 10 % rule, then for 30 %
    rare = _row([PAIRS], t_end=500.0, duty=0.05)
    assert window_clusters(rare)[1].tolist() == [0]
    assert window_clusters(_row([PAIRS], t_end=500.0, duty=0.3))[1].tolist() == [3]


def test_a_window_cut_short_by_the_end_is_left_out_and_gaps_are_required():
    ds = _row([PAIRS, CHAIN], t_end=800.0)
    ends, counts, _ = window_clusters(ds)
    assert ends.tolist() == [500.0] and counts.tolist() == [3]
    with pytest.raises(ParameterError, match="surface_gap"):
        bond_labels(ds.drop_vars("surface_gap"))
    with pytest.raises(ParameterError, match="window"):
        bond_labels(ds, window=0.0)


def test_pinwheels_per_run_counts_turning_bonded_rings():
    from tests.test_analysis_ring import CCW_LAGS, EDGES, _gaps, _ring
    turning = _ring(14.0, 12.0, -2e-4, CCW_LAGS)
    turning = turning.assign(surface_gap=(("time", "gel", "gel_other"), _gaps(turning.time.values, EDGES)))
    still = _ring(14.0, 12.0, 0.0, CCW_LAGS)
    still = still.assign(surface_gap=(("time", "gel", "gel_other"), _gaps(still.time.values, EDGES)))
    apart = _ring(14.0, 12.0, -2e-4, CCW_LAGS)
    apart = apart.assign(surface_gap=(("time", "gel", "gel_other"), _gaps(apart.time.values, [])))
    text = pinwheels_per_run([turning, still, apart], ["turning", "still", "apart"])
    lines = text.splitlines()
    assert "clusters >= 3: 1  turning: 1  omega: -2.00e-04" in lines[1]
    assert "clusters >= 3: 1  turning: 0" in lines[2]
    assert "clusters >= 3: 0  turning: 0" in lines[3]
    assert "mean 0.33 over 3 run(s); runs with n pinwheels: 0 in 2, 1 in 1" in lines[4]


def test_analyze_adds_the_breathing_clusters_for_runs_of_more_than_four_gels(tmp_path):
    from analysis.report import analyze
    _row([PAIRS, CHAIN]).to_netcdf(tmp_path / "row.nc")
    text, _ = analyze(tmp_path, figures=False, echo=False)
    assert "breathing clusters" in text and "pinwheels per run: mean" in text
    assert "ring outcomes" not in text


def test_the_record_at_t_end_joins_the_last_whole_window():
    # records 0..1000 inclusive: the one at t = 1000 (gels apart at that instant) must not
    # make a window of its own, or the clusters at the end would come from one record
    t = np.arange(0.0, 1000.5, 1.0)
    ds = _row([PAIRS, PAIRS], t_end=1000.0)
    gap = np.concatenate([ds.surface_gap.values, np.full((1, 8, 8), 3.0)])
    xy = np.concatenate([ds.centroid.values[:, :, :2], ds.centroid.values[-1:, :, :2]])
    full = run_dataset(t, xy, surface_gap=gap)
    labels = bond_labels(full)
    assert labels.values[-1].tolist() == [0, 0, 1, 1, 2, 3, 3, 4]
    ends, counts, _ = window_clusters(full)
    assert ends.tolist() == [500.0, 1000.0] and counts.tolist() == [3, 3]
