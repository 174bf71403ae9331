"""Wilson intervals, outcome tables and their text rendering."""

import math

import numpy as np
import pytest

from gel_errors import ParameterError
from analysis import ReplicaOutcome, format_table, outcome_table, wilson_interval


def test_wilson_interval_matches_the_known_value_for_four_of_eight():
    low, high = wilson_interval(4, 8)
    # reference (0.2152, 0.7848) is quoted to 4 decimals
    assert (low, high) == pytest.approx((0.2152, 0.7848), abs=5e-5)


def test_wilson_interval_stays_inside_zero_one_at_the_extremes():
    low, high = wilson_interval(0, 8)
    assert low == 0.0 and high == pytest.approx(0.3244, abs=5e-5)   # 4-decimal reference
    low, high = wilson_interval(8, 8)
    assert high == 1.0 and low == pytest.approx(0.6756, abs=5e-5)
    assert all(math.isnan(x) for x in wilson_interval(0, 0))


def test_wilson_interval_rejects_more_successes_than_trials():
    with pytest.raises(ParameterError, match="successes"):
        wilson_interval(9, 8)


def outcome(name, chir="none", freq=float("nan")):
    return ReplicaOutcome(outcome=name, n_gels=4, cluster_sizes=[4], chirality=chir,
                          frequency=freq, frequency_hz=freq / 10.0)


def sample_outcomes():
    return [outcome("pinwheel", "ccw", 0.06), outcome("pinwheel", "ccw", 0.062),
            outcome("pinwheel", "cw", 0.061), outcome("non_rotating_assembly", freq=0.05),
            outcome("non_rotating_assembly", freq=0.051), outcome("clusters", freq=0.048),
            outcome("not_assembled"), outcome("pinwheel", "cw", 0.059)]


def test_outcome_table_counts_fractions_and_chirality_split():
    table = outcome_table(sample_outcomes())
    assert table["count"].values.tolist() == [4, 2, 1, 1]
    assert table["fraction"].sel(outcome="pinwheel").item() == 0.5
    assert table["ci_low"].sel(outcome="pinwheel").item() == pytest.approx(0.2152, abs=5e-5)
    assert table["chirality_count"].values.tolist() == [2, 2]
    assert table["frequency_mean"].sel(outcome="pinwheel").item() == pytest.approx(0.0605)
    assert table.attrs["frequency_ratio_pinwheel_to_non_rotating"] == pytest.approx(0.0605 / 0.0505)


def test_format_table_names_every_outcome_and_replica():
    outcomes = sample_outcomes()
    for k, o in enumerate(outcomes):
        o.label = f"run{k}"
    text = format_table(outcome_table(outcomes), outcomes)
    for word in ["pinwheel", "non_rotating_assembly", "clusters", "not_assembled", "run7",
                 "Wilson 95 %", "chirality"]:
        assert word in text


def test_unknown_outcome_is_refused():
    with pytest.raises(ParameterError, match="outcomes"):
        outcome_table(["spiral"])


def test_ratio_of_means_interval_holds_the_true_ratio_and_narrows_with_samples():
    from analysis.statistics import ratio_of_means_interval
    rng = np.random.default_rng(3)
    widths = []
    for n in (8, 128):
        a = 0.06 + 0.003 * rng.standard_normal(n)
        b = 0.03 + 0.003 * rng.standard_normal(n)
        ratio, lo, hi = ratio_of_means_interval(a, b)
        assert lo < 2.0 < hi and lo < ratio < hi
        widths.append(hi - lo)
    assert widths[1] < 0.5 * widths[0]
    # the same table twice: the resampling is seeded
    assert ratio_of_means_interval(a, b) == ratio_of_means_interval(a, b)
    ratio, lo, hi = ratio_of_means_interval([0.05], [0.025, 0.03])
    assert ratio == pytest.approx(0.05 / 0.0275) and np.isnan(lo) and np.isnan(hi)
