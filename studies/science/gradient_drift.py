"""Which face of a gel leads, and which way the gel moves, in an imposed u gradient.

The review's chain of chemotaxis (results/four-gel/README.md, link 2): a face that sees more u
oscillates faster, so waves start there and run to the other side; a gel moves opposite
to its waves, so it climbs the gradient.  This study puts one BZ gel of ``n^3`` nodes in a
bath whose level rises along x (:class:`gels.surface.GradientBathSurface`,
``u_out = u_bath + gradient (x - x_centroid(0))``) and measures:

* the period of the gel-mean v;
* the wave across the gel (:func:`analysis.waves.gel_wave` on every element's v against
  its x): ``slope < 0`` means the high-u (+x) side fires first and the wave runs to -x;
* the drift: the least-squares x velocity of the centroid over the second half, and the
  total x displacement.  The same gel with ``gradient = 0`` is the control (zero drift by
  symmetry).

    python -m studies.science.gradient_drift --sizes 7 9 11 --gradient 0.005 --t-end 1500
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from analysis.waves import gel_wave
from gels import Gel, GelParams, box_mesh
from gels.bz import BZChemistry
from gels.bz_params import BZParams
from gels.equilibrium import equilibrium_stretch
from gels.stepping import SingleGelStepper
from gels.surface import GradientBathSurface

HEADER = (f"{'nodes':>5} {'u_bath':>7} {'gradient':>8} {'period':>7} {'lag slope':>10} "
          f"{'lag spread':>10} {'drift vx':>10} {'dx total':>9} {'wall s':>7}")


def gradient_run(n, u_bath, gradient, t_end=1500.0, dt=0.02, seed=0, cadence=0.25):
    """One gel of ``n^3`` nodes in the gradient bath; returns a dict of the measurements."""
    params = GelParams()
    surface = GradientBathSurface(u_bath, gradient)
    chem = BZChemistry(BZParams(), surface=surface, seed=seed)
    gel = Gel(box_mesh((n, n, n)), params, chem, stretch=equilibrium_stretch(params))
    surface.x_origin = float(gel.centroid[0])
    stepper = SingleGelStepper(gel, dt, mechanics_substeps="auto")
    times, v, centroid = [], [], []

    def record(s):
        times.append(s.time)
        v.append(chem.W / gel.element_volume)
        centroid.append(gel.centroid.copy())

    start = time.perf_counter()
    stepper.run(t_end, cadence, record)
    wall = time.perf_counter() - start
    times, v, centroid = np.array(times), np.array(v), np.array(centroid)
    late = times >= 0.5 * times[-1]
    wave = gel_wave(times[late], v[late], gel.element_centroid[:, 0])
    drift = float(np.polyfit(times[late], centroid[late, 0], 1)[0])
    return {"nodes": n, "u_bath": u_bath, "gradient": gradient, "period": wave.period,
            "lag_slope": wave.slope, "lag_spread": wave.spread, "drift_vx": drift,
            "dx_total": float(centroid[-1, 0] - centroid[0, 0]), "wall_s": wall}


def format_row(r):
    return (f"{r['nodes']:5d} {r['u_bath']:7.3f} {r['gradient']:8.4f} {r['period']:7.2f} "
            f"{r['lag_slope']:+10.3f} {r['lag_spread']:10.2f} {r['drift_vx']:+10.2e} "
            f"{r['dx_total']:+9.3f} {r['wall_s']:7.0f}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[7, 9, 11],
                    help="nodes per side of the cubic gel (elements + 1)")
    ap.add_argument("--u-bath", type=float, default=0.05, help="bath level at the start centroid")
    ap.add_argument("--gradient", type=float, default=0.005, help="du/dx of the bath (1/L0)")
    ap.add_argument("--t-end", type=float, default=1500.0, help="simulated time per run (T0)")
    ap.add_argument("--control", action="store_true", help="also run gradient = 0")
    args = ap.parse_args(argv)
    print(f"# load average {os.getloadavg()[0]:.2f}")
    print(HEADER)
    for n in args.sizes:
        for g in ([0.0] if args.control else []) + [args.gradient]:
            print(format_row(gradient_run(n, args.u_bath, g, args.t_end)), flush=True)


if __name__ == "__main__":
    main()
