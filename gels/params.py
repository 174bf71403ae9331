"""Validated mechanical and thermodynamic parameters of a gel.

Defaults are those of Yashin and Balazs, J. Chem. Phys. 126, 124707 (2007), as
listed in docs/model.md ("Parameters").  All quantities are dimensionless (stresses in
kT/v0, lengths in L0, time in T0).

Temperature enters through ``chi0(T) = (dh - T ds) / (k T)`` (review eq. R 4).
Here ``delta_h`` is the enthalpy change per monomer in units of k (so in kelvin)
and ``delta_s`` the entropy change per monomer in units of k (dimensionless), so
``chi0 = delta_h / T - delta_s``.  Give either ``chi0`` directly or all of
``temperature``, ``delta_h`` and ``delta_s``.  A mapping (a scene's ``[gel.params]``)
may give the measured ``dh`` (J per monomer) and ``ds`` (J/K per monomer) instead of
``delta_h`` and ``delta_s``; they are divided by k here, so no scene types a rounded
quotient.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Mapping

from gel_errors import ParameterError
from gel_errors.keys import (above, between, check_fields, declared, key, read_table, real,
                             refuse_unknown)

BOLTZMANN_J_PER_K = 1.380649e-23
"""k, exact in the SI since 2019."""

PER_MONOMER_IN_JOULES = {"dh": "delta_h", "ds": "delta_s"}


@dataclass(frozen=True)
class InJoules:
    """The measured enthalpy and entropy changes a mapping may give instead of
    ``delta_h`` and ``delta_s`` (:meth:`GelParams.from_mapping` divides them by k)."""

    dh: float | None = key(None, unit="J", kind=real, allowed="a finite real number; "
                           "instead of delta_h", meaning="enthalpy change per monomer")
    ds: float | None = key(None, unit="J/K", kind=real, allowed="a finite real number; "
                           "instead of delta_s", meaning="entropy change per monomer")


def chi0_of_temperature(temperature: float, delta_h: float, delta_s: float) -> float:
    """chi0(T) = (dh - T ds)/(k T) with dh in kelvin and ds in units of k."""
    return delta_h / temperature - delta_s


@dataclass(frozen=True)
class GelParams:
    """Parameters of the gLSM gel (docs/model.md, "Parameters"), each declared once
    (:func:`gel_errors.keys.key`): the scene reader's ``[gel.params]`` reads, checks,
    defaults and documents them from these fields.

    phi0 : polymer fraction of the as-prepared state, in (0, 1).
    c0v0 : crosslink density times monomer volume, > 0.
    chi0, chi1 : chi(phi, T) = chi0(T) + chi1 phi.
    lambda0 : mobility scale Lambda0 of eq. R 15, > 0.
    temperature, delta_h, delta_s : optional; when given, chi0 is computed from them.
    corner_guard : the corner guard's stiffness, 0 (off) by default (docs/model.md, "Corner guard").
    corner_guard_below : the corner Jacobian below which the corner guard acts.
    """

    phi0: float = key(0.139, unit="1", kind=real, test=between(0.0, 1.0, open_low=True,
                      open_high=True), allowed="0 < phi0 < 1",
                      meaning="polymer fraction as prepared")
    c0v0: float = key(1.3e-3, unit="1", kind=real, test=above(0.0), allowed="c0v0 > 0",
                      meaning="crosslink density times monomer volume")
    chi0: float = key(0.338, unit="1", kind=real, allowed="a finite real number",
                      meaning="Flory-Huggins chi at phi = 0")
    chi1: float = key(0.518, unit="1", kind=real, allowed="a finite real number",
                      meaning="the slope of chi in phi")
    lambda0: float = key(100.0, unit="1", kind=real, test=above(0.0), allowed="lambda0 > 0",
                         meaning="the mobility scale Lambda0 (R 15)")
    temperature: float | None = key(None, unit="K", kind=real, test=between(273.15, 373.15),
                                    allowed="273.15 <= T <= 373.15 K (liquid water, the "
                                    "solvent); with delta_h and delta_s",
                                    meaning="sets chi0(T) = delta_h / T - delta_s")
    delta_h: float | None = key(None, unit="K", kind=real, allowed="a finite real number",
                                meaning="enthalpy change per monomer over k")
    delta_s: float | None = key(None, unit="1", kind=real, allowed="a finite real number",
                                meaning="entropy change per monomer over k")
    corner_guard: float = key(0.0, unit="1", kind=real, test=between(0.0, 0.1),
                              allowed="0 <= corner_guard <= 0.1 (0: off)",
                              meaning="stiffness kappa of the corner guard, an energy "
                              "(kappa/2) (J_min - J)^2 per corner whose Jacobian J is below "
                              "J_min (project; docs/model.md, Corner guard)")
    corner_guard_below: float = key(0.3, unit="1", kind=real,
                                    test=between(0.01, 1.0, open_low=False),
                                    allowed="0.01 <= corner_guard_below <= 1 (L0^3; the "
                                    "reference cube's corner Jacobian is 1)",
                                    meaning="the corner Jacobian J_min below which the "
                                    "corner guard acts")

    def __post_init__(self):
        check_fields(self)
        thermal = (self.temperature, self.delta_h, self.delta_s)
        if any(x is not None for x in thermal):
            missing = [n for n, x in zip(("temperature", "delta_h", "delta_s"), thermal)
                       if x is None]
            if missing:
                raise ParameterError(missing[0], None,
                                     "a number: temperature, delta_h and delta_s go together")
            object.__setattr__(self, "chi0", chi0_of_temperature(*thermal))

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any], where: str = "") -> "GelParams":
        """Build from a mapping (a scene's ``[gel.params]`` at ``where``); an unknown key
        raises :class:`ParameterError` naming it by its dotted path.

        ``dh`` [J] and ``ds`` [J/K] per monomer (:class:`InJoules`) stand for
        ``delta_h = dh / k`` and ``delta_s = ds / k``."""
        values = dict(values) if isinstance(values, Mapping) else values
        refuse_unknown(values, set(declared(cls)) | set(declared(InJoules)), where)
        joules = read_table(InJoules, {k: values.pop(k) for k in PER_MONOMER_IN_JOULES
                                       if k in values}, where)
        for name, target in PER_MONOMER_IN_JOULES.items():
            given = getattr(joules, name)
            if given is not None:
                if target in values:
                    raise ParameterError(f"{where}.{name}" if where else name, given,
                                         f"either {name} or {target}, not both")
                values[target] = given / BOLTZMANN_J_PER_K
        return read_table(cls, values, where)

    def replace(self, **changes) -> "GelParams":
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict:
        return {k: v for k, v in dataclasses.asdict(self).items() if v is not None}
