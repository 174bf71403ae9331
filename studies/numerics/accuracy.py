"""Error against run time: a ladder of time steps per integrator against a fine reference.

For a scene (default ``bz-gel``), each integrator and each dt of its ladder, the
scene is run to ``t_end`` (default 150 T0) and compared with a reference run by
ROS2 at ``dt_ref`` = 1/16 of the smallest ROS2 step (with the Heun coupling in a world).  Observables (of gel 0's mean v unless
stated): the oscillation period (mean of the upward crossings at mid-amplitude
after the first one), the phase drift at the end (shift of the last crossing),
the gel centroid displacement, the element u field at ``t_fix`` (relative L2,
taken early while the phase error is small) and the activator budget (world
scenes).  Each run is timed with compilation excluded (a short warm-up run first),
median of ``repeats`` runs with the thread count fixed.  Failed steps (a stability
stop) are kept in the table and drawn as crosses.  Results go to a netCDF file
and a log-log figure of error against wall time; observed orders are fitted on
the period error over the ladder.

    chemotaxis accuracy [SCENE] [--t-end T] [--out DIR]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numba
import numpy as np
import xarray as xr

from experiments.output_path import check_writable_folder
from experiments.scenes import apply_overrides, load_scene
from gel_errors import ParameterError, StabilityError

LADDERS = {"explicit_euler": [0.0025, 0.00125],
           "rosenbrock": [0.08, 0.04, 0.02, 0.01]}
#: world scenes also run ROS2 with the Heun coupling (``run.coupling``), which also takes
#: their reference run; the two ladders above use the forward-Euler coupling
WORLD_LADDERS = {"rosenbrock+heun": [0.16, 0.08, 0.04, 0.02]}
COUPLING = {"explicit_euler": "euler", "rosenbrock": "euler", "rosenbrock+heun": "heun"}


def _crossings(t, x):
    half_amp = 0.5 * (x.min() + x.max())
    up = np.flatnonzero((x[:-1] < half_amp) & (x[1:] >= half_amp))
    return t[up] + (half_amp - x[up]) / (x[up + 1] - x[up]) * (t[up + 1] - t[up])


def run_once(scene, integrator, dt, t_end, t_fix):
    """Run; return (times, mean v, centroid, u at t_fix, budget residual, steps)."""
    from experiments.single_gel import build_gel
    from experiments.world_scene import build_world, is_world_scene
    from gels.stepping import SingleGelStepper
    chem = integrator.split("+")[0]
    settings = [f"chemistry.integrator={chem}", f"run.dt={dt}"]
    if is_world_scene(scene):
        settings.append(f"run.coupling={COUPLING[integrator]}")
    scene = apply_overrides(scene, settings)
    rows, fix = [], {}
    record_every = max(dt, 0.05)

    def rec(obj, gel):
        rows.append((obj.time, gel.chemistry.record(gel)["mean_v"], *gel.centroid))
        if not fix and obj.time >= t_fix - 1e-9:
            fix["u"] = gel.chemistry.U / gel.element_volume

    if is_world_scene(scene):
        world, _ = build_world(scene, 0)
        world.run(t_end, record_every, lambda w: rec(w, w.gels[0]))
        residual = world.budget["max_step_residual"]
        steps = world.step_count
    else:
        gel = build_gel(scene, 0)
        stepper = SingleGelStepper(gel, dt, mechanics_substeps="auto")
        stepper.run(t_end, record_every, lambda s: rec(s, gel))
        residual, steps = 0.0, stepper.step_count
    arr = np.array(rows)
    return arr[:, 0], arr[:, 1], arr[:, 2:5], fix.get("u"), residual, steps


def study(scene_name="bz-gel", t_end=300.0, t_fix=10.0, repeats=3, ladders=None):
    from experiments.world_scene import is_world_scene
    name, scene, _ = load_scene(scene_name)
    if ladders is None:
        ladders = dict(LADDERS, **WORLD_LADDERS) if is_world_scene(scene) else LADDERS
    # ROS2 at 1/16 of its own smallest step: its error there (second order, about
    # 6e-5 in the period at dt = 0.02, so ~1e-7 here) is below every error measured,
    # explicit Euler's included (1e-4 at its smallest step)
    dt_ref = min(ladders["rosenbrock"]) / 16
    # a world's reference takes the Heun coupling: at the same dt its error is about half
    # the forward-Euler coupling's (measured on four-square, docs/model.md "Coupled step")
    ref_scheme = "rosenbrock+heun" if "rosenbrock+heun" in ladders else "rosenbrock"
    t_ref, v_ref, c_ref, u_ref, _, _ = run_once(scene, ref_scheme, dt_ref, t_end, t_fix)
    cr = _crossings(t_ref, v_ref)
    period_ref = float(np.diff(cr[1:]).mean())
    rows = []
    for integrator, ladder in ladders.items():
        run_once(scene, integrator, ladder[0], 2 * ladder[0], 0.0)  # compile outside the timing
        for dt in ladder:
            walls, result, failure = [], None, ""
            for _ in range(repeats):
                start = time.perf_counter()
                try:
                    result = run_once(scene, integrator, dt, t_end, t_fix)
                except StabilityError as err:
                    failure = err.check
                    walls.append(time.perf_counter() - start)
                    break
                walls.append(time.perf_counter() - start)
            row = {"integrator": integrator, "dt": dt, "wall_s": float(np.median(walls)),
                   "failed": failure}
            if result is not None and not failure:
                t, v, c, u, residual, steps = result
                cx = _crossings(t, v)
                period = float(np.diff(cx[1:]).mean())
                row.update(steps=steps, period=period,
                           period_error=abs(period / period_ref - 1),
                           phase_drift=abs(cx[-1] - cr[-1]) if cx.size == cr.size else np.nan,
                           centroid_error=float(np.linalg.norm((c[-1] - c[0]) - (c_ref[-1] - c_ref[0]))),
                           field_error=float(np.linalg.norm(u - u_ref) / np.linalg.norm(u_ref)),
                           budget_residual=residual)
            rows.append(row)
    orders = {}
    for integrator in ladders:
        ok = [r for r in rows if r["integrator"] == integrator and not r["failed"]]
        if len(ok) >= 2:
            x = np.log([r["dt"] for r in ok])
            y = np.log([max(r["field_error"], 1e-300) for r in ok])
            orders[integrator] = float(np.polyfit(x, y, 1)[0])
    return {"scene": name, "t_end": t_end, "t_fix": t_fix, "dt_ref": dt_ref,
            "reference": ref_scheme,
            "period_ref": period_ref, "rows": rows, "orders": orders,
            "threads": numba.get_num_threads()}


def to_dataset(res):
    keys = ["dt", "wall_s", "steps", "period", "period_error", "phase_drift", "centroid_error",
            "field_error", "budget_residual"]
    data = {k: ("run", np.array([r.get(k, np.nan) for r in res["rows"]], dtype=float))
            for k in keys}
    data["integrator"] = ("run", np.array([r["integrator"] for r in res["rows"]]))
    data["failed"] = ("run", np.array([r["failed"] or "" for r in res["rows"]]))
    attrs = {k: res[k] for k in ("scene", "t_end", "t_fix", "dt_ref", "reference", "period_ref",
                                 "threads")}
    attrs.update({f"order_{k}": v for k, v in res["orders"].items()})
    return xr.Dataset(data, attrs=attrs)


def plot(res, path):
    from matplotlib.figure import Figure
    fig = Figure(figsize=(6, 4.5))
    ax = fig.add_subplot()
    for integrator, marker in (("explicit_euler", "o"), ("rosenbrock", "s"),
                               ("rosenbrock+heun", "^")):
        rows = [r for r in res["rows"] if r["integrator"] == integrator]
        ok = [r for r in rows if not r["failed"]]
        ax.loglog([r["wall_s"] for r in ok], [max(r["period_error"], 1e-8) for r in ok],
                  marker=marker, label=integrator)
        for r in ok:
            ax.annotate(f"{r['dt']:g}", (r["wall_s"], max(r["period_error"], 1e-8)), fontsize=7)
        bad = [r for r in rows if r["failed"]]
        if bad:
            ax.loglog([r["wall_s"] for r in bad], [1.0] * len(bad), "x", color="red",
                      label=f"{integrator} failed")
    ax.set_xlabel("wall time per run [s]")
    ax.set_ylabel("period error (relative)")
    ax.set_title(f"{res['scene']}: error against run time")
    ax.legend()
    fig.savefig(path, dpi=120, bbox_inches="tight")
    return path


def format_table(res):
    lines = [f"scene {res['scene']}, t_end {res['t_end']}, reference {res['reference']} dt "
             f"{res['dt_ref']:.3g}, "
             f"period {res['period_ref']:.4f}, {res['threads']} threads",
             f"{'integrator':>15} {'dt':>8} {'steps':>7} {'wall s':>7} {'period err':>10} "
             f"{'phase drift':>11} {'field err':>9} {'centroid err':>12}"]
    for r in res["rows"]:
        if r["failed"]:
            lines.append(f"{r['integrator']:>15} {r['dt']:8.4g} {'':>7} {r['wall_s']:7.2f} "
                         f"failed: {r['failed']}")
        else:
            lines.append(f"{r['integrator']:>15} {r['dt']:8.4g} {r['steps']:7d} {r['wall_s']:7.2f} "
                         f"{r['period_error']:10.2e} {r['phase_drift']:11.3g} "
                         f"{r['field_error']:9.2e} {r['centroid_error']:12.2e}")
    lines.append("observed order (field at t_fix): " + ", ".join(
        f"{k} {v:.2f}" for k, v in res["orders"].items()))
    return "\n".join(lines)


def check_result_folder(folder) -> None:
    """Refuse (``--out``), before any run, a folder that cannot hold the results."""
    if Path(folder).exists() and not Path(folder).is_dir():
        raise ParameterError("--out", str(folder), "a folder (this is an existing file)")
    check_writable_folder("--out", folder)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene", nargs="?", default="bz-gel")
    ap.add_argument("--t-end", type=float, default=300.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default="accuracy")
    args = ap.parse_args(argv)
    check_result_folder(args.out)
    res = study(args.scene, args.t_end, repeats=args.repeats)
    print(format_table(res))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    from chemotaxis.output import write_dataset
    write_dataset(to_dataset(res), out / f"accuracy-{res['scene']}.nc")
    plot(res, out / f"accuracy-{res['scene']}.png")
    print(f"results: {out.resolve()}")


if __name__ == "__main__":
    main()
