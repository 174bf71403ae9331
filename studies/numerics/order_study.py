"""Observed order in dt of the world step with each part held in turn (issue 25, item 1).

Self-convergence: for each configuration the scene runs to ``t_end`` at every dt of a
ladder halving down; the difference between the end states of neighbouring rungs
(grid u, gels' U and W, node positions; each part's norm relative to the finest run's)
falls as ``dt^p``, and ``p = log2(d(dt) / d(dt/2))`` is the observed order.

Configurations:

* ``held``: every node held in place (no mechanics, no hand-over), reaction on;
* ``held-no-reaction``: the same with the reactions off, the explicit part alone;
* ``no-handover``: the nodes move, the cells keep their owners (no hand-over);
* ``all``: everything on.

    python -m studies.numerics.order_study [--scene four-square] [--t-end 30] [--ladder 0.04 0.02 0.01 0.005]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from experiments.scenes import load_scene
from experiments.world_scene import build_world

CONFIGS = ("held-no-reaction", "held", "no-handover", "all")


def end_state(scene_name, config, dt, t_end, overrides=(), seed=0):
    """The end state as a dict of arrays, and the wall time of the run."""
    _, scene, _ = load_scene(scene_name, [f"run.dt={dt}", *overrides])
    world, _ = build_world(scene, seed)
    if config.startswith("held"):
        world.hold_nodes = True
    elif config == "no-handover":
        world.hold_occupancy = True
    if config == "held-no-reaction":
        for g in world.gels:
            g.chemistry.reaction = False
    world.invalidate_state()
    start = time.perf_counter()
    world.run(t_end)
    wall = time.perf_counter() - start
    b = world._batch
    return {"u": world.grid.u.ravel().copy(), "U": b.U.copy(), "W": b.W.copy(),
            "r": b.node_positions.ravel().copy()}, wall


def observed_orders(states):
    """Per part: the differences of neighbouring rungs (relative to the finest state's
    norm) and the orders between them."""
    out = {}
    for key in states[0]:
        ref = np.linalg.norm(states[-1][key]) or 1.0
        d = np.array([np.linalg.norm(a[key] - b[key]) / ref
                      for a, b in zip(states, states[1:])])
        with np.errstate(divide="ignore", invalid="ignore"):
            p = np.log2(d[:-1] / d[1:])
        out[key] = (d, p)
    return out


def _fmt(values, kind):
    return " ".join(f"{v:.2e}" if kind == "e" else f"{v:.2f}" for v in values)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="four-square")
    ap.add_argument("--t-end", type=float, default=30.0)
    ap.add_argument("--ladder", type=float, nargs="+", default=[0.04, 0.02, 0.01, 0.005])
    ap.add_argument("--configs", nargs="+", default=list(CONFIGS))
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    args = ap.parse_args(argv)
    for config in args.configs:
        end_state(args.scene, config, args.ladder[0], 2 * args.ladder[0], args.overrides)
        states, walls = [], []
        for dt in args.ladder:
            s, w = end_state(args.scene, config, dt, args.t_end, args.overrides)
            states.append(s)
            walls.append(w)
        print(f"{config}: t_end {args.t_end}, ladder {args.ladder}, wall s "
              f"{[round(w, 1) for w in walls]}")
        for key, (d, p) in observed_orders(states).items():
            print(f"  {key}: differences {_fmt(d, 'e')}  "
                  f"orders {_fmt(p, 'f')}")


if __name__ == "__main__":
    main()
