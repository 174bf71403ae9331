"""Period and amplitude of the homeostat's cycle against interface height and heating rate.

Runs the ``thermal-filaments`` scene with the interface plane and the heating rate
varied one at a time around the scene's values, measures the last complete cycle
of each run (:func:`analysis.homeostat.cycle_summary`), and prints a table with the
wall time per period.  Writes ``homeostat.png`` (the default run, as the review's
Fig. 4b-c), ``homeostat_trends.png`` and ``homeostat_trends.nc`` to ``--out``.

    python -m experiments.study_homeostat [--out DIR] [--t-end T]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import xarray as xr

from analysis.homeostat import cycle_summary
from analysis.plots import plot_homeostat
from chemotaxis.output import write_dataset
from experiments.scenes import load_scene
from experiments.single_gel import run_single_gel

INTERFACE_HEIGHTS = (6.3, 6.4, 6.5, 6.6, 6.7, 6.8, 6.9)
HEATING_RATES = (0.2, 0.25, 0.3, 0.4)


def run_case(overrides=(), t_end=600.0):
    """One run; returns (dataset, summary dict with the wall time per period)."""
    _, scene, _ = load_scene("thermal-filaments", overrides)
    scene["run"]["t_end"] = t_end
    start = time.perf_counter()
    ds, _, error = run_single_gel(scene, scene_name="thermal-filaments", overrides=overrides)
    wall = time.perf_counter() - start
    if error is not None:
        raise error
    summary = cycle_summary(ds)
    summary["wall_s"] = wall
    summary["wall_per_period_s"] = wall * summary["period"] / t_end
    return ds, summary


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=".")
    ap.add_argument("--t-end", type=float, default=600.0)
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    run_case((), 5.0)  # compile once, so the timings below are of the stepping
    cases = [("interface_height", z, (f"chemistry.interface_height={z}",))
             for z in INTERFACE_HEIGHTS]
    cases += [("heating_rate", h, (f"chemistry.heating_rate={h}",)) for h in HEATING_RATES]
    rows = []
    print(f"{'varied':>17} {'value':>6} {'cycles':>6} {'period':>8} {'dT':>7} {'dz_tip':>7} "
          f"{'T range [K]':>17} {'conv.':>5} {'wall/period':>11}")
    for name, value, overrides in cases:
        ds, s = run_case(overrides, args.t_end)
        if name == "interface_height" and value == 6.5:
            plot_homeostat(ds, out / "homeostat.png", title="thermal-filaments scene")
        rows.append((name, value, s))
        print(f"{name:>17} {value:6.2f} {s['n_cycles']:6d} {s['period']:8.2f} "
              f"{s['temperature_amplitude']:7.3f} {s['tip_amplitude']:7.3f} "
              f"{s['temperature_min']:8.2f}-{s['temperature_max']:.2f} "
              f"{'yes' if s['converged'] else 'no':>5} {s['wall_per_period_s']:10.3f}s")
    keys = ("period", "temperature_amplitude", "tip_amplitude", "temperature_min",
            "temperature_max", "wall_per_period_s")
    table = xr.Dataset(
        {k: ("case", np.array([r[2][k] for r in rows], dtype=float)) for k in keys},
        coords={"varied": ("case", [r[0] for r in rows]),
                "value": ("case", np.array([r[1] for r in rows], dtype=float))},
        attrs={"scene": "thermal-filaments", "t_end": args.t_end,
               "note": "last complete cycle of each run; other parameters as in the scene"})
    write_dataset(table, out / "homeostat_trends.nc")
    _plot_trends(table, out / "homeostat_trends.png")
    print(f"written {out / 'homeostat.png'}, {out / 'homeostat_trends.png'}, "
          f"{out / 'homeostat_trends.nc'}")
    return table


def _plot_trends(table, path):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(9.0, 3.6), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 2)
    for ax, name, label in zip(axes, ("interface_height", "heating_rate"),
                               ("interface height [L0]", "heating rate [K/T0]")):
        sel = table.where(table.varied == name, drop=True)
        ax.plot(sel.value, sel.period, "o-", color="k")
        ax.set_xlabel(label)
        ax.set_ylabel("period [T0]")
        bx = ax.twinx()
        bx.plot(sel.value, sel.temperature_amplitude, "s--", color="tab:red")
        bx.set_ylabel("T amplitude [K]", color="tab:red")
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
