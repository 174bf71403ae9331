"""Spirobenzopyran (SP) chemistry: light-driven volume transitions (docs/model.md, "SP gels").

Per element the fraction ``c`` of chromophores in the hydrophobic spiro form obeys
(review eq. R 8) ``dc/dt = kL(I) (1 - c) - kD c`` with ``kL = k_light * I(r, t)``
proportional to the local light intensity, and adds ``pi_int = -alpha c phi`` to the
pressure (R 9): light makes the gel shed water.  ``c`` belongs to the polymer, so it
is carried with the elements and needs no transport; there is no u, no BZ
reaction and no solution grid.

Over one step the light at each element is held fixed, so the linear equation is
integrated exactly: ``c <- c_st + (c - c_st) exp(-(kL + kD) dt)`` with the
photostationary value ``c_st = kL / (kL + kD) = 1 / (1 + kD/kL)``.  The step is
therefore stable for any dt; the mechanics limits dt as usual.

Default parameters [choice, see the issue]: ``kL/kD = 10`` at unit intensity (the
review's Fig. 2c setting, ``c_st = 0.909``), ``kD = 0.05`` per T0 and ``alpha = 0.01``,
which lowers the dark transition (steepest swelling change, 306 K) by 3.75 K at
``c = 0.909`` (measured on the analytic curves of R 20).
With ``dh = -12.462e-21 J`` and ``ds = -4.717e-23 J/K`` per monomer (``delta_h = dh/k =
-902.619 K`` and ``delta_s = ds/k = -3.41651``, computed, never typed: scenes give ``dh``
and ``ds``) ``chi0`` is 0.338 at 20 C, the BZ default.  The review's units for this system are T0 of about 5 s and L0 = 30 um.
"""

from __future__ import annotations

import numpy as np

from dataclasses import dataclass

from gels.chemistry import Chemistry
from gel_errors.keys import above, at_least, between, check_fields, key, real
from gels.params import BOLTZMANN_J_PER_K

#: Enthalpy and entropy changes per monomer, measured (J and J/K), and in units of k.
SP_DH_J = -12.462e-21
SP_DS_J_PER_K = -4.717e-23
DELTA_H_K = SP_DH_J / BOLTZMANN_J_PER_K
DELTA_S_K = SP_DS_J_PER_K / BOLTZMANN_J_PER_K
SP_TIME_SCALE_S = 5.0
SP_LENGTH_SCALE_M = 30e-6


def photostationary(k_light, k_dark):
    """``c_st = kL / (kL + kD)`` (0 in the dark)."""
    k_light = np.asarray(k_light, dtype=float)
    return np.where(k_light > 0, k_light / (k_light + k_dark), 0.0)


@dataclass(frozen=True, kw_only=True)
class SPKeys:
    """The numbers of an SP chemistry, each declared once (a scene's ``chemistry (sp)``
    table reads them from here)."""

    alpha: float = key(0.01, unit="1", kind=real, test=at_least(0.0), allowed="alpha >= 0",
                       meaning="pi_int = -alpha c phi")
    k_dark: float = key(0.05, unit="1/T0", kind=real, test=above(0.0), allowed="k_dark > 0",
                        meaning="the dark relaxation rate kD")
    k_light: float = key(0.5, unit="1/T0", kind=real, test=at_least(0.0),
                         allowed="k_light >= 0", meaning="kL at unit intensity")
    c0: float = key(0.0, unit="1", kind=real, test=between(0.0, 1.0), allowed="0 <= c0 <= 1",
                    meaning="the start spiro fraction")

    def __post_init__(self):
        check_fields(self)


class SPChemistry(Chemistry):
    """SP chemistry of one gel.

    alpha : strength of the light-induced hydrophobicity, >= 0
    k_dark : kD > 0, rate of the thermal return to the open form (per T0)
    k_light : kL at unit intensity, >= 0
    light : a pattern of :mod:`gels.light` or None (dark: c relaxes to 0)
    c0 : initial c (default 0, the dark state)
    """

    name = "sp"
    integrator = "exact"
    time_scale_s = SP_TIME_SCALE_S
    length_scale_m = SP_LENGTH_SCALE_M

    def __init__(self, alpha=0.01, k_dark=0.05, k_light=0.5, light=None, c0=0.0):
        keys = SPKeys(alpha=alpha, k_dark=k_dark, k_light=k_light, c0=c0)
        self.alpha, self.k_dark, self.k_light, self.c0 = (keys.alpha, keys.k_dark, keys.k_light,
                                                          keys.c0)
        self.light = light
        self.c = None

    def attach(self, gel):
        ne = gel.mesh.n_elements
        self.c = np.full(ne, self.c0)
        self._coeff = np.zeros(ne)
        self._light = np.zeros(ne)

    def interaction(self, gel):
        if self.c is None:  # before attach
            return np.zeros(0), 1
        np.multiply(self.c, -self.alpha, out=self._coeff)
        return self._coeff, 1

    def step(self, gel, dt, time, step=None):
        if self.light is None:
            self.c *= np.exp(-self.k_dark * dt)
            return
        k_l = self.k_light * self.light.evaluate(gel.element_centroid, time, self._light)
        rate = k_l + self.k_dark
        c_st = k_l / rate
        self.c[:] = c_st + (self.c - c_st) * np.exp(-rate * dt)

    def check(self, gel, *, step=None, time=None, label="gel 0"):
        from gel_errors import StabilityError
        if not np.isfinite(self.c).all() or self.c.min() < 0 or self.c.max() > 1:
            m = int(np.argmax(~np.isfinite(self.c) | (self.c < 0) | (self.c > 1)))
            raise StabilityError("c_range", where=f"{label} element {m}", step=step, time=time,
                                 value=float(self.c[m]), limit="0 <= c <= 1", hint="a bug: report it")

    def record(self, gel):
        return {"mean_c": float(np.average(self.c, weights=gel.element_volume))}
