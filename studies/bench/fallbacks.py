"""Why the implicit contact falls back: the compiled move's counts over a span from a
checkpoint.

Prints T0 per minute, the moves by kind (explicit, implicit, fallen back to explicit), the
stage solves that ended on a jump of the closest-triangle force (a node on a fold of the
other surface), the largest residual such a jump left (``COUNT_JUMP_RESIDUAL``), the
failed implicit moves and the Newton iterations per stage, with the load.

A move falls back when a stage's Newton iteration does not converge or a jump leaves a
residual above :data:`chemotaxis.batch.move.JUMP_FAIL`.  To tell the two apart, run the
same span in a checkout whose ``JUMP_FAIL`` is lifted (a git worktree with
``JUMP_FAIL = 1e30``, run by ``PYTHONPATH``): the fallbacks that remain are Newton's, and
the largest residual is what the jumps would leave::

    python -m studies.bench.fallbacks runs/bench/colony-gathered.ckpt --span 5 --dt 0.125
"""

from __future__ import annotations

import argparse
import os
import time


def count(path, span, dt=None, warmup=1.0):
    """The compiled move's counts over ``span`` T0 after ``warmup``, as a dict."""
    import numba

    # the flat layout's name, so that older checkouts run this file too (chemotaxis.MOVED)
    from chemotaxis.move_kernel import (COUNT_FAILED, COUNT_JUMP_RESIDUAL, COUNT_JUMPS,
                                        COUNT_NEWTON, COUNT_STAGES, JUMP_FAIL)
    from studies.bench.checkpoint import load_world
    numba.set_num_threads(1)
    world = load_world(path, dt)
    world.run(world.time + warmup)
    move = world.stepper.move
    c0, m0 = move.counts.copy(), list(move.moves)
    start = time.perf_counter()
    world.run(world.time + span)
    wall = time.perf_counter() - start
    c = move.counts - c0
    m = [a - b for a, b in zip(move.moves, m0)]
    return {"T0_per_min": 60.0 * span / wall, "explicit": m[0], "implicit": m[1],
            "fallbacks": m[2], "jumps": int(c[COUNT_JUMPS]), "failed": int(c[COUNT_FAILED]),
            "largest_jump_residual": float(move.counts[COUNT_JUMP_RESIDUAL]),
            "newton_per_stage": c[COUNT_NEWTON] / max(1.0, c[COUNT_STAGES]),
            "jump_fail": JUMP_FAIL, "load": os.getloadavg()[0]}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint")
    ap.add_argument("--span", type=float, default=5.0)
    ap.add_argument("--dt", type=float, default=None)
    args = ap.parse_args(argv)
    if args.span <= 0:
        ap.error(f"--span must be > 0 (T0), not {args.span}")
    r = count(args.checkpoint, args.span, args.dt)
    print(f"{args.checkpoint}: {r['T0_per_min']:.0f} T0/min | moves explicit {r['explicit']}, "
          f"implicit {r['implicit']}, fallen back {r['fallbacks']} | stage solves ending on a "
          f"jump {r['jumps']}, largest residual left {r['largest_jump_residual']:.3g} L0 "
          f"(JUMP_FAIL {r['jump_fail']:g}) | failed implicit moves {r['failed']} | Newton per "
          f"stage {r['newton_per_stage']:.2f} | load {r['load']:.2f}")


if __name__ == "__main__":
    main()
