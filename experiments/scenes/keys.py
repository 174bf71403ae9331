"""Every key of a scene, declared once: one dataclass per table, one field per key, with
its unit, allowed values, default and meaning (:func:`gel_errors.keys.key`).

The scene readers (:mod:`experiments.scenes.world`, :mod:`experiments.runs.lone_gel`,
:mod:`experiments.scenes.chemistry`) read each table with
:func:`gel_errors.keys.read_table`, so the keys a table accepts, the checks of its
values (named by dotted path), and its defaults all come from here, and so does the
reference page (:mod:`experiments.scenes.key_docs`).  Tables whose keys are a domain
dataclass's fields are that dataclass: ``gel.params`` is :class:`gels.params.GelParams`,
``chemistry.params`` :class:`gels.bz_params.BZParams`; the BZ, SP and thermal chemistry
tables extend :class:`gels.bz.BZKeys`, :class:`gels.sp.SPKeys` and
:class:`gels.thermal.ThermalKeys`, and ``filaments`` is
:class:`gels.filaments.FilamentKeys`: each domain object checks its keys with the same
declaration.

A key with no check here (``kind`` left as :func:`~gel_errors.keys.anything`) is a
nested table with its own reader, or a value its domain object checks: the reader then
names the domain's refusal by the key's dotted path (:func:`gel_errors.keys.dotted`).
Invariants of several keys (gels apart, the box holding them, ``dt <= t_end``) stay
with the readers and the domain objects.

Units: T0 (time scale, 1 s in BZ scenes, 5 s in SP scenes), L0 (length scale, 40 um in
BZ scenes, 30 um in SP scenes), "1" for dimensionless numbers.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass

from chemotaxis.contact import ADHESION_DEPTH, ADHESION_RANGE, CUTOFF, STIFFNESS, Contact
from chemotaxis.exchange import DIRECT_EXCHANGE_RANGE
from gel_errors import ParameterError
from gel_errors.keys import above, anything, between, key, one_of, real
from gels.bz import BZKeys
from gels.bz_params import BZParams
from gels.filaments import FilamentKeys
from gels.light import T_OFF, T_ON
from gels.params import GelParams, InJoules
from gels.sp import SPKeys
from gels.step_ranges import CHECK_EVERY, DT, LIMIT_EVERY, LIMIT_PHI_CHANGE, MECHANICS_SUBSTEPS
from gels.thermal import ThermalKeys
from solution_field.grid import DIFFUSIVITY_RANGE

#: how a world's gels' chemistry starts: every gel at the homogeneous steady state of its
#: phi (all gels in phase), or each at its own seeded random phase of the limit cycle
START_KINDS = ("steady_state", "random_phase")
#: the world's couplings, for the page (:class:`chemotaxis.world.World` checks the value;
#: ``tests/test_scene_key_docs.py`` holds the two lists equal)
COUPLINGS = ("euler", "heun", "symmetric")


# -- kinds of value -------------------------------------------------------------------
def numbers(n: int):
    """A list of ``n`` finite numbers (floats); an element is named ``key[i]``."""
    def kind(value):
        if not isinstance(value, (list, tuple)) or len(value) != n:
            raise ParameterError("", value, f"a list of {n} numbers")
        out = []
        for i, v in enumerate(value):
            try:
                out.append(real(v))
            except ParameterError:
                raise ParameterError(f"[{i}]", v, "a finite real number") from None
        return out
    return kind


def lattice(value):
    """3 integers >= 2, the nodes of a cube lattice along x, y, z."""
    if (not isinstance(value, (list, tuple)) or len(value) != 3
            or not all(isinstance(v, int) and not isinstance(v, bool) and v >= 2 for v in value)):
        raise ParameterError("", value, "a list of 3 integers >= 2 (nodes along x, y, z)")
    return tuple(value)


def stretch(value):
    """'equilibrium', or a finite number (its range is the key's test)."""
    if value == "equilibrium":
        return value
    if isinstance(value, str):
        raise ParameterError("", value, "a number > 0 or 'equilibrium'")
    return real(value)


def boolean(value):
    if not isinstance(value, bool):
        raise ParameterError("", value, "true or false")
    return value


def text(value):
    if not isinstance(value, str):
        raise ParameterError("", value, "text")
    return value


def interval(value):
    """A finite interval (T0) as a float; its range is the key's test."""
    if isinstance(value, bool):
        raise ParameterError("", value, "an interval > 0 (T0)")
    return real(value)


def indices(value):
    """A non-empty list of distinct integers >= 0 (their upper bound is the reader's: the
    number of gels)."""
    if (not isinstance(value, (list, tuple)) or not value
            or not all(isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in value)
            or len(set(value)) != len(value)):
        raise ParameterError("", value, "a non-empty list of distinct gel indices >= 0")
    return tuple(value)


def _stretch_ok(x):
    return x == "equilibrium" or x > 0


def _table(default, shown, meaning, allowed="a table"):
    """A key whose value is a table read by its own declaration."""
    return key(default, allowed=allowed, default_text=shown, meaning=meaning)


def _gels_ok(value):
    return isinstance(value, list) and len(value) > 0


# -- the top level ----------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class SceneTop:
    """The top-level keys of every scene."""

    title: str = key("", allowed="text", kind=text, meaning="one line shown by `chemotaxis scenes`")
    description: str = key("", allowed="text", kind=text, meaning="free text")
    run: dict = _table({}, "the defaults of [run]", "time step, end time and what is recorded")


@dataclass(frozen=True, kw_only=True)
class LoneScene(SceneTop):
    """The top level of a lone-gel scene (no ``[box]``)."""

    gel: dict = _table({}, "the defaults of [gel]", "the gel")
    chemistry: dict = _table({}, "passive", "the chemistry of the gel")
    filaments: dict | None = key(None, allowed="a table", meaning="filaments embedded in the gel")


@dataclass(frozen=True, kw_only=True)
class WorldScene(SceneTop):
    """The top level of a world scene (a ``[box]`` of solution with ``[[gels]]``)."""

    box: dict = _table({}, "the defaults of [box]",
                       "the solution box; makes the scene a world scene")
    gel: dict = _table({}, "the defaults of [gel]", "the defaults of every gel")
    gels: list = key(test=_gels_ok, allowed="a non-empty array of tables [[gels]]",
                     meaning="one entry per gel of the world")
    chemistry: dict = _table({"kind": "bz"}, "bz", "the chemistry of the gels")
    contact: dict = _table({}, "the defaults of [contact]",
                           "the contact between gels and with the walls")
    light: dict | None = key(None, allowed="a table (see light (world))",
                             meaning="the light over the world")


# -- the box and the gels ---------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class Box:
    size: list = key([40.0, 40.0, 12.0], unit="L0", kind=numbers(3),
                     allowed="3 lengths >= 3 h", meaning="the box's extent in x, y, z")
    h: float = key(1.0, unit="L0", kind=real, test=above(0.0), allowed="h > 0",
                   meaning="the grid spacing of the solution")
    reaction: str = key("disproportionation", allowed="'disproportionation' (-k u^2), "
                        "'linear_decay' (-rate u) or 'none'",
                        meaning="the reaction of u in the solution")
    rate: float | None = key(None, unit="1/T0", allowed=">= 0, required with 'linear_decay'; "
                             "0 < k <= 100, default 1, with 'disproportionation'",
                             meaning="k of -k u (linear decay) or of the loss -k u^2 (a "
                             "sensitivity parameter)")
    walls: dict | None = key(None, allowed="a table per face (x-, x+, y-, y+, z-, z+) of "
                             "`solution_field.walls.Walls`", default_text="u = 0 on the side "
                             "walls, no flux at floor and ceiling", meaning="the wall conditions")
    method: str = key("explicit", allowed="'explicit' or 'spectral'",
                      meaning="the diffusion step of the grid")
    diffusivity: float = key(1.0, unit="L0^2/T0", kind=real, test=between(*DIFFUSIVITY_RANGE),
                             allowed=f"{DIFFUSIVITY_RANGE[0]:g} <= D <= "
                             f"{DIFFUSIVITY_RANGE[1]:g}",
                             meaning="D of u in the solution, du_s/dt = D lap u_s + R (1: the "
                             "model's unit, the gels' own is 1 - phi); the gels' surface "
                             "exchange takes the mean of the two sides', ((1 - phi) + D) / 2, "
                             "and the grid's explicit limit is 2 / (12 D/h^2 + s) (a "
                             "sensitivity)")


_SHAPE = dict(unit="nodes", kind=lattice, meaning="nodes per axis of the gel's cube lattice")
_STRETCH = dict(unit="1", kind=stretch, test=_stretch_ok, allowed="a number > 0 or 'equilibrium'",
                meaning="the start lattice spacing over the dry one")


@dataclass(frozen=True, kw_only=True)
class LoneGel:
    shape: tuple = key((8, 8, 8), allowed="3 integers >= 2", **_SHAPE)
    stretch: object = key(1.0, **_STRETCH)
    params: dict = key({}, allowed="a table (gel.params)", default_text="the defaults",
                       meaning="the gel's mechanical parameters")
    origin: list = key([0.0, 0.0, 0.0], unit="L0", kind=numbers(3), allowed="3 finite numbers",
                       meaning="the lowest corner of the lattice")
    floor: object = key(False, kind=anything, test=lambda v: isinstance(v, bool) or v == "anchored",
                        allowed="true (bottom layer slides on a frictionless floor), false, or "
                        "'anchored' (bottom layer bonded to the substrate)",
                        meaning="what holds the gel's bottom layer")


@dataclass(frozen=True, kw_only=True)
class WorldGel:
    shape: tuple = key((6, 6, 6), allowed="3 integers >= 2", **_SHAPE)
    stretch: object = key("equilibrium", **_STRETCH)
    params: dict = key({}, allowed="a table (gel.params)", default_text="the defaults",
                       meaning="the gels' mechanical parameters")


@dataclass(frozen=True, kw_only=True)
class GelEntry:
    """One entry of ``[[gels]]``."""

    position: list = key(unit="L0", kind=numbers(2), allowed="2 finite numbers",
                         meaning="the gel's centre in x and y, on the floor")
    rotation: float = key(0.0, unit="degree", kind=real, allowed="a finite real number",
                          meaning="the gel's turn about z")
    shape: tuple | None = key(None, allowed="3 integers >= 2", default_text="gel.shape",
                              **{**_SHAPE, "meaning": "this gel's lattice"})
    stretch: object = key(None, default_text="gel.stretch",
                          **{**_STRETCH, "meaning": "this gel's start spacing"})


# -- chemistry --------------------------------------------------------------------------
_BZ_KIND = dict(kind=anything, test=lambda v: v == "bz", allowed="'bz'")


@dataclass(frozen=True, kw_only=True)
class WorldChemistry(BZKeys):
    """A world's ``[chemistry]``: :class:`gels.bz.BZKeys`, its parameters and its start."""

    kind: str = key("bz", allowed="'bz' in a world scene", kind=anything,
                    test=lambda v: v == "bz", meaning="the chemistry (a world's is BZ)")
    params: dict = key({}, allowed="a table (chemistry.params)", default_text="the defaults",
                       meaning="the Oregonator parameters")
    start: str = key("steady_state", kind=anything, test=one_of(*START_KINDS),
                     allowed=f"one of {list(START_KINDS)}",
                     meaning="all gels in phase, or each at its own seeded phase of the "
                     "limit cycle")
    direct_exchange: float = key(1.0, unit="1", kind=real, test=between(*DIRECT_EXCHANGE_RANGE),
                                 allowed=f"{DIRECT_EXCHANGE_RANGE[0]:g} <= factor <= "
                                 f"{DIRECT_EXCHANGE_RANGE[1]:g} (the world's transport limit "
                                 "refuses a factor too strong for its dt)",
                                 meaning="the conductance of the direct exchange of u between "
                                 "the touching faces of two gels, times the interior rule's "
                                 "(1: the model's; 0: touching gels exchange only through the "
                                 "solution; a sensitivity)")


_SWITCH = dict(kind=boolean, allowed="true or false")


@dataclass(frozen=True, kw_only=True)
class BZTable(BZKeys):
    """A lone gel's ``kind = "bz"`` chemistry (:class:`gels.bz.BZChemistry`):
    :class:`gels.bz.BZKeys`, its parameters, surface, light and switches."""

    kind: str = key(**_BZ_KIND, meaning="Belousov-Zhabotinsky gel")
    params: dict = key({}, allowed="a table (chemistry.params)", default_text="the defaults",
                       meaning="the Oregonator parameters")
    surface: object = key(None, allowed="'no_flux', 'bath' or {kind = 'bath', u_bath = U}",
                          default_text="'no_flux'", meaning="what the gel's surface sees "
                          "(`gels.surface`)")
    light: dict | None = key(None, allowed="a table (see chemistry.light)",
                             meaning="light on the gel")
    reaction: bool = key(True, **_SWITCH, meaning="run the reaction")
    transport: bool = key(True, **_SWITCH, meaning="run the transport of u inside the gel")
    advection: bool = key(True, **_SWITCH, meaning="carry u with the solvent")


@dataclass(frozen=True, kw_only=True)
class SPTable(SPKeys):
    """A lone gel's ``kind = "sp"`` chemistry: :class:`gels.sp.SPKeys` and its light."""

    kind: str = key(kind=anything, test=lambda v: v == "sp", allowed="'sp'",
                    meaning="spirobenzopyran gel (`gels.sp.SPChemistry`)")
    light: dict | None = key(None, allowed="a table (see chemistry.light)",
                             meaning="the light pattern")


@dataclass(frozen=True, kw_only=True)
class ThermalTable(ThermalKeys):
    """A lone gel's ``kind = "thermal"`` chemistry: :class:`gels.thermal.ThermalKeys`."""

    kind: str = key(kind=anything, test=lambda v: v == "thermal", allowed="'thermal'",
                    meaning="one uniform temperature (`gels.thermal.ThermalChemistry`)")


@dataclass(frozen=True, kw_only=True)
class PassiveTable:
    kind: str = key("passive", kind=anything, test=lambda v: v == "passive",
                    allowed="'passive'", meaning="no chemistry: the gel only swells")


@dataclass(frozen=True, kw_only=True)
class Surface:
    """A lone BZ gel's ``chemistry.surface`` as a table."""

    kind: str = key("bath", kind=anything, test=one_of("bath", "no_flux"),
                    allowed="'bath' or 'no_flux'", meaning="the condition")
    u_bath: float = key(0.0, unit="1", allowed="u_bath >= 0 (checked by "
                        "gels.surface.BathSurface)", meaning="u of the bath")


# -- light --------------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class LightSwitch:
    """The keys of every light table besides its pattern's own: when it shines
    (:class:`gels.light.SwitchedLight`; the pattern's keys are the arguments of its class,
    chosen by ``kind``)."""

    t_on: float = key(0.0, unit="T0", within=T_ON, meaning="the light shines for t_on < t <= t_off: the state at t_on "
                      "is the dark run's (0: on from the start)")
    t_off: float | None = key(None, unit="T0", within=T_OFF, default_text="never",
                              meaning="the time after which it is dark again")


@dataclass(frozen=True, kw_only=True)
class WorldLight(LightSwitch):
    """A world's ``[light]``: :class:`LightSwitch` and the gels it reaches (the reader
    checks the indices against the number of gels)."""

    gels: tuple | None = key(None, unit="index", kind=indices,
                             allowed="a non-empty list of distinct gel indices, "
                             "0 <= i < the number of [[gels]]", default_text="every gel",
                             meaning="the gels whose chemistry sees the light, wherever "
                             "they move (the others stay dark)")


# -- contact and run --------------------------------------------------------------------
#: the defaults of the contact, as its constructor has them
_CONTACT = {name: p.default for name, p in inspect.signature(Contact).parameters.items()}


@dataclass(frozen=True, kw_only=True)
class ContactTable:
    """``[contact]``: the ranges are :class:`chemotaxis.contact.Contact`'s, which checks
    them again (the cutoff against the box)."""

    cutoff: float = key(_CONTACT["cutoff"], unit="L0", within=CUTOFF,
                        meaning="the range of the repulsion")
    stiffness: float = key(_CONTACT["stiffness"], unit="1", within=STIFFNESS,
                           meaning="the strength of the repulsion")
    adhesion_depth: float = key(_CONTACT["adhesion_depth"], unit="1", within=ADHESION_DEPTH,
                                meaning="depth of the adhesive well between gels, per surface "
                                "node (a sensitivity)")
    adhesion_range: float = key(_CONTACT["adhesion_range"], unit="L0", within=ADHESION_RANGE,
                                meaning="width of the adhesive well beyond the cutoff")


_INTERVAL = dict(unit="T0", kind=interval, test=above(0.0), allowed="an interval > 0 (T0)")
_SUBSTEPS = dict(within=MECHANICS_SUBSTEPS, meaning="sub-steps of the node move per step (the 'heun' and 'euler' steps; "
                 "the symmetric step's RKC2 move takes its own stages)")


@dataclass(frozen=True, kw_only=True)
class RunTimes:
    """The keys every ``[run]`` has; :func:`experiments.runs.checks.check_run_times` adds
    ``dt <= t_end``.  The step's ranges are :mod:`gels.step_ranges`, which the lone-gel
    stepper and the world check with."""

    dt: float = key(unit="T0", within=DT, meaning="the time step")
    t_end: float = key(100.0, unit="T0", kind=real, test=above(0.0),
                       allowed="an end time > 0 (T0)", meaning="the end time")
    record_every: float = key(1.0, **_INTERVAL, meaning="the interval of the records")
    snapshot_every: float | None = key(None, **_INTERVAL, meaning="the interval of full snapshots")
    check_every: int = key(1, unit="steps", within=CHECK_EVERY,
                           meaning="how often the state is checked")


@dataclass(frozen=True, kw_only=True)
class LoneRun(RunTimes):
    """A lone gel's ``[run]`` (:class:`gels.stepping.SingleGelStepper` checks the steps)."""

    dt: float = key(0.1, unit="T0", within=DT, meaning="the time step")
    mechanics_substeps: object = key(1, **_SUBSTEPS)
    limit_every: int = key(200, unit="steps", within=LIMIT_EVERY,
                           meaning="how often the time-step limits are re-estimated")
    limit_phi_change: float | None = key(None, unit="1", within=LIMIT_PHI_CHANGE, meaning="re-estimate the limits whenever "
                                         "an element's phi moved this much")


@dataclass(frozen=True, kw_only=True)
class WorldRun(RunTimes):
    """A world's ``[run]`` (:class:`chemotaxis.world.World` checks the step's keys)."""

    dt: float = key(0.02, unit="T0", within=DT, meaning="the time step (the shipped world scenes set 0.125, the squares "
                    "of 8^3 and 10^3-element gels 0.0625)")
    coupling: str = key("symmetric", allowed=f"one of {', '.join(COUPLINGS)}",
                        meaning="the world step: the second-order palindrome of RKC2 node "
                        "move and IMEX chemistry, or the earlier first-order steps")
    mechanics_substeps: object = key("auto", **_SUBSTEPS)
    limit_every: int | None = key(None, unit="steps", within=LIMIT_EVERY, default_text="every 12.5 T0 with the "
                                  "symmetric step, 500 steps otherwise",
                                  meaning="how often the time-step limits are re-estimated")
    frame_every: float | None = key(None, **_INTERVAL, meaning="the interval of movie frames")


#: the reference page's tables, in its order: title -> dataclass (or dataclasses)
TABLES = {
    "scene (lone gel)": LoneScene,
    "scene (world)": WorldScene,
    "box": Box,
    "gel (lone gel)": LoneGel,
    "gel (world)": WorldGel,
    "gel.params": (GelParams, InJoules),
    "gels[]": GelEntry,
    "chemistry (world)": WorldChemistry,
    "chemistry (bz)": BZTable,
    "chemistry (sp)": SPTable,
    "chemistry (thermal)": ThermalTable,
    "chemistry (passive)": PassiveTable,
    "chemistry.params": BZParams,
    "chemistry.surface": Surface,
    "light (world)": WorldLight,
    "chemistry.light": LightSwitch,
    "contact": ContactTable,
    "filaments": FilamentKeys,
    "run (lone gel)": LoneRun,
    "run (world)": WorldRun,
}

#: the lone gel's chemistry tables by ``kind``
CHEMISTRY_TABLES = {"passive": PassiveTable, "bz": BZTable, "sp": SPTable,
                    "thermal": ThermalTable}
