"""The symmetric world step: its parts against references, and its observed order.

The step ``M(dt/2) C(dt) M(dt/2)`` (docs/model.md, "Coupled step") is built from RKC2
for the node move M (:mod:`gels.rkc`) and the IMEX scheme ARS(2,2,2) for the chemistry C
(explicit exchange, transport and solution step, implicit reaction per element).  The
parts are checked against scipy references; the whole step by self-convergence on a
small world whose gel swells by about one L0 over the run, with each part held in turn
(issue 25): the earlier Heun step is first order even with the nodes held (the reaction
split off the transport), the symmetric step second order with the nodes held and with
them moving; the hand-over of cells at the step in which a surface crosses their centre
remains a first-order event, and the test measures how small it leaves the error.
"""

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.optimize import fsolve

from experiments.scenes import load_scene
from experiments.scenes.world import build_world
from gels.bz_reaction import bz_rates_one, implicit_stage_1
from gels.rkc import rkc_step, stability_bound, stages_for
from solution_field.grid import SolutionGrid

# -- RKC2 ------------------------------------------------------------------------------


@pytest.mark.parametrize("s", [2, 3, 5, 9])
def test_rkc_is_stable_on_its_interval_and_not_far_beyond(s):
    beta = stability_bound(s)
    z = np.linspace(-beta, 0.0, 2001)
    # the scalar test equation y' = z y with h = 1: one step multiplies y by R(z)
    amp = np.array([rkc_step(np.array([1.0]), np.array([zi]), 1.0, s,
                             lambda y, zi=zi: zi * y)[0] for zi in z])
    assert np.abs(amp).max() <= 1.0 + 1e-12
    beyond = 1.5 * beta  # beta is where T_s's argument reaches -1: a slightly safe bound
    grown = rkc_step(np.array([1.0]), np.array([-beyond]), 1.0, s, lambda y: -beyond * y)[0]
    assert abs(grown) > 1.0
    assert beta == pytest.approx(0.65 * s * s, rel=0.25)


def test_rkc_is_second_order_on_a_stiff_linear_system():
    # the fast mode's h lambda (2 to 0.5 over the ladder) needs more than the two stages
    # of the slowest rung's minimum
    a = np.array([[-1.0, 0.3, 0.0], [0.2, -0.5, 0.1], [0.0, 0.4, -40.0]])
    y0 = np.array([1.0, -0.5, 0.2])
    exact = expm(a) @ y0
    errors = []
    s = stages_for(40.0 / 20) + 1  # one method for the whole ladder
    for n in (20, 40, 80):
        h, y = 1.0 / n, y0.copy()
        for _ in range(n):
            y = rkc_step(y, a @ y, h, s, lambda x: a @ x)
        errors.append(np.abs(y - exact).max())
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert orders == pytest.approx(2.0, abs=0.15), orders


def test_stages_cover_the_rate_with_the_fewest():
    for rate in (0.0, 1.0, 1.9, 2.5, 40.0, 700.0):
        s = stages_for(rate)
        assert stability_bound(s) >= rate
        assert s == 2 or stability_bound(s - 1) < rate


# -- the implicit reaction stage ---------------------------------------------------------

EPS, Q, F = 0.354, 9.52e-5, 0.7


@pytest.mark.parametrize("b_u, b_v, phi, c", [
    (0.3, 0.05, 0.12, 0.05), (1e-4, 0.02, 0.15, 0.1), (2e-5, 0.08, 0.2, 0.03),
    (0.7, 0.2, 0.1, 0.2), (-5e-5, 0.03, 0.13, 0.05)])
def test_implicit_stage_solves_its_equation_as_scipy_does(b_u, b_v, phi, c):
    a = 1.0 - phi
    u, v, it = implicit_stage_1(b_u, b_v, a, 0.0, c, EPS, Q, F)
    assert it <= 40
    ru, rv = bz_rates_one(u, v, a, 0.0, EPS, Q, F)
    assert u - c * ru - b_u == pytest.approx(0.0, abs=1e-13)
    assert v - c * rv - b_v == pytest.approx(0.0, abs=1e-13)
    assert u > -Q * a * a

    def residual(y):
        r = bz_rates_one(y[0], y[1], a, 0.0, EPS, Q, F)
        return [y[0] - c * r[0] - b_u, y[1] - c * r[1] - b_v]
    ref = fsolve(residual, [u * 1.01 + 1e-6, v * 0.99], xtol=1e-14)
    assert u == pytest.approx(ref[0], rel=1e-8, abs=1e-13)
    assert v == pytest.approx(ref[1], rel=1e-8, abs=1e-13)


# -- the grid's two stages ------------------------------------------------------------------


def test_grid_stages_are_heun_for_linear_diffusion():
    """Every two-stage explicit method of order two gives ``I + dt L + dt^2 L^2 / 2`` on a
    linear operator L: the IMEX stages of the grid equal its Heun step, wall loss too."""
    rng = np.random.default_rng(4)
    u0 = rng.random((9, 8, 7))
    dt, gamma = 0.1, 1.0 - 1.0 / np.sqrt(2.0)
    delta = 1.0 - 1.0 / (2.0 * gamma)
    heun = SolutionGrid((9, 8, 7), reaction="none", u0=u0)
    heun.start_heun()
    heun.step(dt)
    heun.step(dt)
    heun.finish_heun()
    ars = SolutionGrid((9, 8, 7), reaction="none", u0=u0)
    ars.start_stages()
    ars.step(gamma * dt)
    ars.next_stage()
    ars.step(dt)
    ars.finish_stages(delta / gamma, 1.0 - delta)
    assert np.abs(ars.u - heun.u).max() < 1e-14
    assert ars.last_wall_loss == pytest.approx(heun.last_wall_loss, rel=1e-12)


# -- the whole step --------------------------------------------------------------------


def _end_state(coupling, dt, config, t_end=4.0):
    overrides = ["box.size=[16.0,16.0,10.0]", "gel.shape=[5,5,5]",
                 "gels=[{position=[8.0,8.0]}]", f"run.dt={dt}", f"run.coupling={coupling}",
                 "chemistry.u0=0.3", "chemistry.v0=0.05", "chemistry.noise=0.0"]
    _, scene, _ = load_scene("gel-in-solution", overrides)
    world, _ = build_world(scene, 0)
    world.hold_nodes = config == "held"
    world.hold_occupancy = config == "no-handover"
    world.invalidate_state()
    r0 = world.gels[0].node_positions.copy()
    world.run(t_end)
    b = world._batch
    moved = float(np.abs(b.node_positions - r0).max())
    assert world.budget["max_step_residual"] < 1e-13
    return np.concatenate([b.U, b.W, world.grid.u.ravel()]), moved


def _ladder(coupling, config):
    runs = [_end_state(coupling, dt, config) for dt in (0.08, 0.04, 0.02, 0.01)]
    states = [s for s, _ in runs]
    diffs = np.array([np.linalg.norm(a - b) / np.linalg.norm(states[-1])
                      for a, b in zip(states, states[1:])])
    return diffs, np.log2(diffs[:-1] / diffs[1:]), min(m for _, m in runs)


def test_the_heun_step_is_first_order_even_with_the_nodes_held():
    _, orders, moved = _ladder("heun", "held")
    assert moved == 0.0
    assert orders == pytest.approx(1.0, abs=0.2), orders


def test_the_symmetric_step_is_second_order_with_the_nodes_held():
    _, orders, _ = _ladder("symmetric", "held")
    assert orders.min() >= 1.8, orders


def test_the_symmetric_step_is_second_order_with_moving_gels():
    """The gel swells by about one L0; the cells keep their owners (no hand-over)."""
    _, orders, moved = _ladder("symmetric", "no-handover")
    assert moved > 0.5
    assert orders.min() >= 1.8, orders


def test_with_the_hand_over_the_symmetric_step_errs_far_less_than_heun():
    """The hand-over stays a first-order event; with it, on every rung of the ladder the
    symmetric step's self-convergence difference is at least ten times below Heun's."""
    sym, _, _ = _ladder("symmetric", "all")
    heun, _, _ = _ladder("heun", "all")
    assert (sym * 10 < heun).all(), (sym, heun)


def test_a_fast_move_is_cut_into_parts_that_each_travel_at_most_the_limit(monkeypatch):
    """A move whose nodes would travel more than MAX_NODE_MOVE in one RKC2 step is cut into
    parts (a collapsing 8^3 gel inverted an element otherwise); the parts follow the same
    flow, so the gel ends where the single step puts it, to the step's own error."""
    import chemotaxis.steppers.rkc_move as move_module

    def swelling_world():
        _, scene, _ = load_scene("gel-in-solution", [
            "box.size=[24.0,24.0,14.0]", "gel.shape=[5,5,5]", "gels=[{position=[12.0,12.0]}]",
            "gel.stretch=1.6", "chemistry.noise=0.0"])
        return build_world(scene, 0)[0]

    single = swelling_world()
    single.run(1.0)
    monkeypatch.setattr(move_module, "MAX_NODE_MOVE", 0.005)
    parted = swelling_world()
    seen = []
    move = parted.stepper.move
    run = move._run   # the compiled move: all parts of a half step in one call

    def recording_run(world, h, parts, s, implicit):
        seen.append((h, parts, float(np.abs(world._batch.node_velocity).max())))
        return run(world, h, parts, s, implicit)
    monkeypatch.setattr(move, "_run", recording_run)
    parted.run(1.0)
    assert sum(p for _, p, _ in seen) > 2 * parted.step_count  # more than one part per half step
    first = seen[0]
    assert first[0] * first[2] <= 0.005 * (1 + 1e-12)
    moved = np.abs(single.gels[0].node_positions - parted.gels[0].node_positions).max()
    travel = np.abs(single.gels[0].node_positions - swelling_world().gels[0].node_positions).max()
    # measured 3.5e-3 of the travel: the single step's own error over this fast swelling;
    # parts that broke the motion (a wrong share of h) would miss by a good part of it
    assert travel > 0.1 and moved < 1e-2 * travel


# -- touching gels: the contact's core implicit in the move (issue 40) -------------------------


def _touching_end_state(dt, config, implicit, t_end=4.0):
    from tests.touching_world import pressed_world
    world = pressed_world(dt, ["chemistry.noise=0.0"])
    world.stepper.move.implicit_contact = implicit
    world.hold_occupancy = config == "no-handover"
    world.invalidate_state()
    world.run(t_end)
    b = world._batch
    assert world.budget["max_step_residual"] < 1e-13
    return np.concatenate([b.U, b.W, world.grid.u.ravel()]), world.stepper.move.moves


def _touching_ladder(config, implicit):
    runs = [_touching_end_state(dt, config, implicit) for dt in (0.08, 0.04, 0.02, 0.01)]
    states = [s for s, _ in runs]
    diffs = np.array([np.linalg.norm(a - b) / np.linalg.norm(states[-1])
                      for a, b in zip(states, states[1:])])
    return diffs, runs[-1][1]


def test_touching_gels_with_the_core_implicit_converge_at_second_order():
    """Two gels swelling into each other and into the walls (about 50 node-gel pairs and
    50 node-wall contacts in the core) over 4 T0, the cells keeping their owners: with the
    contact's core implicit the self-convergence is second order (measured 2.49, 2.22); the
    explicit move, its stages covering the contact's rate, is irregular (0.91, 2.31)."""
    diffs, moves = _touching_ladder("no-handover", True)
    assert moves[1] > 0 and moves[0] == 0  # every move implicit
    orders = np.log2(diffs[:-1] / diffs[1:])
    assert orders.min() >= 1.8, orders


def test_touching_gels_with_everything_on_err_no_more_than_the_explicit_move():
    """With the hand-over too, the implicit move's self-convergence differences are at most
    those of the explicit move on every rung but for round-off of the jumps (measured 0.71,
    0.33 and 0.96 times the explicit's), and over the ladder the order is about two
    (log2(d_0.08 / d_0.02) / 2 measured 2.48)."""
    implicit, _ = _touching_ladder("all", True)
    explicit, _ = _touching_ladder("all", False)
    assert (implicit <= 1.1 * explicit).all(), (implicit, explicit)
    assert np.log2(implicit[0] / implicit[2]) / 2 >= 1.8, implicit
