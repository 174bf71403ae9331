"""Oscillation period of a BZ gel against the activator level of the bath around it.

The mechanism of chemotaxis in the review: the frequency of a BZ gel rises with
the u of the solution around it.  Two measurements for a ladder of bath values:

* a lone gel (``shape`` nodes, passive-equilibrium start) with a fixed bath on
  every surface face (:class:`gels.surface.BathSurface`), period from the mean v;
* the 0-D model driven by the same bath: one element at the gel's mean phi with
  ``du/dt = F + k (u_bath - ut)``, ``k`` the gel's mean surface conductance per
  unit solvent volume (sum of face conductances / (V (1 - phi))), integrated with
  scipy's Radau.

    python -m studies.science.bath_frequency [--baths 0 0.01 0.02 0.05 0.1]
"""

from __future__ import annotations

import argparse

import numpy as np
from scipy.integrate import solve_ivp

from gels import Gel, GelParams, box_mesh
from gels.bz import BZChemistry
from gels.bz_params import BZParams
from gels.equilibrium import equilibrium_stretch
from gels.limit_cycle import oregonator_rates
from gels.stepping import SingleGelStepper
from gels.surface import BathSurface


def _period(t, x):
    half = t.size // 2
    lo, hi = x[half:].min(), x[half:].max()
    if hi - lo < 1e-3:
        return np.nan
    thr = 0.5 * (lo + hi)
    up = np.flatnonzero((x[:-1] < thr) & (x[1:] >= thr))
    up = up[up > half]
    if up.size < 2:
        return np.nan
    tc = t[up] + (thr - x[up]) / (x[up + 1] - x[up]) * (t[up + 1] - t[up])
    return float(np.diff(tc).mean())


def gel_period(u_bath, shape=(4, 4, 4), t_end=400.0, dt=0.02):
    params = GelParams()
    chem = BZChemistry(BZParams(), surface=BathSurface(u_bath), seed=0)
    gel = Gel(box_mesh(shape), params, chem, stretch=equilibrium_stretch(params))
    stepper = SingleGelStepper(gel, dt, mechanics_substeps="auto")
    rows = []
    stepper.run(t_end, 0.2, lambda s: rows.append((s.time, chem.record(gel)["mean_v"], gel.mean_phi())))
    rows = np.array(rows)
    # mean surface conductance per solvent volume, at the final state
    n_faces = gel.mesh.surface_faces.shape[0]
    area = np.linalg.norm(gel.face_area_vectors[gel.mesh.surface_faces[:, 0],
                                                gel.mesh.surface_faces[:, 1]], axis=1)
    thickness = gel.element_volume[gel.mesh.surface_faces[:, 0]] / area
    g = (1 - 0.5 * gel.element_phi[gel.mesh.surface_faces[:, 0]]) * area / thickness
    k = float(g.sum() / (gel.volume * (1 - gel.mean_phi())))
    return _period(rows[:, 0], rows[:, 1]), float(rows[rows.shape[0] // 2:, 2].mean()), k, n_faces


def zero_d_period(u_bath, phi, k, t_end=600.0):
    p = BZParams()
    a = 1 - phi

    def rhs(t, y):
        rate_u, rate_v = oregonator_rates(y[0], y[1], a, p)
        return [rate_u + k * (u_bath * a - y[0]), rate_v]

    sol = solve_ivp(rhs, (0, t_end), [1e-3, 0.01], method="Radau", rtol=1e-9, atol=1e-12,
                    dense_output=True)
    t = np.linspace(0, t_end, 60001)
    return _period(t, sol.sol(t)[1])


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--baths", type=float, nargs="*", default=[0.0, 0.005, 0.01, 0.02, 0.05, 0.1])
    ap.add_argument("--nodes", type=int, default=4, help="nodes per side of the cubic gel")
    ap.add_argument("--t-end", type=float, default=400.0, help="simulated time per bath (T0)")
    args = ap.parse_args(argv)
    print(f"# gel of {args.nodes}^3 nodes, {args.t_end:g} T0 per bath")
    print(f"{'u_bath':>8} {'gel period':>11} {'mean phi':>9} {'k':>7} {'0-D period':>11}")
    for ub in args.baths:
        period, phi, k, _ = gel_period(ub, shape=(args.nodes,) * 3, t_end=args.t_end)
        print(f"{ub:8.3f} {period:11.2f} {phi:9.4f} {k:7.3f} {zero_d_period(ub, phi, k):11.2f}")


if __name__ == "__main__":
    main()
