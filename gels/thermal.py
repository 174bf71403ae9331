"""A purely thermoresponsive gel heated by the catalyst tips of its filaments.

The gel has no chemistry of its own (pi_int = 0); it responds to one scene-wide
temperature T(t) through ``chi0(T) = delta_h / T - delta_s`` (review eq. R 4, the
R 20 values of :mod:`gels.sp` by default).  T is uniform and follows the sample
instantly (review section on the homeostat, after R 19).  The exothermic reaction
runs only at tips above the interface plane ``z = interface_height`` (the upper,
reagent-filled fluid), and heat is lost to the surroundings all the time:

    dT/dt = heating_rate * f_above - (T - T_ambient) / cooling_time

[choice] ``f_above`` is the fraction of tips above the plane (``gate =
"fraction"``, each tip heats the same amount) or 1 when any tip is above it
(``gate = "any"``).  The loss is Newtonian cooling with one time constant.  With
f held over a step the equation is linear, so the step is exact:
``T <- T_eq + (T - T_eq) exp(-dt / cooling_time)``, ``T_eq = T_ambient +
heating_rate * cooling_time * f``; it is stable for any dt, and the time step only
sets how finely the tip crossings are resolved.  The tips are read at the start of
the step, like the rest of the explicit update.  T can never exceed
``T_ambient + heating_rate * cooling_time``, which must stay below 373.15 K.

The new T enters the gel by ``gel.params = gel.params.replace(temperature=T)``, so
the recorded parameters are always the ones in force.

What sustains the cycle (measured on the ``thermal-filaments`` scene; tests in
``tests/test_thermal_gel.py``).  The heating is a switch on the tip height, and the
tip height answers T through the gel's relaxation, a lag: a switch acting through
two lags (T integrates the heating, the gel follows T) gives oscillations that
shrink onto the plane.  With R 20's chi1 = 0.518 the volume transition is
continuous and that is what happens: one overshoot, then the tips sit on the plane
within 4e-4 L0 and T within 0.02 K.  A limit cycle needs the tip height to be
double-valued in T, the bistability the review names; here it comes from a
first-order volume transition (chi1 = 0.7: swollen and collapsed states coexist
for 300.5-301.75 K in free swelling).  Then the cycle (period 58.4 T0, T between
300.07 and 302.56 K, tips between 6.25 and 7.12 L0) is reached within two periods
from a swollen, a hot and a collapsed start; at the same T the tips are higher
while T rises (the gel still swollen) than while it falls.  Raising the plane
shortens the cycle and narrows it, until above about 6.9 L0 the swollen branch
reaches the plane and the system settles; heating faster shortens it.

The filaments shape the cycle through their bonds, which resist the vertical
shrinking: without filament forces (kb = ka = 0) the period is 47.4 T0 and the T
amplitude 2.17 K, with bonds only (ka = 0) 58.34 T0 and 2.49 K, the same as with
the angle term, which a straight filament does not feel.  A layer bonded to its
substrate (``anchor_bottom``) oscillates too (period 63.4 T0), but held at 304 K,
past the collapse, a bonded 12 x 4 x 6 element layer inverts elements (with or
without filaments): its bottom cannot shrink while the rest collapses to phi
0.4-0.55, where a real layer would crease.  The scene lets the layer slide.
Filaments much stiffer than the gel also invert elements next to them during the
collapse, since the angle term gives no linear bending stiffness (see
:mod:`gels.filaments`): in the scene kb = ka = 0.01 stops at t = 121 T0, while
0.002 and 0.005 run; the scene uses 0.001.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gels.chemistry import PassiveChemistry
from gel_errors import ParameterError, StabilityError
from gel_errors.keys import above, at_least, check_fields, key, one_of, real

_GATES = ("fraction", "any")


@dataclass(frozen=True, kw_only=True)
class ThermalKeys:
    """The numbers of a thermal chemistry, each declared once (a scene's ``chemistry
    (thermal)`` table reads them from here), named ``chemistry.KEY``; the temperatures
    against each other and the gel are checked by :meth:`ThermalChemistry.attach`."""

    interface_height: float = key(unit="L0", kind=real, allowed="a finite real number",
                                  meaning="the plane the tips heat above")
    heating_rate: float = key(unit="K/T0", kind=real, test=at_least(0.0),
                              allowed="heating_rate >= 0 K/T0",
                              meaning="heating with every tip above the plane")
    cooling_time: float = key(unit="T0", kind=real, test=above(0.0),
                              allowed="cooling_time > 0 T0",
                              meaning="relaxation time towards ambient")
    ambient: float | None = key(None, unit="K", kind=real,
                                allowed="a finite real number (273.15 to 373.15 K)",
                                default_text="gel.params.temperature",
                                meaning="the ambient temperature")
    gate: str = key("fraction", test=one_of(*_GATES), allowed=f"one of {list(_GATES)}",
                    meaning="how the tips switch the heating")
    start_temperature: float | None = key(None, unit="K", kind=real,
                                          allowed="a finite real number (273.15 to 373.15 K)",
                                          default_text="ambient", meaning="T at t = 0")

    def __post_init__(self):
        check_fields(self, "chemistry")


class ThermalChemistry(PassiveChemistry):  # pi_int = 0: the gel is purely thermal
    """Scene-wide temperature driven by the tips of the gel's filaments.

    Parameters
    ----------
    interface_height : float
        z of the plane above which the tips heat (L0)
    heating_rate : float
        temperature rise per T0 with every tip above the plane, >= 0 (K/T0)
    cooling_time : float
        relaxation time towards ``ambient``, > 0 (T0)
    ambient : float, optional
        ambient temperature (K); default the gel's temperature
    gate : str
        "fraction" or "any" (see the module text)
    start_temperature : float, optional
        T at t = 0 (K); default the gel's temperature (the one its parameters and start
        state were built at); another value starts the same system from another point
        (T, z_tip)
    """

    name = "thermal"
    integrator = "exact"

    def __init__(self, interface_height, heating_rate, cooling_time, ambient=None,
                 gate="fraction", start_temperature=None):
        keys = ThermalKeys(interface_height=interface_height, heating_rate=heating_rate,
                           cooling_time=cooling_time, ambient=ambient, gate=gate,
                           start_temperature=start_temperature)
        self.interface_height, self.heating_rate = keys.interface_height, keys.heating_rate
        self.cooling_time, self.ambient, self.gate = keys.cooling_time, keys.ambient, keys.gate
        self.start_temperature = keys.start_temperature
        self.temperature = None

    def attach(self, gel):
        if gel.filaments is None:
            raise ParameterError("filaments", None, "a thermal gel needs filaments (their tips heat it)")
        if gel.params.temperature is None:
            raise ParameterError("gel.params.temperature", None,
                                 "a temperature with delta_h and delta_s (chi0 follows T)")
        if self.ambient is None:
            self.ambient = float(gel.params.temperature)
        for name in ("ambient", "start_temperature"):
            value = getattr(self, name)
            if value is not None and not 273.15 <= value <= 373.15:
                raise ParameterError(f"chemistry.{name}", value, f"273.15 <= {name} <= 373.15 K")
        if self.start_temperature is not None:
            gel.params = gel.params.replace(temperature=self.start_temperature)
        self.temperature = float(gel.params.temperature)
        hottest = max(self.ambient + self.heating_rate * self.cooling_time, self.temperature)
        if hottest > 373.15:
            raise ParameterError("chemistry.heating_rate", self.heating_rate,
                                 f"ambient + heating_rate * cooling_time <= 373.15 K "
                                 f"(here {hottest:.2f} K)")
        lattice_k = np.rint(gel.mesh.reference_positions[:, 2]).astype(np.int64)
        self._top = np.flatnonzero(lattice_k == lattice_k.max())
        self._bottom = gel.mesh.bottom_nodes

    def fraction_above(self, gel) -> float:
        above = gel.filaments.tips(gel.node_positions)[:, 2] > self.interface_height
        if self.gate == "any":
            return float(above.any())
        return float(above.mean())

    def step(self, gel, dt, time, step=None):
        f = self.fraction_above(gel)
        t_eq = self.ambient + self.heating_rate * self.cooling_time * f
        self.temperature = t_eq + (self.temperature - t_eq) * math.exp(-dt / self.cooling_time)
        if not np.isfinite(self.temperature):
            raise StabilityError("non_finite_temperature", where="scene", step=step, time=time,
                                 value=self.temperature, limit="finite", hint="a bug: report it")
        gel.params = gel.params.replace(temperature=self.temperature)

    def attributes(self) -> dict:
        """Scalars a run records as dataset attributes."""
        return {"interface_height": self.interface_height, "heating_rate": self.heating_rate,
                "cooling_time": self.cooling_time, "ambient": self.ambient, "gate": self.gate}

    def record(self, gel):
        z = gel.filaments.tips(gel.node_positions)[:, 2]
        pos = gel.node_positions
        return {
            "temperature": self.temperature,
            "tip_height": float(z.mean()),
            "tip_height_min": float(z.min()),
            "tip_height_max": float(z.max()),
            "fraction_above": float((z > self.interface_height).mean()),
            "thickness": float(pos[self._top, 2].mean() - pos[self._bottom, 2].mean()),
        }
