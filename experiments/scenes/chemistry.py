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

import inspect

import numpy as np

from experiments.scenes.keys import CHEMISTRY_TABLES, LightSwitch, Surface
from gel_errors import ParameterError
from gel_errors.keys import declared, dotted, given, read_table, refuse_unknown

KINDS = tuple(CHEMISTRY_TABLES)


def _arguments(table: dict) -> dict:
    """The keys of a lone gel's chemistry table (read by its kind's declaration in
    :mod:`experiments.scenes.keys`) without ``kind``, defaults filled in."""
    cls = CHEMISTRY_TABLES[table.get("kind", "passive")]
    args = given(read_table(cls, table, "chemistry"))
    args.pop("kind")
    return args


def argument_names(function) -> set:
    """The keyword arguments ``function`` (a class: its constructor) accepts."""
    return {name for name in inspect.signature(function).parameters if name != "self"}


def light_keys(table, where="light", keys=LightSwitch):
    """The declared keys of a light table (``keys``: :class:`~experiments.scenes.keys.LightSwitch`,
    or :class:`~experiments.scenes.keys.WorldLight` for a world's ``[light]``), read and
    checked; the pattern's own keys are left to :func:`light_from_table`."""
    return read_table(keys, {k: v for k, v in table.items() if k in declared(keys)}, where)


def light_from_table(table, where="light", keys=LightSwitch):
    """A light pattern of :mod:`gels.light` from ``{kind = "uniform" | "mask" | "stripe",
    ...}`` (None: dark).  A mask is an array, a ``.npy`` or text file, or shapes
    (:meth:`gels.light.MaskLight.from_shapes`).  ``where`` is the table's dotted name in
    the scene (``light`` in a world, ``chemistry.light`` in a lone gel), ``keys`` the
    declaration of its keys besides the pattern's (:func:`light_keys`).  With ``t_on > 0``
    or a ``t_off`` the pattern is wrapped in :class:`gels.light.SwitchedLight`; without,
    it is the bare pattern, as before the switch existed."""
    from gels.light import MaskLight, MovingStripe, SwitchedLight, UniformLight

    if table is None:
        return None
    if not isinstance(table, dict):
        raise ParameterError(where, table, "a table {kind = 'uniform' | 'mask' | 'stripe', ...}")
    table = dict(table)
    kind = table.pop("kind", "uniform")
    builders = {"uniform": UniformLight, "mask": MaskLight, "stripe": MovingStripe}
    if kind not in builders:
        raise ParameterError(f"{where}.kind", kind, f"one of {sorted(builders)}")
    shapes = kind == "mask" and "mask" not in table
    refuse_unknown(table, argument_names(MaskLight.from_shapes if shapes else builders[kind])
                   | set(declared(keys)), where)
    switch = light_keys(table, where, keys)
    for name in declared(keys):
        table.pop(name, None)
    pattern = _pattern(builders[kind], table, where, shapes)
    if switch.t_on == 0.0 and switch.t_off is None:
        return pattern
    with dotted(where, LightSwitch):
        return SwitchedLight(pattern, switch.t_on, switch.t_off)


def _pattern(builder, table, where, shapes):
    """The pattern ``builder`` (a class of :mod:`gels.light`) from its keys in ``table``."""
    from gels.light import MaskLight

    if shapes:
        try:
            return MaskLight.from_shapes(**table)
        except TypeError as err:
            raise ParameterError(where, table,
                                 f"the arguments of MaskLight.from_shapes: {err}") from None
    if builder is MaskLight and isinstance(table["mask"], str):
        path = table.pop("mask")
        try:
            arr = np.load(path) if path.endswith(".npy") else np.loadtxt(path)
        except OSError:
            raise ParameterError(f"{where}.mask", path,
                                 "an existing .npy or text file of a 2-D array") from None
        return MaskLight(arr, **table)
    try:
        return builder(**table)
    except TypeError as err:
        raise ParameterError(where, table,
                             f"the arguments of {builder.__name__}: {err}") from None


def surface_from_table(value, where="chemistry.surface"):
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
            surface = read_table(Surface, value, where)
            with dotted(where, Surface):
                return BathSurface(surface.u_bath)
    raise ParameterError(where, value, "'no_flux', 'bath' or {kind = 'bath', u_bath = ...}")


def bz_params(table, where: str):
    """:class:`gels.bz_params.BZParams` from a scene's ``params`` table at ``where``."""
    from gels.bz_params import BZParams

    return BZParams.from_mapping(table, where)


def gel_params(table, where: str):
    """:class:`gels.GelParams` from a scene's ``params`` table at ``where``."""
    from gels.params import GelParams

    return GelParams.from_mapping(table, where)


def bz_chemistry(table: dict, seed=None):
    """:class:`gels.bz.BZChemistry` from a ``kind = "bz"`` table."""
    from gels.bz import BZChemistry  # noqa: PLC0415 - only BZ scenes pay for it

    args = _arguments(table)
    params = bz_params(args.pop("params"), "chemistry.params")
    surface = surface_from_table(args.pop("surface"))
    light = light_from_table(args.pop("light"), "chemistry.light")
    return BZChemistry(params, surface=surface, light=light, seed=seed, **args)


def sp_chemistry(table: dict, seed=None):
    """:class:`gels.sp.SPChemistry` from a ``kind = "sp"`` table (``seed`` is unused: the
    SP start state has no noise)."""
    from gels.sp import SPChemistry  # noqa: PLC0415

    args = _arguments(table)
    light = light_from_table(args.pop("light"), "chemistry.light")
    return SPChemistry(light=light, **args)


def thermal_chemistry(table: dict, seed=None):
    """:class:`gels.thermal.ThermalChemistry` from a ``kind = "thermal"`` table (``seed``
    is unused)."""
    from gels.thermal import ThermalChemistry  # noqa: PLC0415

    return ThermalChemistry(**_arguments(table))


def passive_chemistry(table: dict, seed=None):
    """:class:`gels.chemistry.PassiveChemistry` (no chemistry; the table holds only
    ``kind``)."""
    from gels.chemistry import PassiveChemistry

    _arguments(table)
    return PassiveChemistry()


BUILDERS = {"passive": passive_chemistry, "bz": bz_chemistry, "sp": sp_chemistry,
            "thermal": thermal_chemistry}


def build_chemistry(table: dict, seed=None):
    """The chemistry a lone-gel scene's ``[chemistry]`` table asks for (default passive)."""
    if not isinstance(table, dict):
        refuse_unknown(table, (), "chemistry")
    kind = table.get("kind", "passive")
    if kind not in BUILDERS:
        raise ParameterError("chemistry.kind", kind, f"one of {list(KINDS)}")
    return BUILDERS[kind](table, seed)
