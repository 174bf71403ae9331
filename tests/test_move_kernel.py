"""The symmetric step's node move in one compiled call (chemotaxis.batch.move).

The explicit move is the Python stage loop (:meth:`RKCMove.rkc_step`) to the bit, with
and without contact and across a rebuild of the neighbour list inside the move; the move
with the contact's core implicit matches its numpy reference (:meth:`RKCMove.imex_step`:
brute-force contact, dense Newton) to round-off; the IMEX RKC2 behind it is second order
and stable on RKC2's interval for any implicit stiffness; a move gives the same bits on
one and two threads and across a checkpoint resume; and a broken state still stops the
run with the check that names it.
"""

import pickle

import numba
import numpy as np
import pytest

from experiments.scenes import load_scene
from experiments.scenes.world import build_world
from gel_errors import StabilityError
from gels.rkc import imex_coefficients, imex_rkc_step, stability_bound, stages_for
from tests.touching_world import pressed_world

TWO_THREADS = pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="numba has one thread")


@pytest.fixture(scope="module")
def settled():
    """The pressed world after 5 T0 (its contacts settled) and its state."""
    world = pressed_world()
    world.run(5.0)
    b = world._batch
    assert world.contact.last_gel_pairs > 20 and world.contact.last_wall_contacts > 20
    return world, (b.node_positions.copy(), b.node_velocity.copy(), b.extra_force.copy())


def _reset(world, state):
    b = world._batch
    for array, value in zip((b.node_positions, b.node_velocity, b.extra_force), state):
        array[...] = value
    b.positions_changed()
    world._mechanics_state()


def _explicit_both_ways(world, state, h, s):
    move = world.stepper.move
    _reset(world, state)
    move._run(world, h, 1, s, False)
    kernel = world._batch.node_positions.copy()
    _reset(world, state)
    move.rkc_step(world, h, s)
    return kernel, world._batch.node_positions.copy()


@pytest.mark.parametrize("s", [2, 5, 9])
def test_the_compiled_explicit_move_is_the_python_stage_loop_to_the_bit(settled, s):
    world, state = settled
    kernel, python = _explicit_both_ways(world, state, 0.0625, s)
    assert kernel.tobytes() == python.tobytes()
    assert np.abs(kernel - state[0]).max() > 1e-4  # it moved


def test_the_compiled_move_without_contact_is_the_python_stage_loop_to_the_bit():
    _, scene, _ = load_scene("gel-in-solution", ["box.size=[16.0,16.0,10.0]", "gel.shape=[5,5,5]",
                                                 "gels=[{position=[8.0,8.0]}]", "gel.stretch=1.2"])
    world = build_world(scene, 0)[0]
    assert world.contact is None
    world.run(1.0)
    b = world._batch
    state = (b.node_positions.copy(), b.node_velocity.copy(), b.extra_force.copy())
    kernel, python = _explicit_both_ways(world, state, 0.0625, 4)
    assert kernel.tobytes() == python.tobytes()


def test_a_neighbour_list_rebuilt_inside_the_move_changes_no_bit(settled):
    """With a skin of 1e-4 L0 the list is rebuilt at nearly every stage of the move: the
    forces are the full search's either way, so the move is the same to the bit."""
    world, state = settled
    contact, move = world.contact, world.stepper.move
    normal, _ = _explicit_both_ways(world, state, 0.0625, 6)
    builds = move.counts[2]
    skin = contact.skin
    try:
        contact.skin = 1e-4
        rebuilt, python = _explicit_both_ways(world, state, 0.0625, 6)
    finally:
        contact.skin = skin
    assert move.counts[2] - builds >= 4
    assert rebuilt.tobytes() == normal.tobytes() == python.tobytes()


def test_the_implicit_move_matches_its_numpy_reference_to_round_off(settled):
    """At a half step small enough that the Newton tolerance is its floor (1e-13 L0) the
    kernel and the dense numpy reference solve the same stage equations to round-off; at
    the campaign's half step (0.0625) to the kernel's tolerance, 4e-6 h^3 = 1e-9 L0."""
    world, state = settled
    move = world.stepper.move
    for h, s, tol in ((0.003, 2, 1e-11), (0.0625, 3, 1e-7)):
        _reset(world, state)
        jumps = move.counts[6]
        assert move._run(world, h, 1, s, True) == 0
        assert move.counts[6] == jumps  # no force jump in this stage: the solution is unique
        kernel = world._batch.node_positions.copy()
        _reset(world, state)
        move.imex_step(world, h, s)
        reference = world._batch.node_positions
        assert np.abs(kernel - reference).max() < tol, (h, np.abs(kernel - reference).max())
        assert np.abs(kernel - state[0]).max() > 100 * tol


def test_the_implicit_move_takes_the_stages_of_the_gels_the_well_and_the_mobility_change(settled):
    world, state = settled
    _reset(world, state)
    move = world.stepper.move
    before = list(move.moves or [0, 0, 0])
    move.advance(world, 0.0625)
    assert move.moves[1] == before[1] + 1
    from chemotaxis.steppers.rkc_move import MOBILITY_CHANGE_PER_TRAVEL
    travel = float(np.abs(state[1]).max()) * 0.0625
    mismatch = MOBILITY_CHANGE_PER_TRAVEL * travel * world._contact_rate_bound
    assert world.n_sub == stages_for(0.0625 * (world._gel_rate + world._well_rate_bound
                                               + mismatch) / world.safety)
    assert world.n_sub < stages_for(0.0625 * (world._gel_rate + world._contact_rate_bound)
                                    / world.safety)


# -- the IMEX RKC2 scheme --------------------------------------------------------------


@pytest.mark.parametrize("s", [2, 3, 4, 5, 7, 10, 16, 25, 40])
def test_imex_rkc_is_stable_on_rkc2s_interval_for_any_implicit_stiffness(s):
    """The scalar test ``y' = z_E y + z_I y``: ``|R| <= 1`` for ``z_E`` in ``[-beta(s), 0]``
    and every ``z_I <= 0``, and the stiff limit damps (``|R(z_E, -inf)| < 1``)."""
    beta = stability_bound(s)

    def amp(ze, zi):
        return imex_rkc_step(1.0, 1.0, s, lambda y: ze * y, lambda y: zi * y,
                             lambda r, c: r / (1.0 - c * zi))
    worst = max(abs(amp(ze, zi)) for ze in np.linspace(-beta, 0.0, 41)
                for zi in -np.concatenate([[0.0], np.logspace(-3, 9, 49)]))
    assert worst <= 1.0 + 1e-12
    assert max(abs(amp(ze, -1e14)) for ze in np.linspace(-beta, 0.0, 11)) < 1.0


def test_imex_rkc_is_second_order_with_a_nonlinear_implicit_part():
    """``y' = A sin(y) + b + g(y)``: A symmetric negative (explicit), ``g`` a cubic spring
    towards ``y*`` (implicit, solved by Newton); the error against a fine reference falls
    as h^2 (measured 1.98-2.00); with the weights of Verwer et al. alone (the implicit
    part's first moment not 1/2) the method would be first order.  A stiffer spring drives
    the state onto the equilibrium of ``F_E + F_I``, which the method keeps to round-off
    (the test below)."""
    rng = np.random.default_rng(3)
    q = rng.standard_normal((5, 5))
    a = -(q @ q.T) / 5.0
    b = rng.uniform(-1.0, 1.0, 5)
    rest = rng.uniform(-0.5, 0.5, 5)
    y0 = rng.uniform(-0.5, 0.5, 5)
    stiff = 5.0

    def implicit(y):
        return -stiff * ((y - rest) + (y - rest) ** 3)

    def solve(r, c):
        y = r.copy()
        for _ in range(60):
            g = y - r - c * implicit(y)
            y = y - g / (1.0 + c * stiff * (1.0 + 3.0 * (y - rest) ** 2))
        return y

    def run(n, s=4, span=2.0):
        y = y0.copy()
        for _ in range(n):
            y = imex_rkc_step(y, span / n, s, lambda x: a @ np.sin(x) + b, implicit, solve)
        return y
    ref = run(4096)
    errors = np.array([np.abs(run(n) - ref).max() for n in (32, 64, 128)])
    orders = np.log2(errors[:-1] / errors[1:])
    assert orders == pytest.approx(2.0, abs=0.1), orders


def test_the_imex_weights_sum_to_rkc2s_and_keep_an_equilibrium():
    """Every stage's implicit weights sum to the explicit ones (one set of abscissae), so a
    state at which F_E + F_I = 0 stays put exactly."""
    for s in (2, 3, 6, 11):
        c1, mu, nu, mut, gt, kap, lam, rho = imex_coefficients(s)
        for j in range(2, s + 1):
            assert kap[j] + lam[j] + rho[j] + c1 == pytest.approx(mut[j] + gt[j], abs=1e-14)
        y = imex_rkc_step(np.array([2.0]), 0.3, s, lambda x: 3.0 * (x - 2.0) + 1.0,
                          lambda x: -5.0 * (x - 2.0) - 1.0,
                          lambda r, c: (r + c * (10.0 - 1.0)) / (1.0 + 5.0 * c))
        assert y[0] == pytest.approx(2.0, abs=1e-13)


# -- bits and stops -----------------------------------------------------------------------


def _run_pressed(threads, span=2.0, resume_at=None):
    before = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        world = pressed_world()
        if resume_at is not None:
            world.run(resume_at)
            world = pickle.loads(pickle.dumps(world))  # what a checkpoint keeps
        world.run(span)
        assert world.stepper.move.moves[1] > 0  # the implicit move ran
        b = world._batch
        return b.node_positions.tobytes() + b.U.tobytes() + b.W.tobytes() + world.grid.u.tobytes()
    finally:
        numba.set_num_threads(before)


@TWO_THREADS
def test_the_implicit_move_gives_the_same_bits_on_one_and_two_threads_and_on_resume():
    one = _run_pressed(1)
    assert _run_pressed(2) == one
    assert _run_pressed(1, resume_at=1.0) == one


def test_a_non_finite_velocity_in_an_implicit_move_still_stops_the_run_by_its_check():
    """The implicit stage solve fails on a NaN, the move falls back to the explicit one,
    which carries the NaN into the nodes; the next step's check names it."""
    world = pressed_world()
    world.run(1.0)
    move = world.stepper.move
    fallbacks = move.moves[2]
    world._batch.node_velocity[7, 0] = np.nan  # the state stays 'current' for the next step
    with pytest.raises(StabilityError) as err:
        for _ in range(3):
            world.step()
    assert err.value.check == "non_finite_positions"
    assert move.moves[2] >= fallbacks + 1  # each half move after the NaN fell back
