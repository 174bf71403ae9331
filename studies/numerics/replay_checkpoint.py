"""Replay a world from a checkpoint to a given time, with the move's contact explicit or
implicit, and say whether it gets there (a check of a failed replica, not a benchmark)::

    python -m studies.numerics.replay_checkpoint CKPT --dt 0.125 --contact explicit --t-end 4960
    python -m studies.numerics.replay_checkpoint CKPT --corner-guard 0.005 --t-end 5400

``--corner-guard KAPPA`` (with ``--corner-guard-below J``, default 0.3) sets every gel's
corner guard (docs/model.md, "Corner guard"), 0 to switch it off.  Prints the code's path,
the start time, the outcome (reached, or the error that stopped the run), the smallest
corner Jacobian of all gels every ``--every`` T0, and the wall time with the load average.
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
    ap.add_argument("--corner-guard", type=float, default=None, metavar="KAPPA")
    ap.add_argument("--corner-guard-below", type=float, default=0.3, metavar="J")
    ap.add_argument("--every", type=float, default=10.0, help="T0 between the Jacobian lines")
    args = ap.parse_args(argv)
    numba.set_num_threads(1)
    world = load_world(args.checkpoint, args.dt)
    if args.corner_guard is not None:
        for gel in world.gels:
            gel.params = gel.params.replace(corner_guard=args.corner_guard,
                                            corner_guard_below=args.corner_guard_below)
        world.invalidate_state()  # the next step re-reads the parameters
    move = getattr(world.stepper, "move", None)
    if hasattr(move, "implicit_contact"):
        move.implicit_contact = args.contact == "implicit"
    elif args.contact == "implicit":
        raise SystemExit("--contact implicit: this code's move has no implicit contact")
    import chemotaxis
    print(f"code {os.path.dirname(chemotaxis.__file__)}, t {world.time}, dt {world.dt}, "
          f"contact {args.contact}, corner guard {args.corner_guard}", flush=True)
    start = time.perf_counter()
    try:
        while world.time < args.t_end - 1e-9:
            world.run(min(args.t_end, world.time + args.every))
            worst = min(float(g.element_min_jacobian.min()) for g in world.gels)
            print(f"t {world.time:.1f}: smallest corner Jacobian {worst:.4f}", flush=True)
        print(f"reached t = {world.time}", flush=True)
    except Exception as error:  # the outcome is the message; the run is a check
        print(f"stopped: {type(error).__name__}: {error}", flush=True)
    print(f"wall {time.perf_counter() - start:.0f} s, load {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
