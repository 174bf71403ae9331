"""Where a cluster parts (analysis.cluster_partings), on synthetic rows of breathing gels
whose groups are set block by block: a row of eight that parts inside, one that loses an
end gel, clusters that only merge, a pair that parts."""

from analysis.cluster_partings import partings, partings_text
from analysis.many_gels import classify_clusters
from analysis.synthetic import grouped_row

ALONE = [[g] for g in range(8)]
EIGHT = [list(range(8))]
FOURS = [[0, 1, 2, 3], [4, 5, 6, 7]]


def _partings(groups, label="seed 0"):
    return partings(classify_clusters(grouped_row(groups), label=label))


def test_a_row_of_eight_that_parts_inside_is_cut_at_one_inner_bond():
    (p,) = _partings([ALONE, EIGHT, [[0, 1, 2, 3, 4], [5, 6, 7]]])
    assert (p.t_from, p.t_to) == (2000.0, 3000.0)
    assert p.gels == tuple(range(8)) and p.pieces == (5, 3)
    assert p.cut == ((4, 5),) and p.at_end == (False,)
    assert p.gap_before == () or all(g != g for g in p.gap_before)   # no dataset: no gap


def test_an_end_gel_that_leaves_is_cut_at_the_end_and_a_piece_of_one():
    (p,) = _partings([EIGHT, [list(range(7)), [7]]])
    assert p.pieces == (7, 1) and p.cut == ((6, 7),) and p.at_end == (True,)


def test_a_row_that_parts_in_three_has_two_cuts_and_its_pieces_part_again_later():
    ps = _partings([EIGHT, [[0, 1, 2], [3, 4, 5], [6, 7]], [[0], [1, 2], [3, 4, 5], [6, 7]]])
    assert [(p.t_from, p.pieces, p.cut) for p in ps] == [
        (1000.0, (3, 3, 2), ((2, 3), (5, 6))),
        (2000.0, (2, 1), ((0, 1),))]
    assert ps[1].at_end == (True,)


def test_clusters_that_only_merge_and_pairs_that_part_are_no_parting():
    assert _partings([ALONE, FOURS, EIGHT, EIGHT]) == []
    assert _partings([[[0, 1]] + [[g] for g in range(2, 8)], ALONE]) == []


def test_the_text_counts_end_and_inner_cuts_and_the_clusters_of_all_gels_apart():
    ps = (_partings([ALONE, EIGHT, FOURS], "seed 1")
          + _partings([EIGHT, [list(range(7)), [7]]], "seed 2")
          + _partings([FOURS, [[0, 1], [2, 3], [4, 5, 6, 7]]], "seed 3"))
    text = partings_text(ps, n_gels=8)
    assert "- seed 1: 2000 -> 3000 T0, 8 into 4+4, cut 3-4 (inner)" in text
    assert "- seed 2: 1000 -> 2000 T0, 8 into 7+1, cut 6-7 (end)" in text
    assert "- seed 3: 1000 -> 2000 T0, 4 into 2+2, cut 1-2 (inner)" in text
    assert "- 3 parting(s), 3 cut bond(s): 1 at an end, 2 inner; 1 piece(s) of one gel" in text
    assert "- of the clusters of all 8 gels: 2 parting(s), 2 cut bond(s): 1 at an end" in text
    assert partings_text([]).endswith("- no cluster parts")


def test_the_campaign_table_of_a_row_says_where_it_parts(tmp_path, capsys):
    from experiments.tables import run
    folder = tmp_path / "row"
    folder.mkdir()
    ds = grouped_row([ALONE, EIGHT, [[0, 1, 2, 3, 4, 5], [6, 7]]])
    ds.attrs["seed"] = 4
    ds.to_netcdf(folder / "eight-seed0004.nc")
    run(["campaign", str(folder)])
    out = capsys.readouterr().out
    # touching at 10.9 L0 centre to centre (half-widths 5 (1 + 0.08 cos)): median gap 0.9;
    # then gel 5 at 62 + 2.5 x 10.9 and gel 6 at 134 - 10.9 / 2, 39.3 apart: gap 29.3
    assert "- seed 4: 2000 -> 3000 T0, 8 into 6+2, cut 5-6 (inner, gap 0.9 -> 29.3 L0)" in out
    assert ("- of the clusters of all 8 gels: 1 parting(s), 1 cut bond(s): 0 at an end, 1 "
            "inner; 0 piece(s) of one gel; the cut bonds' median gap 0.9 L0 before") in out
