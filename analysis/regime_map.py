"""The regime map of the four-gel square: one point per field-study run.

Each point is a JSON file ``map_*.json`` written by ``studies.science.four_gel_field
--json``: the run's settings (gel nodes per side, spacing, box, start, seed, any ``--set``),
its wall time and load average, and a table of windows (mean centroid distance ``R`` from the
box centre, ``dRdt``, the wave's lag slope and the gels' phase mode).  Per point this module
reports:

* the verdict on gathering: ``gathers`` when R fell by more than ``GATHER_DROP`` = 1 L0 from
  the first window to the last and is not rising at the end, ``drifts apart`` when it rose by
  more than ``APART_RISE`` = 0.5 L0, otherwise ``no net gathering``;
* the mean dR/dt in the windows where the gels were in phase and in the others (the two
  modes push in opposite directions, see results/four-gel/README.md);
* the fraction of windows in phase, and the cost in T0 per wall minute with the load.

Reads JSON only; knows nothing about simulations.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

#: R must fall by more than this (L0) from the first window to the last to count as gathering
GATHER_DROP = 1.0
#: R rising by more than this (L0) counts as drifting apart
APART_RISE = 0.5


def load_points(folder) -> list[dict]:
    """Every ``map_*.json`` in ``folder``, sorted by file name, each with its ``name``."""
    points = []
    for path in sorted(Path(folder).glob("map_*.json")):
        point = json.loads(path.read_text())
        point["name"] = path.stem[len("map_"):]
        points.append(point)
    return points


def _nan(x):
    return float("nan") if x is None else float(x)


def summarise(point: dict) -> dict:
    windows = point["windows"]
    radius = np.array([_nan(w["R"]) for w in windows])
    rate = np.array([_nan(w["dRdt"]) for w in windows])
    in_phase = np.array([w["mode"] == "in_phase" for w in windows])
    change = float(radius[-1] - radius[0])
    if change < -GATHER_DROP and rate[-1] <= 0.0:
        verdict = "gathers"
    elif change > APART_RISE:
        verdict = "drifts apart"
    else:
        verdict = "no net gathering"
    s = point["settings"]
    return {"name": point["name"], "nodes": s["nodes"], "spacing": s["spacing"],
            "box": s["box"], "start": s["start"], "seed": s["seed"],
            "extra": " ".join(s.get("set") or []), "t_end": s["t_end"],
            "R_first": float(radius[0]), "R_last": float(radius[-1]), "R_min": float(radius.min()),
            "verdict": verdict, "in_phase_fraction": float(in_phase.mean()),
            "dRdt_in_phase": float(rate[in_phase].mean()) if in_phase.any() else float("nan"),
            "dRdt_other": float(rate[~in_phase].mean()) if (~in_phase).any() else float("nan"),
            "T0_per_min": 60.0 * s["t_end"] / point["wall_s"], "load": point.get("load_average")}


def map_table(points) -> str:
    rows = [summarise(p) for p in points]
    head = (f"{'point':<44} {'n':>2} {'spacing':>7} {'box':>4} {'start':<12} {'T':>6} "
            f"{'R first':>7} {'R last':>6} {'R min':>5} {'verdict':<16} {'in phase':>8} "
            f"{'dR/dt in phase':>14} {'dR/dt other':>11} {'T0/min':>6} {'load':>4}")
    lines = ["four-gel regime map (results of studies.science.four_gel_field)", head]
    for r in rows:
        lines.append(f"{r['name']:<44} {r['nodes'] - 1:>2} {r['spacing']:7.1f} {r['box']:4.0f} "
                     f"{r['start']:<12} {r['t_end']:6.0f} {r['R_first']:7.2f} {r['R_last']:6.2f} "
                     f"{r['R_min']:5.2f} {r['verdict']:<16} {r['in_phase_fraction']:8.2f} "
                     f"{r['dRdt_in_phase']:+14.2e} {r['dRdt_other']:+11.2e} "
                     f"{r['T0_per_min']:6.0f} {r['load'] if r['load'] is not None else float('nan'):4.1f}")
    lines.append("n: elements per side; R: mean centroid distance from the box centre (L0); "
                 "dR/dt in L0/T0 (< 0 gathering); T0/min at the load shown")
    return "\n".join(lines)


def plot_map(points, path) -> Path:
    """R against time for every point, in-phase windows drawn as open markers."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4.5))
    for point in points:
        w = point["windows"]
        t = np.array([0.5 * (x["t0"] + x["t1"]) for x in w])
        r = np.array([_nan(x["R"]) for x in w])
        phase = np.array([x["mode"] == "in_phase" for x in w])
        line, = ax.plot(t, r, "-", label=point["name"])
        ax.plot(t[phase], r[phase], "o", mfc="none", color=line.get_color())
        ax.plot(t[~phase], r[~phase], "o", color=line.get_color())
    ax.set_xlabel("time (T0)")
    ax.set_ylabel("mean distance from the box centre R (L0)")
    ax.set_title("four-gel square: open markers in phase (gels drift apart), filled not")
    ax.legend(fontsize=7)
    fig.tight_layout()
    from analysis.plots import save_figure
    path = save_figure(fig, path)
    plt.close(fig)
    return path
