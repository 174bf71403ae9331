"""Bad input to the solution grid is refused with a ParameterError naming the parameter,
and a dt above the explicit limit with a StabilityError naming the limit."""

import numpy as np
import pytest

from gel_errors import ParameterError, StabilityError
from solution_field import SolutionGrid, Walls, WallCondition

SHAPE = (16, 16, 16)


@pytest.mark.parametrize("kwargs,name", [
    ({"shape": (16, 16)}, "shape"),
    ({"shape": (2, 16, 16)}, "shape"),
    ({"shape": (16.5, 16, 16)}, "shape"),
    ({"shape": (True, 16, 16)}, "shape"),
    ({"shape": 16}, "shape"),
    ({"h": 0.0}, "h"),
    ({"h": -1.0}, "h"),
    ({"h": float("nan")}, "h"),
    ({"h": "one"}, "h"),
    ({"walls": {"x-": "periodic"}}, "walls['x-'].kind"),
    ({"walls": {"top": "fixed"}}, "wall face"),
    ({"walls": {"x+": ("fixed", float("inf"))}}, "walls['x+'].value"),
    ({"walls": {"floor": ("no_flux", 1.0)}}, "walls['z-'].value"),
    ({"walls": {"y-": {"kind": "fixed", "valeu": 1.0}}}, "walls['y-']"),
    ({"walls": {"y-": 3}}, "walls['y-']"),
    ({"walls": ["fixed"] * 6}, "walls"),
    ({"reaction": "autocatalysis"}, "reaction"),
    ({"reaction": "linear_decay"}, "rate"),
    ({"reaction": "linear_decay", "rate": -1.0}, "rate"),
    ({"reaction": "linear_decay", "rate": float("nan")}, "rate"),
    ({"reaction": "disproportionation", "rate": 0.0}, "rate"),
    ({"reaction": "disproportionation", "rate": -0.3}, "rate"),
    ({"reaction": "disproportionation", "rate": 101.0}, "rate"),
    ({"reaction": "none", "rate": 2.0}, "rate"),
    ({"method": "implicit"}, "method"),
    ({"method": "spectral", "walls": {"x-": ("fixed", 1.0)}}, "walls"),
    ({"u0": np.zeros((4, 4, 4))}, "u"),
])
def test_bad_parameters_raise_parameter_error_naming_the_parameter(kwargs, name):
    args = {"shape": SHAPE, **kwargs}
    with pytest.raises(ParameterError) as info:
        SolutionGrid(args.pop("shape"), **args)
    assert f"parameter {name!r}" in str(info.value)
    assert "allowed" in str(info.value)


def test_bad_occupancy_and_dt_raise_parameter_error():
    grid = SolutionGrid(SHAPE)
    with pytest.raises(ParameterError, match="'occupancy'"):
        grid.set_occupancy(np.zeros((4, 4, 4), bool))
    with pytest.raises(ParameterError, match="'occupancy'"):
        grid.set_occupancy(np.full(SHAPE, 2))
    with pytest.raises(ParameterError, match="'occupancy'"):
        grid.set_occupancy(np.zeros(SHAPE, float))
    for dt in (0.0, -0.1, float("nan")):
        with pytest.raises(ParameterError, match="'dt'"):
            grid.step(dt)


def test_spectral_method_refuses_occupied_cells():
    grid = SolutionGrid(SHAPE, method="spectral")
    mask = np.zeros(SHAPE, bool)
    grid.set_occupancy(mask)  # no cells occupied: fine
    mask[5:8, 5:8, 0:3] = True
    with pytest.raises(ParameterError, match="'occupancy'.*27 occupied cells.*explicit"):
        grid.set_occupancy(mask)


def test_wall_kinds_accept_aliases_and_default_is_the_reviews_setting():
    walls = Walls.default()
    assert walls.kinds() == ("fixed",) * 4 + ("no_flux",) * 2
    assert walls.fixed_values_are_zero
    assert Walls.from_mapping({"ceiling": "dirichlet"})["z+"] == WallCondition("fixed", 0.0, "z+")
    assert Walls.from_mapping({"x-": "Neumann"})["x-"].kind == "no_flux"


@pytest.mark.parametrize("reaction,rate,u0,limit", [
    ("none", None, 1.0, 1.0 / 6.0),                       # h^2/6
    ("linear_decay", 50.0, 1.0, 2.0 / (12.0 + 50.0)),     # 2/(12/h^2 + k)
    ("disproportionation", None, 100.0, 2.0 / (12.0 + 200.0)),  # 2/(12/h^2 + 2 max u)
    ("disproportionation", 0.3, 100.0, 2.0 / (12.0 + 60.0)),  # 2/(12/h^2 + 2 k max u)
])
def test_dt_above_explicit_limit_raises_stability_error_naming_the_limit(reaction, rate, u0,
                                                                           limit):
    grid = SolutionGrid(SHAPE, reaction=reaction, rate=rate, u0=u0)
    # rel 1e-15: the same closed formula, evaluated in a different order (a rounding or two)
    assert grid.dt_limit() == pytest.approx(limit, rel=1e-15)
    before = grid.u.copy()
    with pytest.raises(StabilityError) as info:
        grid.step(1.01 * limit, step_index=7, time=0.5)
    err = info.value
    assert err.check == "dt_above_limit"
    assert err.limit == pytest.approx(limit, rel=1e-15)
    assert err.value == 1.01 * limit and err.step == 7
    assert "limit" in str(err) and err.hint
    assert np.array_equal(grid.u, before) and grid.steps_taken == 0  # nothing changed
    grid.step(limit)  # exactly at the limit is allowed


def test_spectral_method_takes_steps_far_above_the_explicit_limit():
    rng = np.random.default_rng(1)
    grid = SolutionGrid(SHAPE, method="spectral", u0=rng.random(SHAPE))
    assert grid.dt_limit() == np.inf
    grid.step(50.0)
    assert np.all(np.isfinite(grid.u)) and grid.u.min() >= 0.0 and grid.u.max() < 1.0


@pytest.mark.parametrize("hot_cell_occupied", [False, True])
def test_flagged_limit_check_decides_as_the_exact_formula(hot_cell_occupied):
    # The step flags cells above the largest |u| its dt allows and runs the exact test
    # only then; it must raise exactly when dt > limit (1 + slack) with the limit from the
    # max |u| of the active cells, at any distance from the limit.
    from solution_field.grid import DT_LIMIT_SLACK
    rng = np.random.default_rng(5)
    u0 = rng.uniform(0.0, 1.0, SHAPE)
    u0[2, 3, 1] = 40.0  # the hottest cell sets the limit unless it is occupied
    mask = np.zeros(SHAPE, dtype=bool)
    mask[2, 3, 1] = hot_cell_occupied
    top = float(u0[~mask].max())
    limit = 2.0 / (12.0 + 2.0 * top)
    raised_at = []
    for rel in (-1e-6, -1e-9, -1e-12, -1e-14, 0.0, 1e-14, 1e-12, 1e-11, 1e-9, 1e-6):
        grid = SolutionGrid(SHAPE, u0=u0)
        grid.set_occupancy(mask)
        dt = limit * (1.0 + rel)
        expected = dt > (2.0 / (12.0 + grid.reaction.stiffness(top))) * (1.0 + DT_LIMIT_SLACK)
        try:
            grid.step(dt)
            raised = False
        except StabilityError as err:
            assert err.check == "dt_above_limit" and err.limit == pytest.approx(limit)
            raised = True
        assert raised == expected, rel
        raised_at.append(raised)
    assert raised_at == [False] * 7 + [True] * 3  # the slack is 1e-12: up to it passes


def test_dt_beyond_the_diffusion_limit_alone_is_refused_with_any_u():
    # dt > h^2/6: no |u| makes the step stable, so the flag is off and the exact test runs
    grid = SolutionGrid(SHAPE, u0=1e-6)
    with pytest.raises(StabilityError) as info:
        grid.step(1.001 / 6.0)
    assert info.value.check == "dt_above_limit"
    assert info.value.limit == pytest.approx(2.0 / (12.0 + 2e-6), rel=1e-12)

