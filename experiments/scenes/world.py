"""Build a :class:`chemotaxis.world.World` from a scene table.

Scene layout (every key declared in :mod:`experiments.scenes.keys`, read and checked
there before anything is built; unknown keys are refused)::

    title = "..."
    [box]            size = [Lx, Ly, Lz] (L0), h = 1.0, reaction = "disproportionation",
                     rate (linear_decay only), walls = {face = "no_flux" | "fixed" ...},
                     method = "explicit", diffusivity = 1.0
    [gel]            defaults for every gel: shape = [nx, ny, nz] nodes,
                     stretch = "equilibrium" | number, [gel.params] (gels.GelParams)
    [chemistry]      kind = "bz", integrator, noise, start = "steady_state" | "random_phase",
                     direct_exchange = 1.0 (between touching gels), [chemistry.params]
                     (BZParams)
    [[gels]]         position = [x, y] (centre of the footprint), rotation = degrees,
                     optional shape / stretch overriding [gel]
    [contact]        cutoff, stiffness, adhesion_depth, adhesion_range
                     (chemotaxis.contact.Contact)
    [light]          kind = "uniform" | "mask" | "stripe", ... (gels.light), t_on, t_off
                     (T0: gels.light.SwitchedLight), gels = [i, ...] (the lit gels;
                     default every gel)
    [run]            dt, coupling = "symmetric" | "heun" | "euler" (chemotaxis.world.World), t_end,
                     record_every, snapshot_every, mechanics_substeps,
                     check_every, limit_every, frame_every (T0, optional: movie frames,
                     chemotaxis.output.frames)

Seeds: one ``numpy.random.SeedSequence(seed)`` for the run, spawned into one child
per gel (the initial relative noise of u and v per element), so a run is fully
determined by its scene and seed.
"""

from __future__ import annotations

import math
import os

import numpy as np

from experiments.scenes.chemistry import (bz_params as read_bz_params, gel_params,
                                          light_from_table, light_keys)
from experiments.scenes.keys import (START_KINDS, Box, ContactTable, GelEntry,  # noqa: F401
                                    WorldChemistry, WorldGel, WorldLight, WorldRun, WorldScene)
from gels import Gel, box_mesh
from gels.bz import BZChemistry
from gels.equilibrium import equilibrium_stretch
from gel_errors import ParameterError, StabilityError
from gel_errors.keys import dotted, given, read_table

BYTES_PER_CELL = 48
"""Memory of the world per solution cell: 43 bytes measured (tracemalloc peak of
gel-in-solution in a 100^3 box after one step), rounded up."""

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
    from chemotaxis.contact.geometry import check_no_overlap
    try:
        check_no_overlap([s.gel.node_positions for s in world.slots],
                         [s.triangles for s in world.slots], world.contact.box)
    except StabilityError as err:
        positions = [e.get("position") for e in entries]
        raise ParameterError("gels", f"positions {positions}",
                             f"gels apart and inside the box at the start ({err.where})") from None


def build_world(scene: dict, seed=0):
    """The world of a world scene and its ``[run]`` table (as given).  Every table is
    read by its declaration (:mod:`experiments.scenes.keys`) before anything is built."""
    from chemotaxis.world import World
    from solution_field import SolutionGrid

    top = read_table(WorldScene, scene, "scene")
    box = read_table(Box, top.box, "box")
    defaults = read_table(WorldGel, top.gel, "gel")
    chem = read_table(WorldChemistry, top.chemistry, "chemistry")
    if chem.start == "random_phase" and (chem.u0 is not None or chem.v0 is not None):
        raise ParameterError("chemistry.start", chem.start, "'steady_state' when u0 or v0 is given")
    entries = [_entry(entry, gi) for gi, entry in enumerate(top.gels)]
    contact_keys = given(read_table(ContactTable, top.contact, "contact"))
    run = read_table(WorldRun, top.run, "run")

    h = box.h
    for i, s in enumerate(box.size):
        if s < 3 * h:
            raise ParameterError(f"box.size[{i}]", s, f"a length >= 3 h = {3 * h:g} (L0)")
    shape = tuple(int(round(s / h)) for s in box.size)
    check_memory(shape)
    _check_walls_table(box.walls)
    grid = SolutionGrid(shape, h, walls=box.walls, reaction=box.reaction, rate=box.rate,
                        method=box.method, diffusivity=box.diffusivity)

    params = gel_params(defaults.params, "gel.params")
    bz_params = read_bz_params(chem.params, "chemistry.params")
    light = light_from_table(top.light, "light", WorldLight)
    lit = lit_gels(top.light, len(entries))
    children = np.random.SeedSequence(seed).spawn(len(entries))
    gels = []
    for gi, entry in enumerate(entries):
        gshape = entry.shape if entry.shape is not None else defaults.shape
        stretch = entry.stretch if entry.stretch is not None else defaults.stretch
        if stretch == "equilibrium":
            stretch = equilibrium_stretch(params)
        x, y = entry.position
        angle = math.radians(entry.rotation)
        u0, v0 = chem.u0, chem.v0
        if chem.start == "random_phase":
            u0, v0 = random_phase_state(params.phi0 / stretch ** 3, bz_params, children[gi])
        chemistry = BZChemistry(bz_params, integrator=chem.integrator,
                                light=light if gi in lit else None,
                                noise=chem.noise, u0=u0, v0=v0, seed=children[gi])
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
        with dotted("contact", ContactTable):
            contact = Contact(box=tuple(np.array(shape) * h), **contact_keys)

    with dotted("run", WorldRun):
        world = World(gels, grid, contact, dt=run.dt, coupling=run.coupling,
                      mechanics_substeps=run.mechanics_substeps, check_every=run.check_every,
                      limit_every=run.limit_every, direct_exchange=chem.direct_exchange)
    if contact is not None:
        check_apart(world, top.gels)
    return world, dict(top.run)


def lit_gels(table, n_gels: int) -> set:
    """The indices of the gels a world's ``[light]`` reaches: its ``gels`` (checked
    against ``n_gels``), or every gel; none without a light."""
    if table is None:
        return set()
    chosen = light_keys(table, "light", WorldLight).gels
    if chosen is None:
        return set(range(n_gels))
    if max(chosen) >= n_gels:
        raise ParameterError("light.gels", list(chosen), "a non-empty list of distinct gel "
                             f"indices 0 <= i <= {n_gels - 1} (the {n_gels} [[gels]])")
    return set(chosen)


def _entry(entry, gi: int) -> GelEntry:
    """The ``gi``-th entry of ``[[gels]]``, read by its declaration."""
    if not isinstance(entry, dict):
        raise ParameterError(f"gels[{gi}]", entry, "a table with position = [x, y]")
    return read_table(GelEntry, entry, f"gels[{gi}]")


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
