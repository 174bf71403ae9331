"""A scene's ``[chemistry]`` table to a chemistry object of :mod:`gels`.

The table's ``kind`` picks the chemistry ("passive", "bz", "sp" or "thermal"); its other
keys are that chemistry's constructor arguments, except the nested tables: ``params``
(BZ: :class:`gels.bz_params.BZParams`), ``surface`` (BZ: :func:`surface_from_table`) and
``light`` (BZ and SP: :func:`light_from_table`, also a world scene's ``[light]``).  An
unknown key, a missing required one or a value out of range is a
:class:`~gel_errors.ParameterError` naming the key and what is allowed.  The simulation
packages know nothing of scene tables; this module is their reader.
"""

from __future__ import annotations

import numpy as np

from experiments.scenes import require_keys
from gel_errors import ParameterError

KINDS = ("passive", "bz", "sp", "thermal")
BZ_KEYS = {"params", "integrator", "surface", "light", "u0", "v0", "noise", "reaction",
           "transport", "advection"}
SP_KEYS = {"alpha", "k_dark", "k_light", "light", "c0"}
THERMAL_KEYS = {"interface_height", "heating_rate", "cooling_time", "ambient", "gate",
                "start_temperature"}
THERMAL_REQUIRED = ("interface_height", "heating_rate", "cooling_time")


def _arguments(table: dict, allowed: set) -> dict:
    """The table without ``kind``, after refusing keys outside ``allowed``."""
    require_keys(table, allowed | {"kind"}, "chemistry")
    return {key: value for key, value in table.items() if key != "kind"}


def light_from_table(table):
    """A light pattern of :mod:`gels.light` from ``{kind = "uniform" | "mask" | "stripe",
    ...}`` (None: dark).  A mask is an array, a ``.npy`` or text file, or shapes
    (:meth:`gels.light.MaskLight.from_shapes`)."""
    from gels.light import MaskLight, MovingStripe, UniformLight

    if table is None:
        return None
    table = dict(table)
    kind = table.pop("kind", "uniform")
    builders = {"uniform": UniformLight, "mask": MaskLight, "stripe": MovingStripe}
    if kind not in builders:
        raise ParameterError("light.kind", kind, f"one of {sorted(builders)}")
    if kind == "mask" and "mask" not in table:
        try:
            return MaskLight.from_shapes(**table)
        except TypeError as err:
            raise ParameterError("light", table,
                                 f"the arguments of MaskLight.from_shapes: {err}") from None
    if kind == "mask" and isinstance(table["mask"], str):
        path = table.pop("mask")
        try:
            arr = np.load(path) if path.endswith(".npy") else np.loadtxt(path)
        except OSError:
            raise ParameterError("light.mask", path,
                                 "an existing .npy or text file of a 2-D array") from None
        return MaskLight(arr, **table)
    try:
        return builders[kind](**table)
    except TypeError as err:
        raise ParameterError("light", table,
                             f"the arguments of {builders[kind].__name__}: {err}") from None


def surface_from_table(value):
    """A lone BZ gel's surface condition (:mod:`gels.surface`): ``"no_flux"`` (also the
    default, None), ``"bath"``, or ``{kind = "bath", u_bath = ...}``."""
    from gels.surface import BathSurface, NoFluxSurface

    if value is None or value == "no_flux":
        return NoFluxSurface()
    if value == "bath":
        return BathSurface()
    if isinstance(value, dict):
        table = dict(value)
        kind = table.pop("kind", "bath")
        if kind == "no_flux" and not table:
            return NoFluxSurface()
        if kind == "bath":
            unknown = sorted(set(table) - {"u_bath"})
            if unknown:
                raise ParameterError(f"surface.{unknown[0]}", table[unknown[0]],
                                     "only u_bath for a bath surface")
            return BathSurface(**table)
    raise ParameterError("surface", value, "'no_flux', 'bath' or {kind = 'bath', u_bath = ...}")


def bz_chemistry(table: dict, seed=None):
    """:class:`gels.bz.BZChemistry` from a ``kind = "bz"`` table."""
    from gels.bz import BZChemistry  # noqa: PLC0415 - only BZ scenes pay for it
    from gels.bz_params import BZParams

    args = _arguments(table, BZ_KEYS)
    params = BZParams.from_mapping(args.pop("params", {}))
    surface = surface_from_table(args.pop("surface", None))
    light = light_from_table(args.pop("light", None))
    return BZChemistry(params, surface=surface, light=light, seed=seed, **args)


def sp_chemistry(table: dict, seed=None):
    """:class:`gels.sp.SPChemistry` from a ``kind = "sp"`` table (``seed`` is unused: the
    SP start state has no noise)."""
    from gels.sp import SPChemistry  # noqa: PLC0415

    args = _arguments(table, SP_KEYS)
    light = light_from_table(args.pop("light", None))
    return SPChemistry(light=light, **args)


def thermal_chemistry(table: dict, seed=None):
    """:class:`gels.thermal.ThermalChemistry` from a ``kind = "thermal"`` table (``seed``
    is unused)."""
    from gels.thermal import ThermalChemistry  # noqa: PLC0415

    args = _arguments(table, THERMAL_KEYS)
    for key in THERMAL_REQUIRED:
        if key not in args:
            raise ParameterError(f"chemistry.{key}", None, "a number (required)")
    return ThermalChemistry(**args)


def passive_chemistry(table: dict, seed=None):
    """:class:`gels.chemistry.PassiveChemistry` (no chemistry; the table holds only
    ``kind``)."""
    from gels.chemistry import PassiveChemistry

    _arguments(table, set())
    return PassiveChemistry()


BUILDERS = {"passive": passive_chemistry, "bz": bz_chemistry, "sp": sp_chemistry,
            "thermal": thermal_chemistry}


def build_chemistry(table: dict, seed=None):
    """The chemistry a lone-gel scene's ``[chemistry]`` table asks for (default passive)."""
    kind = table.get("kind", "passive")
    if kind not in BUILDERS:
        raise ParameterError("chemistry.kind", kind, f"one of {list(KINDS)}")
    return BUILDERS[kind](table, seed)
