"""Which light intensity stops a gel of a square? (issue 29, item 6: the light scenes.)

Branches a run from a saved state (a final state of a dark ensemble, at time t_b) with a
uniform light of intensity Phi on the chosen gels from t_b on
(:func:`experiments.runs.branch.branch_checkpoint`), runs it for ``--span`` T0, and prints
the peak-to-peak of each gel's mean v over the second half of that span against the dark
record's over the same length before t_b.  A gel whose swing falls to about 1 % of its dark
one is stopped; its neighbours' activator may keep a ripple in it.

    python -m studies.science.light_calibration runs/i29/point1/four-square-random-phase-n8-seed0003.nc \\
        --scene four-square-random-phase-n8 --seed 3 --set run.dt=0.125 \\
        --set contact.adhesion_depth=1e-4 --set contact.adhesion_range=1.0 \\
        --intensity 3e-2 5e-2 --gels 0 --span 400 --out runs/calibration

The first argument is the dark replica's file; its final state (``FILE.final.checkpoint``)
is the start.  Measured for the 8^3 light scenes (seed 3 of point 1, a pinwheel at 4000 T0):
Phi 3e-2 leaves gel 0 a swing of 0.015 (0.26 dark), 5e-2 stops it (0.003).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import xarray as xr

from chemotaxis.output.checkpoint import final_state_path, load_checkpoint


def light_overrides(intensity: float, t_on: float, gels) -> list[str]:
    return ['light.kind="uniform"', f"light.intensity={intensity!r}", f"light.t_on={t_on!r}",
            f"light.gels={list(gels)!r}"]


def swing(ds, a: float, b: float) -> np.ndarray:
    """Peak-to-peak of each gel's mean v over ``[a, b]``."""
    return np.ptp(ds.mean_v.sel(time=slice(a, b)).values, axis=0)


def calibrate(dark_file, scene, seed, overrides, intensity, gels, span, out_dir) -> dict:
    """``{"dark": swings before t_b, "lit": swings over the second half of the lit span}``."""
    from experiments.runs.branch import branch_checkpoint
    from experiments.runs.run import run_scene
    from experiments.scenes import load_scene

    state = final_state_path(dark_file)
    t_b = float(load_checkpoint(state)[0].time)
    over = list(overrides) + light_overrides(intensity, t_b, gels)
    name, table, _ = load_scene(scene, over + [f"run.t_end={t_b + span!r}"])
    out = Path(out_dir) / f"{name}-seed{seed:04d}-phi{intensity:g}.nc"
    out.parent.mkdir(parents=True, exist_ok=True)
    branch_checkpoint(state, name, table, seed, out)
    lit, _ = run_scene(scene, seed=seed, overrides=over, out=out, t_end=t_b + span, resume=True,
                       force=True)
    with xr.open_dataset(dark_file) as dark:
        before = swing(dark, t_b - span / 2, t_b)
    return {"dark": before, "lit": swing(lit, t_b + span / 2, t_b + span), "t_b": t_b}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dark_file", help="a dark replica's file; its final state is the start")
    ap.add_argument("--scene", required=True)
    ap.add_argument("--seed", type=int, required=True)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--intensity", type=float, nargs="+", required=True)
    ap.add_argument("--gels", type=int, nargs="+", default=[0])
    ap.add_argument("--span", type=float, default=400.0, help="T0 lit (default 400)")
    ap.add_argument("--out", default="runs/calibration")
    args = ap.parse_args(argv)
    if not args.span > 0:
        ap.error(f"--span: got {args.span}, allowed a time > 0 (T0)")
    for phi in args.intensity:
        r = calibrate(args.dark_file, args.scene, args.seed, args.set, phi, args.gels,
                      args.span, args.out)
        print(f"Phi {phi:g} on gels {args.gels} from t = {r['t_b']:g}: swing of mean v per gel, "
              f"dark {np.round(r['dark'], 3)}, lit {np.round(r['lit'], 3)}")


if __name__ == "__main__":
    main()
