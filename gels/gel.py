"""One gel: its mesh, parameters, node positions, chemistry and derived geometry.

:class:`Gel` holds state and work arrays and calls the compiled kernels of
:mod:`gels.mechanics`; it never loops over nodes or
elements itself.  The derived fields (face areas, volumes, centres, phi,
smallest corner Jacobian, pressure) are refreshed by :meth:`Gel.update_geometry`
(geometry only) and :meth:`Gel.compute_velocity` (geometry, pressure and node
velocity in one fused pass); :meth:`Gel.move_nodes` marks them stale and
:meth:`Gel.ensure_geometry` refreshes them when needed.

Nothing here knows about other gels or the solution; a world adds contact forces
through the ``extra_force`` argument and constraints (the floor) on the velocity.
"""

from __future__ import annotations

import numpy as np

from gels.chemistry import Chemistry, PassiveChemistry
from gels.mechanics import element_forces, gather_node_velocity
from gels.mesh import GelMesh
from gels.params import GelParams

_NO_FORCE = np.zeros((0, 3), dtype=np.float64)


class Gel:
    """A gLSM gel.

    Parameters
    ----------
    mesh : :class:`gels.mesh.GelMesh`
    params : :class:`gels.params.GelParams`
    chemistry : a :class:`gels.chemistry.Chemistry` (default passive)
    stretch : initial uniform linear stretch of the reference lattice (1 = as prepared)
    origin : position of the lattice node (0, 0, 0) after stretching
    fix_floor : when true, nodes of the bottom layer have zero z velocity (they
        slide freely in x and y on a frictionless floor at their initial height)
    anchor_bottom : when true, nodes of the bottom layer do not move at all (a layer
        bonded to its substrate); implies the floor
    filaments : a :class:`gels.filaments.Filaments` whose forces (review eq. R 18)
        join F1 + F2 before the mobility (R 19), or None
    """

    def __init__(self, mesh: GelMesh, params: GelParams | None = None,
                 chemistry: Chemistry | None = None, stretch: float = 1.0,
                 origin=(0.0, 0.0, 0.0), fix_floor: bool = False,
                 anchor_bottom: bool = False, filaments=None):
        self.mesh = mesh
        self.params = params if params is not None else GelParams()
        self.chemistry = chemistry if chemistry is not None else PassiveChemistry()
        self.anchor_bottom = bool(anchor_bottom)
        self.fix_floor = bool(fix_floor) or self.anchor_bottom
        self.filaments = filaments
        if filaments is not None:
            filaments.check_mesh(mesh.n_nodes)
        ne, nn = mesh.n_elements, mesh.n_nodes
        self.node_positions = np.ascontiguousarray(
            mesh.reference_positions * float(stretch) + np.asarray(origin, dtype=np.float64))
        self.face_area_vectors = np.zeros((ne, 6, 3))
        self.element_volume = np.zeros(ne)
        self.element_centroid = np.zeros((ne, 3))
        self.element_phi = np.zeros(ne)
        self.element_pressure = np.zeros(ne)
        self.node_velocity = np.zeros((nn, 3))
        self.node_contrib = np.zeros((ne, 8, 3))
        self.element_min_jacobian = np.zeros(ne)
        self._extra = np.zeros((nn, 3)) if filaments is not None else _NO_FORCE
        self.geometry_current = False
        self.update_geometry()  # before attach: a chemistry sizes its state from the volumes
        self.chemistry.attach(self)

    # -- derived geometry -------------------------------------------------
    def update_geometry(self) -> None:
        """Face areas, volumes, centres, phi, corner Jacobians (and pressure) of the current nodes."""
        self.compute_forces()

    def ensure_geometry(self) -> None:
        """Refresh the geometry only if nodes moved since it was last computed."""
        if not self.geometry_current:
            self.update_geometry()

    # -- mechanics ---------------------------------------------------------
    def compute_forces(self) -> None:
        """Geometry, phi, pressure and per-corner force shares for the current positions."""
        p = self.params
        coeff, power = self.chemistry.interaction(self)
        element_forces(self.node_positions, self.mesh.element_nodes, coeff, power, p.chi0,
                       p.chi1, p.c0v0, p.phi0, self.face_area_vectors, self.element_volume,
                       self.element_centroid, self.element_phi, self.element_pressure,
                       self.element_min_jacobian, self.node_contrib, p.corner_guard,
                       p.corner_guard_below)
        self.geometry_current = True

    def compute_velocity(self, extra_force: np.ndarray | None = None) -> np.ndarray:
        """Refresh geometry and pressure, then ``dr/dt = M (F1 + F2 + extra)`` (eq. R 15).

        The floor constraint (zero z velocity of the bottom layer) is applied when
        ``fix_floor`` is set.  Also leaves the geometry current for these positions.
        """
        self.compute_forces()
        mesh = self.mesh
        gather_node_velocity(mesh.node_element_start, mesh.node_element, mesh.node_element_local,
                             self.node_contrib, self.element_phi, self._extra_force(extra_force),
                             True, self.params.lambda0, self.params.phi0, self.node_velocity)
        if self.anchor_bottom:
            self.node_velocity[mesh.bottom_nodes] = 0.0
        elif self.fix_floor:
            self.node_velocity[mesh.bottom_nodes, 2] = 0.0
        return self.node_velocity

    def _extra_force(self, extra_force):
        """Forces beyond F1 + F2: the caller's (contact) plus the filaments'."""
        if self.filaments is None:
            return _NO_FORCE if extra_force is None else extra_force
        if extra_force is None:
            self._extra[:] = 0.0
        else:
            self._extra[:] = extra_force
        self.filaments.add_forces(self.node_positions, self._extra)
        return self._extra

    def total_force(self) -> np.ndarray:
        """F1 + F2 (+ filament forces) per node ``(nn, 3)`` for the current positions (no mobility)."""
        self.compute_forces()
        mesh = self.mesh
        out = np.zeros((mesh.n_nodes, 3))
        gather_node_velocity(mesh.node_element_start, mesh.node_element, mesh.node_element_local,
                             self.node_contrib, self.element_phi, self._extra_force(None), False,
                             self.params.lambda0, self.params.phi0, out)
        return out

    def move_nodes(self, dt: float) -> None:
        """Explicit Euler move ``r += dt v`` with the last computed velocity."""
        self.node_positions += dt * self.node_velocity
        self.geometry_current = False

    # -- summaries ---------------------------------------------------------
    @property
    def volume(self) -> float:
        return float(self.element_volume.sum())

    @property
    def centroid(self) -> np.ndarray:
        w = self.element_volume
        return (self.element_centroid * w[:, None]).sum(axis=0) / w.sum()

    def mean_phi(self) -> float:
        """Polymer fraction of the whole gel: phi0 n_elements / total volume."""
        return float(self.params.phi0 * self.mesh.n_elements / self.element_volume.sum())
