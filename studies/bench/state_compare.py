"""Bitwise comparison of whole end states (a check for optimisations, not a test).

    python -m studies.bench.state_compare --write DIR    # store end states
    python -m studies.bench.state_compare --check DIR    # compare bitwise

Runs four-square for 8 T0 and sixteen-colony for 3 T0 (seed 0, with the scene's
recorder) and stores node positions, U, W, the grid u, the labels and the budget.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

CASES = (("four-square", 8.0), ("sixteen-colony", 3.0))


def end_state(name, t_end):
    from chemotaxis.recording import RunRecorder  # the old name: any checkout has it
    from experiments.scenes import load_scene
    from experiments.world_scene import build_world
    _, scene, _ = load_scene(name)
    world, run = build_world(scene, 0)
    rec = RunRecorder(world, snapshot_every=run.get("snapshot_every"))
    world.run(t_end, run.get("record_every", 1.0), rec)
    out = {"grid_u": world.grid.u.copy(), "labels": world.labels.copy()}
    for gi, g in enumerate(world.gels):
        out[f"nodes_{gi}"] = g.node_positions.copy()
        out[f"U_{gi}"] = g.chemistry.U.copy()
        out[f"W_{gi}"] = g.chemistry.W.copy()
        out[f"velocity_{gi}"] = g.node_velocity.copy()
    for key, value in world.budget.items():
        out[f"budget_{key}"] = np.array(value)
    for key, rows in rec.rows.items():
        out[f"rec_{key}"] = np.array(rows)
    for key, rows in rec.budget_rows.items():
        out[f"recbudget_{key}"] = np.array(rows)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--write")
    ap.add_argument("--check")
    ap.add_argument("--t-end", type=float, nargs=2, metavar=("FOUR_SQUARE", "SIXTEEN"),
                    help="other run lengths (12 T0 of four-square crosses a limit refresh)")
    args = ap.parse_args(argv)
    ok = True
    cases = CASES if args.t_end is None else tuple(zip((c[0] for c in CASES), args.t_end))
    for name, t_end in cases:
        state = end_state(name, t_end)
        if args.write:
            Path(args.write).mkdir(parents=True, exist_ok=True)
            np.savez(Path(args.write) / f"{name}.npz", **state)
            print(f"wrote {name}")
        if args.check:
            ref = np.load(Path(args.check) / f"{name}.npz")
            bad = [k for k in ref.files if k not in state
                   or ref[k].shape != state[k].shape
                   or not np.array_equal(ref[k], state[k], equal_nan=True)]
            bad += [k for k in state if k not in ref.files]
            print(f"{name}: {'bitwise equal' if not bad else 'DIFFERS in ' + ', '.join(bad)}"
                  f" ({len(ref.files)} arrays)")
            ok &= not bad
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
