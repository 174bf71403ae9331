"""Replay a world from a checkpoint to a given time, with the move's contact explicit or
implicit, and say whether it gets there (a check of a failed replica, not a benchmark)::

    python -m studies.numerics.replay_checkpoint CKPT --dt 0.125 --contact explicit --t-end 4960

Prints the code's path, the start time, the outcome (reached, or the error that stopped the
run) and the wall time with the load average.
"""

from __future__ import annotations

import argparse
import os
import time

import numba

from studies.bench.checkpoint import load_world


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint")
    ap.add_argument("--dt", type=float, default=None)
    ap.add_argument("--contact", choices=("implicit", "explicit"), default="implicit")
    ap.add_argument("--t-end", type=float, required=True)
    args = ap.parse_args(argv)
    numba.set_num_threads(1)
    world = load_world(args.checkpoint, args.dt)
    move = getattr(world.stepper, "move", None)
    if hasattr(move, "implicit_contact"):
        move.implicit_contact = args.contact == "implicit"
    elif args.contact == "implicit":
        raise SystemExit("--contact implicit: this code's move has no implicit contact")
    import chemotaxis
    print(f"code {os.path.dirname(chemotaxis.__file__)}, t {world.time}, dt {world.dt}, "
          f"contact {args.contact}", flush=True)
    start = time.perf_counter()
    try:
        world.run(args.t_end)
        print(f"reached t = {world.time}", flush=True)
    except Exception as error:  # the outcome is the message; the run is a check
        print(f"stopped: {type(error).__name__}: {error}", flush=True)
    print(f"wall {time.perf_counter() - start:.0f} s, load {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
