"""What a gel's surface faces exchange with, for a gel on its own.

A surface condition fills ``surface_flux (n_surface,)``, the amount of u per unit
time entering the gel through each surface face (see :mod:`gels.transport`).
The multi-gel world supplies its own condition (the solution-field exchange)
with the same ``fill`` method, so the gel's transport does not change.

* :class:`NoFluxSurface`: nothing crosses the surface (an isolated gel).
* :class:`BathSurface`: a well-stirred bath of fixed concentration ``u_bath``
  just outside every face (the lone-gel condition is a choice of this project).
"""

from __future__ import annotations

import numpy as np

from gel_errors import ParameterError, require_finite
from gels.mesh import FACE_NODES
from gels.transport import bath_surface_flux


class NoFluxSurface:
    name = "no_flux"

    def fill(self, gel, ut, out, advect=True):
        out.fill(0.0)
        return out


class BathSurface:
    name = "bath"

    def __init__(self, u_bath=0.0):
        self.u_bath = require_finite("u_bath", u_bath)
        if self.u_bath < 0.0:
            raise ParameterError("u_bath", u_bath, "u_bath >= 0")
        self._outside = None

    def fill(self, gel, ut, out, advect=True):
        n = gel.mesh.surface_faces.shape[0]
        if self._outside is None or self._outside.shape[0] != n:
            self._outside = np.full(n, self.u_bath)
        bath_surface_flux(gel.mesh.surface_faces, self._outside, ut, gel.element_phi,
                          gel.element_centroid, gel.face_area_vectors, gel.mesh.element_nodes,
                          gel.node_positions, gel.node_velocity, advect, out)
        return out


class PrescribedSurface:
    """Surface fluxes set from outside before each step (the multi-gel world's exchange)."""

    name = "prescribed"

    def __init__(self, n_surface):
        self.flux = np.zeros(int(n_surface))

    def fill(self, gel, ut, out, advect=True):
        out[:] = self.flux
        return out


class GradientBathSurface(BathSurface):
    """A bath whose level varies linearly along x in the lab frame.

    ``u_out(face) = max(0, u_bath + gradient (x_f - x_origin))`` with ``x_f`` the face's
    mean node x, re-evaluated at every fill so the gradient stays fixed in space while the
    gel moves through it.  Used to ask which face of a gel leads its oscillation and which
    way the gel migrates in an imposed gradient (``studies.science.gradient_drift``).
    """

    name = "gradient_bath"

    def __init__(self, u_bath=0.0, gradient=0.0, x_origin=0.0):
        super().__init__(u_bath)
        self.gradient = require_finite("gradient", gradient)
        self.x_origin = require_finite("x_origin", x_origin)

    def outside_levels(self, gel):
        """Bath level just outside every surface face, ``(n_surface,)``."""
        faces = gel.mesh.surface_faces
        corners = gel.mesh.element_nodes[faces[:, 0][:, None], FACE_NODES[faces[:, 1]]]
        x_face = gel.node_positions[corners, 0].mean(axis=1)
        return np.maximum(self.u_bath + self.gradient * (x_face - self.x_origin), 0.0)

    def fill(self, gel, ut, out, advect=True):
        self._outside = self.outside_levels(gel)
        return super().fill(gel, ut, out, advect)
