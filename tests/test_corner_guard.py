"""The corner guard (docs/model.md, "Corner guard"): its force is minus the gradient of its
energy; the lone gel and the world's one pass add it the same way, bit for bit, in every
kind of pass; it leaves a gel whose corners are all above the threshold untouched, bit for
bit; and it holds a corner that a point load folds without it."""

import numpy as np
import pytest

from chemotaxis.batch.mechanics import FORCES, FULL, PRESSURE
from gels import Gel, GelParams, box_mesh, reference
from gels.equilibrium import equilibrium_stretch
from gel_errors import ParameterError
from tests.test_batch_mechanics import _gel, _run_pass

KAPPA, J_MIN = 0.005, 0.3
GUARDED = GelParams(corner_guard=KAPPA, corner_guard_below=1.0)   # high: many corners act
STRETCH = equilibrium_stretch(GelParams())


def _folded_gel(shape, x, seed, params=GUARDED, noise=0.3):
    """A BZ gel with its nodes shaken by ``noise`` (L0): with the guard's threshold at 1,
    many of its corners are below it."""
    return _gel(shape, x, seed, noise=noise, params=params)


def test_the_guard_force_is_minus_the_gradient_of_its_energy():
    gel = _folded_gel((3, 3, 2), 0.0, 4)
    pos, en = gel.node_positions, gel.mesh.element_nodes
    jac = reference.corner_jacobians(pos, en)
    assert 0 < np.sum(jac < 1.0) < jac.size          # some corners act, not all
    force = reference.corner_guard_forces(pos, en, KAPPA, 1.0)
    h = 1e-6
    for n in (0, 7, 13, 17):
        for a in range(3):
            up, down = pos.copy(), pos.copy()
            up[n, a] += h
            down[n, a] -= h
            grad = (reference.corner_guard_energy(up, en, KAPPA, 1.0)
                    - reference.corner_guard_energy(down, en, KAPPA, 1.0)) / (2 * h)
            assert force[n, a] == pytest.approx(-grad, rel=1e-6, abs=1e-12)
    np.testing.assert_allclose(force.sum(axis=0), 0.0, atol=1e-15)   # no net force


def test_the_lone_gel_adds_mobility_times_the_guard_force():
    gel = _folded_gel((4, 3, 3), 0.0, 5)
    on = gel.compute_velocity().copy()
    gel.params = gel.params.replace(corner_guard=0.0)
    off = gel.compute_velocity().copy()
    p, en = gel.params, gel.mesh.element_nodes
    mob = reference.node_mobility(gel.element_phi, en, gel.mesh.n_nodes, p.lambda0, p.phi0)
    expected = mob[:, None] * reference.corner_guard_forces(gel.node_positions, en, KAPPA, 1.0)
    expected[gel.mesh.bottom_nodes, 2] = 0.0
    assert np.abs(expected).max() > 1e-2 * np.abs(off).max()        # the guard matters here
    assert np.abs((on - off) - expected).max() <= 1e-12 * np.abs(on).max()


def test_every_kind_of_world_pass_adds_the_guard_as_the_lone_gel_does_bit_for_bit():
    gels = [_folded_gel((4, 3, 3), 0.0, 6), _folded_gel((3, 3, 3), 12.0, 7)]
    rng = np.random.default_rng(9)
    extra = 1e-3 * rng.standard_normal((sum(g.mesh.n_nodes for g in gels), 3))
    full, ns, _ = _run_pass(gels, extra, FULL)
    lean, _, _ = _run_pass(gels, extra, FORCES)
    for i, g in enumerate(gels):
        v = g.compute_velocity(extra[ns[i]:ns[i + 1]])
        assert np.array_equal(full["v"][ns[i]:ns[i + 1]], v)
        assert np.array_equal(lean["v"][ns[i]:ns[i + 1]], v)
    for g in gels:   # W changes at fixed nodes: the stored share carries the guard
        g.chemistry.W[:] *= rng.uniform(0.3, 2.0, g.chemistry.W.shape)
    again, _, _ = _run_pass(gels, extra, FULL)
    quick, _, _ = _run_pass(gels, extra, PRESSURE, out=full)
    assert np.array_equal(quick["v"], again["v"])


def test_a_gel_whose_corners_are_all_above_the_threshold_is_untouched_bit_for_bit():
    plain = _folded_gel((4, 4, 3), 0.0, 8, params=GelParams(), noise=0.08)
    guarded = _folded_gel((4, 4, 3), 0.0, 8, params=GelParams(corner_guard=KAPPA), noise=0.08)
    assert plain.element_min_jacobian.min() > J_MIN
    assert np.array_equal(plain.compute_velocity(), guarded.compute_velocity())


def _pressed_corner(params, t_end=6.0, dt=0.002, load=1.5e-3):
    """A passive 3^3 gel with a load on its top corner node pushing it in along the body
    diagonal; returns the smallest corner Jacobian over the run."""
    gel = Gel(box_mesh((3, 3, 3)), params, stretch=STRETCH)
    gel.fix_floor = True
    corner = int(np.argmax(gel.node_positions.sum(axis=1)))
    extra = np.zeros(gel.node_positions.shape)
    extra[corner] = -load / np.sqrt(3.0)
    worst = np.inf
    for _ in range(int(round(t_end / dt))):
        v = gel.compute_velocity(extra)
        worst = min(worst, float(gel.element_min_jacobian.min()))
        if worst <= 0.0:
            break
        gel.node_positions += dt * v
    return worst


def test_the_guard_holds_a_corner_that_a_point_load_folds_without_it():
    assert _pressed_corner(GelParams()) <= 0.0                         # folds
    held = _pressed_corner(GelParams(corner_guard=KAPPA, corner_guard_below=J_MIN))
    assert 0.0 < held < J_MIN                                          # held, inside the band


@pytest.mark.parametrize("key,value", [("corner_guard", -1e-3), ("corner_guard", 0.5),
                                       ("corner_guard_below", 0.0), ("corner_guard_below", 2.0)])
def test_the_guards_keys_refuse_values_out_of_range(key, value):
    with pytest.raises(ParameterError, match=key):
        GelParams(**{key: value})
