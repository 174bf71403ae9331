"""The multi-gel world: approach, mirror and square symmetry, no overlap, seeds."""

import numpy as np
import pytest

from chemotaxis.contact import Contact
from chemotaxis.contact.geometry import check_no_overlap
from chemotaxis.world import World
from gels import Gel, GelParams, box_mesh
from gels.bz import BZChemistry
from gels.equilibrium import equilibrium_stretch
from solution_field import SolutionGrid

PARAMS = GelParams()
STRETCH = equilibrium_stretch(PARAMS)
SHAPE = (5, 5, 5)


def _mirror_index(mesh):
    lat = mesh.element_lattice
    ex = mesh.shape[0] - 2
    index = {tuple(l): i for i, l in enumerate(lat)}
    return np.array([index[(ex - l[0], l[1], l[2])] for l in lat])


def _gel_at(x, y, deviates=None, noise=0.05, shape=SHAPE):
    mesh = box_mesh(shape)
    gel = Gel(mesh, PARAMS, BZChemistry(initial_noise=deviates, noise=noise), stretch=STRETCH)
    pos = gel.node_positions
    centre = 0.5 * (pos.min(axis=0) + pos.max(axis=0))
    gel.node_positions = np.ascontiguousarray(pos - np.array([centre[0] - x, centre[1] - y, 0.0]))
    gel.update_geometry()
    return gel


@pytest.mark.slow
def test_two_gels_approach_each_other_as_mirror_images():
    box = (30.0, 16.0, 10.0)
    mesh = box_mesh(SHAPE)
    dev0 = np.random.default_rng(1).uniform(-1, 1, (2, mesh.n_elements))
    dev1 = dev0[:, _mirror_index(mesh)]  # the mirror image of gel 0's noise
    gels = [_gel_at(box[0] / 2 - 6, box[1] / 2, dev0), _gel_at(box[0] / 2 + 6, box[1] / 2, dev1)]
    world = World(gels, SolutionGrid((30, 16, 10), 1.0), Contact(box=box), dt=0.02)
    d0 = gels[1].centroid[0] - gels[0].centroid[0]
    world.run(100.0)
    c0, c1 = gels[0].centroid, gels[1].centroid
    moved = (d0 - (c1[0] - c0[0])) / 2
    # measured: each gel moves 6.5e-3 towards the other in 100 T0 (slow, as expected)
    assert moved > 2e-3
    # mirror images: the mismatch (measured 1e-7) is far below the displacement; it
    # comes from round-off amplified by the relaxation oscillation, not from a bias
    assert abs(c0[0] - (box[0] - c1[0])) < 1e-3 * moved
    assert abs(c0[1] - c1[1]) < 1e-2 * moved + 1e-6


@pytest.mark.slow
def test_four_gels_without_noise_keep_the_square_symmetry():
    box = (32.0, 32.0, 10.0)
    gels = [_gel_at(x, y, noise=0.0) for x, y in ((9, 9), (23, 9), (9, 23), (23, 23))]
    world = World(gels, SolutionGrid((32, 32, 10), 1.0), Contact(box=box), dt=0.02)
    world.run(60.0)
    c = np.array([g.centroid for g in gels])
    centre = np.array([box[0] / 2, box[1] / 2])
    rel = c[:, :2] - centre
    moved = np.linalg.norm([7.0, 7.0]) - np.linalg.norm(rel[0])
    # the half-turn maps the mesh onto itself: gels 0 and 3 agree to round-off
    # (measured 1e-14 over 3000 steps; 1e-10 leaves room for its growth)
    np.testing.assert_allclose(rel[3], -rel[0], atol=1e-10)
    # a mirror does not: each surface quad is split into triangles along one diagonal
    # (occupancy) and a mirror swaps the diagonals, so gels 1 and 2 agree with gel 0
    # to a fraction of the displacement (measured 5e-7 for 1.7e-2: 3e-5)
    tol = 1e-3 * moved
    np.testing.assert_allclose(rel[1], [-rel[0, 0], rel[0, 1]], atol=tol)
    np.testing.assert_allclose(rel[2], [rel[0, 0], -rel[0, 1]], atol=tol)
    u = [g.chemistry.U.sum() for g in gels]
    assert abs(u[3] - u[0]) < 1e-10 * u[0]  # half-turn: round-off
    assert np.ptp(u) < 1e-4 * np.mean(u)  # mirrors: the diagonal split again
    assert moved > 1e-3  # they drew in towards the centre


def test_gels_started_in_contact_never_overlap_and_stay_in_the_box():
    box = (24.0, 14.0, 9.0)
    # 5 x 5 x 5 nodes at equilibrium are 5.06 wide: centres 5.4 apart leave a 0.34 gap
    gels = [_gel_at(9.3, 7.0), _gel_at(14.7, 7.0)]
    world = World(gels, SolutionGrid((24, 14, 9), 1.0), Contact(box=box), dt=0.02)
    for _ in range(1500):  # world.step() checks overlap and the box at every step
        world.step()
    pos = [g.node_positions for g in gels]
    check_no_overlap(pos, [s.triangles for s in world.slots], box)
    gap = pos[1][:, 0].min() - pos[0][:, 0].max()
    assert gap > -0.5  # surfaces may interleave within the cutoff, never cross
    assert world.contact.last_gel_pairs >= 0
    # the labels and the grid mask, updated cell by cell, agree with a fresh occupancy
    labels = world.labels.copy()
    np.testing.assert_array_equal(world.grid.active.reshape(-1) == 0, labels >= 0)
    assert world.grid.n_occupied == int((labels >= 0).sum())
    fresh = World(gels, SolutionGrid((24, 14, 9), 1.0), Contact(box=box), dt=0.02)
    np.testing.assert_array_equal(fresh.labels, labels)


def test_one_gel_world_builds_no_contact_search():
    world = World([_gel_at(8, 8)], SolutionGrid((16, 16, 8), 1.0),
                  Contact(box=(16.0, 16.0, 8.0)), dt=0.02)
    assert world.contact is None


def test_a_world_stepped_after_invalidate_state_matches_one_that_never_kept_it():
    box = (20.0, 14.0, 9.0)
    worlds = []
    for keep in (True, False):
        rng = np.random.default_rng(4)  # the same seeded noise in both worlds
        gels = [_gel_at(x, 7.0, rng.uniform(-1, 1, (2, 64))) for x in (7.0, 13.0)]
        world = World(gels, SolutionGrid((20, 14, 9), 1.0), Contact(box=box), dt=0.02)
        for _ in range(30):
            if not keep:
                world.invalidate_state()  # recompute the state at every step
            world.step()
        worlds.append(world)
    for a, b in zip(worlds[0].gels, worlds[1].gels):
        np.testing.assert_array_equal(a.node_positions, b.node_positions)
        np.testing.assert_array_equal(a.chemistry.U, b.chemistry.U)
    np.testing.assert_array_equal(worlds[0].grid.u, worlds[1].grid.u)
