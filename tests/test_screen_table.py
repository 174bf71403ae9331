"""The screen's regime-map table: the closed-assembly rule and the gathering speed."""

import numpy as np
import xarray as xr

from analysis.screen_table import closed_assembly, replica_row


def _square(close_fraction, shrink_rate=-1e-3, n=401):
    """Four gels on a square whose side shrinks at ``shrink_rate`` (L0/T0); every pair's
    surface gap is 0.2 in the first ``close_fraction`` of the records and 2.0 after."""
    t = np.linspace(0.0, 4000.0, n)
    half = 9.0 + shrink_rate * t / 2.0
    corners = np.array([[-1, -1], [1, -1], [-1, 1], [1, 1]], dtype=float)
    c = np.zeros((n, 4, 3))
    c[:, :, :2] = 26.0 + corners[None] * half[:, None, None]
    gap = np.full((n, 4, 4), 2.0)
    gap[: int(close_fraction * n)] = 0.2
    for g in range(4):
        gap[:, g, g] = np.nan
    ds = xr.Dataset({"centroid": (("time", "gel", "axis"), c),
                     "surface_gap": (("time", "gel", "gel_other"), gap),
                     "orientation": (("time", "gel"), np.zeros((n, 4))),
                     "mean_v": (("time", "gel"), np.sin(0.15 * t)[:, None] * np.ones(4))},
                    coords={"time": t, "gel": np.arange(4), "axis": ["x", "y", "z"],
                            "gel_other": np.arange(4)},
                    attrs={"wall_time_s": 400.0})
    return ds


def test_a_closed_assembly_needs_every_pair_close_in_half_the_last_window():
    # the last window is 2000-4000 T0, the second half of the records
    assert closed_assembly(_square(1.0), 2000.0)
    assert closed_assembly(_square(0.8), 2000.0)      # 60 % of the last window close
    assert not closed_assembly(_square(0.7), 2000.0)  # 40 %
    assert not closed_assembly(_square(0.0), 2000.0)


def test_the_gathering_speed_is_the_slope_of_the_mean_distance_to_the_centre():
    row = replica_row(_square(1.0, shrink_rate=-1e-3), 2000.0)
    # each gel sits half * sqrt(2) from the centre, half shrinking at rate / 2
    expected = -1e-3 / 2.0 * np.sqrt(2.0)
    assert abs(row["speed_all"] - expected) < 1e-9
    assert abs(row["speed_early"] - expected) < 1e-9
    assert row["R0"] > row["R_end"]
    assert row["wall_per_1000"] == 100.0


def test_the_table_carries_the_breathing_rule_beside_the_closed_assembly():
    from analysis.screen_table import table
    still = replica_row(_square(1.0, shrink_rate=0.0), 2000.0)
    assert still["rule"] == "S" and still["cycle_touch"] == 1.0
    assert abs(still["worst_approach"] - 0.2) < 1e-9
    apart = replica_row(_square(0.7, shrink_rate=0.0), 2000.0)   # gaps 2.0 after t = 2800
    assert apart["rule"] == "n" and apart["cycle_touch"] == 0.0
    row = table([("point", [still, apart])], 2000.0).splitlines()[2]
    assert "| 1 | Sn | 1.00 0.00 | 0.20 2.00 |" in row
