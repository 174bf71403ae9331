"""The contact's neighbour list and its broad phase (chemotaxis.contact.neighbour_list).

The list keeps, for every surface node near another gel, the triangles that could come
within the contact's reach while no node moves more than the skin; evaluated there, it
gives the full search's forces to the bit.  Checked over random moves within the skin
(with and without the adhesive well, walls and ceiling), against the full search and to
round-off against the brute-force numpy reference, and with a move beyond the skin that
the validity test refuses and a rebuild serves (while the stale list would miss pairs).
"""

import numpy as np
import pytest

import gels
from chemotaxis.contact.geometry import gel_boxes, near_gel_pairs, surface_nodes
from chemotaxis.contact.kernels import contact_forces
from chemotaxis.contact.neighbour_list import (DEFAULT_SKIN, build_list, ensure_list, list_forces,
                                     list_valid)
from chemotaxis.reference import near_pairs_reference, reference_forces
from gels.mesh import surface_triangles

STRETCH = 1.266
MESH = gels.box_mesh((4, 4, 4))
TRIS = surface_triangles(MESH)
SURF = surface_nodes(TRIS)
WIDTH = 3 * STRETCH
BOX = (12.0, 12.0, 8.0)


def _offsets(counts):
    return np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)


def _scene(seed, noise=0.15):
    """Four distorted 4^3 gels in a 2 x 2 square 0 to 0.4 apart, one against a wall."""
    rng = np.random.default_rng(seed)
    step = WIDTH + 2 * noise
    gaps = rng.uniform(0.0, 0.4, 3)
    origins = [(0.3, 3.0, 0.0), (0.3 + step + gaps[0], 3.0, 0.0),
               (0.3, 3.0 + step + gaps[1], 0.0), (0.3 + step + gaps[2], 3.0 + step + gaps[1], 0.2)]
    pos = [MESH.reference_positions * STRETCH + np.array(o) + rng.uniform(-noise, noise,
                                                                          MESH.reference_positions.shape)
           for o in origins]
    n = len(pos)
    return dict(positions=np.ascontiguousarray(np.concatenate(pos)),
                node_start=_offsets([p.shape[0] for p in pos]),
                triangles=np.ascontiguousarray(np.concatenate([TRIS] * n)),
                triangle_start=_offsets([TRIS.shape[0]] * n),
                surface=np.ascontiguousarray(np.concatenate([SURF] * n)),
                surface_start=_offsets([SURF.size] * n)), rng


def _full(s, positions, depth, width, walls=True, ceiling=True):
    out, stats = np.zeros_like(positions), np.zeros(3)
    n_gel, work = contact_forces(positions, s["node_start"], s["triangles"], s["triangle_start"],
                                 s["surface"], s["surface_start"], 0.5, 0.015, walls, ceiling,
                                 np.zeros(3), np.array(BOX), out, stats, depth, width)
    return out, stats, n_gel, work


def _listed(s, nl, positions, depth, width, core=True):
    out, stats = np.zeros_like(positions), np.zeros(3)
    core_out = np.zeros_like(positions) if core else np.zeros((0, 3))
    assign = np.empty(nl[3].shape[0], dtype=np.int64)
    n_gel, work = list_forces(positions, nl, s["node_start"], s["triangles"],
                              s["triangle_start"], s["surface"], s["surface_start"], 0.5, 0.015,
                              depth, width, np.array(BOX), out, core_out, assign, stats)
    return out, stats, n_gel, work, core_out, assign


def _build(s, positions, depth, width, walls=True, ceiling=True, skin=DEFAULT_SKIN):
    reach = 0.5 + width if depth > 0 else 0.5
    return build_list(positions, s["node_start"], s["triangles"], s["triangle_start"],
                      s["surface"], s["surface_start"], reach, 0.5, skin, walls, ceiling,
                      np.array(BOX))


def _move_within(rng, positions, skin):
    """Every node moved by a random vector of length up to ``skin`` (some exactly ``skin``)."""
    d = rng.normal(size=positions.shape)
    d /= np.linalg.norm(d, axis=1)[:, None]
    length = skin * np.where(rng.random(positions.shape[0]) < 0.2, 1.0,
                             rng.random(positions.shape[0]))
    return np.ascontiguousarray(positions + d * length[:, None] * (1 - 1e-12))


@pytest.mark.parametrize("depth, width", [(0.0, 1.0), (1e-4, 1.0), (2e-3, 0.8)])
def test_the_list_gives_the_full_search_to_the_bit_over_moves_within_the_skin(depth, width):
    for seed in range(6):
        s, rng = _scene(seed)
        nl = _build(s, s["positions"], depth, width)
        for trial in range(8):
            moved = _move_within(rng, s["positions"], DEFAULT_SKIN)
            assert list_valid(moved, nl, DEFAULT_SKIN, s["surface"], s["surface_start"],
                              s["node_start"])
            full, fstats, n_full, w_full = _full(s, moved, depth, width)
            got, stats, n_got, w_got, core, assign = _listed(s, nl, moved, depth, width)
            assert got.tobytes() == full.tobytes(), (seed, trial)
            assert stats.tobytes() == fstats.tobytes() and (n_got, w_got) == (n_full, w_full)
            # the core's share alone is the full search without the well, to the bit
            plain, _, _, _ = _full(s, moved, 0.0, 1.0)
            assert core.tobytes() == plain.tobytes()
            assert (assign >= 0).sum() >= n_full  # the core, and the pairs about to enter it


def test_the_list_matches_the_brute_force_reference_to_round_off():
    for seed in range(3):
        s, rng = _scene(seed)
        nl = _build(s, s["positions"], 2e-3, 0.8)
        moved = _move_within(rng, s["positions"], DEFAULT_SKIN)
        got, stats, n_gel, _, _, _ = _listed(s, nl, moved, 2e-3, 0.8)
        ns = s["node_start"]
        per_gel = [moved[ns[g]:ns[g + 1]] for g in range(4)]
        ref, n_ref, e_ref = reference_forces(per_gel, [TRIS] * 4, [SURF] * 4, BOX, 0.5, 0.015,
                                             True, True, 2e-3, 0.8)
        np.testing.assert_allclose(got, np.concatenate(ref), rtol=0, atol=1e-12)
        assert stats[0] == n_ref and stats[1] == pytest.approx(e_ref, rel=1e-12)


def test_a_move_beyond_the_skin_forces_a_rebuild_that_finds_every_pair_again():
    """Gel 1 slides into gel 0 by more than twice the skin: the stale list misses the new
    pairs (the comparison can fail), the validity test refuses it, and the rebuilt list
    gives the full search's forces."""
    s, _ = _scene(0)
    pos = s["positions"].copy()
    ns = s["node_start"]
    pos[ns[1]:ns[2], 0] += 1.5  # move gel 1 away, then build the list there
    nl = _build(s, pos, 0.0, 1.0)
    moved = pos.copy()
    moved[ns[1]:ns[2], 0] -= 1.5  # back into contact: 1.5 > 2 skin
    assert not list_valid(moved, nl, DEFAULT_SKIN, s["surface"], s["surface_start"], ns)
    full, fstats, _, _ = _full(s, moved, 0.0, 1.0)
    stale, _, _, _, _, _ = _listed(s, nl, moved, 0.0, 1.0)
    assert stale.tobytes() != full.tobytes()
    fresh, rebuilt = ensure_list(moved, nl, ns, s["triangles"], s["triangle_start"], s["surface"],
                                 s["surface_start"], 0.5, 0.5, DEFAULT_SKIN, True, True,
                                 np.array(BOX))
    assert rebuilt
    got, stats, _, _, _, _ = _listed(s, fresh, moved, 0.0, 1.0)
    assert got.tobytes() == full.tobytes() and stats.tobytes() == fstats.tobytes()
    same, again = ensure_list(moved, fresh, ns, s["triangles"], s["triangle_start"],
                              s["surface"], s["surface_start"], 0.5, 0.5, DEFAULT_SKIN, True,
                              True, np.array(BOX))
    assert not again and np.shares_memory(same[3], fresh[3])


def test_a_non_finite_node_invalidates_the_list():
    s, _ = _scene(1)
    nl = _build(s, s["positions"], 0.0, 1.0)
    bad = s["positions"].copy()
    bad[s["node_start"][2] + s["surface"][0], 1] = np.nan
    assert not list_valid(bad, nl, DEFAULT_SKIN, s["surface"], s["surface_start"],
                          s["node_start"])


def test_the_walls_alone_and_without_walls():
    for walls, ceiling in ((False, False), (True, False), (False, True)):
        s, rng = _scene(3)
        nl = _build(s, s["positions"], 1e-4, 1.0, walls, ceiling)
        moved = _move_within(rng, s["positions"], DEFAULT_SKIN)
        full, fstats, _, _ = _full(s, moved, 1e-4, 1.0, walls, ceiling)
        got, stats, _, _, _, _ = _listed(s, nl, moved, 1e-4, 1.0)
        assert got.tobytes() == full.tobytes() and stats.tobytes() == fstats.tobytes()


# -- the broad phase ---------------------------------------------------------------------


def test_the_cell_list_finds_the_pairs_all_pairs_find_in_their_order():
    rng = np.random.default_rng(5)
    for trial in range(40):
        n = int(rng.integers(1, 40))
        centres = rng.uniform(0, rng.uniform(5, 80), (n, 3)) * np.array([1, 1, 0.1])
        half = rng.uniform(0.2, 4.0, (n, 3))
        boxes = np.concatenate([centres - half, centres + half], axis=1)
        if trial % 5 == 0 and n > 2:
            boxes[rng.integers(n)] = np.nan
        margin = float(rng.uniform(0, 2))
        pairs, tests = near_gel_pairs(boxes, margin)
        want = near_pairs_reference(boxes, margin)
        assert pairs.shape == want.shape and (pairs == want).all(), trial
        assert tests <= n * (n - 1) // 2


def test_the_cell_list_tests_a_number_of_boxes_linear_in_the_gels_of_a_lattice():
    """Gels of side 10 on a square lattice 14 apart: each tests its few neighbours, where
    all pairs would test n (n - 1) / 2 (quadratic)."""
    per_gel = []
    for k in (2, 4, 8, 16):
        ij = np.array([(i, j) for i in range(k) for j in range(k)], dtype=float)
        centres = np.concatenate([14.0 * ij, np.full((k * k, 1), 5.0)], axis=1)
        boxes = np.concatenate([centres - 5.0, centres + 5.0], axis=1)
        pairs, tests = near_gel_pairs(boxes, 1.0)
        assert pairs.shape[0] == 0
        per_gel.append(tests / (k * k))
    assert max(per_gel) <= 4.0 and per_gel[-1] <= 1.25 * per_gel[-2]


def test_gel_boxes_are_the_nodes_extent():
    s, _ = _scene(2)
    boxes = gel_boxes(s["positions"], s["node_start"])
    for g in range(4):
        p = s["positions"][s["node_start"][g]:s["node_start"][g + 1]]
        assert (boxes[g, :3] == p.min(axis=0)).all() and (boxes[g, 3:] == p.max(axis=0)).all()


# -- the overlap check's ray winding, binned ------------------------------------------------


def test_the_binned_ray_winding_counts_what_the_plain_one_counts():
    """Points around and inside a distorted gel, some on its nodes and the midpoints of its
    edges (the tie rules): the same winding numbers, and those of the solid-angle
    reference where a point is not on the surface."""
    from chemotaxis.contact.geometry import ray_winding, ray_winding_binned
    from chemotaxis.reference import winding_number_reference
    rng = np.random.default_rng(8)
    for trial in range(4):
        pos_b = np.ascontiguousarray(MESH.reference_positions * STRETCH + np.array([5.0, 5.0, 0.0])
                                     + rng.uniform(-0.2, 0.2, MESH.reference_positions.shape))
        inside = rng.uniform(4.0, 5.0 + WIDTH + 1.0, (300, 3)) * np.array([1, 1, 0.0]) \
            + np.array([0, 0, 1]) * rng.uniform(-0.5, WIDTH + 0.5, (300, 1))
        on = np.concatenate([pos_b[SURF[:40]], 0.5 * (pos_b[TRIS[:40, 0]] + pos_b[TRIS[:40, 1]])])
        points = np.ascontiguousarray(np.concatenate([inside, on]))
        idx = np.arange(points.shape[0], dtype=np.int64)
        plain = np.empty(idx.size, dtype=np.int64)
        binned = np.empty(idx.size, dtype=np.int64)
        ray_winding(idx, points, pos_b, TRIS, plain)
        ray_winding_binned(idx, points, pos_b, TRIS, binned)
        assert (plain == binned).all()
        ref = winding_number_reference(inside, pos_b, TRIS)
        assert (binned[:300] == np.rint(ref).astype(np.int64)).all()
        assert 0 < binned[:300].sum() < 300
