"""Occupancy labels of the world: the compiled update against its numpy reference."""

import numpy as np

from chemotaxis.world.labels import relabel, relabel_reference
from chemotaxis.occupancy import cells_inside_surface, cells_inside_surfaces
from gels import box_mesh
from gels.mesh import surface_triangles
from solution_field import SolutionGrid
from tests.conftest import distorted_positions


def _sets(rng, n_cells, n_gels):
    """Per-gel cell sets drawn from a small range, so that gels share cells."""
    return [np.unique(rng.integers(0, n_cells, rng.integers(0, 40))).astype(np.int64)
            for _ in range(n_gels)]


def _stack(sets):
    start = np.concatenate([[0], np.cumsum([s.size for s in sets])]).astype(np.int64)
    return np.concatenate(sets).astype(np.int64), start


def test_relabel_matches_the_numpy_reference_on_random_overlapping_sets():
    rng = np.random.default_rng(0)
    n_cells, n_gels = 120, 4
    labels = -np.ones(n_cells, dtype=np.int64)
    old_sets = [np.zeros(0, dtype=np.int64)] * n_gels
    for _ in range(30):
        new_sets = _sets(rng, n_cells, n_gels)
        ref_labels = labels.copy()
        ref_cov, ref_unc = relabel_reference(ref_labels, old_sets, new_sets)
        old, old_start = _stack(old_sets)
        new, new_start = _stack(new_sets)
        covered = np.empty(new.size, dtype=np.bool_)
        uncovered = np.empty(old.size, dtype=np.bool_)
        n_cov, n_unc = relabel(labels, old, old_start, new, new_start, covered, uncovered)
        np.testing.assert_array_equal(labels, ref_labels)
        for g in range(n_gels):
            a, b = new_start[g], new_start[g + 1]
            c, d = old_start[g], old_start[g + 1]
            np.testing.assert_array_equal(new[a:b][covered[a:b]], ref_cov[g])
            np.testing.assert_array_equal(old[c:d][uncovered[c:d]], ref_unc[g])
            assert n_cov[g] == ref_cov[g].size and n_unc[g] == ref_unc[g].size
        old_sets = new_sets


def test_mark_cells_gives_the_mask_set_occupancy_gives():
    rng = np.random.default_rng(1)
    shape = (6, 5, 4)
    grid, ref = SolutionGrid(shape, 1.0), SolutionGrid(shape, 1.0)
    occupied = np.zeros(grid.active.size, dtype=bool)
    for _ in range(20):
        now = occupied.copy()
        now[rng.integers(0, now.size, 10)] = True
        now[rng.integers(0, now.size, 10)] = False
        became = np.flatnonzero(now & ~occupied)
        freed = np.flatnonzero(~now & occupied)
        grid.mark_cells(np.concatenate([became, became[:3]]), freed)  # repeats count once
        ref.set_occupancy(now.reshape(shape))
        np.testing.assert_array_equal(grid.active, ref.active)
        assert grid.n_occupied == ref.n_occupied
        occupied = now


def test_cells_inside_surfaces_stacks_the_single_gel_results():
    mesh = box_mesh((5, 4, 3))
    tri = surface_triangles(mesh)
    shape, h = (30, 20, 8), 0.8
    parts = [np.ascontiguousarray(distorted_positions(mesh, 0.2, seed=s) * 1.2 + o)
             for s, o in enumerate(([2.0, 2.0, 0.5], [9.0, 3.0, 0.3], [16.0, 6.0, 0.4],
                                    [60.0, 60.0, 0.0]))]  # the last one outside the grid
    node_start = np.array([0, 60, 120, 180, 240], dtype=np.int64)
    tris = np.concatenate([tri] * 4).astype(np.int64)
    tri_start = np.arange(5, dtype=np.int64) * tri.shape[0]
    cells, start = cells_inside_surfaces(np.concatenate(parts), node_start, tris, tri_start,
                                         h, *shape)
    for g, pos in enumerate(parts):
        np.testing.assert_array_equal(cells[start[g]:start[g + 1]],
                                      cells_inside_surface(pos, tri, h, *shape))
    assert start[3] > 100 and start[4] == start[3]
