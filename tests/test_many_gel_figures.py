"""The figures of rows and colonies (analysis.many_gel_figures): the cluster sizes of every
replica against time, and the top views of the gels over the floor's u, read from a real
two-gel run's snapshots."""

import numpy as np
import pytest
import xarray as xr

from analysis.many_gel_figures import (has_gel_snapshots, plot_cluster_timeline, plot_top_views,
                                       snapshot_indices, timeline_arrays, top_faces)
from analysis.many_gels import classify_clusters
from gel_errors import ParameterError
from tests.test_analysis_many_gels import _colony, _merging_row


@pytest.fixture(scope="module")
def two_gel_run(tmp_path_factory):
    """Two BZ gels for 20 T0 with snapshots every 10 T0."""
    from experiments.runs.run import run_scene
    out = tmp_path_factory.mktemp("top") / "two.nc"
    run_scene("two-gels", t_end=20.0, out=out, overrides=["run.snapshot_every=10.0"])
    return out


def test_the_timeline_arrays_hold_every_replica_window_by_window():
    row = classify_clusters(_merging_row(), label="row")
    short = classify_clusters(_merging_row().sel(time=slice(0.0, 2000.0)), label="short")
    ends, largest, count = timeline_arrays([row, short])
    np.testing.assert_array_equal(ends, [1000.0, 2000.0, 3000.0, 4000.0])
    np.testing.assert_array_equal(largest[0], [1, 2, 4, 8])
    np.testing.assert_array_equal(count[0], [0, 4, 2, 1])
    # the shorter replica has no window after 2000: NaN, not a zero that would drag the mean
    np.testing.assert_array_equal(largest[1, :2], [1, 2])
    assert np.isnan(largest[1, 2:]).all() and np.isnan(count[1, 2:]).all()


def test_the_cluster_timeline_figure_draws_each_replica_and_the_mean(tmp_path):
    results = [classify_clusters(_merging_row(), label="row"),
               classify_clusters(_colony(), label="colony")]
    fig = plot_cluster_timeline(results, tmp_path / "clusters.png")
    assert (tmp_path / "clusters.png").stat().st_size > 0
    left = fig.axes[0]
    mean = left.lines[len(results)]          # after one line per replica
    # the row's largest cluster 1, 2, 4, 8 and the colony's 4, 4, 4: mean per window
    np.testing.assert_allclose(mean.get_ydata(), [2.5, 3.0, 4.0, 8.0])
    with pytest.raises(ParameterError, match="results"):
        plot_cluster_timeline([])


def test_snapshots_are_picked_first_middle_last_or_nearest_without_repeats():
    t = np.arange(0.0, 8001.0, 500.0)
    assert snapshot_indices(t) == [0, 8, 16]
    assert snapshot_indices(t, (480.0, 4100.0, 9999.0)) == [1, 8, 16]
    assert snapshot_indices([0.0, 10.0], (0.0, 1.0, 10.0)) == [0, 1]
    with pytest.raises(ParameterError, match="snapshots"):
        snapshot_indices([])


def test_top_faces_tile_each_gels_top_at_its_centroid(two_gel_run):
    snap = xr.open_dataset(two_gel_run, group="snapshots").load()
    run = xr.open_dataset(two_gel_run).load()
    assert has_gel_snapshots(two_gel_run) and has_gel_snapshots(snap)
    k = len(snap["snap_time"]) - 1
    polys, values = top_faces(snap, k)
    lattice = snap["element_centroid_lattice"].values
    per_gel = [(lat[:, 2] == lat[:, 2].max()).sum() for lat in lattice]
    assert len(polys) == sum(per_gel)
    # the values are the top elements' v, in element order
    top0 = lattice[0][:, 2] == lattice[0][:, 2].max()
    np.testing.assert_array_equal(values[:per_gel[0]], snap["element_v"].values[k, 0][top0])
    # every face is counter-clockwise from above (positive shoelace area), and each gel's
    # faces sit about its centroid at that time
    x, y = polys[..., 0], polys[..., 1]
    area = 0.5 * np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y, axis=1)
    assert (area > 0).all()
    t_snap = float(snap["snap_time"].values[k])
    centroid = run["centroid"].sel(time=t_snap).values[:, :2]
    start = 0
    for g, n in enumerate(per_gel):
        centre = polys[start:start + n].reshape(-1, 2).mean(axis=0)
        np.testing.assert_allclose(centre, centroid[g], atol=0.5)
        start += n


def test_top_views_draw_three_times_and_analyze_writes_them(two_gel_run, tmp_path):
    fig = plot_top_views(two_gel_run, tmp_path / "top.png")
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    assert titles == ["t = 0 T0", "t = 10 T0", "t = 20 T0"]
    from analysis.report import analyze
    _, written = analyze(two_gel_run, out_dir=tmp_path, echo=False)
    assert any(p.name == "two_top_views.png" for p in written)


def test_top_views_refuse_a_file_without_gel_snapshots(tmp_path):
    path = tmp_path / "plain.nc"
    _merging_row().to_netcdf(path)
    assert not has_gel_snapshots(path)
    with pytest.raises(ParameterError, match="snapshots"):
        plot_top_views(path)


def test_the_campaign_table_draws_the_colonys_clusters_with_figures(tmp_path, capsys):
    from experiments.tables import run
    folder = tmp_path / "colony"
    folder.mkdir()
    for seed in (0, 1):
        ds = _colony()
        ds.attrs["seed"] = seed
        ds.to_netcdf(folder / f"sixteen-seed{seed:04d}.nc")
    run(["campaign", str(folder), "--figures", str(tmp_path / "figures")])
    target = tmp_path / "figures" / "colony_clusters.png"
    assert f"figure: {target}" in capsys.readouterr().out
    assert target.stat().st_size > 0
