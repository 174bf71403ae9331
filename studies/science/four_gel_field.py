"""The four-gel square, link by link: u between and outside the gels, waves, radial motion.

Runs a four-gel square (the ``four-square`` scene with its gel size, spacing and box
replaced) and records, every ``cadence`` T0, each gel's centroid, every element's v, and
the floor-layer u of the solution at the box centre (``u_in``, between the four gels) and
just outside each gel on the far side from the centre (``u_out``, two L0 beyond the gel's
outer face, averaged over the gels).  It then reports in windows of ``window`` T0:

* ``R``, the mean centroid distance from the box centre, and ``dR/dt`` (< 0: gathering);
* ``u_in`` and ``u_out`` averaged over the window;
* the period, and the wave across each gel (:func:`analysis.waves.gel_wave` against the
  outward radial coordinate of its elements): ``lag slope > 0`` is a wave from the inner
  face to the outer one, the review's direction;
* the phase mode: each gel's phase against gel 0 (``in_phase`` when all are within 0.1
  of a cycle, ``checkerboard`` when the two side neighbours of gel 0 are half a cycle
  off and the diagonal one in phase, otherwise ``mixed``).

And, over a chosen window, u_in and u_out resolved by the phase of gel 0 (``--phase-window``),
which shows when in the cycle the inner faces see more u than the outer ones.

    python -m studies.science.four_gel_field --nodes 7 --spacing 14 --box 44 \\
        --t-end 3000 --seed 0 [--start random_phase] [--save field.npz]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from analysis.oscillation import upward_crossings
from analysis.waves import gel_wave, nearest_offsets
from experiments.scenes import load_scene
from experiments.world_scene import build_world


def square_scene(nodes=7, spacing=14.0, box=44.0, height=14.0, start="steady_state",
                 overrides=()):
    """The four-square scene with ``nodes^3``-node gels ``spacing`` apart in a ``box^2 x height``
    box, gels centred on the box centre."""
    _, scene, _ = load_scene("four-square", list(overrides))
    scene["box"]["size"] = [box, box, height]
    scene["gel"]["shape"] = [nodes] * 3
    scene["chemistry"]["start"] = start
    c, s = 0.5 * box, 0.5 * spacing
    scene["gels"] = [{"position": [c - s, c - s]}, {"position": [c + s, c - s]},
                     {"position": [c - s, c + s]}, {"position": [c + s, c + s]}]
    return scene


class FieldRecorder:
    """Per-record centroids, element v, and floor u at the centre and outside each gel."""

    def __init__(self, world, centre):
        self.world, self.centre = world, np.asarray(centre, dtype=float)
        self.time, self.centroid, self.v, self.u_in, self.u_out = [], [], [], [], []

    def _floor_u(self, xy):
        grid = self.world.grid
        i = np.clip((np.asarray(xy) / grid.h).astype(int), 0, np.array(grid.shape[:2]) - 1)
        return float(grid.u[i[0], i[1], 0:2].mean())

    def __call__(self, world):
        self.time.append(world.time)
        self.centroid.append(np.array([g.centroid for g in world.gels]))
        self.v.append(np.concatenate([g.chemistry.W / g.element_volume for g in world.gels]))
        self.u_in.append(self._floor_u(self.centre))
        outside = []
        for g in world.gels:
            e = g.centroid[:2] - self.centre
            e /= np.linalg.norm(e)
            half = 0.5 * np.ptp(g.node_positions[:, :2] @ e)
            outside.append(self._floor_u(g.centroid[:2] + e * (half + 2.0)))
        self.u_out.append(float(np.mean(outside)))

    def arrays(self):
        return {"time": np.array(self.time), "centroid": np.array(self.centroid),
                "v": np.array(self.v, dtype=np.float32), "u_in": np.array(self.u_in),
                "u_out": np.array(self.u_out), "centre": self.centre,
                "n_elements": np.array([g.mesh.n_elements for g in self.world.gels]),
                # element positions at the end: the wave's radial coordinate
                "element_xy": [g.element_centroid[:, :2].copy() for g in self.world.gels]}


def _gel_columns(n_elements):
    off = np.concatenate([[0], np.cumsum(n_elements)])
    return [slice(off[i], off[i + 1]) for i in range(len(n_elements))]


def phase_mode(time, mean_v):
    """``in_phase``, ``checkerboard`` or ``mixed`` from the gels' mean v (t, 4), with the
    phases of gels 1-3 against gel 0 in cycles, in (-0.5, 0.5]."""
    crossings = [upward_crossings(time, mean_v[:, g], 0.5 * (mean_v[:, g].min() + mean_v[:, g].max()))
                 for g in range(mean_v.shape[1])]
    ref = crossings[0]
    if ref.size < 2 or any(c.size == 0 for c in crossings):
        return "none", [np.nan] * (mean_v.shape[1] - 1)
    period = np.diff(ref).mean()
    phases = []
    for c in crossings[1:]:
        d = nearest_offsets(c, ref)
        phases.append(float(np.angle(np.exp(2j * np.pi * d / period).mean()) / (2 * np.pi)))
    p = np.abs(phases)
    if np.all(p < 0.1):
        return "in_phase", phases
    # gels 1 and 2 are the side neighbours of gel 0 in the square, gel 3 the diagonal
    if p[0] > 0.4 and p[1] > 0.4 and p[2] < 0.1:
        return "checkerboard", phases
    return "mixed", phases


def window_table(data, window):
    """One row per window: R, dR/dt, u_in, u_out, period, lag slope, phase mode."""
    t, cen, v = data["time"], data["centroid"], data["v"]
    cols = _gel_columns(data["n_elements"])
    radius = np.linalg.norm(cen[:, :, :2] - data["centre"], axis=2)
    rows = []
    for t0 in np.arange(0.0, t[-1] - 1e-9, window):
        sel = (t >= t0) & (t < t0 + window)
        if sel.sum() < 10:
            continue
        r = radius[sel].mean(axis=1)
        mean_v = np.column_stack([v[sel][:, c].mean(axis=1) for c in cols])
        mode, phases = phase_mode(t[sel], mean_v)
        slopes, periods = [], []
        for gi, c in enumerate(cols):
            xy = data["element_xy"][gi]
            e = xy.mean(axis=0) - data["centre"]
            e /= np.linalg.norm(e)
            wave = gel_wave(t[sel], v[sel][:, c], (xy - xy.mean(axis=0)) @ e)
            slopes.append(wave.slope)
            periods.append(wave.period)
        rows.append({"t0": t0, "t1": t0 + window, "R": float(r.mean()),
                     "dRdt": float(np.polyfit(t[sel], r, 1)[0]),
                     "u_in": float(data["u_in"][sel].mean()), "u_out": float(data["u_out"][sel].mean()),
                     "period": float(np.nanmean(periods)), "lag_slope": float(np.nanmean(slopes)),
                     "inner_first": int(np.sum(np.array(slopes) > 0)), "mode": mode,
                     "phases": phases})
    return rows


def phase_resolved_u(data, t0, t1, bins=10):
    """u_in and u_out averaged in ``bins`` bins of gel 0's phase over [t0, t1)."""
    t = data["time"]
    mean_v = data["v"][:, _gel_columns(data["n_elements"])[0]].mean(axis=1)
    sel = (t >= t0) & (t < t1)
    ref = upward_crossings(t[sel], mean_v[sel], 0.5 * (mean_v[sel].min() + mean_v[sel].max()))
    phase = np.full(t.size, np.nan)
    for a, b in zip(ref[:-1], ref[1:]):
        m = (t >= a) & (t < b)
        phase[m] = (t[m] - a) / (b - a)
    out = []
    for k in range(bins):
        m = (phase >= k / bins) & (phase < (k + 1) / bins)
        out.append((k / bins, float(data["u_in"][m].mean()), float(data["u_out"][m].mean())))
    return out


def write_json(path, settings, wall, rows):
    """The window table with the run's settings and wall time, as JSON (NaN as null)."""
    import json
    import math

    def clean(x):
        if isinstance(x, float) and not math.isfinite(x):
            return None
        if isinstance(x, list):
            return [clean(v) for v in x]
        return x

    body = {"settings": {k: v for k, v in settings.items() if k not in ("save", "json")},
            "wall_s": wall, "load_average": os.getloadavg()[0],
            "windows": [{k: clean(v) for k, v in r.items()} for r in rows]}
    with open(path, "w") as fh:
        json.dump(body, fh, indent=1)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nodes", type=int, default=7, help="nodes per side of each cubic gel")
    ap.add_argument("--spacing", type=float, default=14.0, help="centre-to-centre distance (L0)")
    ap.add_argument("--box", type=float, default=44.0, help="box side (L0)")
    ap.add_argument("--height", type=float, default=14.0, help="box height (L0)")
    ap.add_argument("--start", default="steady_state", help="steady_state or random_phase")
    ap.add_argument("--t-end", type=float, default=3000.0, help="simulated time (T0)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--dt", type=float, default=0.02)
    ap.add_argument("--cadence", type=float, default=1.0, help="record interval (T0)")
    ap.add_argument("--window", type=float, default=250.0, help="table window (T0)")
    ap.add_argument("--phase-window", type=float, nargs=2, default=None,
                    help="t0 t1 of the phase-resolved u table")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a scene value, as in chemotaxis run (repeatable)")
    ap.add_argument("--save", default=None, help="write the recorded arrays to this .npz")
    ap.add_argument("--json", default=None, help="write the window table and the run's settings "
                    "to this JSON file (what results/four-gel keeps)")
    args = ap.parse_args(argv)

    scene = square_scene(args.nodes, args.spacing, args.box, args.height, args.start, args.set)
    scene["run"]["dt"] = args.dt
    world, _ = build_world(scene, args.seed)
    recorder = FieldRecorder(world, (0.5 * args.box, 0.5 * args.box))
    start = time.perf_counter()
    world.run(args.t_end, args.cadence, recorder)
    wall = time.perf_counter() - start
    data = recorder.arrays()
    print(f"# nodes {args.nodes} spacing {args.spacing} box {args.box}x{args.height} start "
          f"{args.start} seed {args.seed} dt {args.dt}: {args.t_end:g} T0 in {wall:.0f} s, "
          f"load {os.getloadavg()[0]:.2f}")
    print(f"{'t0':>6} {'t1':>6} {'R':>6} {'dR/dt':>9} {'u_in':>7} {'u_out':>7} {'period':>7} "
          f"{'lag/dr':>7} {'in-first':>8} mode")
    rows = window_table(data, args.window)
    if args.json:
        write_json(args.json, vars(args), wall, rows)
    for r in rows:
        print(f"{r['t0']:6.0f} {r['t1']:6.0f} {r['R']:6.2f} {r['dRdt']:+9.2e} {r['u_in']:7.4f} "
              f"{r['u_out']:7.4f} {r['period']:7.2f} {r['lag_slope']:+7.3f} {r['inner_first']:>6}/4 "
              f"{r['mode']} {' '.join(f'{p:+.2f}' for p in r['phases'])}")
    if args.phase_window:
        print(f"# u by the phase of gel 0 over {args.phase_window[0]:g}-{args.phase_window[1]:g}")
        print(f"{'phase':>6} {'u_in':>7} {'u_out':>7} {'in-out':>8}")
        for p, ui, uo in phase_resolved_u(data, *args.phase_window):
            print(f"{p:6.1f} {ui:7.4f} {uo:7.4f} {ui - uo:+8.4f}")
    if args.save:
        np.savez_compressed(args.save, wall=wall, **{k: v for k, v in data.items()
                                                     if k != "element_xy"},
                            element_xy=np.concatenate(data["element_xy"]))


if __name__ == "__main__":
    main()
