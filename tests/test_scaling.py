"""The work of a world step grows linearly with elements plus cells, never with their product.

Counted, not timed (timings scatter by 2x on shared machines): ``World.work`` holds the
items the last step visited in the gel-side parts that touch the grid or other gels,
the labelled cells of the occupancy update, the stencil cells of the exchange and the
surface items of the gel pairs the contact searched.  Three ladders, as in
:mod:`studies.bench.scaling` but small: gels in a row (touching neighbours, so the
contact search works), elements of one gel, and grid cells around one gel.
"""

import numpy as np

from experiments.scenes import apply_overrides, load_scene
from experiments.scenes.world import build_world

KEYS = ("occupancy_cells", "exchange_cells", "contact_items")


def _row_scene(n_gels, nodes=5, side=None, gap=0.3):
    width = 1.266 * (nodes - 1)  # passive equilibrium size of the gel
    pitch = width + gap
    length = side or pitch * n_gels + 12.0
    size = [length, side or 12.0 + width, max(12.0, width + 6.0)]
    _, scene, _ = load_scene("four-square")
    scene = apply_overrides(scene, [f"gel.shape=[{nodes},{nodes},{nodes}]",
                                    f"box.size=[{size[0]},{size[1]},{size[2]}]"])
    scene["gels"] = [{"position": [6.0 + width / 2 + pitch * i, size[1] / 2]}
                     for i in range(n_gels)]
    return scene


def _work(scene, steps=3):
    world, _ = build_world(scene, 0)
    for _ in range(steps):
        world.step()
    elements = sum(g.mesh.n_elements for g in world.gels)
    return dict(world.work), elements, int(np.prod(world.grid.shape)), len(world.gels)


def test_gel_side_work_is_linear_in_the_number_of_gels():
    rows = [_work(_row_scene(n)) for n in (1, 2, 4, 8)]
    for key in ("occupancy_cells", "exchange_cells"):
        per_gel = [w[key] / n for w, _, _, n in rows]
        # the gels sit at different offsets to the grid cells, so their inside-sets differ
        # by up to a layer of cells (measured: 10 %)
        assert max(per_gel) <= 1.25 * min(per_gel), (key, per_gel)
    # contact: each touching neighbour pair once, n - 1 pairs in a row of n
    contact = [w["contact_items"] for w, _, _, _ in rows]
    assert contact[0] == 0 and contact[1] > 0
    for (w, _, _, n) in rows[1:]:
        assert abs(w["contact_items"] / (n - 1) - contact[1]) <= 0.1 * contact[1]


def test_gel_side_work_does_not_grow_with_the_grid():
    rows = [_work(_row_scene(2, side=side)) for side in (24.0, 48.0, 100.0)]
    cells = [c for _, _, c, _ in rows]
    assert cells[-1] > 15 * cells[0]
    for key in KEYS:
        values = [w[key] for w, _, _, _ in rows]
        assert values == [values[0]] * len(values), (key, values)  # same gels, same work


def test_gel_side_work_grows_at_most_linearly_with_elements():
    rows = [_work(_row_scene(2, nodes=n)) for n in (4, 6, 9)]
    elements = np.array([e for _, e, _, _ in rows], dtype=float)
    assert elements[-1] / elements[0] > 15
    for key in KEYS:
        per_element = np.array([w[key] for w, _, _, _ in rows]) / elements
        # volume terms (labelled cells) stay flat per element, surface terms fall
        assert per_element[-1] <= 1.2 * per_element[0], (key, per_element)
        assert np.all(per_element > 0), (key, per_element)


def _lattice_scene(columns, rows, nodes=4, gap=0.3):
    """``columns x rows`` gels on a square lattice, neighbours ``gap`` apart (in the contact's
    core), 6 L0 to the walls; with the lattice's touching pairs (sides) and the pairs whose
    boxes come within the contact's reach (sides and diagonals)."""
    width = 1.266 * (nodes - 1)
    pitch = width + gap
    size = [12.0 + pitch * columns, 12.0 + pitch * rows, max(12.0, width + 6.0)]
    _, scene, _ = load_scene("four-square")
    scene = apply_overrides(scene, [f"gel.shape=[{nodes},{nodes},{nodes}]",
                                    f"box.size=[{size[0]},{size[1]},{size[2]}]"])
    scene["gels"] = [{"position": [6.0 + width / 2 + pitch * i, 6.0 + width / 2 + pitch * j]}
                     for j in range(rows) for i in range(columns)]
    sides = columns * (rows - 1) + rows * (columns - 1)
    return scene, sides, sides + 2 * (columns - 1) * (rows - 1)


def test_the_contact_and_the_exchange_stay_linear_from_4_to_16_gels():
    """A 2 x 2, 2 x 4 and 4 x 4 lattice of touching gels: the contact's broad phase tests
    at most the 8 neighbours' boxes per gel (a cell list: 1.5, 2.5, 4.0 tests per gel
    measured, where all pairs would be 1.5, 3.5, 7.5), its narrow phase works per pair of
    boxes within its reach (sides and diagonals) and the direct exchange per touching pair,
    and the occupancy and the exchange with the grid per gel, all flat."""
    rows = []
    for columns, lines in ((2, 2), (2, 4), (4, 4)):
        scene, sides, near = _lattice_scene(columns, lines)
        work, _, _, n = _work(scene)
        rows.append((work, n, sides, near))
    tests = [w["contact_pair_tests"] / n for w, n, _, _ in rows]
    assert max(tests) <= 4.0, tests  # 8 neighbours, each pair tested once
    assert rows[2][0]["contact_pair_tests"] <= 0.55 * 16 * 15 / 2
    for key, col in (("contact_items", 3), ("direct_exchange_scans", 2)):
        per_pair = [row[0][key] / row[col] for row in rows]
        assert min(per_pair) > 0 and max(per_pair) <= 1.1 * min(per_pair), (key, per_pair)
    for key in ("occupancy_cells", "exchange_cells"):
        per_gel = [w[key] / n for w, n, _, _ in rows]
        assert max(per_gel) <= 1.1 * min(per_gel), (key, per_gel)
