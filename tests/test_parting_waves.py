"""Whether a row parts where its waves meet (analysis.parting_waves), on synthetic rows of
breathing gels whose firing is set by their phase lags and whose groups are set block by
block."""

import numpy as np

from analysis.many_gels import classify_clusters
from analysis.parting_waves import meeting_positions, parting_waves, parting_waves_text
from analysis.synthetic import grouped_row

EIGHT = [list(range(8))]
PERIOD = 40.0                                  # the synthetic gels' period, T0
# fired from both ends: gel k fires (delay k) x 2.5 T0 after gel 0, the waves meeting at
# gel 4, which fires last
DELAY = np.array([0, 1, 2, 3, 4, 3, 2, 1]) * 2.5


def _waves(groups, label="seed 0"):
    ds = grouped_row(groups, lags=2 * np.pi * DELAY / PERIOD)
    return parting_waves(ds, classify_clusters(ds, label=label))


def test_the_gels_that_fire_after_both_neighbours_are_the_meetings():
    assert meeting_positions([2.5, 2.5, 2.5, 2.5, -2.5, -2.5, -2.5]) == [4]
    assert meeting_positions([1.0, -1.0, 1.0, -1.0]) == [1, 3]
    assert meeting_positions([2.0, 2.0, 2.0]) == []          # one wave, out at the end
    assert meeting_positions([-2.0, 2.0]) == []              # a pacemaker inside


def test_a_row_fired_from_both_ends_that_parts_beside_the_meeting_is_cut_at_it():
    (w,) = _waves([EIGHT, EIGHT, [[0, 1, 2, 3], [4, 5, 6, 7]]])
    assert w.t_from == 2000.0 and w.order == tuple(range(8))
    np.testing.assert_allclose(w.lags, [2.5, 2.5, 2.5, 2.5, -2.5, -2.5, -2.5], atol=0.2)
    assert w.meetings == (4,) and w.cut_bonds == (3,) and w.at_meeting == (True,)
    assert w.chance == 2 / 7                                  # bonds 3-4 and 4-5 of seven


def test_a_cut_away_from_the_meeting_is_not_at_it_and_the_text_counts_against_chance():
    (far,) = _waves([EIGHT, EIGHT, [[0, 1], [2, 3, 4, 5, 6, 7]]], "seed 1")
    assert far.cut_bonds == (1,) and far.at_meeting == (False,)
    (near,) = _waves([EIGHT, EIGHT, [[0, 1, 2, 3, 4], [5, 6, 7]]], "seed 2")
    assert near.cut_bonds == (4,) and near.at_meeting == (True,)
    text = parting_waves_text([far, near])
    assert "- seed 1, 2000 T0: gels 0-1-2-3-4-5-6-7" in text
    assert "meetings at gel 4; cut 1-2 (not)" in text
    assert "cut 4-5 (at a meeting)" in text
    assert text.endswith("- cuts at a meeting: 1 of 2; by chance 0.6 (each cut at a random "
                         "bond of its cluster)")
    whole = parting_waves_text([far, near] + _waves([EIGHT, [[0, 1, 2, 3], [4, 5, 6, 7]]]),
                               n_gels=8)
    assert whole.endswith("- of the clusters of all 8 gels: 2 of 3; by chance 0.9")
    assert parting_waves_text([]) == ""
