"""The thermal gel with catalyst-tipped filaments (the homeostat of review Fig. 4).

The start state is at rest, the temperature step is exact, the cycle is a limit
cycle reached from different starts, the heating branch lies above the cooling
branch, and moving the interface or changing the heating rate moves period and
amplitude in the measured directions.
"""

import numpy as np
import pytest

from analysis.homeostat import branch_heights, cycle_summary, cycles
from experiments.scenes import load_scene
from experiments.runs.lone_gel import build_gel, run_single_gel
from gels import ParameterError



def _spacing_at_start():
    """Lattice spacing of the scene's gel in free-swelling equilibrium at its start T."""
    from gels.equilibrium import equilibrium_stretch
    from gels.params import GelParams
    _, scene, _ = load_scene("thermal-filaments")
    return equilibrium_stretch(GelParams.from_mapping(scene["gel"]["params"]))


SPACING_AT_START = _spacing_at_start()


def _run(*overrides, t_end=None):
    _, scene, _ = load_scene("thermal-filaments", overrides)
    if t_end is not None:
        scene["run"]["t_end"] = t_end
    ds, _, error = run_single_gel(scene)
    assert error is None
    return ds


def test_start_state_is_at_rest_without_heating():
    _, scene, _ = load_scene("thermal-filaments", ["chemistry.heating_rate=0"])
    gel = build_gel(scene)
    assert gel.filaments.delta == pytest.approx(SPACING_AT_START, rel=1e-12)
    assert np.abs(gel.total_force()).max() < 1e-13
    ds = _run("chemistry.heating_rate=0", t_end=100.0)
    assert np.all(ds.temperature.values == 295.15)
    assert float(np.ptp(ds.tip_height.values)) < 1e-10
    assert float(np.ptp(ds.thickness.values)) < 1e-10


def test_temperature_step_is_exact():
    """With every tip always above (or below) the plane, T follows the linear ODE exactly."""
    heat, tau, ambient = 0.2, 50.0, 295.15
    ds = _run("chemistry.interface_height=-100.0", t_end=20.0)
    t = ds.time.values
    expected = ambient + heat * tau * (1.0 - np.exp(-t / tau))
    np.testing.assert_allclose(ds.temperature.values[:, 0], expected, rtol=1e-13)
    ds = _run("chemistry.interface_height=100.0", "chemistry.start_temperature=300.0", t_end=20.0)
    expected = ambient + (300.0 - ambient) * np.exp(-ds.time.values / tau)
    np.testing.assert_allclose(ds.temperature.values[:, 0], expected, rtol=1e-13)


@pytest.fixture(scope="module")
def default_cycle():
    return _run()


def test_heating_gives_a_limit_cycle_reached_from_different_starts(default_cycle):
    starts = {
        "swollen at 22 C": default_cycle,
        "swollen but hot": _run("chemistry.start_temperature=303.5"),
        "collapsed and warm": _run("chemistry.start_temperature=301.0", "gel.stretch=0.75",
                                   f"filaments.delta={SPACING_AT_START!r}"),
    }
    summaries = {name: cycle_summary(ds) for name, ds in starts.items()}
    ref = summaries["swollen at 22 C"]
    assert ref["n_cycles"] >= 8
    assert 55.0 < ref["period"] < 62.0  # the documented cycle: about 58 T0
    assert 2.2 < ref["temperature_amplitude"] < 2.8
    for name, s in summaries.items():
        assert s["converged"], name
        for key in ("period", "temperature_amplitude", "tip_amplitude"):
            assert s[key] == pytest.approx(ref[key], rel=0.01), (name, key)


def test_tips_are_higher_while_heating_than_while_cooling(default_cycle):
    s = cycle_summary(default_cycle)
    for frac in (0.25, 0.5, 0.75):
        temperature = s["temperature_min"] + frac * s["temperature_amplitude"]
        heating, cooling = branch_heights(default_cycle, temperature)
        assert heating > cooling + 0.1, frac


def test_tips_cross_the_interface_every_cycle(default_cycle):
    table = cycles(default_cycle)
    level = default_cycle.attrs["interface_height"]
    assert np.all(table.tip_height_max > level) and np.all(table.tip_height_min < level)


@pytest.mark.slow
def test_interface_height_and_heating_rate_trends():
    """Raising the plane shortens the cycle and shrinks its T amplitude; heating faster
    shortens it and widens the amplitude (measured; see the closing note's table)."""
    by_plane = [cycle_summary(_run(f"chemistry.interface_height={z}", t_end=500.0))
                for z in (6.3, 6.5, 6.7)]
    periods = [s["period"] for s in by_plane]
    amps = [s["temperature_amplitude"] for s in by_plane]
    assert periods[0] > periods[1] > periods[2]
    assert amps[0] > amps[1] > amps[2]
    by_rate = [cycle_summary(_run(f"chemistry.heating_rate={h}", t_end=500.0))
               for h in (0.2, 0.3)]
    assert by_rate[0]["period"] > by_rate[1]["period"]
    assert by_rate[0]["temperature_amplitude"] < by_rate[1]["temperature_amplitude"]


@pytest.mark.slow
def test_filament_bonds_lengthen_the_cycle_and_the_angle_term_does_not_matter(default_cycle):
    """Measured: 47.4 T0 without filament forces, 58.3 with bonds only, 58.4 with both."""
    bare = cycle_summary(_run("filaments.kb=0", "filaments.ka=0"))
    bonds = cycle_summary(_run("filaments.ka=0"))
    full = cycle_summary(default_cycle)
    assert bare["period"] < 0.9 * full["period"]
    assert bonds["period"] == pytest.approx(full["period"], rel=0.01)


def test_continuous_transition_settles_on_the_plane():
    """With R 20's chi1 = 0.518 (a continuous transition) the relay loop stops oscillating.

    Measured: one overshoot, then from t = 68 T0 the tips chatter on the plane within
    4e-4 L0 and T within 0.02 K of 301.98 K (against 0.87 L0 and 2.5 K in the cycle).
    """
    ds = _run("gel.params.chi1=0.518", "chemistry.interface_height=7.4", t_end=500.0)
    late = ds.sel(time=slice(400.0, None))
    assert float(np.ptp(late.temperature.values)) < 0.05
    assert float(np.ptp(late.tip_height.values)) < 1e-3
    assert float(abs(late.tip_height.mean() - 7.4)) < 1e-3


def test_bad_thermal_inputs_are_refused():
    with pytest.raises(ParameterError, match="chemistry.heating_rate"):
        _run("chemistry.heating_rate=10.0")  # 295.15 + 10 * 50 K is past boiling
    with pytest.raises(ParameterError, match="chemistry.cooling_time"):
        _run("chemistry.cooling_time=0")
    with pytest.raises(ParameterError, match="chemistry.gate"):
        _run("chemistry.gate='all'")
    with pytest.raises(ParameterError, match="chemistry.height"):
        _run("chemistry.height=3")
    with pytest.raises(ParameterError, match="filaments.spacing"):
        _run("filaments.spacing=3")
    _, scene, _ = load_scene("thermal-filaments")
    del scene["filaments"]
    with pytest.raises(ParameterError, match="filaments"):
        build_gel(scene)
    _, scene, _ = load_scene("thermal-filaments", ["gel.floor='glued'"])
    with pytest.raises(ParameterError, match="gel.floor"):
        build_gel(scene)


@pytest.mark.slow
def test_cycle_converges_as_dt_shrinks():
    """Measured: period errors 4.2e-3 (dt 0.05) and 2.2e-3 (0.025, the scene's) against
    dt = 0.003125, and 2.9e-4 at 0.00625: about first order, as the tips switch the
    heating at step boundaries and the mechanics is explicit."""
    from studies.science.homeostat import dt_ladder
    table = dt_ladder(600.0, ladder=(0.05, 0.025), reference=0.00625)
    err = table.period_error.values
    assert err[0] < 1e-2 and err[1] < 5e-3
    assert err[1] < err[0]


def test_heating_gates_fraction_and_any():
    _, scene, _ = load_scene("thermal-filaments")
    gel = build_gel(scene)
    chem = gel.chemistry
    top = gel.filaments.chains[:, -1]
    gel.node_positions[top[0], 2] += 2.0  # first tip well above the plane, the others below
    gel.node_positions[top[1:], 2] -= 2.0
    assert chem.fraction_above(gel) == pytest.approx(1.0 / 3.0)
    chem.gate = "any"
    assert chem.fraction_above(gel) == 1.0
    gel.node_positions[top[0], 2] -= 4.0
    assert chem.fraction_above(gel) == 0.0
