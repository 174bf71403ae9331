"""Swelling curves of SP gels against temperature: simulation against R 20.

For each temperature and light level (dark, and two intensities), a small sample
starts 2 % off its analytic state and relaxes; its degree of swelling is compared with
the exact solution of review eq. R 20 (``gels.equilibrium``, scipy's brentq).  Prints a
table, writes ``sp_swelling.png`` (lambda normalised by the dark value at 20 C, as the
review's Fig. 2a) and returns the largest relative error.

    python -m studies.science.sp_swelling [--out DIR]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from gels import Gel, GelParams, box_mesh
from gels.equilibrium import swelling_equilibria
from gels.light import UniformLight
from gels.sp import DELTA_H_K, DELTA_S_K, SPChemistry, photostationary
from gels.stepping import SingleGelStepper

TEMPERATURES = np.arange(293.0, 314.0, 1.5)
INTENSITIES = (0.0, 0.25, 1.0)


def analytic(temperature, c, alpha=0.01):
    p = GelParams(temperature=temperature, delta_h=DELTA_H_K, delta_s=DELTA_S_K)
    return (p.phi0 / swelling_equilibria(p, pi_coeff=-alpha * c)[0]) ** (1 / 3)


def simulate(temperature, intensity, t_end=600.0):
    p = GelParams(temperature=temperature, delta_h=DELTA_H_K, delta_s=DELTA_S_K)
    c = float(photostationary(0.5 * intensity, 0.05))
    chem = SPChemistry(light=UniformLight(intensity) if intensity else None, c0=c)
    gel = Gel(box_mesh((3, 3, 3)), p, chem, stretch=1.02 * analytic(temperature, c))
    SingleGelStepper(gel, 0.1, mechanics_substeps="auto").run(t_end)
    gel.ensure_geometry()
    return float(np.mean((p.phi0 / gel.element_phi) ** (1 / 3))), c


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=".")
    args = ap.parse_args(argv)
    ref = analytic(293.15, 0.0)
    print(f"{'T [K]':>7} " + " ".join(f"{'I=' + str(i):>22}" for i in INTENSITIES))
    worst = 0.0
    curves = {i: [] for i in INTENSITIES}
    for t in TEMPERATURES:
        cells = []
        for i in INTENSITIES:
            lam, c = simulate(t, i)
            exact = analytic(t, c)
            err = abs(lam / exact - 1)
            worst = max(worst, err)
            curves[i].append((lam / ref, exact / ref))
            cells.append(f"{lam / ref:8.4f} ({err:8.1e})")
        print(f"{t:7.1f} " + " ".join(f"{c:>22}" for c in cells))
    print(f"largest relative error against R 20: {worst:.2e}")
    from matplotlib.figure import Figure
    fig = Figure(figsize=(5, 4))
    ax = fig.add_subplot()
    for i, marker in zip(INTENSITIES, "o^s"):
        sim, exact = np.array(curves[i]).T
        ax.plot(TEMPERATURES - 273.15, exact, "-", label=f"R 20, I = {i}")
        ax.plot(TEMPERATURES - 273.15, sim, marker, mfc="none")
    ax.set_xlabel("T [C]")
    ax.set_ylabel("lambda / lambda(dark, 20 C)")
    ax.legend()
    path = Path(args.out) / "sp_swelling.png"
    fig.savefig(path, dpi=120, bbox_inches="tight")
    print(f"figure: {path}")
    return worst


if __name__ == "__main__":
    main()
