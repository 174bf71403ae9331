"""The ring state in sliding windows, on synthetic rings that start turning half way through."""

import numpy as np

from analysis.ring_timeline import settled_since, timeline, timeline_table
from tests.test_analysis_ring import CCW_LAGS, EDGES, _gaps, _ring


def _with_gaps(ds, pairs):
    return ds.assign(surface_gap=(("time", "gel", "gel_other"), _gaps(ds.time.values, pairs)))


def test_a_touching_ring_that_starts_turning_reads_still_then_pinwheel():
    ends, states = timeline(_with_gaps(_ring(14.0, 12.0, -2e-4, CCW_LAGS, t_end=5000.0), EDGES))
    np.testing.assert_array_equal(ends, [2000.0, 3000.0, 4000.0, 5000.0])
    # turning from t = 2500 on: [1000, 3000] turns for its last 500 T0 only
    assert states == ["S", "S", "P", "P"]
    apart = timeline(_with_gaps(_ring(14.0, 12.0, -2e-4, CCW_LAGS, t_end=5000.0), []))[1]
    assert apart[0] == "." and apart[2:] == ["r", "r"]


def test_settled_since_is_the_start_of_the_final_run_of_states():
    ends = np.array([2000.0, 3000.0, 4000.0, 5000.0])
    assert settled_since(ends, ["S", "S", "P", "P"]) == 2000.0
    assert settled_since(ends, ["P", "P", "P", "P"]) == 0.0
    assert settled_since(ends, ["P", "S", "P", "S"]) == 3000.0


def test_the_table_counts_each_state_per_window():
    turning = _with_gaps(_ring(14.0, 12.0, -2e-4, CCW_LAGS, t_end=5000.0), EDGES)
    still = _with_gaps(_ring(14.0, 12.0, 0.0, CCW_LAGS, t_end=5000.0), EDGES)
    lines = timeline_table([turning, still], ["turning", "still"]).splitlines()
    assert lines[3].split()[2:] == ["S", "S", "S", "S", "S", "0"]
    assert lines[2].split()[-2:] == ["P", "2000"]
    counts = {line.split()[2]: line.split()[3:] for line in lines[4:]}
    assert counts["P"][2:] == ["1", "1"] and counts["S"] == ["2", "2", "1", "1"]


def test_final_statistics_count_the_last_window():
    from analysis.ring_timeline import final_statistics
    turning = _with_gaps(_ring(14.0, 12.0, -2e-4, CCW_LAGS, t_end=5000.0), EDGES)
    still = _with_gaps(_ring(14.0, 12.0, 0.0, CCW_LAGS, t_end=5000.0), EDGES)
    apart = _with_gaps(_ring(14.0, 12.0, 0.0, CCW_LAGS, t_end=5000.0), [])
    lines = final_statistics([turning, still, apart]).splitlines()
    counts = {line.split()[1]: int(line.split()[-4]) for line in lines[1:5]}
    assert counts == {"P": 1, "S": 1, "r": 0, ".": 1}
    assert "ccw 0, cw 1" in lines[5]
    assert "against the rotation: 1 of 1" in lines[6]
    assert "frequency P / S" in lines[7] and "1 and 1" in lines[7]
