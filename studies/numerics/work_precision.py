"""Work against precision of whole world steps: error against wall time, variants side by side.

For a world scene, each variant (a label and scene overrides, for instance the coupling)
runs over a ladder of dt to ``t_end``; every run is compared with one reference run (a
variant at a small dt).  Observables, as in :mod:`studies.numerics.accuracy`: the period of gel 0's
mean v (mean of its upward crossings after the first), and the centroid displacement of
gel 0 over the run.  The variants' runs are taken in turns, so a drifting load hits all
alike; the load average is printed with every timing.  Writes a table (stdout), a netCDF
of the rows and a log-log figure of period error against wall time.

    python -m studies.numerics.work_precision --scene four-square --t-end 200 \\
        --variant 'heun:run.coupling=heun' --ladder heun=0.04,0.025,0.0125 \\
        --variant 'symmetric:run.coupling=symmetric' --ladder symmetric=0.16,0.1,0.05 \\
        --reference symmetric=0.005 --out docs
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

from experiments.scenes import load_scene
from experiments.world_scene import build_world
from studies.numerics.accuracy import _crossings


def run(scene_name, overrides, dt, t_end, record_every=0.25):
    """One run: (times, mean v of gel 0, centroid of gel 0, wall s, steps, world)."""
    _, scene, _ = load_scene(scene_name, [*overrides, f"run.dt={dt}"])
    world, _ = build_world(scene, 0)
    rows = []

    def rec(w):
        g = w.gels[0]
        rows.append((w.time, g.chemistry.record(g)["mean_v"], *g.centroid))

    every = max(dt, record_every)
    start = time.perf_counter()
    world.run(t_end, every, rec)
    wall = time.perf_counter() - start
    a = np.array(rows)
    return a[:, 0], a[:, 1], a[:, 2:5], wall, world.step_count, world


def period_of(t, v):
    cx = _crossings(t, v)
    return float(np.diff(cx[1:]).mean())


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="four-square")
    ap.add_argument("--t-end", type=float, default=200.0)
    ap.add_argument("--variant", action="append", default=[],
                    help="LABEL:KEY=VALUE;KEY=VALUE")
    ap.add_argument("--ladder", action="append", default=[], help="LABEL=DT,DT,...")
    ap.add_argument("--reference", required=True, help="LABEL=DT")
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--out", default=None, help="folder for the netCDF and the figure")
    args = ap.parse_args(argv)
    if args.threads:
        import numba
        numba.set_num_threads(args.threads)
    variants = {}
    for text in args.variant:
        label, _, rest = text.partition(":")
        variants[label] = [x for x in rest.split(";") if x]
    ladders = {}
    for text in args.ladder:
        label, _, rest = text.partition("=")
        ladders[label] = [float(x) for x in rest.split(",")]
    ref_label, _, ref_dt = args.reference.partition("=")
    ref_dt = float(ref_dt)
    # compile outside the timings
    for label, overrides in variants.items():
        run(args.scene, overrides, ladders[label][0], 2 * ladders[label][0])
    t0 = time.perf_counter()
    t, v, c, wall, steps, _ = run(args.scene, variants[ref_label], ref_dt, args.t_end)
    period_ref = period_of(t, v)
    disp_ref = c[-1] - c[0]
    print(f"{args.scene}: reference {ref_label} dt {ref_dt}, period {period_ref:.5f}, "
          f"{steps} steps, {wall:.1f} s, load {os.getloadavg()[0]:.2f}", flush=True)
    rows = []
    depth = max(len(x) for x in ladders.values())
    for i in range(depth):  # in turns
        for label, overrides in variants.items():
            if i >= len(ladders[label]):
                continue
            dt = ladders[label][i]
            row = {"variant": label, "dt": dt, "load": os.getloadavg()[0]}
            try:
                t, v, c, wall, steps, world = run(args.scene, overrides, dt, args.t_end)
            except Exception as err:  # a stability stop is a result: the row says so
                row.update(failed=f"{type(err).__name__}: {err}"[:120])
                rows.append(row)
                print(f"{label:>12} dt {dt:<7g} failed: {row['failed']}", flush=True)
                continue
            row.update(failed="", wall_s=wall, steps=steps,
                       T0_per_min=60.0 * args.t_end / wall,
                       period_error=abs(period_of(t, v) / period_ref - 1),
                       centroid_error=float(np.linalg.norm((c[-1] - c[0]) - disp_ref)),
                       max_substeps=world.max_substeps_used,
                       residual=world.budget["max_step_residual"])
            rows.append(row)
            print(f"{label:>12} dt {dt:<7g} steps {steps:>6} wall {wall:7.1f} s "
                  f"({row['T0_per_min']:6.0f} T0/min, load {row['load']:.2f})  period err "
                  f"{row['period_error']:.2e}  centroid err {row['centroid_error']:.2e} L0  "
                  f"stages {world.max_substeps_used}", flush=True)
    print(f"total {time.perf_counter() - t0:.0f} s")
    if args.out:
        _write(args, rows, period_ref, ref_label, ref_dt)


def _write(args, rows, period_ref, ref_label, ref_dt):
    import xarray as xr
    from matplotlib.figure import Figure
    from chemotaxis.output import write_dataset
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    keys = ["dt", "wall_s", "steps", "T0_per_min", "period_error", "centroid_error", "load"]
    data = {k: ("run", np.array([r.get(k, np.nan) for r in rows], dtype=float)) for k in keys}
    data["variant"] = ("run", np.array([r["variant"] for r in rows]))
    data["failed"] = ("run", np.array([r["failed"] for r in rows]))
    ds = xr.Dataset(data, attrs={"scene": args.scene, "t_end": args.t_end,
                                 "reference": f"{ref_label} dt {ref_dt}",
                                 "period_ref": period_ref})
    write_dataset(ds, out / f"work-precision-{args.scene}.nc")
    fig = Figure(figsize=(6.5, 4.5))
    axes = fig.subplots(1, 2)
    for label in dict.fromkeys(r["variant"] for r in rows):
        ok = [r for r in rows if r["variant"] == label and not r["failed"]]
        for ax, key in zip(axes, ("period_error", "centroid_error")):
            ax.loglog([r["wall_s"] for r in ok], [max(r[key], 1e-9) for r in ok], "o-",
                      label=label)
            for r in ok:
                ax.annotate(f"{r['dt']:g}", (r["wall_s"], max(r[key], 1e-9)), fontsize=7)
    axes[0].axhline(1e-3, color="grey", lw=0.8, ls=":")
    axes[1].axhline(1e-2, color="grey", lw=0.8, ls=":")
    axes[0].set_ylabel("period error (relative)")
    axes[1].set_ylabel("centroid error [L0]")
    for ax in axes:
        ax.set_xlabel(f"wall s for {args.t_end:g} T0")
    axes[0].legend(fontsize=8)
    fig.suptitle(f"{args.scene}: error against run time (reference {ref_label} dt {ref_dt:g})",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(out / f"work-precision-{args.scene}.png", dpi=120)


if __name__ == "__main__":
    main()
