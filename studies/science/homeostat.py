"""Period and amplitude of the homeostat's cycle against interface height and heating rate.

Runs the ``thermal-filaments`` scene with the interface plane and the heating rate
varied one at a time around the scene's values, measures the last complete cycle
of each run (:func:`analysis.homeostat.cycle_summary`), and prints a table with the
wall time per period.  Then the error against run time: the scene at a ladder of
time steps against a reference at ``DT_REFERENCE`` (period and T amplitude of the
last cycle).  Writes ``homeostat.png`` (the default run, as the review's Fig. 4b-c),
``homeostat_trends.png``, ``homeostat_trends.nc`` and ``homeostat_dt.nc`` to ``--out``.

    python -m studies.science.homeostat [--out DIR] [--t-end T]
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
DT_LADDER = (0.05, 0.025, 0.0125, 0.00625)
DT_REFERENCE = 0.003125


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
    write_dataset(dt_ladder(args.t_end), out / "homeostat_dt.nc")
    print(f"written {out / 'homeostat.png'}, {out / 'homeostat_trends.png'}, "
          f"{out / 'homeostat_trends.nc'}, {out / 'homeostat_dt.nc'}")
    return table


def dt_ladder(t_end=600.0, ladder=DT_LADDER, reference=DT_REFERENCE):
    """Period and T amplitude errors of the scene against a small-dt reference, with wall times."""
    _, ref = run_case((f"run.dt={reference}",), t_end)
    rows = []
    print(f"\nerror against run time (reference dt = {reference}: period "
          f"{ref['period']:.4f} T0, T amplitude {ref['temperature_amplitude']:.4f} K)")
    print(f"{'dt':>8} {'wall s':>7} {'period':>9} {'period err':>10} {'dT err':>9}")
    for dt in ladder:
        _, s = run_case((f"run.dt={dt}",), t_end)
        err_p = abs(s["period"] / ref["period"] - 1.0)
        err_a = abs(s["temperature_amplitude"] / ref["temperature_amplitude"] - 1.0)
        rows.append((dt, s["wall_s"], s["period"], err_p, err_a))
        print(f"{dt:8.5f} {s['wall_s']:7.2f} {s['period']:9.4f} {err_p:10.2e} {err_a:9.2e}")
    rows = np.array(rows)
    return xr.Dataset(
        {"wall_s": ("dt", rows[:, 1], {"units": "s"}),
         "period": ("dt", rows[:, 2], {"units": "T0"}),
         "period_error": ("dt", rows[:, 3], {"units": "1"}),
         "temperature_amplitude_error": ("dt", rows[:, 4], {"units": "1"})},
        coords={"dt": ("dt", rows[:, 0], {"units": "T0"})},
        attrs={"scene": "thermal-filaments", "t_end": t_end, "dt_reference": reference,
               "reference_period": ref["period"], "reference_wall_s": ref["wall_s"]})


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
