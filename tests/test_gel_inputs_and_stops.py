"""Bad inputs give errors naming the parameter; an unstable dt stops with the limit."""

import math

import numpy as np
import pytest

from gels import Gel, GelParams, ParameterError, StabilityError, box_mesh
from gels.checks import check_mechanics, mechanical_rate
from gels.stepping import SingleGelStepper


@pytest.mark.parametrize("key,value,fragment", [
    ("phi0", 0.0, "0 < phi0 < 1"), ("phi0", 1.0, "0 < phi0 < 1"), ("phi0", -0.2, "phi0"),
    ("c0v0", 0.0, "c0v0 > 0"), ("c0v0", -1e-3, "c0v0 > 0"), ("lambda0", 0.0, "lambda0 > 0"),
    ("chi0", math.nan, "finite"), ("chi1", math.inf, "finite"), ("phi0", "a", "finite"),
])
def test_bad_gel_parameter_names_parameter_value_and_range(key, value, fragment):
    with pytest.raises(ParameterError) as err:
        GelParams(**{key: value})
    assert key in str(err.value) and fragment in str(err.value)
    assert err.value.name == key


def test_unknown_parameter_key_is_refused():
    with pytest.raises(ParameterError, match="'chi_zero'.*one of"):
        GelParams.from_mapping({"chi_zero": 0.3})


def test_temperature_needs_enthalpy_and_entropy():
    with pytest.raises(ParameterError, match="delta_h"):
        GelParams(temperature=300.0)
    with pytest.raises(ParameterError, match="temperature"):
        GelParams(temperature=-5.0, delta_h=1.0, delta_s=0.0)
    assert GelParams(temperature=300.0, delta_h=150.0, delta_s=0.1).chi0 == pytest.approx(0.4)


@pytest.mark.parametrize("shape", [(1, 4, 4), (4, 0, 4), (4, 4), (4, 4, 2.5), "abc"])
def test_lattice_needs_at_least_two_nodes_per_axis(shape):
    with pytest.raises(ParameterError, match="shape"):
        box_mesh(shape)


def test_bad_dt_and_substeps_are_refused():
    gel = Gel(box_mesh((3, 3, 3)))
    for kwargs, name in [({"dt": 0.0}, "dt"), ({"dt": math.nan}, "dt"),
                         ({"dt": 0.1, "mechanics_substeps": 0}, "mechanics_substeps"),
                         ({"dt": 0.1, "safety": 2.0}, "safety")]:
        with pytest.raises(ParameterError, match=name):
            SingleGelStepper(gel, **kwargs)


def _dense_rate(gel):
    """Largest |eigenvalue| of the full finite-difference Jacobian of r -> dr/dt."""
    pos0 = gel.node_positions.copy()
    n = pos0.size
    jac = np.zeros((n, n))
    h = 1e-6
    for i in range(n):
        e = np.zeros(n)
        e[i] = h
        vel = []
        for sign in (1, -1):
            gel.node_positions = np.ascontiguousarray(pos0 + sign * e.reshape(pos0.shape))
            gel.update_geometry()
            vel.append(gel.compute_velocity().ravel().copy())
        jac[:, i] = (vel[0] - vel[1]) / (2 * h)
    gel.node_positions = pos0
    gel.update_geometry()
    return np.abs(np.linalg.eigvals(jac)).max()


def test_mechanical_rate_estimate_matches_dense_eigenvalues():
    for stretch in (1.0, 1.266):
        gel = Gel(box_mesh((3, 3, 4)), stretch=stretch)
        exact = _dense_rate(gel)
        # power iteration converges from below; 60 iterations reach ~1 %
        assert mechanical_rate(gel) == pytest.approx(exact, rel=0.02)


def test_dt_above_mechanical_limit_stops_with_check_and_limit():
    gel = Gel(box_mesh((4, 4, 4)))
    stepper = SingleGelStepper(gel, 1.0)
    with pytest.raises(StabilityError) as err:
        stepper.step()
    assert err.value.check == "dt_above_mechanical_limit"
    assert "dt <=" in str(err.value.limit) and "mechanics_substeps" in str(err.value)


def test_auto_substeps_make_a_large_dt_stable():
    gel = Gel(box_mesh((4, 4, 4)))
    stepper = SingleGelStepper(gel, 1.0, mechanics_substeps="auto")
    stepper.run(50.0)
    assert stepper.max_substeps_used >= 10
    assert np.isfinite(gel.node_positions).all()


def test_limit_is_sharp_explicit_euler_blows_up_just_above_it():
    """Bypassing the check, dt = 1.3 x limit diverges while 0.9 x limit converges."""
    results = {}
    for factor in (0.9, 1.3):
        gel = Gel(box_mesh((3, 3, 3)), stretch=1.2)
        limit = 2.0 / _dense_rate(gel)
        dt = factor * limit
        for _ in range(200):
            gel.update_geometry()
            gel.compute_velocity()
            gel.move_nodes(dt)
        gel.update_geometry()
        results[factor] = np.abs(gel.node_velocity).max()
    assert results[0.9] < 1e-6
    assert not results[1.3] < 1e-3  # grew or turned into NaN


def test_checks_name_inverted_elements_and_phi_out_of_range():
    gel = Gel(box_mesh((3, 3, 3)))
    gel.node_positions[13] += np.array([2.5, 0.0, 0.0])  # push the centre node through
    gel.update_geometry()
    with pytest.raises(StabilityError) as err:
        check_mechanics(gel, step=7, time=0.7)
    assert err.value.check == "inverted_element" and "element" in err.value.where
    assert "step 7" in str(err.value)
    gel = Gel(box_mesh((3, 3, 3)), stretch=0.5)  # phi = 8 phi0 > 1
    with pytest.raises(StabilityError) as err:
        check_mechanics(gel)
    assert err.value.check == "phi_range"
    gel = Gel(box_mesh((3, 3, 3)))
    gel.node_positions[0, 0] = np.nan
    with pytest.raises(StabilityError, match="non_finite_positions"):
        check_mechanics(gel)


def test_phi_change_trigger_validates_and_re_estimates_the_limit():
    gel = Gel(box_mesh((3, 3, 3)), GelParams(), stretch=1.0)  # swells a lot from phi0
    for bad in (0.0, 1.0, -0.1, float("nan")):
        with pytest.raises(ParameterError, match="limit_phi_change"):
            SingleGelStepper(gel, 0.01, limit_phi_change=bad)
    plain = SingleGelStepper(gel, 0.05, mechanics_substeps="auto", limit_every=1000)
    plain.run(20.0)
    gel = Gel(box_mesh((3, 3, 3)), GelParams(), stretch=1.0)
    trig = SingleGelStepper(gel, 0.05, mechanics_substeps="auto", limit_every=1000,
                            limit_phi_change=0.1)
    trig.run(20.0)
    assert plain.limit_estimates == 1
    # phi falls from 0.139 towards 0.068: at least ln(2)/ln(1/0.9) ~ 6 re-estimates
    assert trig.limit_estimates >= 6
