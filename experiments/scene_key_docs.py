"""What each scene key means, with its unit and allowed values: the text of the scene
reference in the documentation (docs/guide/scene-keys.md).

The keys themselves are not listed here by hand.  :func:`accepted_keys` builds every
shipped scene, without stepping it, and records the key sets that the scene reader's
validation (:func:`experiments.scenes.require_keys`) accepts at each table;
:func:`mismatches` then names any accepted key with no entry in :data:`KEYS` and any
entry that no table accepts.  The documentation build fails on a mismatch, and so does
``tests/test_scene_key_docs.py``, so the reference cannot drift from the code.

Units: T0 (time scale, 1 s in BZ scenes, 5 s in SP scenes), L0 (length scale, 40 um in
BZ scenes, 30 um in SP scenes), "1" for dimensionless numbers.
"""

from __future__ import annotations

import contextlib
from collections import defaultdict

#: table -> key -> (unit, allowed values and default, meaning).  A table is named by its
#: dotted path in a scene; ``gels[]`` is every entry of the array ``[[gels]]``; a lone
#: gel's ``chemistry`` table depends on its kind, so it is named ``chemistry (KIND)``.
#: ``world``/``lone``: the table is read in world scenes (with a ``[box]``) or lone-gel
#: scenes.
KEYS = {
    "scene": {
        "title": ("", "text", "one line shown by `chemotaxis scenes`"),
        "description": ("", "text", "free text"),
        "box": ("", "table", "the solution box; makes the scene a world scene"),
        "gel": ("", "table", "the gel (lone gel) or the defaults of every gel (world)"),
        "gels": ("", "array of tables", "one entry per gel of a world"),
        "chemistry": ("", "table", "the chemistry of the gels"),
        "contact": ("", "table", "the contact repulsion between gels and with the walls"),
        "light": ("", "table", "the light over a world (BZ gels)"),
        "filaments": ("", "table", "filaments embedded in a lone gel"),
        "run": ("", "table", "time step, end time and what is recorded"),
    },
    "box": {
        "size": ("L0", "3 lengths >= 3 h; default [40, 40, 12]", "the box's extent in x, y, z"),
        "h": ("L0", "> 0; default 1", "the grid spacing of the solution"),
        "reaction": ("", "'disproportionation' (-u^2, default), 'linear_decay' (-rate u), 'none'",
                     "the reaction of u in the solution"),
        "rate": ("1/T0", ">= 0, required with 'linear_decay'; 0 < k <= 100, default 1, with "
                 "'disproportionation'", "k of -k u (linear decay) or of the loss -k u^2 (a "
                 "sensitivity parameter)"),
        "walls": ("", "a table per face (x-, x+, y-, y+, z-, z+); default: u = 0 on the side "
                  "walls, no flux at floor and ceiling", "the wall conditions "
                  "(`solution_field.walls.Walls`)"),
        "method": ("", "'explicit' (default) or 'spectral'", "the diffusion step of the grid"),
    },
    "gel": {
        "shape": ("nodes", "3 integers >= 2; default [8, 8, 8] (lone), [6, 6, 6] (world)",
                  "nodes per axis of the gel's cube lattice"),
        "stretch": ("1", "a number > 0 or 'equilibrium'; default 1 (lone), 'equilibrium' "
                    "(world)", "the start lattice spacing over the dry one"),
        "params": ("", "table", "the gel's mechanical parameters (`gel.params`)"),
        "origin": ("L0", "3 finite numbers; default [0, 0, 0]; lone gel only",
                   "the lowest corner of the lattice"),
        "floor": ("", "true or false (default); lone gel only",
                  "the gel slides on a frictionless floor at z = 0"),
    },
    "gel.params": {
        "phi0": ("1", "0 < phi0 < 1; default 0.139", "polymer fraction as prepared"),
        "c0v0": ("1", "> 0; default 1.3e-3", "crosslink density times monomer volume"),
        "chi0": ("1", "finite; default 0.338", "Flory-Huggins chi at phi = 0"),
        "chi1": ("1", "finite; default 0.518", "the slope of chi in phi"),
        "lambda0": ("1", "> 0; default 100", "the mobility scale Lambda0 (R 15)"),
        "temperature": ("K", "273.15 <= T <= 373.15, with delta_h and delta_s",
                        "sets chi0(T) = delta_h / T - delta_s"),
        "delta_h": ("K", "finite", "enthalpy change per monomer over k"),
        "delta_s": ("1", "finite", "entropy change per monomer over k"),
        "dh": ("J", "finite; instead of delta_h", "enthalpy change per monomer"),
        "ds": ("J/K", "finite; instead of delta_s", "entropy change per monomer"),
    },
    "gels[]": {
        "position": ("L0", "2 finite numbers", "the gel's centre in x and y, on the floor"),
        "rotation": ("degree", "finite; default 0", "the gel's turn about z"),
        "shape": ("nodes", "as gel.shape", "this gel's lattice, overriding gel.shape"),
        "stretch": ("1", "as gel.stretch", "this gel's start spacing"),
    },
    "chemistry": {
        "kind": ("", "'bz' (the only kind of a world)", "the chemistry"),
        "integrator": ("", "'rosenbrock' (ROS2, default) or 'explicit_euler'",
                       "the scheme of the BZ reaction"),
        "noise": ("1", ">= 0; default 0.01", "relative seeded noise on u and v per element"),
        "params": ("", "table", "the Oregonator parameters (`chemistry.params`)"),
        "u0": ("1", "> -q; default: the homogeneous steady state", "the start u"),
        "v0": ("1", ">= 0; default: the homogeneous steady state", "the start v"),
        "start": ("", "'steady_state' (default) or 'random_phase'",
                  "all gels in phase, or each at its own seeded phase of the limit cycle"),
    },
    "chemistry (bz)": {
        "kind": ("", "'bz'", "Belousov-Zhabotinsky gel (`gels.bz.BZChemistry`)"),
        "params": ("", "table", "the Oregonator parameters (`chemistry.params`)"),
        "integrator": ("", "'rosenbrock' (default) or 'explicit_euler'", "the reaction scheme"),
        "surface": ("", "'no_flux' (default), 'bath' or {kind = 'bath', u_bath = U}",
                    "what the gel's surface sees (`gels.surface`)"),
        "light": ("", "table (see light)", "light on the gel"),
        "u0": ("1", "> -q; default: steady state", "the start u"),
        "v0": ("1", ">= 0; default: steady state", "the start v"),
        "noise": ("1", ">= 0; default 0.01", "relative seeded noise on u and v"),
        "reaction": ("", "true (default) or false", "run the reaction"),
        "transport": ("", "true (default) or false", "run the transport of u inside the gel"),
        "advection": ("", "true (default) or false", "carry u with the solvent"),
    },
    "chemistry (sp)": {
        "kind": ("", "'sp'", "spirobenzopyran gel (`gels.sp.SPChemistry`)"),
        "alpha": ("1", ">= 0; default 0.01", "pi_int = -alpha c phi"),
        "k_dark": ("1/T0", "> 0; default 0.05", "the dark relaxation rate kD"),
        "k_light": ("1/T0", ">= 0; default 0.5", "kL at unit intensity"),
        "light": ("", "table (see light)", "the light pattern"),
        "c0": ("1", "0 <= c0 <= 1; default 0", "the start spiro fraction"),
    },
    "chemistry (thermal)": {
        "kind": ("", "'thermal'", "one uniform temperature (`gels.thermal.ThermalChemistry`)"),
        "interface_height": ("L0", "finite; required", "the plane the tips heat above"),
        "heating_rate": ("K/T0", ">= 0; required", "heating with every tip above the plane"),
        "cooling_time": ("T0", "> 0; required", "relaxation time towards ambient"),
        "ambient": ("K", "finite; default gel.params.temperature", "the ambient temperature"),
        "gate": ("", "'fraction' (default) or another gate of the module",
                 "how the tips switch the heating"),
        "start_temperature": ("K", "finite; default ambient", "T at t = 0"),
    },
    "chemistry (passive)": {
        "kind": ("", "'passive' (default)", "no chemistry: the gel only swells"),
    },
    "chemistry.params": {
        "eps": ("1", "> 0; default 0.354", "time-scale ratio of activator and catalyst"),
        "q": ("1", "> 0; default 9.52e-5", "the Oregonator's small constant"),
        "f": ("1", "> 0; default 0.7", "stoichiometric factor"),
        "chi_star": ("1", ">= 0; default 0.105", "pi_int = chi_star v phi (R 14)"),
    },
    "chemistry.surface": {
        "kind": ("", "'bath' or 'no_flux'", "the condition"),
        "u_bath": ("1", ">= 0", "u of the bath"),
    },
    "contact": {
        "cutoff": ("L0", "0 < cutoff <= half the smaller side of the box; default 0.5",
                   "the range of the repulsion"),
        "stiffness": ("1", "> 0", "the strength of the repulsion"),
        "adhesion_depth": ("1", "0 <= depth <= 0.01; default 0 (no adhesion)",
                           "depth of the adhesive well between gels, per surface node (a "
                           "sensitivity)"),
        "adhesion_range": ("L0", "0 < range <= 5; default 1",
                           "width of the adhesive well beyond the cutoff"),
    },
    "filaments": {
        "columns": ("lattice", "a list of [i, j] node columns", "where the filaments run"),
        "kb": ("1", "> 0", "bond stiffness (R 18)"),
        "ka": ("1", ">= 0", "angle stiffness (R 18)"),
        "delta": ("L0", "> 0 or 'equilibrium' (default: the start spacing)",
                  "bond rest length"),
        "tip_length": ("L0", "> 0", "the part above the gel that carries the catalyst"),
        "theta0": ("rad", "finite; default pi", "the rest angle"),
    },
    "run": {
        "dt": ("T0", "> 0 and <= t_end; default 0.1 (lone), 0.02 (world; the shipped world "
                      "scenes set 0.125, the squares of 8^3 and 10^3-element gels 0.0625)", "the time step"),
        "t_end": ("T0", "> 0; default 100", "the end time"),
        "record_every": ("T0", "> 0; default 1", "the interval of the records"),
        "snapshot_every": ("T0", "> 0; default none", "the interval of full snapshots"),
        "frame_every": ("T0", "> 0, finite; world only; default none",
                        "the interval of movie frames"),
        "mechanics_substeps": ("", "an integer >= 1 or 'auto' (world default)",
                               "sub-steps of the node move per step (the 'heun' and 'euler' "
                               "steps; the symmetric step's RKC2 move takes its own stages)"),
        "check_every": ("steps", "an integer >= 1; default 1", "how often the state is checked"),
        "limit_every": ("steps", "an integer >= 1; default 200 (lone); world: every 12.5 T0 "
                        "with the symmetric step, 500 steps otherwise",
                        "how often the time-step limits are re-estimated"),
        "limit_phi_change": ("1", "> 0; lone gel only; default none",
                             "re-estimate the limits whenever an element's phi moved this much"),
        "coupling": ("", "'symmetric' (default), 'heun' or 'euler'; world only",
                     "the world step: the second-order palindrome of RKC2 node move and "
                     "IMEX chemistry, or the earlier first-order steps"),
    },
}

#: tables whose keys are the arguments of a class, described by a link to it instead
BY_CLASS = {
    "light": "`gels.light.UniformLight`, `gels.light.MaskLight` (or "
             "`gels.light.MaskLight.from_shapes`) or `gels.light.MovingStripe`, chosen by "
             "`kind` ('uniform', 'mask', 'stripe')",
    "chemistry.light": "as `light`",
}


def _scene_paths():
    from experiments.scenes import list_scenes

    return sorted(list_scenes())


def _table_name(where: str, scene: dict) -> str:
    """The :data:`KEYS` name of a table that the reader validated at ``where``."""
    if where.startswith("gels["):
        return "gels[]"
    if where == "chemistry" and "box" not in scene:
        return f"chemistry ({scene.get('chemistry', {}).get('kind', 'passive')})"
    return where


def accepted_keys() -> dict:
    """``{table: accepted keys}``, recorded while every shipped scene is built (not run).

    Wraps :func:`experiments.scenes.require_keys` where the scene readers imported it.
    """
    import experiments.scene_chemistry as chemistry_reader
    import experiments.single_gel as single_gel
    import experiments.world_scene as world_scene
    from experiments.scenes import load_scene

    readers = (chemistry_reader, single_gel, world_scene)
    seen = defaultdict(set)
    scene = {}

    def recording(original):
        def require_keys(table, allowed, where):
            seen[_table_name(where, scene)] |= set(allowed)
            return original(table, allowed, where)
        return require_keys

    with contextlib.ExitStack() as undo:
        for module in readers:
            original = module.require_keys
            module.require_keys = recording(original)
            undo.callback(setattr, module, "require_keys", original)
        for name in _scene_paths():
            _, scene, _ = load_scene(name)
            if "box" in scene:
                world_scene.build_world(scene, 0)
            else:
                single_gel.build_gel(scene, 0)
    return dict(seen)


def code_tables() -> dict:
    """Key sets the code validates outside the scene builders: ``{table: keys}`` (the
    parameter dataclasses, and the lone gel's ``[run]``, read when it runs)."""
    import dataclasses

    from experiments.single_gel import RUN_KEYS
    from gels.bz_params import BZParams
    from gels.params import PER_MONOMER_IN_JOULES, GelParams

    gel = {f.name for f in dataclasses.fields(GelParams)} | set(PER_MONOMER_IN_JOULES)
    return {"gel.params": gel, "chemistry.params": set(BZParams.allowed_keys()),
            "run": set(RUN_KEYS)}


#: keys the readers take without checking the table they sit in (so no key set of the
#: code lists them): a lone gel's top level and its chemistry's surface table
READ_UNCHECKED = {"scene": {"filaments"}, "chemistry.surface": {"kind", "u_bath"}}


def mismatches(accepted=None) -> list[str]:
    """What :data:`KEYS` and the code disagree on, one sentence each (empty: nothing)."""
    accepted = dict(accepted if accepted is not None else accepted_keys())
    for source in (code_tables(), READ_UNCHECKED):
        for table, keys in source.items():
            accepted[table] = accepted.get(table, set()) | keys
    out = []
    for table, keys in sorted(accepted.items()):
        if table in BY_CLASS:
            continue
        documented = set(KEYS.get(table, {}))
        for key in sorted(keys - documented):
            out.append(f"{table}.{key} is accepted by the scene reader but not documented")
        for key in sorted(documented - keys):
            out.append(f"{table}.{key} is documented but no scene reader accepts it")
    for table in sorted(set(KEYS) - set(accepted)):
        out.append(f"table {table} is documented but no shipped scene reads it")
    return out


def markdown_tables() -> str:
    """The reference as MyST Markdown: one table per scene table, in :data:`KEYS` order."""
    lines = []
    for table, keys in KEYS.items():
        lines += [f"## `{table}`", "", "| key | unit | allowed | meaning |",
                  "|---|---|---|---|"]
        for key, (unit, allowed, meaning) in keys.items():
            lines.append(f"| `{key}` | {unit} | {allowed} | {meaning} |")
        lines.append("")
    for table, text in BY_CLASS.items():
        lines += [f"## `{table}`", "", f"The arguments of {text}.", ""]
    return "\n".join(lines)
