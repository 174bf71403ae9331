"""The time steppers give the stored bits, on one thread and on two.

The stored runs (tests/stepper_reference.py) were first made by commit b2b5053, when the
three couplings were methods of :class:`chemotaxis.world.World`, and each stepper
reproduced them bit for bit; they were rewritten once, when the element pass's
arithmetic changed at round-off (issue 30, :mod:`gels.element_block`).  A checkpoint that
b2b5053 wrote continues to the stored state.
"""

import numba
import numpy as np
import pytest

from chemotaxis.output.checkpoint import load_checkpoint
from tests.stepper_reference import (CASES, CHECKPOINT, CHECKPOINT_MADE_BY, REFERENCE,
                                     RESUME_END, run_case, state_of)

THREADS = [1, pytest.param(2, marks=pytest.mark.skipif(
    numba.config.NUMBA_NUM_THREADS < 2, reason="numba has one thread"))]


@pytest.fixture
def threads(request):
    before = numba.get_num_threads()
    numba.set_num_threads(request.param)
    yield request.param
    numba.set_num_threads(before)


def _assert_same_bits(now, prefix):
    ref = np.load(REFERENCE)
    keys = [k.split("/", 1)[1] for k in ref.files if k.startswith(prefix + "/")]
    assert sorted(keys) == sorted(now), (keys, sorted(now))
    for key in keys:
        want = ref[f"{prefix}/{key}"]
        got = np.asarray(now[key])
        assert got.shape == want.shape and got.dtype == want.dtype, key
        if got.tobytes() != want.tobytes():
            diff = np.abs(got.astype(float) - want.astype(float)).max()
            pytest.fail(f"{prefix}: {key} differs from the stored bits (max |diff| {diff:.3g})")


@pytest.mark.parametrize("threads", THREADS, indirect=True)
@pytest.mark.parametrize("case", sorted(CASES))
def test_each_stepper_reproduces_the_stored_bits(case, threads):
    _assert_same_bits(run_case(case), case)


@pytest.mark.parametrize("threads", THREADS, indirect=True)
def test_a_checkpoint_written_before_the_move_continues_bit_identically(threads):
    world, _, meta = load_checkpoint(CHECKPOINT)
    assert meta == {"made_by": CHECKPOINT_MADE_BY}
    assert "_stepper" not in world.__dict__
    world.run(RESUME_END)
    _assert_same_bits(state_of(world), "resume")


def test_the_stored_bits_are_not_those_of_another_scheme():
    """The comparison can fail: the Heun case run with the Euler stepper differs."""
    from tests.stepper_reference import build, CASES as cases
    scene, overrides, span = cases["heun"]
    world = build(scene, overrides)
    world.coupling = "euler"
    world.run(span)
    ref = np.load(REFERENCE)
    assert world.grid.u.tobytes() != ref["heun/u"].tobytes()
