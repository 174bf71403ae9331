"""Scaling curves: cost per world step against gels, elements per gel and grid cells.

Three ladders, each varying one size with the others fixed: the number of gels
(1 to 16, 6 x 6 x 6 elements each, on a lattice of pitch 16 L0, box growing with
them); the elements of one gel (5^3 to 20^3, box growing with it); the grid cells
around one 5^3-element gel (1e5 to 2e6).  For each, the median wall time per step
over ``steps`` steps after a warm-up.  A table, a figure ``scaling.png`` and a fit
``cost = a + b * elements + c * cells`` whose residuals show whether cost grows
linearly with elements plus cells (it must never grow with their product).

    python -m studies.bench.scaling [--steps 50] [--out DIR]
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from experiments.scenes import apply_overrides, load_scene
from experiments.world_scene import build_world


def _scene(n_gels=1, nodes=7, box=None):
    side = math.ceil(math.sqrt(n_gels))
    pitch = max(16.0, 1.266 * (nodes - 1) + 8.0)
    size = box or [pitch * side + 12.0, pitch * side + 12.0, max(14.0, 1.266 * nodes + 6.0)]
    gels = [{"position": [6.0 + pitch * (0.5 + i % side), 6.0 + pitch * (0.5 + i // side)]}
            for i in range(n_gels)]
    _, scene, _ = load_scene("four-square")
    scene = apply_overrides(scene, [f"gel.shape=[{nodes},{nodes},{nodes}]",
                                    f"box.size=[{size[0]},{size[1]},{size[2]}]"])
    scene["gels"] = gels
    return scene


def cost_per_step(scene, steps):
    world, _ = build_world(scene, 0)
    for _ in range(10):
        world.step()
    times = []
    for _ in range(steps):
        t = time.perf_counter()
        world.step()
        times.append(time.perf_counter() - t)
    elements = sum(g.mesh.n_elements for g in world.gels)
    return float(np.median(times)), elements, int(np.prod(world.grid.shape))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=50)
    ap.add_argument("--out", default=".")
    args = ap.parse_args(argv)
    rows = []
    for n in (1, 2, 4, 8, 16):
        rows.append(("gels", n, *cost_per_step(_scene(n_gels=n), args.steps)))
    for nodes in (6, 9, 13, 17, 21):
        rows.append(("elements", nodes - 1, *cost_per_step(_scene(nodes=nodes), args.steps)))
    for side in (60, 100, 160, 230):
        rows.append(("cells", side, *cost_per_step(_scene(nodes=6, box=[side, side, 38.0]),
                                                   args.steps)))
    print(f"{'ladder':>9} {'value':>6} {'elements':>9} {'cells':>9} {'ms/step':>8}")
    for ladder, value, cost, el, cells in rows:
        print(f"{ladder:>9} {value:>6} {el:>9} {cells:>9} {1e3 * cost:8.3f}")
    cost = np.array([r[2] for r in rows])
    design = np.column_stack([np.ones(len(rows)), [r[3] for r in rows], [r[4] for r in rows]])
    coef, *_ = np.linalg.lstsq(design, cost, rcond=None)
    pred = design @ coef
    print(f"fit: cost = {1e3 * coef[0]:.3f} ms + {1e9 * coef[1]:.1f} ns x elements + "
          f"{1e9 * coef[2]:.2f} ns x cells; largest relative residual "
          f"{np.max(np.abs(pred / cost - 1)):.2f}")
    from matplotlib.figure import Figure
    fig = Figure(figsize=(9, 3))
    for i, ladder in enumerate(("gels", "elements", "cells")):
        ax = fig.add_subplot(1, 3, i + 1)
        sel = [j for j, r in enumerate(rows) if r[0] == ladder]
        x = [rows[j][3] if ladder != "cells" else rows[j][4] for j in sel]
        ax.loglog(x, 1e3 * cost[sel], "o-", label="measured")
        ax.loglog(x, 1e3 * pred[sel], "k--", label="a + b el + c cells")
        ax.set_xlabel("elements" if ladder != "cells" else "grid cells")
        ax.set_ylabel("ms per step")
        ax.set_title(f"varying {ladder}")
    fig.axes[0].legend(fontsize=7)
    path = Path(args.out) / "scaling.png"
    fig.savefig(path, dpi=110, bbox_inches="tight")
    print(f"figure: {path}")
    return rows, coef


if __name__ == "__main__":
    main()
