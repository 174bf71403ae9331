"""The recorded surface gap between gels against a brute-force numpy reference."""

import pickle

import numpy as np
import pytest

from chemotaxis.reference import point_triangle_contacts
from chemotaxis.output.recording import RunRecorder
from chemotaxis.output.surface_gap import EXACT_RANGE, GelSurface, surface_gaps
from experiments.scenes.world import build_world
from gels import box_mesh


def reference_gap(pos_a, pos_b, surface):
    """Every surface node of each gel against every surface triangle of the other."""
    s_ab = point_triangle_contacts(pos_a[surface.nodes], pos_b, surface.triangles)[0]
    s_ba = point_triangle_contacts(pos_b[surface.nodes], pos_a, surface.triangles)[0]
    return min(s_ab.min(), s_ba.min())


def small_world():
    """Three small gels: 0 and 1 close (1 turned by 30 degrees), 2 farther off."""
    scene = {"box": {"size": [34.0, 14.0, 6.0]},
             "gel": {"shape": [4, 4, 4]},
             "gels": [{"position": [6.0, 7.0]}, {"position": [11.6, 7.5], "rotation": 30.0},
                      {"position": [27.0, 7.0], "rotation": 10.0}]}
    world, _ = build_world(scene, seed=0)
    return world


def test_recorded_gap_equals_the_brute_force_reference_on_a_small_world():
    world = small_world()
    recorder = RunRecorder(world)
    recorder(world)
    ds, _ = recorder.datasets({})
    gap = ds["surface_gap"].values[0]
    assert ds["surface_gap"].dims == ("time", "gel", "gel_other")
    assert np.isnan(np.diag(gap)).all() and np.array_equal(gap, gap.T, equal_nan=True)
    surface = GelSurface(world.gels[0].mesh)
    pos = [g.node_positions for g in world.gels]
    exact_01 = reference_gap(pos[0], pos[1], surface)
    assert 0.05 < exact_01 < 2.0
    assert gap[0, 1] == pytest.approx(exact_01, rel=1e-12, abs=1e-12)
    node_gap = np.linalg.norm(pos[0][surface.nodes][:, None] - pos[1][surface.nodes][None], axis=-1)
    assert gap[0, 1] < node_gap.min() - 0.1        # a node faces the other's face, not its node
    # far pairs hold their bounding-box distance: a lower bound, at least EXACT_RANGE
    for i, j in ((0, 2), (1, 2)):
        assert EXACT_RANGE <= gap[i, j] <= reference_gap(pos[i], pos[j], surface) + 1e-12


def test_gap_matches_the_reference_for_random_poses_near_contact():
    mesh = box_mesh((5, 5, 4))
    surface = GelSurface(mesh)
    rng = np.random.default_rng(3)
    base = mesh.reference_positions * 1.7
    for _ in range(30):
        angle = rng.uniform(0, np.pi / 2)
        c, s = np.cos(angle), np.sin(angle)
        turned = base @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]).T
        shift = np.array([rng.uniform(6.5, 10.5), rng.uniform(-3, 3), rng.uniform(-0.5, 0.5)])
        pos_a = base + rng.normal(0, 0.05, base.shape)
        pos_b = turned + shift + rng.normal(0, 0.05, base.shape)
        gap = surface_gaps([pos_a, pos_b], [surface, surface])[0, 1]
        expected = reference_gap(pos_a, pos_b, surface)
        if expected < EXACT_RANGE:
            assert gap == pytest.approx(expected, rel=1e-12, abs=1e-12)


def test_a_recorder_from_an_older_checkpoint_pads_its_earlier_gaps_with_nan():
    """The state a checkpoint of an earlier version pickled (the world recorder, before
    gaps, the phi range and lone gels) resumes; what it did not keep is NaN."""
    world = small_world()
    recorder = RunRecorder(world, snapshot_every=1.0)
    recorder(world)
    state = pickle.loads(pickle.dumps(recorder)).__dict__
    state["world"] = state.pop("model")
    for key in ("_surfaces", "gap_rows", "frames"):
        del state[key]
    for key in ("min_phi", "max_phi", "amount_u", "amount_v", "min_corner_jacobian"):
        del state["rows"][key]
    state["snapshots"] = [{"time": s["time"], "positions": s["positions"],
                           "solution": s["solution"],
                           "u": [f["element_u"] for f in s["fields"]],
                           "v": [f["element_v"] for f in s["fields"]],
                           "phi": [f["element_phi"] for f in s["fields"]]}
                          for s in state["snapshots"]]
    old = RunRecorder.__new__(RunRecorder)
    old.__setstate__(state)
    old.model = world
    world.time = 1.0
    old(world)
    ds, groups = old.datasets({})
    gap = ds["surface_gap"].values
    assert np.isnan(gap[0]).all() and np.isfinite(gap[1, 0, 1])
    assert np.isnan(ds.min_phi.values[0]).all() and np.isfinite(ds.min_phi.values[1]).all()
    jac = ds.min_corner_jacobian.values
    assert np.isnan(jac[0]).all() and (jac[1] > 0).all()
    assert groups["snapshots"].element_u.shape[:2] == (2, len(world.gels))
