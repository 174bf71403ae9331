"""The stored runs of the time steppers' bit test (tests/test_stepper_bits.py).

First made by the code before the steppers left the World (commit b2b5053), which the
steppers then reproduced bit for bit.  Rewritten once since, when the element pass began
to work on blocks of elements in coordinates relative to each element's first node
(:mod:`gels.element_block`, issue 30): that changed every node force at round-off, so
every stored number moved at round-off (positions by up to 1.5e-13 L0 after 3 T0, 7e-15
in the Euler and Heun cases; U by up to 2.4e-14; the budget by up to 1e-13), and the cases
were rerun by the new code and the b2b5053 checkpoint continued by it.  Rewrite with

    python tests/stepper_reference.py --write

only after a deliberate change of the bits; the writer checks that one and two threads
agree, and keeps the old checkpoint (continuing it) unless ``--new-checkpoint --made-by
COMMIT`` is given (then also set :data:`CHECKPOINT_MADE_BY` to COMMIT).

Each case is a short run of a scene with small gels on a coarse grid; the file holds the
final node positions, U, W and grid u (as arrays) and the budget.  One more case is a
world pickled half-way by b2b5053 (a checkpoint of the old format) and the state its
continuation reaches, so a resume of a checkpoint written before the move stays tested.
"""

import hashlib
import sys
from pathlib import Path

import numpy as np

DATA = Path(__file__).parent / "data"
REFERENCE = DATA / "stepper_bits.npz"
CHECKPOINT = DATA / "stepper_bits_symmetric.checkpoint"
SMALL = ["gel.shape=[5,5,5]", "box.h=2.0"]
#: name: (scene, overrides, span in T0)
CASES = {
    "symmetric": ("four-square", SMALL, 3.0),
    "heun": ("two-gels", SMALL + ["run.coupling=heun", "run.dt=0.025"], 2.0),
    "euler": ("four-square", SMALL + ["run.coupling=euler", "run.dt=0.02"], 2.0),
}
#: the checkpoint case: saved at RESUME_AT, continued to RESUME_END
RESUME_SCENE = ("two-gels", SMALL)
RESUME_AT, RESUME_END = 1.5, 3.0
#: the code that wrote the stored checkpoint (its metadata, checked by the test)
CHECKPOINT_MADE_BY = "b2b5053"
BUDGET_KEYS = ("gels", "solution", "reaction_gels", "reaction_solution", "wall_loss",
               "residual", "max_step_residual")


def build(scene_name, overrides):
    from experiments.scenes import load_scene
    from experiments.world_scene import build_world
    _, scene, _ = load_scene(scene_name, list(overrides))
    return build_world(scene, 0)[0]


def state_of(world):
    """The arrays and numbers compared bit for bit."""
    b = world._batch
    out = {"positions": b.node_positions.copy(), "U": b.U.copy(), "W": b.W.copy(),
           "u": world.grid.u.copy(),
           "budget": np.array([world.budget[k] for k in BUDGET_KEYS]),
           "clock": np.array([world.time, world.step_count, world.n_sub])}
    return out


def digest(state):
    h = hashlib.sha256()
    for key in sorted(state):
        h.update(np.ascontiguousarray(state[key]).tobytes())
    return h.hexdigest()[:16]


def run_case(name):
    scene, overrides, span = CASES[name]
    world = build(scene, overrides)
    world.run(span)
    return state_of(world)


def write(new_checkpoint=False, made_by=None):
    import numba
    from chemotaxis.output.checkpoint import save_checkpoint
    arrays = {}
    for name in CASES:
        states = []
        for threads in (1, 2):
            numba.set_num_threads(threads)
            states.append(run_case(name))
        assert digest(states[0]) == digest(states[1]), f"{name}: threads change the bits"
        for key, value in states[0].items():
            arrays[f"{name}/{key}"] = value
        print(name, digest(states[0]))
    numba.set_num_threads(1)
    if new_checkpoint or not CHECKPOINT.exists():
        if not made_by:
            raise SystemExit("a new checkpoint needs --made-by COMMIT, the code that writes it")
        world = build(*RESUME_SCENE)
        world.run(RESUME_AT)
        save_checkpoint(CHECKPOINT, world, None, {"made_by": made_by})
    else:  # continue the stored one with this code
        from chemotaxis.output.checkpoint import load_checkpoint
        world = load_checkpoint(CHECKPOINT)[0]
    world.run(RESUME_END)
    for key, value in state_of(world).items():
        arrays[f"resume/{key}"] = value
    print("resume", digest(state_of(world)))
    np.savez_compressed(REFERENCE, **arrays)


if __name__ == "__main__" and "--write" in sys.argv:
    made = sys.argv[sys.argv.index("--made-by") + 1] if "--made-by" in sys.argv else None
    write(new_checkpoint="--new-checkpoint" in sys.argv, made_by=made)
