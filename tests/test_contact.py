"""Contact between gels and with the walls (chemotaxis.contact, docs/model.md "Contact")."""

import numpy as np
import pytest

import gels
from gel_errors import ParameterError, StabilityError
from gels.mesh import surface_triangles
from chemotaxis.contact import Contact
from chemotaxis.contact.kernels import points_against_surface
from chemotaxis.contact.geometry import (bounding_box, check_no_overlap, ray_winding,
                                         surface_nodes, triangle_boxes)
from chemotaxis.reference import (point_triangle_contacts, reference_forces,
                                  winding_number_reference)

STRETCH = 1.266  # passive equilibrium swelling of the default gel (docs/model.md, "Swelling equilibrium")
MESH = gels.box_mesh((4, 4, 4))
TRIS = surface_triangles(MESH)
SURF = surface_nodes(TRIS)
WIDTH = 3 * STRETCH


def _gel_positions(origin, rng=None, noise=0.0):
    pos = MESH.reference_positions * STRETCH + np.asarray(origin, dtype=np.float64)
    if rng is not None:
        pos = pos + rng.uniform(-noise, noise, pos.shape)
    return np.ascontiguousarray(pos)


def _box(pos):
    out = np.empty(6)
    bounding_box(pos, out)
    return out


def _tri_boxes(pos):
    out = np.empty((TRIS.shape[0], 6))
    triangle_boxes(pos, TRIS, out)
    return out


def _close_scene(seed, noise=0.15):
    """Four distorted 4^3 gels in a 2 x 2 square, gaps 0 to 0.4 apart, one near a wall."""
    rng = np.random.default_rng(seed)
    step = WIDTH + 2 * noise
    gaps = rng.uniform(0.0, 0.4, 3)
    origins = [(0.3, 3.0, 0.0), (0.3 + step + gaps[0], 3.0, 0.0),
               (0.3, 3.0 + step + gaps[1], 0.0),
               (0.3 + step + gaps[2], 3.0 + step + gaps[1], 0.2)]
    return [_gel_positions(o, rng, noise) for o in origins]


def _offsets(counts):
    return np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)


def _forces(contact, positions):
    """:meth:`Contact.forces` on gels of the mesh MESH, per gel."""
    n = len(positions)
    stacked = np.ascontiguousarray(np.concatenate(positions))
    out = np.zeros_like(stacked)
    count = contact.forces(stacked, _offsets([p.shape[0] for p in positions]),
                           np.ascontiguousarray(np.concatenate([TRIS] * n)),
                           _offsets([TRIS.shape[0]] * n),
                           np.ascontiguousarray(np.concatenate([SURF] * n)),
                           _offsets([SURF.size] * n), out)
    return np.split(out, np.cumsum([p.shape[0] for p in positions])[:-1]), count


def test_kernel_matches_brute_force_reference_on_close_random_gels():
    box = (12.0, 12.0, 8.0)
    for seed in range(8):
        positions = _close_scene(seed)
        contact = Contact(box, cutoff=0.5 + 0.1 * seed, stiffness=0.015, ceiling=True)
        out, n = _forces(contact, positions)
        ref, n_ref, e_ref = reference_forces(positions, [TRIS] * 4, [SURF] * 4, box,
                                             contact.cutoff, contact.stiffness, True, True)
        assert n == n_ref and contact.last_gel_pairs > 20 and contact.last_wall_contacts > 0
        assert contact.last_energy == pytest.approx(e_ref, rel=1e-12)
        # 1e-12 absolute on forces of ~1e-3: the reference finds the closest point by a
        # different algorithm; the direction (p - c)/|p - c| carries round-off ~eps/|p - c|.
        for a, b in zip(out, ref):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)


def test_contact_pushes_each_node_away_from_the_other_surface_and_vanishes_beyond_cutoff():
    rng = np.random.default_rng(3)
    rc, k = 0.5, 0.015
    for gap in (0.12, 0.25, 0.4):  # +-0.1 from the node noise
        pa = _gel_positions((0, 0, 0), rng, 0.05)
        pb = _gel_positions((WIDTH + gap, 0.3, 0), rng, 0.05)
        force_a = np.zeros_like(pa)
        force_b = np.zeros_like(pb)
        stats = np.zeros(2)
        points_against_surface(pa, SURF, pb, TRIS, _box(pb), _tri_boxes(pb), rc, k, 0.0, 1.0,
                                force_a, force_b, stats)
        assert stats[0] > 0
        s, direction, _ = point_triangle_contacts(pa[SURF], pb, TRIS)
        best = s.min(axis=1)
        away = direction[np.arange(SURF.size), s.argmin(axis=1)]
        f = force_a[SURF]
        # Point forces only (reactions went to force_b): along p - c, magnitude k (rc - s).
        assert (np.einsum("ij,ij->i", f, away) >= 0).all()
        np.testing.assert_allclose(np.linalg.norm(f, axis=1), k * np.clip(rc - best, 0, None),
                                   rtol=0, atol=1e-15)
        assert (f[best >= rc] == 0).all()
    # Whole gels beyond the cutoff (closest approach rc + 1e-9) feel nothing.
    pa = _gel_positions((1.0, 1.0, 0))
    pb = _gel_positions((1.0 + WIDTH + 0.5 + 1e-9, 1.0, 0))
    out, n = _forces(Contact((20.0, 20.0, 8.0), cutoff=0.5, stiffness=k), [pa, pb])
    assert n == 0 and all((o == 0).all() for o in out)
    # ... and at rc - 1e-3 they push apart: gel A's total force points from B to A.
    pb = _gel_positions((1.0 + WIDTH + 0.5 - 1e-3, 1.0, 0))
    out, n = _forces(Contact((20.0, 20.0, 8.0), cutoff=0.5, stiffness=k), [pa, pb])
    assert n > 0 and out[0].sum(axis=0)[0] < 0 < out[1].sum(axis=0)[0]


def test_gel_gel_contact_conserves_momentum_and_angular_momentum():
    positions = _close_scene(11)
    contact = Contact((30.0, 30.0, 8.0), walls=False)
    out, n = _forces(contact, [p + np.array([5.0, 5.0, 0.0]) for p in positions])
    assert n > 20
    total = sum(o.sum(axis=0) for o in out)
    torque = sum(np.cross(p + np.array([5.0, 5.0, 0.0]), o).sum(axis=0)
                 for p, o in zip(positions, out))
    scale = max(np.abs(o).max() for o in out)
    # Round-off of sums of ~100 terms of size <= scale (torque: times positions ~10).
    assert np.abs(total).max() < 1e-13 * scale * 100
    assert np.abs(torque).max() < 1e-13 * scale * 1000


def _assert_force_is_minus_the_energy_gradient(contact, positions, picks, seed):
    out, _ = _forces(contact, positions)
    rng = np.random.default_rng(seed)
    h = 1e-6
    moved = [(g, n) for g in range(4) for n in np.flatnonzero(np.abs(out[g]).max(axis=1) > 0)]
    for pick in rng.choice(len(moved), size=picks, replace=False):
        g, n = moved[pick]
        for axis in range(3):
            energies = []
            for sign in (1.0, -1.0):
                trial = [p.copy() for p in positions]
                trial[g][n, axis] += sign * h
                _forces(contact, trial)
                energies.append(contact.last_energy)
            grad = (energies[0] - energies[1]) / (2 * h)
            # Central differences: O(h^2 U''') ~ 1e-12, round-off eps E / h ~ 1e-11, and
            # a jump of U'' (closest point changing region: face, edge, vertex) inside
            # [-h, h] costs at most ~h k = 2e-8 (the adhesive well's curvature, at most
            # 4 depth / width^2, is below k too).  Forces are ~1e-3.
            assert -grad == pytest.approx(out[g][n, axis], abs=5e-8)


def test_contact_force_is_minus_the_gradient_of_the_contact_energy():
    _assert_force_is_minus_the_energy_gradient(Contact((12.0, 12.0, 8.0), ceiling=True),
                                               _close_scene(5, noise=0.1), 40, 0)


def test_dt_limit_bounds_the_contact_stiffness():
    rng = np.random.default_rng(2)
    pa = _gel_positions((1.0, 1.0, 0), rng, 0.1)
    pb = _gel_positions((1.0 + WIDTH + 0.45, 1.15, 0), rng, 0.1)
    contact = Contact((30.0, 30.0, 8.0))
    x0 = [pa, pb]

    def force(x):
        return _forces(contact, x)[0]

    vec = [rng.standard_normal(p.shape) for p in x0]
    lam = 0.0
    h = 1e-7
    for _ in range(150):  # power iteration on the Hessian (minus the force Jacobian)
        norm = np.sqrt(sum((v**2).sum() for v in vec))
        vec = [v / norm for v in vec]
        fp = force([p + h * v for p, v in zip(x0, vec)])
        fm = force([p - h * v for p, v in zip(x0, vec)])
        hv = [-(a - b) / (2 * h) for a, b in zip(fp, fm)]
        lam = sum((a * v).sum() for a, v in zip(hv, vec))
        vec = hv
    assert 3.0 * contact.stiffness < lam <= contact.effective_stiffness
    assert contact.dt_limit(1000.0) == pytest.approx(2.0 / (1000.0 * contact.effective_stiffness))


def _step_pair(contact, box, push, steps, dt=0.02, against_wall=False):
    """Gels of 4^3 nodes pushed by ``push`` per node (x), explicit Euler, checks every step."""
    a = gels.Gel(MESH, stretch=STRETCH, origin=(8.0, 8.0, 0.0), fix_floor=True)
    b = gels.Gel(MESH, stretch=STRETCH, origin=(8.0 + WIDTH + 0.6, 8.0, 0.0), fix_floor=True)
    group = [a] if against_wall else [a, b]
    drive = np.zeros((MESH.n_nodes, 3))
    drive[:, 0] = push
    for step in range(steps):
        out, _ = _forces(contact, [g.node_positions for g in group])
        a.compute_velocity(out[0] + drive)
        if not against_wall:
            b.compute_velocity(out[1] - drive)
        for g in group:
            g.move_nodes(dt)
        check_no_overlap([g.node_positions for g in group], [TRIS] * len(group), box,
                         step=step, time=step * dt)
    return a, b


def test_gels_pushed_into_each_other_never_overlap_and_rest_within_the_cutoff():
    # 3e-4 per node (0.019 per gel) on every node: a 4^3 gel bears about 5e-4 before its
    # elements invert (moduli ~c0v0 = 1.3e-3), whatever the contact does.
    box = (30.0, 20.0, 10.0)
    contact = Contact(box)
    push = 3e-4
    a, b = _step_pair(contact, box, push, steps=500)
    s, _, _ = point_triangle_contacts(a.node_positions[SURF], b.node_positions, TRIS)
    gap = s.min()
    assert 0.3 < gap < contact.cutoff
    # At rest: the gels approach each other at under 2 % of the free drift speed M push.
    free = 2 * 1061.5 * push
    approach = (a.node_velocity.mean(axis=0) - b.node_velocity.mean(axis=0))[0]
    assert abs(approach) < 0.02 * free
    # Force balance: the contact holds the whole push on gel A.
    out, _ = _forces(contact, [a.node_positions, b.node_positions])
    assert -out[0][:, 0].sum() == pytest.approx(push * MESH.n_nodes, rel=0.02)


def test_gel_pushed_against_a_side_wall_stays_inside_the_box():
    box = (8.0 + WIDTH + 0.6, 20.0, 10.0)
    contact = Contact(box)
    a, _ = _step_pair(contact, box, 3e-4, steps=500, against_wall=True)
    gap = box[0] - a.node_positions[:, 0].max()
    assert 0.0 < gap < contact.cutoff


def test_check_no_overlap_reports_a_node_inside_another_gel():
    box = (20.0, 20.0, 8.0)
    pa = _gel_positions((1.0, 1.0, 0.0))
    pb = _gel_positions((1.0 + WIDTH + 0.1, 1.0, 0.0))
    check_no_overlap([pa, pb], [TRIS, TRIS], box)  # touching, no overlap
    corner = int(np.flatnonzero((MESH.reference_positions == [3, 3, 3]).all(axis=1))[0])
    pa[corner] += [0.6, -0.5, -0.5]  # the top corner of A pokes 0.5 into B
    with pytest.raises(StabilityError) as err:
        check_no_overlap([pa, pb], [TRIS, TRIS], box, step=7, time=0.14)
    assert err.value.check == "gel_overlap" and err.value.step == 7
    assert err.value.where == f"gel 0 node {corner} inside gel 1"


def test_check_no_overlap_reports_nodes_below_the_floor_or_outside_the_walls():
    box = (20.0, 20.0, 8.0)
    for node_move, what in (([0, 0, -1e-6], "floor"), ([-1.1, 0, 0], "wall x"),
                            ([0, 25.0, 0], "wall y"), ([0, 0, 9.0], "ceiling")):
        pa = _gel_positions((1.0, 1.0, 0.0))
        pa[0] += node_move
        with pytest.raises(StabilityError) as err:
            check_no_overlap([pa], [TRIS], box)
        assert err.value.check == "outside_box" and what in err.value.where
    pa = _gel_positions((1.0, 1.0, 0.0))
    pa[0, 2] = -1e-10  # within the 1e-9 round-off tolerance of the floor
    check_no_overlap([pa], [TRIS], box)


def test_ray_winding_matches_the_solid_angle_winding_number():
    rng = np.random.default_rng(4)
    surface = _gel_positions((0.0, 0.0, 0.0), rng, 0.2)
    points = np.ascontiguousarray(rng.uniform(-0.5, WIDTH + 0.5, (400, 3)))
    wind = np.empty(400, dtype=np.int64)
    ray_winding(np.arange(400, dtype=np.int64), points, surface, TRIS, wind)
    ref = winding_number_reference(points, surface, TRIS)
    # The solid-angle sum is 0 or 1 to round-off away from the surface.
    np.testing.assert_array_equal(wind, np.rint(ref).astype(np.int64))


def test_contact_costs_nothing_apart_and_is_deterministic():
    contact = Contact((40.0, 40.0, 8.0))
    far = [_gel_positions((5.0, 5.0, 0)), _gel_positions((20.0, 20.0, 0))]
    out, n = _forces(contact, far)
    assert n == 0 and all((o == 0).all() for o in out)
    close = _close_scene(1)
    first, n1 = _forces(contact, close)
    again, n2 = _forces(contact, close)
    assert n1 == n2 and all((x == y).all() for x, y in zip(first, again))


@pytest.mark.parametrize("kwargs, name", [
    (dict(box=(10.0, 10.0)), "box"),
    (dict(box=(10.0, -1.0, 5.0)), "box[y]"),
    (dict(box=(10.0, 10.0, 5.0), cutoff=0.0), "cutoff"),
    (dict(box=(10.0, 10.0, 5.0), cutoff=6.0), "cutoff"),
    (dict(box=(10.0, 10.0, 5.0), stiffness=float("nan")), "stiffness"),
    (dict(box=(10.0, 10.0, 5.0), stiffness=-1.0), "stiffness"),
    (dict(box=(10.0, 10.0, 5.0), walls="yes"), "walls"),
    (dict(box=(10.0, 10.0, 5.0), ceiling=1), "ceiling"),
])
def test_bad_contact_parameters_raise_parameter_error_naming_the_parameter(kwargs, name):
    with pytest.raises(ParameterError) as err:
        Contact(**kwargs)
    assert err.value.name == name and name in str(err.value)


def test_bad_contact_call_arguments_raise_parameter_error():
    contact = Contact((10.0, 10.0, 5.0))
    with pytest.raises(ParameterError) as err:
        contact.dt_limit(0.0)
    assert err.value.name == "max_mobility"



# -- the adhesive well (a sensitivity, issue 26) ---------------------------------------------

ADHESION = dict(adhesion_depth=2e-3, adhesion_range=0.8)


def test_adhesive_kernel_matches_the_brute_force_reference():
    box = (12.0, 12.0, 8.0)
    for seed in range(4):
        positions = _close_scene(seed)
        contact = Contact(box, cutoff=0.5, stiffness=0.015, ceiling=True, **ADHESION)
        out, n = _forces(contact, positions)
        ref, n_ref, e_ref = reference_forces(positions, [TRIS] * 4, [SURF] * 4, box, 0.5, 0.015,
                                             True, True, 2e-3, 0.8)
        assert n == n_ref
        assert contact.last_energy == pytest.approx(e_ref, rel=1e-12)
        for a, b in zip(out, ref):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)


def test_adhesion_pulls_gels_together_beyond_the_cutoff_and_conserves_momentum():
    pa = _gel_positions((1.0, 1.0, 0))
    for gap in (0.7, 0.9, 1.2):  # beyond r_c = 0.5, within r_c + 0.8
        pb = _gel_positions((1.0 + WIDTH + gap, 1.0, 0))
        out, n = _forces(Contact((20.0, 20.0, 8.0), walls=False, **ADHESION), [pa, pb])
        assert n == 0  # no core contact
        assert out[0].sum(axis=0)[0] > 0 > out[1].sum(axis=0)[0]  # A pulled towards B
        total = out[0].sum(axis=0) + out[1].sum(axis=0)
        assert np.abs(total).max() < 1e-15 * 100
    pb = _gel_positions((1.0 + WIDTH + 1.3 + 1e-9, 1.0, 0))  # beyond the well
    out, _ = _forces(Contact((20.0, 20.0, 8.0), walls=False, **ADHESION), [pa, pb])
    assert all((o == 0).all() for o in out)


def test_adhesive_force_is_minus_the_gradient_of_the_energy():
    _assert_force_is_minus_the_energy_gradient(Contact((12.0, 12.0, 8.0), **ADHESION),
                                               _close_scene(5, noise=0.1), 30, 1)


def test_no_adhesion_gives_the_repulsive_forces_to_the_bit():
    positions = _close_scene(2)
    plain, _ = _forces(Contact((12.0, 12.0, 8.0)), positions)
    zero, _ = _forces(Contact((12.0, 12.0, 8.0), adhesion_depth=0.0, adhesion_range=3.0),
                      positions)
    for a, b in zip(plain, zero):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("kwargs, name", [
    ({"adhesion_depth": -1e-4}, "adhesion_depth"), ({"adhesion_depth": 0.5}, "adhesion_depth"),
    ({"adhesion_depth": "deep"}, "adhesion_depth"), ({"adhesion_range": 0.0}, "adhesion_range"),
    ({"adhesion_range": 6.0}, "adhesion_range")])
def test_bad_adhesion_parameters_name_the_parameter(kwargs, name):
    from gel_errors import ParameterError
    with pytest.raises(ParameterError, match=name):
        Contact((12.0, 12.0, 8.0), **kwargs)


def _brute_points_against_surface(pos_a, pos_b, tris, cutoff, stiffness, depth, width):
    """Every point of ``pos_a`` against every triangle of B in ascending order, the kernel's
    rule (closest within the reach, ties to the lower index) and its scatter order."""
    from chemotaxis.contact.kernels import _contact_with_triangle, pair_force
    reach = cutoff + width if depth > 0.0 else cutoff
    force_a, force_b = np.zeros_like(pos_a), np.zeros_like(pos_b)
    pairs, energy, nearest = 0, 0.0, np.inf
    for n in range(pos_a.shape[0]):
        best = (reach, -1, None)
        for t in range(tris.shape[0]):
            got = _contact_with_triangle(*pos_a[n], pos_b, *tris[t])
            if got[0] < best[0]:
                best = (got[0], t, got)
        s, t, got = best
        if t < 0:
            continue
        nearest = min(nearest, s)
        f, e = pair_force(s, cutoff, stiffness, depth, width)
        energy += e
        pairs += s < cutoff
        fvec = f * np.array(got[1:4])
        force_a[n] += fvec
        for v, w in zip(tris[t], got[4:7]):
            force_b[v] -= w * fvec
    return force_a, force_b, (pairs, energy, nearest)


def test_the_pruned_narrow_phase_finds_what_measuring_every_triangle_finds_to_the_bit():
    """Points far from the origin and within 1e-8 L0 of a face, or just off an edge where
    two faces are equally near to round-off: the triangle the kernel skips by its box
    (chemotaxis.contact.kernels.PRUNE_TOLERANCE) is never one that measuring would pick."""
    rng = np.random.default_rng(11)
    for noise in (0.1, 0.0):  # distorted, and flat faces whose boxes are their distances
        _assert_pruned_search_is_exhaustive(rng, _gel_positions((31.0, 40.0, 0.0), rng, noise))


def _assert_pruned_search_is_exhaustive(rng, pos_b):
    centres = pos_b[TRIS].mean(axis=1)
    normals = np.cross(pos_b[TRIS[:, 1]] - pos_b[TRIS[:, 0]], pos_b[TRIS[:, 2]] - pos_b[TRIS[:, 0]])
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    picks = rng.choice(TRIS.shape[0], 60, replace=False)
    near = [centres[t] + normals[t] * d for t, d in zip(picks, 10.0 ** rng.uniform(-9, -1, 60))]
    # above the middle of each edge of a triangle (a face's diagonal among them), where
    # two triangles are equally near but for round-off
    edges = [0.5 * (pos_b[TRIS[t, k]] + pos_b[TRIS[t, (k + 1) % 3]]) + normals[t] * height
             for t in picks[:40] for k in range(3) for height in 10.0 ** rng.uniform(-9, -4, 2)]
    pos_a = np.ascontiguousarray(np.vstack(near + edges + [pos_b[SURF[:30]] + 1e-9]))
    points = np.arange(pos_a.shape[0], dtype=np.int64)
    for depth, width in ((0.0, 1.0), (1e-4, 1.0)):
        force_a, force_b, stats = np.zeros_like(pos_a), np.zeros_like(pos_b), np.zeros(3)
        stats[2] = np.inf
        points_against_surface(pos_a, points, pos_b, TRIS, _box(pos_b), _tri_boxes(pos_b), 0.5,
                               0.015, depth, width, force_a, force_b, stats)
        ref_a, ref_b, (pairs, energy, nearest) = _brute_points_against_surface(
            pos_a, pos_b, TRIS, 0.5, 0.015, depth, width)
        assert pairs > 100
        assert force_a.tobytes() == ref_a.tobytes() and force_b.tobytes() == ref_b.tobytes()
        assert (stats[0], stats[1], stats[2]) == (pairs, energy, nearest)
