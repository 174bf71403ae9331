"""The world's one-pass mechanics (full and force-only) against the lone gel's two-pass
kernels and the numpy oracle; the RKC2 stage combination against its numpy form; the
nearest distance the contact search reports, and the move's contact charge built on it."""

import numpy as np
import pytest

from chemotaxis.batch.mechanics import FORCES, FULL, PRESSURE, batch_mechanics
from chemotaxis.contact import Contact
from chemotaxis.world import NEAR_GUARD, World
from gels import Gel, GelParams, box_mesh, reference
from gels.bz import BZChemistry
from gels.equilibrium import equilibrium_stretch
from gels.rkc import stage_combination
from solution_field import SolutionGrid

PARAMS = GelParams()
STRETCH = equilibrium_stretch(PARAMS)


def _gel(shape, x, seed, noise=0.08, params=PARAMS):
    gel = Gel(box_mesh(shape), params, BZChemistry(noise=0.05, seed=seed), stretch=STRETCH)
    rng = np.random.default_rng(seed)
    pos = gel.node_positions + noise * rng.standard_normal(gel.node_positions.shape)
    pos[:, 0] += x
    pos[gel.mesh.bottom_nodes, 2] = 0.0
    gel.node_positions = np.ascontiguousarray(pos)
    gel.chemistry.W[:] *= rng.uniform(0.5, 1.5, gel.chemistry.W.shape)
    gel.fix_floor = True
    return gel


def _stacks(gels):
    ns = np.concatenate([[0], np.cumsum([g.mesh.n_nodes for g in gels])]).astype(np.int64)
    es = np.concatenate([[0], np.cumsum([g.mesh.n_elements for g in gels])]).astype(np.int64)
    en = np.concatenate([g.mesh.element_nodes + ns[i] for i, g in enumerate(gels)])
    inc = np.concatenate([[0], np.cumsum([g.mesh.node_element.size for g in gels])])
    nes = np.concatenate([g.mesh.node_element_start[:-1] + inc[i] for i, g in enumerate(gels)]
                         + [inc[-1:]]).astype(np.int64)
    floor = np.zeros(ns[-1], dtype=np.int64)
    for i, g in enumerate(gels):
        floor[ns[i] + g.mesh.bottom_nodes] = 1
    return ns, es, np.ascontiguousarray(en, dtype=np.int64), nes, floor


def _run_pass(gels, extra, kind, out=None):
    """One :func:`batch_mechanics` pass of ``kind`` over ``gels``; ``out`` the arrays of an
    earlier pass to continue from (a pressure-only pass reads them)."""
    ns, es, en, nes, floor = _stacks(gels)
    nn, ne = int(ns[-1]), int(es[-1])
    pos = np.concatenate([g.node_positions for g in gels])
    W = np.concatenate([g.chemistry.W for g in gels])
    per = lambda f: np.array([f(g) for g in gels], dtype=np.float64)  # noqa: E731
    if out is None:
        out = {"fa": np.full((ne, 6, 3), np.nan), "vol": np.zeros(ne),
               "cen": np.full((ne, 3), np.nan), "phi": np.zeros(ne), "pres": np.zeros(ne),
               "jac": np.full(ne, np.nan), "f1": np.zeros((ne, 8, 3)),
               "faces": np.zeros((ne, 8, 3)), "v": np.zeros((nn, 3))}
    batch_mechanics(ns, es, pos, en, W, per(lambda g: g.chemistry.params.chi_star / g.params.phi0),
                    2, per(lambda g: g.params.chi0), per(lambda g: g.params.chi1),
                    per(lambda g: g.params.c0v0), per(lambda g: g.params.phi0),
                    per(lambda g: g.params.lambda0), nes, extra, floor, kind, out["fa"],
                    out["vol"], out["cen"], out["phi"], out["pres"], out["jac"], out["f1"],
                    out["faces"], np.zeros((nn, 3)), np.zeros(nn), out["v"],
                    per(lambda g: g.params.corner_guard), per(lambda g: g.params.corner_guard_below))
    return out, ns, es


@pytest.mark.parametrize("with_extra", [False, True])
def test_one_pass_gives_the_lone_gels_two_pass_numbers_bit_for_bit(with_extra):
    """Full pass: every stored number equals the lone gel's element pass and gather
    exactly (same sums in the same order); force-only: the same velocities, volumes, phi
    and pressures, and the face vectors, centres and Jacobians left untouched."""
    gels = [_gel((4, 5, 3), 0.0, 1), _gel((5, 4, 4), 12.0, 2), _gel((3, 3, 3), 24.0, 3)]
    rng = np.random.default_rng(7)
    nn = sum(g.mesh.n_nodes for g in gels)
    extra = 1e-3 * rng.standard_normal((nn, 3)) if with_extra else np.zeros((0, 3))
    full, ns, es = _run_pass(gels, extra, FULL)
    lean, _, _ = _run_pass(gels, extra, FORCES)
    for i, g in enumerate(gels):
        v = g.compute_velocity(extra[ns[i]:ns[i + 1]] if with_extra else None)
        n, e = slice(ns[i], ns[i + 1]), slice(es[i], es[i + 1])
        assert np.array_equal(full["v"][n], v)
        assert np.array_equal(lean["v"][n], v)
        for key, attr in (("fa", "face_area_vectors"), ("vol", "element_volume"),
                          ("cen", "element_centroid"), ("phi", "element_phi"),
                          ("pres", "element_pressure"), ("jac", "element_min_jacobian")):
            assert np.array_equal(full[key][e], getattr(g, attr)), key
        for key, attr in (("vol", "element_volume"), ("phi", "element_phi"),
                          ("pres", "element_pressure")):
            assert np.array_equal(lean[key][e], getattr(g, attr)), key
    assert np.isnan(lean["fa"]).all() and np.isnan(lean["cen"]).all()
    assert np.isnan(lean["jac"]).all()


def test_pressure_only_pass_after_a_change_of_w_is_the_full_pass_bit_for_bit():
    """W changes at fixed nodes (the chemistry's stages): the pressure-only pass from the
    stored volumes and W-free corner parts gives the full pass's velocities exactly."""
    gels = [_gel((4, 5, 3), 0.0, 21), _gel((3, 4, 4), 12.0, 22)]
    rng = np.random.default_rng(8)
    extra = 1e-3 * rng.standard_normal((sum(g.mesh.n_nodes for g in gels), 3))
    first, _, _ = _run_pass(gels, extra, FULL)
    before = first["v"].copy()
    for g in gels:
        g.chemistry.W[:] *= rng.uniform(0.3, 2.0, g.chemistry.W.shape)
    again, _, _ = _run_pass(gels, extra, FULL)
    first["v"][:] = np.nan
    quick, _, _ = _run_pass(gels, extra, PRESSURE, out=first)
    assert np.array_equal(quick["v"], again["v"])
    assert np.array_equal(quick["pres"], again["pres"])
    assert np.abs(again["v"] - before).max() > 1e-3 * np.abs(before).max()  # W mattered


def test_one_pass_matches_the_numpy_oracle_to_round_off():
    gel = _gel((4, 4, 3), 0.0, 5)
    out, _, _ = _run_pass([gel], np.zeros((0, 3)), FORCES)
    p, en = gel.params, gel.mesh.element_nodes
    areas, volume, _ = reference.element_geometry(gel.node_positions, en)
    phi = p.phi0 / volume
    pi = gel.chemistry.params.chi_star * gel.chemistry.W / p.phi0 * phi ** 2
    pressure = reference.element_pressure(phi, pi, p.chi0, p.chi1, p.c0v0, p.phi0)
    f1, f2 = reference.node_forces(gel.node_positions, en, areas, pressure, p.c0v0)
    mob = reference.node_mobility(phi, en, gel.mesh.n_nodes, p.lambda0, p.phi0)
    oracle = mob[:, None] * (f1 + f2)
    oracle[gel.mesh.bottom_nodes, 2] = 0.0
    scale = np.abs(oracle).max()
    assert scale > 0
    assert np.abs(out["v"] - oracle).max() <= 1e-12 * scale


def test_stage_combination_is_the_numpy_recursion_bit_for_bit():
    rng = np.random.default_rng(2)
    a, y0, p, f, f0 = (rng.standard_normal((50, 3)) for _ in range(5))
    nu, c_y0, mu, c_f, c_f0 = -0.37, 0.12, 1.25, 0.031, -0.004
    expect = a.copy()
    expect *= nu
    expect += c_y0 * y0
    expect += mu * p
    expect += c_f * f
    expect += c_f0 * f0
    got = a.copy()
    stage_combination(got, y0, p, f, f0, nu, c_y0, mu, c_f, c_f0)
    assert np.array_equal(got, expect)


def _pair(gap, depth=1e-4):
    gels = [_gel((4, 4, 3), 0.0, 11, noise=0.0), _gel((4, 4, 3), 0.0, 12, noise=0.0)]
    right = gels[0].node_positions[:, 0].max()
    left = gels[1].node_positions[:, 0].min()
    gels[1].node_positions[:, 0] += right + gap - left
    for g in gels:
        g.node_positions[:, :2] += 6.0
        g.update_geometry()
    box = (30.0, 16.0, 10.0)
    contact = Contact(box=box, walls=False, adhesion_depth=depth, adhesion_range=1.0)
    world = World(gels, SolutionGrid((30, 16, 10), 1.0), contact, dt=0.125)
    world._mechanics_state()
    world.refresh_limits()
    return world


@pytest.mark.parametrize("gap", [0.3, 0.9, 1.3])
def test_the_contact_reports_the_nearest_node_surface_distance_within_its_reach(gap):
    world = _pair(gap)
    c = world.contact
    assert c.reach == pytest.approx(1.5)
    # two flat faces in register: the nearest surface node of either gel is gap away
    assert c.last_nearest == pytest.approx(gap, abs=1e-9)
    far = _pair(1.8)
    assert far.contact.last_nearest == np.inf  # beyond the reach: none found


def test_the_move_charges_the_contact_rate_only_when_the_core_is_within_reach():
    """Two gels whose faces are 1.3 L0 apart (inside the well, outside the core): a move
    whose nodes travel 0.2 L0 cannot bring them within the cutoff (0.5 + 2 * 0.2 + guard
    < 1.3), so only the well's rate is charged; one travelling 0.4 L0 could, and is
    charged the core's; at 0.3 L0 apart the core is charged whatever the travel; without
    a well the search does not reach beyond the cutoff and the boxes decide, as before."""
    world = _pair(1.3)
    bound, well = world._contact_rate_bound, world._well_rate_bound
    assert 0 < well < 0.05 * bound
    assert world._contact_rate_in_move(0.2) == well
    assert 0.5 + 2 * 0.4 + NEAR_GUARD > 1.3
    assert world._contact_rate_in_move(0.4) == bound
    assert _pair(0.3)._contact_rate_in_move(0.0) == bound
    bare = _pair(1.3, depth=0.0)
    assert bare.contact.reach == 0.5
    assert bare._contact_rate_in_move(0.0) == bare._contact_rate_bound > 0


def test_the_forward_difference_power_iteration_gives_the_central_differences_rate():
    """One evaluation per iteration instead of two: the rate agrees to 1e-6 with power
    iteration by central differences from the same start vector, and both sit within 2 %
    of the dense Jacobian's largest eigenvalue."""
    from gels.checks import mechanical_rates, start_vector
    gel = _gel((3, 3, 3), 0.0, 31, noise=0.05)
    pos = gel.node_positions

    def evaluate():
        return gel.compute_velocity()

    forward = mechanical_rates(pos, (0, gel.mesh.n_nodes), [start_vector(gel)], evaluate)[0]
    pos0, vec, h = pos.copy(), start_vector(gel), 1e-6
    for _ in range(60):
        pos[:] = pos0 + h * vec
        vp = evaluate().copy()
        pos[:] = pos0 - h * vec
        jv = (vp - evaluate()) / (2 * h)
        central = np.linalg.norm(jv)
        vec = jv / central
    pos[:] = pos0
    assert forward == pytest.approx(central, rel=1e-6)
    n = pos.size
    jac = np.empty((n, n))
    base = evaluate().reshape(-1).copy()
    for j in range(n):
        pos.reshape(-1)[j] += 1e-6
        jac[:, j] = (evaluate().reshape(-1) - base) / 1e-6
        pos.reshape(-1)[j] -= 1e-6
    exact = np.abs(np.linalg.eigvals(jac)).max()
    assert forward == pytest.approx(exact, rel=0.02)
