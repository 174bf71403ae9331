"""Senses of a colony's pinwheels and whether neighbours turn like gears
(analysis.pinwheel_gears): rings sharing an edge, rings bonded across, rings apart; the
binomial test of the senses; the synthetic colony of the N-gel rule's tests."""

from types import SimpleNamespace

import pytest
from scipy.stats import binomtest

from analysis.pinwheel_gears import gears_text, neighbour_pairs, senses


def _ring(gels, sense):
    return SimpleNamespace(gels=tuple(gels), verdict=SimpleNamespace(chirality=sense))


def _replica(label, rings, bonds, counted=None):
    """A stand-in of analysis.many_gels.ManyGelResult with what the module reads."""
    return SimpleNamespace(label=label, pinwheel_rings=rings,
                           pinwheels=rings if counted is None else counted,
                           end=SimpleNamespace(bonds=[(i, j, 1.0) for i, j in bonds]))


# a 4 x 4 block, gel = 4 row + column: rings A (0-1-5-4) and B (1-2-6-5) share the edge 1-5;
# C (8-9-13-12) sits below A, bonded to it by 4-8 (5-9 would bond it to B too);
# D (10-11-15-14) touches none
A, B = _ring((0, 1, 5, 4), "ccw"), _ring((1, 2, 6, 5), "cw")
C, D = _ring((8, 9, 13, 12), "ccw"), _ring((10, 11, 15, 14), "cw")


def test_rings_sharing_gels_or_bonded_across_are_neighbours_and_others_are_not():
    r = _replica("seed 0", [A, B, C, D], bonds=[(4, 8), (0, 1)], counted=[A, C, D])
    pairs = neighbour_pairs(r)
    assert [(p.a, p.b, p.how, p.turn) for p in pairs] == [
        (A.gels, B.gels, "shared", "opposite"), (A.gels, C.gels, "bonded", "same")]
    # senses count the rings the replica's count counts (sharing no gel): A, C and D
    assert senses([r]) == {"ccw": 2, "cw": 1}


def test_the_text_gives_the_senses_test_and_the_pairs_by_kind():
    r0 = _replica("seed 0", [A, B, C, D], bonds=[(4, 8)], counted=[A, C, D])
    r1 = _replica("seed 1", [A, C], bonds=[(5, 9)])
    text = gears_text([r0, r1])
    p = binomtest(4, 5, 0.5).pvalue
    assert text.splitlines()[0].endswith(f"4 ccw, 1 cw; two-sided binomial p = {p:.3g} "
                                         "against even odds")
    assert "- seed 0: 0-1-5-4 (ccw) and 1-2-6-5 (cw), shared: opposite" in text
    assert "- seed 1: 0-1-5-4 (ccw) and 8-9-13-12 (ccw), bonded: same" in text
    assert "- shared: 1 of 1 opposite" in text and "- bonded: 0 of 2 opposite" in text
    assert text.splitlines()[-1] == "- all: 1 of 3 opposite, 2 the same"


def test_without_neighbouring_pinwheels_the_text_says_so():
    assert gears_text([_replica("seed 2", [A, D], bonds=[])]).splitlines()[-1] == (
        "- no two pinwheels of a replica are neighbours")
    assert gears_text([]).splitlines()[0] == (
        "senses of the pinwheels (rings sharing no gel, all replicas): 0 ccw, 0 cw")


def test_the_synthetic_colonys_two_pinwheels_sit_in_separate_clusters():
    from analysis.many_gels import classify_clusters
    from tests.test_analysis_many_gels import _colony
    r = classify_clusters(_colony(), label="colony")
    assert senses([r]) == {"ccw": 1, "cw": 1} and neighbour_pairs(r) == []
