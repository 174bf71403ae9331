"""Build (or check against) the stored short four-gel reference run.

    python tests/regression_four_square.py --write     # after a deliberate physics change
"""

import sys
from pathlib import Path

import numpy as np

REFERENCE = Path(__file__).parent / "data" / "four_square_t4.npz"
# the scheme of the stored reference, pinned so the reference outlives changes of the
# scenes' defaults
OVERRIDES = ["run.t_end=4.0", "run.record_every=0.5", "gel.shape=[5,5,5]", "run.dt=0.02",
             "run.coupling=euler"]


def short_run():
    from experiments.scenes import load_scene
    from experiments.scenes.world import build_world
    from chemotaxis.output.recording import RunRecorder
    _, scene, _ = load_scene("four-square", OVERRIDES)
    world, run = build_world(scene, seed=1)
    rec = RunRecorder(world)
    world.run(4.0, 0.5, rec)
    return {"centroid": np.array(rec.rows["centroid"]), "mean_u": np.array(rec.rows["mean_u"]),
            "mean_v": np.array(rec.rows["mean_v"]), "volume": np.array(rec.rows["volume"]),
            "solution": np.array(rec.budget_rows["solution"]),
            "field": world.grid.u.copy()}


if __name__ == "__main__" and "--write" in sys.argv:
    REFERENCE.parent.mkdir(exist_ok=True)
    np.savez_compressed(REFERENCE, **short_run())
    print(f"wrote {REFERENCE}")
