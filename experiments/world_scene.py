"""Build a :class:`chemotaxis.world.World` from a scene table.

Scene layout (every key validated; unknown keys are refused)::

    title = "..."
    [box]            size = [Lx, Ly, Lz] (L0), h = 1.0, reaction = "disproportionation",
                     rate (linear_decay only), walls = {face = "no_flux" | "fixed" ...},
                     method = "explicit"
    [gel]            defaults for every gel: shape = [nx, ny, nz] nodes,
                     stretch = "equilibrium" | number, [gel.params] (gels.GelParams)
    [chemistry]      kind = "bz", integrator, noise, start = "steady_state" | "random_phase",
                     [chemistry.params] (BZParams)
    [[gels]]         position = [x, y] (centre of the footprint), rotation = degrees,
                     optional shape / stretch overriding [gel]
    [contact]        cutoff, stiffness (chemotaxis.contact.Contact)
    [light]          kind = "uniform" | "mask" | "stripe", ... (gels.light)
    [run]            dt, coupling = "symmetric" | "heun" | "euler" (chemotaxis.world.World), t_end,
                     record_every, snapshot_every, mechanics_substeps,
                     check_every, limit_every, frame_every (T0, optional: movie frames,
                     chemotaxis.frames)

Seeds: one ``numpy.random.SeedSequence(seed)`` for the run, spawned into one child
per gel (the initial relative noise of u and v per element), so a run is fully
determined by its scene and seed.
"""

from __future__ import annotations

import math
import os

import numpy as np

from experiments.run_checks import check_interval
from experiments.scene_chemistry import bz_params as read_bz_params, gel_params, light_from_table
from experiments.scenes import require_keys
from gels import Gel, box_mesh
from gels.bz import BZChemistry
from gels.equilibrium import equilibrium_stretch
from gel_errors import ParameterError, StabilityError, require_finite

BYTES_PER_CELL = 48
"""Memory of the world per solution cell: 43 bytes measured (tracemalloc peak of
gel-in-solution in a 100^3 box after one step), rounded up."""

WORLD_RUN_KEYS = {"dt", "coupling", "t_end", "record_every", "snapshot_every", "mechanics_substeps",
                  "check_every", "limit_every", "frame_every"}


#: how the gels' chemistry starts: every gel at the homogeneous steady state of its phi (all
#: gels in phase), or each gel at its own seeded random phase of the local limit cycle
START_KINDS = ("steady_state", "random_phase")
#: spawn-key suffix of the phase draw under a gel's own seed sequence (never spawned otherwise)
PHASE_SPAWN_KEY = 0x70


def random_phase_state(phi, bz_params, seed_sequence):
    """(u0, v0) of one gel at a seeded uniform phase of the 0-D cycle at ``phi``.

    The phase comes from a child spawned off the gel's own seed sequence, so the per-element
    noise drawn from that sequence is the same as with ``start = "steady_state"``.
    """
    from gels.limit_cycle import limit_cycle
    child = np.random.SeedSequence(seed_sequence.entropy,
                                   spawn_key=tuple(seed_sequence.spawn_key) + (PHASE_SPAWN_KEY,))
    phase = np.random.default_rng(child).uniform()
    return limit_cycle(phi, bz_params).state_at(phase)


def is_world_scene(scene: dict) -> bool:
    return "box" in scene or "gels" in scene


def number_list(value, name, length):
    if not isinstance(value, (list, tuple)) or len(value) != length:
        raise ParameterError(name, value, f"a list of {length} numbers")
    return [require_finite(f"{name}[{i}]", v) for i, v in enumerate(value)]


def _shape(value, name):
    if (not isinstance(value, (list, tuple)) or len(value) != 3
            or not all(isinstance(v, int) and not isinstance(v, bool) and v >= 2 for v in value)):
        raise ParameterError(name, value, "a list of 3 integers >= 2 (nodes along x, y, z)")
    return tuple(value)


def machine_memory() -> int:
    """Physical memory of this machine in bytes."""
    return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")


def check_memory(shape) -> None:
    """Refuse a grid whose world would not fit in this machine's memory."""
    cells = math.prod(shape)
    need, have = cells * BYTES_PER_CELL, machine_memory()
    if need > have:
        raise ParameterError("box.size", list(shape), f"a box whose grid fits in memory: "
                             f"{cells:.3g} cells need about {need / 1e9:.3g} GB, this machine "
                             f"has {have / 1e9:.3g} GB")


def check_apart(world, entries) -> None:
    """Refuse gels that overlap (or leave the box) at the start: bad input, not a stop."""
    from chemotaxis.contact_geometry import check_no_overlap
    try:
        check_no_overlap([s.gel.node_positions for s in world.slots],
                         [s.triangles for s in world.slots], world.contact.box)
    except StabilityError as err:
        positions = [e.get("position") for e in entries]
        raise ParameterError("gels", f"positions {positions}",
                             f"gels apart and inside the box at the start ({err.where})") from None


def build_world(scene: dict, seed=0):
    from chemotaxis.world import World
    from solution_field import SolutionGrid

    require_keys(scene, {"title", "box", "gel", "chemistry", "gels", "contact", "light", "run",
                         "description"}, "scene")
    box = dict(scene.get("box", {}))
    require_keys(box, {"size", "h", "reaction", "rate", "walls", "method"}, "box")
    size = number_list(box.get("size", [40.0, 40.0, 12.0]), "box.size", 3)
    h = require_finite("box.h", box.get("h", 1.0))
    if h <= 0:
        raise ParameterError("box.h", h, "h > 0")
    for i, s in enumerate(size):
        if s < 3 * h:
            raise ParameterError(f"box.size[{i}]", s, f"a length >= 3 h = {3 * h:g} (L0)")
    shape = tuple(int(round(s / h)) for s in size)
    check_memory(shape)
    _check_walls_table(box.get("walls"))
    grid = SolutionGrid(shape, h, walls=box.get("walls"), reaction=box.get("reaction",
                        "disproportionation"), rate=box.get("rate"),
                        method=box.get("method", "explicit"))

    defaults = dict(scene.get("gel", {}))
    require_keys(defaults, {"shape", "stretch", "params"}, "gel")
    params = gel_params(defaults.get("params", {}), "gel.params")
    chem_table = dict(scene.get("chemistry", {"kind": "bz"}))
    require_keys(chem_table, {"kind", "integrator", "noise", "params", "u0", "v0", "start"},
                 "chemistry")
    start = chem_table.get("start", "steady_state")
    if start not in START_KINDS:
        raise ParameterError("chemistry.start", start, f"one of {list(START_KINDS)}")
    if start == "random_phase" and ("u0" in chem_table or "v0" in chem_table):
        raise ParameterError("chemistry.start", start, "'steady_state' when u0 or v0 is given")
    if chem_table.get("kind", "bz") != "bz":
        raise ParameterError("chemistry.kind", chem_table.get("kind"), "'bz' in a world scene")
    bz_params = read_bz_params(chem_table.get("params", {}), "chemistry.params")
    light = light_from_table(scene.get("light"))

    entries = scene.get("gels")
    if not isinstance(entries, list) or not entries:
        raise ParameterError("gels", entries, "a non-empty array of tables [[gels]]")
    children = np.random.SeedSequence(seed).spawn(len(entries))
    gels = []
    for gi, entry in enumerate(entries):
        if not isinstance(entry, dict):
            raise ParameterError(f"gels[{gi}]", entry, "a table with position = [x, y]")
        require_keys(entry, {"position", "rotation", "shape", "stretch"}, f"gels[{gi}]")
        gshape = _shape(entry.get("shape", defaults.get("shape", [6, 6, 6])), f"gels[{gi}].shape")
        stretch = entry.get("stretch", defaults.get("stretch", "equilibrium"))
        if stretch == "equilibrium":
            stretch = equilibrium_stretch(params)
        stretch = require_finite(f"gels[{gi}].stretch", stretch)
        if stretch <= 0:
            raise ParameterError(f"gels[{gi}].stretch", stretch, "stretch > 0")
        x, y = number_list(entry.get("position"), f"gels[{gi}].position", 2)
        angle = math.radians(require_finite(f"gels[{gi}].rotation", entry.get("rotation", 0.0)))
        u0, v0 = chem_table.get("u0"), chem_table.get("v0")
        if start == "random_phase":
            u0, v0 = random_phase_state(params.phi0 / stretch ** 3, bz_params, children[gi])
        chemistry = BZChemistry(bz_params, integrator=chem_table.get("integrator", "rosenbrock"),
                                light=light, noise=chem_table.get("noise", 0.01),
                                u0=u0, v0=v0, seed=children[gi])
        mesh = box_mesh(gshape)
        gel = Gel(mesh, params, chemistry, stretch=stretch)
        pos = gel.node_positions
        centre = 0.5 * (pos.min(axis=0) + pos.max(axis=0))
        rot = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
        xy = (pos[:, :2] - centre[:2]) @ rot.T + np.array([x, y])
        gel.node_positions = np.ascontiguousarray(np.column_stack([xy, pos[:, 2] - pos[:, 2].min()]))
        gel.update_geometry()
        gels.append(gel)

    contact = None
    if len(gels) > 1:
        from chemotaxis.contact import Contact
        ctable = dict(scene.get("contact", {}))
        require_keys(ctable, {"cutoff", "stiffness", "adhesion_depth", "adhesion_range"},
                     "contact")
        contact = Contact(box=tuple(np.array(shape) * h), **ctable)

    run = dict(scene.get("run", {}))
    require_keys(run, WORLD_RUN_KEYS, "run")
    check_interval(run, "frame_every")
    world = World(gels, grid, contact, dt=run.get("dt", 0.02),
                  coupling=run.get("coupling", "symmetric"),
                  mechanics_substeps=run.get("mechanics_substeps", "auto"),
                  check_every=run.get("check_every", 1), limit_every=run.get("limit_every"))
    if contact is not None:
        check_apart(world, entries)
    return world, run


def _check_walls_table(walls):
    """Name an unknown face or key of ``[box.walls]`` by its dotted path, as every other
    table's (the conditions themselves are checked by :class:`solution_field.walls.Walls`)."""
    from solution_field.walls import canonical_face
    if not isinstance(walls, dict):
        return
    for face, spec in walls.items():
        try:
            canonical_face(face)
        except ParameterError:
            raise ParameterError(f"box.walls.{face}", walls[face],
                                 "a known key: a face x-, x+, y-, y+, z- (floor) or z+ "
                                 "(ceiling)") from None
        if isinstance(spec, dict):
            for key in spec:
                if key not in ("kind", "value"):
                    raise ParameterError(f"box.walls.{face}.{key}", spec[key],
                                         "a known key: kind, value")
