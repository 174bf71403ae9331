"""Full-field snapshots of a run, for pictures and restarts by hand (docs/guide/output.md).

A snapshot holds, for every gel, the node positions, phi per element and the
chemistry's element fields (u and v for BZ, c for SP), and the whole solution u when the
run has a grid.  :func:`snapshot_group` turns the snapshots into the netCDF group
``snapshots``: ``node_positions(snap_time, gel, node, axis)``, ``element_*(snap_time,
gel, element)``, ``solution_u(snap_time, x, y, z)`` with a grid, and the fixed mesh
tables ``element_nodes(gel, element, corner)`` and ``element_centroid_lattice(gel,
element, axis)``.  Gels of different sizes are padded: NaN for fields, -1 for indices.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from chemotaxis.output.writer import dimensionless, scaled

ELEMENT_FIELDS = {"element_u": "activator concentration u per element",
                  "element_v": "catalyst oxidation v per element",
                  "element_c": "fraction c of chromophores in the spiro form per element",
                  "element_phi": "polymer volume fraction per element"}


def element_fields(gel) -> dict:
    """The chemistry's fields per element (copies), by variable name."""
    chem = gel.chemistry
    if getattr(chem, "U", None) is not None:
        return {"element_u": chem.U / gel.element_volume, "element_v": chem.W / gel.element_volume}
    if getattr(chem, "c", None) is not None:
        return {"element_c": chem.c.copy()}
    return {}


def take_snapshot(time, gels, grid) -> dict:
    """The state to keep at ``time`` (arrays copied)."""
    snap = {"time": time, "positions": [g.node_positions.copy() for g in gels],
            "fields": [dict(element_fields(g), element_phi=g.element_phi.copy()) for g in gels]}
    if grid is not None:
        snap["solution"] = grid.u.copy()
    return snap


def _pad(arrays, size, tail=(), fill=np.nan, dtype=float):
    out = np.full((len(arrays), size) + tail, fill, dtype=dtype)
    for i, a in enumerate(arrays):
        out[i, :a.shape[0]] = a
    return out


def snapshot_group(snapshots, gels, grid) -> xr.Dataset:
    """The ``snapshots`` group of the output (module docstring)."""
    nn = max(g.mesh.n_nodes for g in gels)
    ne = max(g.mesh.n_elements for g in gels)
    snap_time = np.array([s["time"] for s in snapshots])
    data = {"node_positions": (("snap_time", "gel", "node", "axis"),
                               np.array([_pad(s["positions"], nn, (3,)) for s in snapshots]),
                               scaled("L0", "node positions"))}
    for name in snapshots[0]["fields"][0]:
        data[name] = (("snap_time", "gel", "element"),
                      np.array([_pad([f[name] for f in s["fields"]], ne) for s in snapshots]),
                      dimensionless(ELEMENT_FIELDS[name]))
    data["element_nodes"] = (("gel", "element", "corner"),
                             _pad([g.mesh.element_nodes for g in gels], ne, (8,), -1, np.int64),
                             dimensionless("node indices of each element (-1: padding)"))
    data["element_centroid_lattice"] = (
        ("gel", "element", "axis"),
        _pad([g.mesh.element_lattice for g in gels], ne, (3,), -1, np.int64),
        dimensionless("lattice position of each element (-1: padding)"))
    if grid is not None:
        data["solution_u"] = (("snap_time", "x", "y", "z"),
                              np.array([s["solution"] for s in snapshots]),
                              dimensionless("activator concentration u in the solution"))
    return xr.Dataset(data, coords={"snap_time": ("snap_time", snap_time,
                                                  scaled("T0", "snapshot time")),
                                    "gel": np.arange(len(gels)), "axis": ["x", "y", "z"]})
