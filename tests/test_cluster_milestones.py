"""The stages of a gathering row (analysis.cluster_milestones) on synthetic rows of breathing
gels whose groups are set block by block: pairs then fours then one row, a row that
jumps to fours, a row with a gel left alone."""

import math

import pytest

from analysis.cluster_milestones import milestones, milestones_markdown
from analysis.many_gels import classify_clusters
from analysis.synthetic import grouped_row


ALONE = [[g] for g in range(8)]
PAIRS = [[0, 1], [2, 3], [4, 5], [6, 7]]
FOURS = [[0, 1, 2, 3], [4, 5, 6, 7]]
EIGHT = [list(range(8))]


def _stages(ds, label="row"):
    return milestones(ds, classify_clusters(ds, label=label))


def test_pairs_then_fours_then_one_row_pass_every_stage_at_its_window():
    ds = grouped_row([ALONE, PAIRS, FOURS, EIGHT])
    m = _stages(ds)
    # the pairs are gathered from t = 1000: the first record after it touches
    assert m.first_touch == pytest.approx(1000.0)
    assert (m.first_pair, m.small_clusters, m.all_in_clusters, m.one_cluster) == (
        2000.0, 2000.0, 2000.0, 4000.0)
    assert m.kept and m.held == (1, 1)


def test_a_row_that_gathers_and_parts_again_holds_one_cluster_in_some_windows_only():
    m = _stages(grouped_row([ALONE, EIGHT, FOURS, EIGHT, FOURS]))
    assert m.one_cluster == 2000.0 and not m.kept and m.held == (2, 4)


def test_a_row_that_jumps_to_fours_has_no_stage_of_two_or_three():
    m = _stages(grouped_row([ALONE, ALONE, FOURS, FOURS]))
    assert m.first_pair == 3000.0 and m.all_in_clusters == 3000.0
    assert math.isnan(m.small_clusters) and math.isnan(m.one_cluster) and not m.kept


def test_a_gel_left_alone_keeps_the_row_from_all_in_clusters_and_one_cluster():
    few = [[0, 1], [2, 3]] + [[g] for g in range(4, 8)]      # two pairs: half the gels
    one_short = [list(range(7)), [7]]
    m = _stages(grouped_row([ALONE, few, one_short, one_short]))
    assert m.first_pair == 2000.0 and m.small_clusters == 2000.0
    assert math.isnan(m.all_in_clusters) and math.isnan(m.one_cluster)
    # a single pair is less than half the gels: not the stage of small clusters
    lone_pair = _stages(grouped_row([ALONE, [[0, 1]] + [[g] for g in range(2, 8)]]))
    assert lone_pair.first_pair == 2000.0 and math.isnan(lone_pair.small_clusters)


def test_a_row_that_never_touches_has_no_stage_and_prints_dashes():
    m = _stages(grouped_row([ALONE, ALONE]), label="seed 9")
    assert all(math.isnan(x) for x in (m.first_touch, m.first_pair, m.one_cluster))
    text = milestones_markdown([m, _stages(grouped_row([ALONE, PAIRS, FOURS, EIGHT]), "seed 1")])
    lines = text.splitlines()
    assert lines[2] == "| seed 9 | - | - | - | - | - | False | - |"
    assert lines[-2] == "| median (min-max) | 1000 (1000-1000) | 2000 (2000-2000) | " \
        "2000 (2000-2000) | 2000 (2000-2000) | 4000 (4000-4000) |  |  |"
    assert lines[-1].endswith("| 1 of 2 | 1 of 2 | 1 of 2 | 1 of 2 | 1 of 2 | 1 of 2 | 1 of 1 |")
