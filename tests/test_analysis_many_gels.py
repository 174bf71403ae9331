"""The N-gel rule (analysis.many_gels) on synthetic rows and colonies of breathing square
gels: clusters that merge, a colony of two turning and two still rings, a block of 16
turning rigidly, a ring that drifts apart; the ring geometry on its own; analyze and the
campaign table on rows and colonies."""

from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from analysis.assembly import classify_assembly
from analysis.many_gels import (box_centre, classify_clusters, clusters_text, disjoint_rings,
                                histogram_text, neighbour_pairs, rings_of_four, window_clusters)
from analysis.synthetic import breathing_gels, square_gaps, square_layout
from gel_errors import ParameterError

PERIOD = 40.0
DT = 2.0
#: centre to centre of gathered gels: half-width 5 breathing by +-8 %, so a side's gap
#: swings between 0.1 and 1.7 L0 (in phase) or 0.33 and 1.47 L0 (a quarter cycle apart)
SIDE = 10.9
#: corners of a square (as tests/test_analysis_assembly.py); counter-clockwise: 0, 1, 3, 2
CORNERS = np.array([[-1.0, -1.0], [1.0, -1.0], [-1.0, 1.0], [1.0, 1.0]])
CCW_LAGS = np.array([0.0, 0.5, 1.5, 1.0]) * np.pi     # the wave circles counter-clockwise
CW_LAGS = np.array([0.0, 1.5, 0.5, 1.0]) * np.pi      # and clockwise


def _times(t_end):
    return np.arange(0.0, t_end + 0.5 * DT, DT)


def _turn(points, centre, angle):
    """``points`` (gel, 2) turned by ``angle`` (time,) about ``centre``: (time, gel, 2)."""
    offset = np.asarray(points, dtype=float) - centre
    c, s = np.cos(angle)[:, None], np.sin(angle)[:, None]
    return np.stack([c * offset[:, 0] - s * offset[:, 1], s * offset[:, 0] + c * offset[:, 1]],
                    axis=-1) + np.asarray(centre, dtype=float)


# ----------------------------------------------------------------------------- a row

ROW_Y = 17.0
ROW_BOX = (160.0, 34.0)                       # the eight-row-n8 box: centre (80, 17)
START = 17.0 + 18.0 * np.arange(8)            # 18 L0 apart, 17 L0 from the walls


def _merging_row():
    """Eight gels 18 L0 apart until t = 1000; then pairs, from 2000 fours, from 3000 one
    row of eight centred at x = 70 (10 L0 off the box centre), each group gathered
    about the mean of its gels' starting places."""
    t = _times(4000.0)
    x = np.empty((t.size, 8))
    offsets = {2: np.array([-0.5, 0.5]), 4: np.arange(4) - 1.5, 8: np.arange(8) - 3.5}
    for k, size in enumerate((1, 2, 4, 8)):
        rows = np.ones(t.size, dtype=bool) if k == 0 else t > 1000.0 * k
        for g0 in range(0, 8, size):
            gels = np.arange(g0, g0 + size)
            middle = 70.0 if size == 8 else START[gels].mean()
            x[rows, g0:g0 + size] = (START[gels] if size == 1 else middle + SIDE * offsets[size])
    xy = np.stack([x, np.full_like(x, ROW_Y)], axis=-1)
    return breathing_gels(t, xy, box=ROW_BOX)


def test_a_row_merges_from_pairs_to_fours_to_one_cluster_window_by_window():
    r = classify_clusters(_merging_row(), label="row")
    assert [w.t_end for w in r.windows] == [1000.0, 2000.0, 3000.0, 4000.0]
    assert [w.sizes for w in r.windows] == [[1] * 8, [2, 2, 2, 2], [4, 4], [8]]
    assert [w.size_text() for w in r.windows] == ["-", "2+2+2+2", "4+4", "8"]
    assert r.box_centre == (80.0, 17.0)
    # each cluster's distance from the box centre: pairs about 26, 62, 98, 134; fours
    # about 44 and 116; the row at 70
    np.testing.assert_allclose([c.distance for c in r.windows[1].clusters], [54, 18, 18, 54],
                               atol=1e-9)
    np.testing.assert_allclose([c.distance for c in r.windows[2].clusters], [36, 36], atol=1e-9)
    # the window's first record (t = 3000) still has the fours about x = 80: the mean
    # over its 501 records is 10 * 500 / 501 L0 off the centre
    assert r.windows[3].clusters[0].distance == pytest.approx(10.0 * 500 / 501, abs=1e-9)
    assert r.windows[2].clusters[1].gels == [4, 5, 6, 7]
    # only neighbours bond, in every cycle (25 cycles of the gels' own 40 T0)
    end = r.end
    assert end.n_cycles == 25 and end.period == pytest.approx(PERIOD, rel=1e-6)
    assert [(i, j) for i, j, _ in end.bonds] == [(g, g + 1) for g in range(7)]
    assert all(f == 1.0 for _, _, f in end.bonds)
    assert end.rings == [] and r.rings == [] and r.n_pinwheels == 0
    assert not r.settled and r.before.sizes == [4, 4]


def test_a_sliding_window_sees_a_merge_once_it_holds_80_percent_of_the_cycles():
    r = classify_clusters(_merging_row(), step=500.0)
    by_end = {w.t_end: w.size_text() for w in r.windows}
    # the window ending at 1500 holds the pairs in only half of its cycles
    assert by_end == {1000.0: "-", 1500.0: "-", 2000.0: "2+2+2+2", 2500.0: "2+2+2+2",
                      3000.0: "4+4", 3500.0: "4+4", 4000.0: "8"}


# ----------------------------------------------------------------------------- a colony

COLONY_BOX = (88.0, 88.0)                     # the 18 L0 colony box: centre (44, 44)
SQUARES = np.array([[26.0, 26.0], [62.0, 26.0], [26.0, 62.0], [62.0, 62.0]])


def _colony(turns=(0.7, -0.6, 0.0, 0.0), lags=(CW_LAGS, CCW_LAGS, CCW_LAGS, np.zeros(4)),
            t_end=3000.0):
    """Four squares of four gels (gels 4k..4k+3 about SQUARES[k]), 36 L0 apart; square k
    turns steadily by ``turns[k]`` rad per 2000 T0 with its waves ``lags[k]``."""
    t = _times(t_end)
    xy, angles = [], []
    for centre, total in zip(SQUARES, turns):
        angle = total * t / 2000.0
        xy.append(_turn(centre + 0.5 * SIDE * CORNERS, centre, angle))
        angles.append(np.repeat(angle[:, None], 4, axis=1))
    return breathing_gels(t, np.concatenate(xy, axis=1), lags=np.concatenate(lags),
                          orientation=np.concatenate(angles, axis=1), box=COLONY_BOX)


def test_a_colony_with_two_turning_rings_and_two_still_ones():
    r = classify_clusters(_colony(), label="colony")
    end = r.end
    assert end.sizes == [4, 4, 4, 4]
    np.testing.assert_allclose([c.distance for c in end.clusters], 18.0 * np.sqrt(2), atol=1e-9)
    # the in-phase square (gels 12-15) bonds its diagonals too (corners 0.14 L0 apart at
    # the closest); the neighbour pairs leave one ring of it all the same
    assert {(i, j) for i, j, _ in end.bonds if i >= 12} == {
        (12, 13), (12, 14), (12, 15), (13, 14), (13, 15), (14, 15)}
    assert [ring.gels for ring in r.rings] == [(0, 1, 3, 2), (4, 5, 7, 6), (8, 9, 11, 10),
                                              (12, 13, 15, 14)]
    a, b, c, d = r.rings
    assert not any(ring.relative for ring in r.rings)   # each ring is its whole cluster
    assert a.cls == "pinwheel" and a.verdict.chirality == "ccw"
    assert a.verdict.turn == pytest.approx(0.7, rel=1e-3)
    assert a.verdict.wave == "cw" and a.verdict.wave_opposite_rotation is True
    assert b.cls == "pinwheel" and b.verdict.chirality == "cw"
    assert b.verdict.turn == pytest.approx(-0.6, rel=1e-3)
    assert b.verdict.wave == "ccw" and b.verdict.wave_opposite_rotation is True
    assert c.cls == "still" and c.verdict.wave == "ccw"
    assert d.cls == "still" and d.verdict.wave == "synchronous"
    assert all(ring.verdict.cycle_touch == 1.0 for ring in r.rings)
    assert r.n_pinwheels == 2 and r.settled
    text = clusters_text([r])
    assert "n-gel colony: 2 pinwheel(s); rings 2 pinwheel, 2 still, 0 other" in text
    assert "n-gel replicas with n pinwheels: 0: 0, 1: 0, 2: 1, 3: 0, 4: 0" in text
    assert "n-gel colony ring 0-1-3-2 in 4: pinwheel turn +0.700 own +0.700" in text


def _rigid_block(total=-0.6, t_end=3000.0, offset=(5.0, -3.0)):
    """Sixteen gels packed 4 x 4 about (44, 44) + offset, turning as one body by ``total``
    rad per 2000 T0, each at its own small phase lag (so diagonals bond too)."""
    t = _times(t_end)
    centre = np.array([44.0, 44.0]) + np.asarray(offset)
    angle = total * t / 2000.0
    lags = np.random.default_rng(1).uniform(0.0, 0.6, 16)
    return breathing_gels(t, _turn(square_layout(4, SIDE, centre), centre, angle), lags=lags,
                          orientation=np.repeat(angle[:, None], 16, axis=1), box=COLONY_BOX)


def test_a_block_of_16_turning_rigidly_is_one_body_not_nine_pinwheels():
    ds = _rigid_block()
    r = classify_clusters(ds, label="block")
    block = r.end.clusters[0]
    assert r.end.sizes == [16] and r.settled
    assert block.distance == pytest.approx(np.hypot(5.0, 3.0), abs=1e-9)
    assert block.body_turn == pytest.approx(-0.6, rel=1e-6) and block.same_sign == 8
    # 24 sides and 18 diagonals bond; the rings are the nine unit squares
    assert len(r.end.bonds) == 42
    assert len(r.rings) == 9 and (0, 1, 5, 4) in [x.gels for x in r.rings]
    for ring in r.rings:
        assert ring.relative and ring.ring_turn == pytest.approx(-0.6, rel=1e-6)
        assert ring.body_turn == pytest.approx(-0.6, rel=1e-6)
        assert abs(ring.verdict.turn) < 1e-6 and ring.cls == "still"
    assert r.n_pinwheels == 0 and r.pinwheel_rings == []
    # judged on its own turn, the same ring would pass for a pinwheel
    alone = classify_assembly(ds.isel(gel=[0, 1, 5, 4], gel_other=[0, 1, 5, 4]),
                              pairs=[(0, 1), (1, 2), (2, 3), (0, 3)])
    assert alone.cls == "pinwheel" and alone.chirality == "cw"


def test_a_ring_turning_inside_a_still_frame_is_a_pinwheel_against_the_body():
    # the inner 2 x 2 of a packed 4 x 4 block turns by 0.7 rad per 2000 T0, the outer
    # twelve hold still: the body turns by a quarter of it (4 of its 16 gels), and the
    # inner ring by the other three quarters relative to it
    t = _times(3000.0)
    centre = np.array([44.0, 44.0])
    pos = square_layout(4, SIDE, centre)
    inner = [5, 6, 9, 10]
    angle = 0.7 * t / 2000.0
    xy = np.repeat(pos[None], t.size, axis=0)
    xy[:, inner] = _turn(pos[inner], centre, angle)
    orientation = np.zeros((t.size, 16))
    orientation[:, inner] = angle[:, None]
    lags = np.random.default_rng(2).uniform(0.0, 0.6, 16)
    r = classify_clusters(breathing_gels(t, xy, lags=lags, orientation=orientation,
                                         box=COLONY_BOX))
    assert r.end.sizes == [16]
    assert r.end.clusters[0].body_turn == pytest.approx(0.175, rel=1e-6)
    ring = next(x for x in r.rings if x.gels == (5, 6, 10, 9))
    assert ring.relative and ring.ring_turn == pytest.approx(0.7, rel=1e-6)
    assert ring.verdict.turn == pytest.approx(0.525, rel=1e-6)
    assert ring.cls == "pinwheel" and ring.verdict.chirality == "ccw"
    assert [x.gels for x in r.pinwheels] == [(5, 6, 10, 9)]


def test_a_still_block_is_still_and_so_are_its_rings():
    r = classify_clusters(_rigid_block(total=0.0))
    assert abs(r.end.clusters[0].body_turn) < 1e-9
    assert [x.cls for x in r.rings] == ["still"] * 9


# ----------------------------------------------------------------------------- apart

def _drifting_ring(t_end=3000.0):
    """One square turning ccw by 0.35 rad per 1000 T0, its sides at SIDE until t = 2000,
    then opening by 0.004 L0 per T0: the closest gap of a cycle, 0.33 L0, passes 1 L0 at
    about t = 2167."""
    t = _times(t_end)
    angle = 0.35 * t / 1000.0
    side = SIDE + 0.004 * np.clip(t - 2000.0, 0.0, None)
    corners = 0.5 * side[:, None, None] * CORNERS[None, :, :]
    c, s = np.cos(angle)[:, None], np.sin(angle)[:, None]
    xy = np.stack([c * corners[..., 0] - s * corners[..., 1],
                   s * corners[..., 0] + c * corners[..., 1]], axis=-1) + 44.0
    return breathing_gels(t, xy, lags=CW_LAGS, orientation=np.repeat(angle[:, None], 4, axis=1),
                          box=COLONY_BOX)


def test_a_ring_that_drifts_apart_is_a_pinwheel_until_its_bonds_fail():
    ds = _drifting_ring()
    r = classify_clusters(ds, step=250.0)
    sizes = {w.t_end: w.sizes for w in r.windows}
    rings = {w.t_end: len(w.rings) for w in r.windows}
    # a window ending at e bonds while the pair touched in >= 20 of its 25 cycles:
    # (2167 - (e - 1000)) / 40 >= 20, so up to e of about 2367
    for e in (1000.0, 1500.0, 2000.0, 2250.0):
        assert sizes[e] == [4] and rings[e] == 1
    for e in (2500.0, 2750.0, 3000.0):
        assert sizes[e] == [1, 1, 1, 1] and rings[e] == 0
    assert r.rings == [] and r.n_pinwheels == 0 and not r.settled
    # cut while it still holds: a ccw pinwheel, at the box centre
    cut = classify_clusters(ds.sel(time=slice(None, 2250.0)))
    assert cut.n_pinwheels == 1 and cut.rings[0].verdict.chirality == "ccw"
    assert cut.end.clusters[0].distance == pytest.approx(0.0, abs=1e-6)


# ----------------------------------------------------------------------------- geometry

def _lattice(nx, ny):
    return np.array([[i, j] for j in range(ny) for i in range(nx)], dtype=float)


def _king(xy):
    """Every pair at most sqrt 2 apart bonded: a packed block's sides and diagonals."""
    d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    return (d > 0) & (d < 1.5)


def test_neighbours_are_the_sides_of_a_square_not_its_diagonals():
    xy = CORNERS
    nb = neighbour_pairs(xy)
    assert {(i, j) for i in range(4) for j in range(i + 1, 4) if nb[i, j]} == {
        (0, 1), (0, 2), (1, 3), (2, 3)}
    # the three sides of a near-equilateral triangle are all neighbour pairs
    tri = np.array([[0.0, 0.0], [1.0, 0.0], [0.52, 0.86]])
    assert neighbour_pairs(tri).sum() == 6
    with pytest.raises(ParameterError, match="lune"):
        neighbour_pairs(xy, lune=0.0)


def test_rings_are_chordless_four_cycles_of_bonded_neighbours():
    square = CORNERS
    full = ~np.eye(4, dtype=bool)                            # sides and diagonals bonded
    assert rings_of_four(full, square) == []                 # K4 has chords
    assert rings_of_four(full & neighbour_pairs(square), square) == [(0, 1, 3, 2)]
    # a rhombus of two equilateral triangles: its short diagonal is a neighbour pair
    rhombus = np.array([[0.0, 0.0], [1.0, 0.0], [1.5, 0.866], [0.5, 0.866]])
    assert rings_of_four(full & neighbour_pairs(rhombus), rhombus) == []
    # a packed 3 x 3 block: four unit squares, not the diamond around the centre gel, not
    # the parallelograms of a side and a diagonal
    xy = _lattice(3, 3)
    assert rings_of_four(_king(xy) & neighbour_pairs(xy), xy) == [
        (0, 1, 4, 3), (1, 2, 5, 4), (3, 4, 7, 6), (4, 5, 8, 7)]
    xy = _lattice(4, 4)
    assert len(rings_of_four(_king(xy) & neighbour_pairs(xy), xy)) == 9
    # a row has no ring
    xy = _lattice(8, 1)
    assert rings_of_four(_king(xy) & neighbour_pairs(xy), xy) == []


def test_overlapping_pinwheels_count_as_the_most_that_share_no_gel():
    xy = _lattice(4, 4)
    rings = rings_of_four(_king(xy) & neighbour_pairs(xy), xy)
    best = disjoint_rings(rings)
    assert len(best) == 4 and len(set().union(*map(set, best))) == 16
    assert len(disjoint_rings([(0, 1, 5, 4), (1, 2, 6, 5)])) == 1   # sharing a side
    assert len(disjoint_rings(rings_of_four(_king(_lattice(3, 3)) & neighbour_pairs(
        _lattice(3, 3)), _lattice(3, 3)))) == 1                     # all share the centre
    assert disjoint_rings([]) == []
    assert histogram_text([0, 2, 2, 3, 4]) == "0: 1, 1: 0, 2: 2, 3: 1, 4: 1"
    assert histogram_text([6]) == "0: 0, 1: 0, 2: 0, 3: 0, 4: 0, 5: 0, 6: 1"


def test_square_gaps_are_exact_for_squares_of_one_orientation():
    # two squares of half-width 5 side by side, 0.5 L0 apart, then turned together by 30
    # degrees: the same gap; diagonal neighbours of a packed square meet corner to corner
    centroid = np.array([[[0.0, 0.0], [10.5, 0.0], [10.5, 10.5]]])
    gaps = square_gaps(centroid, 5.0)
    assert gaps[0, 0, 1] == pytest.approx(0.5) and gaps[0, 0, 2] == pytest.approx(0.5 * np.sqrt(2))
    a = np.pi / 6
    turned = centroid @ np.array([[np.cos(a), np.sin(a)], [-np.sin(a), np.cos(a)]])
    np.testing.assert_allclose(square_gaps(turned, 5.0, np.full((1, 3), a))[0], gaps[0])


def test_the_box_centre_comes_from_the_grid_the_scene_or_the_caller():
    ds = _rigid_block(t_end=1200.0)
    assert box_centre(ds) == (44.0, 44.0)                   # grid_shape "(88, 88, 20)"
    del ds.attrs["grid_shape"]
    assert box_centre(ds) is None
    ds.attrs["scene_toml"] = '[box]\nsize = [160.0, 34.0, 22.0]\nh = 1.0\n'
    assert box_centre(ds) == (80.0, 17.0)
    ds.attrs["scene_overrides"] = "box.size=[181.0,34.0,22.0] run.t_end=4000.0"
    assert box_centre(ds) == (90.5, 17.0)
    assert box_centre(ds, (10, 20)) == (10.0, 20.0)
    for bad in ((1.0,), "middle", (np.nan, 1.0)):
        with pytest.raises(ParameterError, match="box_centre"):
            box_centre(ds, bad)
    del ds.attrs["scene_toml"], ds.attrs["scene_overrides"]
    r = classify_clusters(ds)
    assert r.box_centre is None and np.isnan(r.end.clusters[0].distance)
    assert classify_clusters(ds, centre=(44.0, 44.0)).end.clusters[0].distance == pytest.approx(
        np.hypot(5.0, 3.0))


def test_bad_input_is_refused_naming_the_parameter():
    ds = _drifting_ring(t_end=1200.0)
    with pytest.raises(ParameterError, match="step"):
        classify_clusters(ds, step=0.0)
    with pytest.raises(ParameterError, match="assembled_fraction"):
        classify_clusters(ds, assembled_fraction=1.5)
    with pytest.raises(ParameterError, match="surface_gap"):
        classify_clusters(ds.drop_vars("surface_gap"))
    with pytest.raises(ParameterError, match="pairs"):
        classify_assembly(ds, pairs=[(0, 4)])
    with pytest.raises(ParameterError, match="turn_reference"):
        classify_assembly(ds, turn_reference=np.zeros(ds.sizes["time"]))


def test_without_oscillation_no_pair_bonds():
    ds = _drifting_ring(t_end=1200.0)
    ds["mean_v"] = ds["mean_v"] * 0.0 + 0.17
    w = window_clusters(ds)
    assert w.sizes == [1, 1, 1, 1] and "no gel oscillates" in w.note


# ----------------------------------------------------------------------------- commands

def test_analyze_prints_the_cluster_timeline_and_rings_for_rows_and_colonies(tmp_path):
    from analysis.report import analyze
    _merging_row().to_netcdf(tmp_path / "row.nc")
    text, _ = analyze(tmp_path / "row.nc", figures=False, echo=False)
    lines = text.splitlines()
    assert "n-gel rule of issue 38 (analysis.many_gels)" in text
    assert any(line.split() == ["n-gel", "row", "-", "2+2+2+2", "4+4", "8"] for line in lines)
    assert any(line.split() == ["n-gel", "row", "-", "54.0", "36.0", "10.0"] for line in lines)
    assert "n-gel row: 8@10.0 [0,1,2,3,4,5,6,7]" in text
    colony = tmp_path / "colony"
    colony.mkdir()
    _colony().to_netcdf(colony / "colony.nc")
    text, _ = analyze(colony, figures=False, echo=False)
    assert "n-gel colony ring 4-5-7-6 in 4: pinwheel turn -0.600" in text
    assert "n-gel colony: 2 pinwheel(s)" in text


def test_analyze_leaves_four_gel_runs_to_the_four_gel_rule(tmp_path):
    from analysis.report import analyze
    _drifting_ring(t_end=1500.0).to_netcdf(tmp_path / "square.nc")
    text, _ = analyze(tmp_path, figures=False, echo=False)
    assert "assembly square" in text and "n-gel " not in text


def test_the_campaign_table_reads_a_folder_of_colonies(tmp_path, capsys):
    from experiments.tables import run
    main = lambda argv: run(["campaign", *argv])  # noqa: E731 (chemotaxis table campaign)
    folder = tmp_path / "colony"
    folder.mkdir()
    for seed, ds in ((0, _colony()), (1, _rigid_block())):
        ds.attrs["seed"] = seed
        ds.to_netcdf(folder / f"sixteen-seed{seed:04d}.nc")
    main([str(folder)])
    out = capsys.readouterr().out
    assert "## colony: 2 replica(s) of 16 gels, up to 3000 T0" in out
    assert "| seed 0 | 4+4+4+4 | 4+4+4+4 | True | 4 | 25.5 |" in out
    assert "| seed 1 | 16 | 16 | True | 16 | 5.8 | -0.600 | 9 | 0 / 9 / 0 | 0 |" in out
    assert "**pinwheel**, turn +0.700 rad" in out
    assert "relative to the body (own -0.600, body -0.600)" in out
    assert "- replicas with n pinwheels: 0: 1, 1: 0, 2: 1, 3: 0, 4: 0" in out
    assert "settled (the same cluster partition at the end and 1000 T0 before): 2 of 2" in out
    assert "old: ring state" not in out
    # the senses of the two pinwheels (seed 0's, in clusters of their own: not neighbours)
    assert "all replicas): 1 ccw, 1 cw; two-sided binomial p = 1 against even odds" in out
    assert "- no two pinwheels of a replica are neighbours" in out


ROW_SCREEN = Path(__file__).resolve().parents[1] / "results" / "many-gels" / "eight-row-random-phase"


@pytest.mark.skipif(not ROW_SCREEN.exists(), reason="the 6^3 row ensemble is not kept")
def test_the_kept_6_cubed_row_holds_one_bonded_pair_by_4000_T0():
    # results/many-gels: the 6^3 row reaches only its first pairs; by the cycle rule a
    # single pair (seed 2, gels 4-5) holds in the last window
    with xr.open_dataset(ROW_SCREEN / "eight-row-seed0002.nc") as ds:
        r = classify_clusters(ds.load())
    assert r.box_centre == (70.0, 15.0)
    assert r.end.size_text() == "2" and r.end.clusters[0].gels == [4, 5]
    assert [w.size_text() for w in r.windows[:3]] == ["-", "-", "-"]
