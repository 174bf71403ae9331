"""Elastic filaments embedded in a gel (review eqs. R 18 and R 19).

A filament is a chain of gel nodes: its nodes *are* nodes of the gel lattice, so
they move only with the gel (review: "the filaments can move only with the gel
nodes").  Its energy is

    U_fil = sum_bonds kb/2 (r_ij - delta)^2 + sum_angles ka/2 (cos theta_ijk - cos theta0)^2

with the bond sum over neighbouring chain nodes and the angle sum over every chain
node with two neighbours (theta0 = pi: a straight filament).  The forces
``-dU_fil/dr`` are added to F1 + F2 before the mobility is applied (R 19).

The part of each filament above the gel is not simulated as nodes: following the
review, the tip is placed from the two uppermost chain nodes, on the straight
continuation of the last bond (so the angle at the surface node stays theta0 = pi)
at a fixed distance ``tip_length`` from the surface node.  It carries the catalyst.

Bending stiffness.  With theta0 = pi and a bend angle psi = pi - theta,
``cos theta - cos theta0 = 1 - cos psi = psi^2/2 + O(psi^4)``, so one kink costs
``ka psi^4 / 8``: the angle term of R 18 has *no* linear bending stiffness.  A
filament resists a small bend only through the gel around its nodes; the angle
term takes over at finite angles (restoring torque ``ka psi^3 / 2``; at psi = 30
degrees it is 0.18 ka, at 60 degrees 0.75 ka; ``tests/test_filaments.py`` checks
the psi^4 law).  A compressed filament is therefore held straight by the gel's
shear stiffness alone.  Measured in a gel (a filament through a bonded 4 x 4 x 5
element block, lateral load on its top node): a load of 1e-4 tilts the top bond 3.43
degrees with ka = 0 and 3.27 with ka = 0.1, 5 % less; a load of 1e-3 tilts it 30.8
and 23.2 degrees, 25 % less.  So the filaments resist bending as the review
describes only once they are visibly bent; in the homeostat's cycle they stay
straight and the angle term changes nothing measurable (:mod:`gels.thermal`).

The force kernel has a plain numpy twin,
:func:`gels.reference.filament_forces_reference`, and a test compares them and checks the
forces against finite differences of :func:`filament_energy`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from gel_errors import ParameterError
from gel_errors.keys import above, at_least, between, check_fields, key, real


@njit(cache=True)
def filament_forces_kernel(positions, chains, kb, ka, cos0, delta, out):
    """Add ``-dU_fil/dr`` of every chain to ``out`` (nn, 3); chains are (n_fil, n_per).

    Equation: docs/model.md, "Filaments".
    """
    n_fil, n_per = chains.shape
    for f in range(n_fil):
        for s in range(n_per - 1):  # bonds
            a = chains[f, s]
            b = chains[f, s + 1]
            dx = positions[b, 0] - positions[a, 0]
            dy = positions[b, 1] - positions[a, 1]
            dz = positions[b, 2] - positions[a, 2]
            r = np.sqrt(dx * dx + dy * dy + dz * dz)
            g = kb * (r - delta) / r  # force on a is +g d, on b is -g d
            out[a, 0] += g * dx
            out[a, 1] += g * dy
            out[a, 2] += g * dz
            out[b, 0] -= g * dx
            out[b, 1] -= g * dy
            out[b, 2] -= g * dz
        if ka == 0.0:
            continue
        for s in range(1, n_per - 1):  # angles at chain node s
            a = chains[f, s - 1]
            b = chains[f, s]
            c = chains[f, s + 1]
            ux = positions[a, 0] - positions[b, 0]
            uy = positions[a, 1] - positions[b, 1]
            uz = positions[a, 2] - positions[b, 2]
            wx = positions[c, 0] - positions[b, 0]
            wy = positions[c, 1] - positions[b, 1]
            wz = positions[c, 2] - positions[b, 2]
            lu = np.sqrt(ux * ux + uy * uy + uz * uz)
            lw = np.sqrt(wx * wx + wy * wy + wz * wz)
            cos_t = (ux * wx + uy * wy + uz * wz) / (lu * lw)
            pre = -ka * (cos_t - cos0)
            # d cos / d r_a = w/(lu lw) - cos u/lu^2 ; d cos / d r_c likewise
            inv = 1.0 / (lu * lw)
            ax = pre * (wx * inv - cos_t * ux / (lu * lu))
            ay = pre * (wy * inv - cos_t * uy / (lu * lu))
            az = pre * (wz * inv - cos_t * uz / (lu * lu))
            cx = pre * (ux * inv - cos_t * wx / (lw * lw))
            cy = pre * (uy * inv - cos_t * wy / (lw * lw))
            cz = pre * (uz * inv - cos_t * wz / (lw * lw))
            out[a, 0] += ax
            out[a, 1] += ay
            out[a, 2] += az
            out[c, 0] += cx
            out[c, 1] += cy
            out[c, 2] += cz
            out[b, 0] -= ax + cx
            out[b, 1] -= ay + cy
            out[b, 2] -= az + cz


def filament_energy(positions, chains, kb, ka, theta0, delta) -> float:
    """U_fil of review eq. R 18 (numpy)."""
    p = np.asarray(positions, dtype=np.float64)[np.asarray(chains)]  # (n_fil, n_per, 3)
    bonds = np.linalg.norm(p[:, 1:] - p[:, :-1], axis=2)
    energy = 0.5 * kb * ((bonds - delta) ** 2).sum()
    u = p[:, :-2] - p[:, 1:-1]
    w = p[:, 2:] - p[:, 1:-1]
    cos_t = (u * w).sum(axis=2) / (np.linalg.norm(u, axis=2) * np.linalg.norm(w, axis=2))
    return float(energy + 0.5 * ka * ((cos_t - np.cos(theta0)) ** 2).sum())


def tip_positions(positions, chains, tip_length) -> np.ndarray:
    """Catalyst tips: ``r_top + tip_length (r_top - r_below)/|r_top - r_below|`` per filament."""
    top = positions[chains[:, -1]]
    below = positions[chains[:, -2]]
    d = top - below
    return top + tip_length * d / np.linalg.norm(d, axis=1, keepdims=True)


def _delta(value):
    """'equilibrium' (the reader puts the start spacing in) or a finite number."""
    return value if value == "equilibrium" else real(value)


@dataclass(frozen=True, kw_only=True)
class FilamentKeys:
    """The keys of a scene's ``[filaments]``, each declared once; :class:`Filaments`
    checks its numbers with the same declaration (named ``filaments.KEY``)."""

    columns: list = key(unit="lattice", allowed="a list of [i, j] node columns",
                        meaning="where the filaments run")
    kb: float = key(unit="1", kind=real, test=at_least(0.0), allowed="kb >= 0",
                    meaning="bond stiffness (R 18)")
    ka: float = key(unit="1", kind=real, test=at_least(0.0), allowed="ka >= 0",
                    meaning="angle stiffness (R 18)")
    delta: object = key("equilibrium", unit="L0", kind=_delta,
                        test=lambda x: x == "equilibrium" or x > 0.0,
                        allowed="a number > 0 or 'equilibrium' (the start spacing)",
                        meaning="bond rest length")
    tip_length: float = key(unit="L0", kind=real, test=above(0.0), allowed="tip_length > 0",
                            meaning="the part above the gel that carries the catalyst")
    theta0: float = key(math.pi, unit="rad", kind=real, test=between(0.0, math.pi, open_low=True),
                        allowed="0 < theta0 <= pi", meaning="the rest angle")

    def __post_init__(self):
        check_fields(self, "filaments")


class Filaments:
    """A set of equal filaments, each a chain of gel nodes from bottom to top.

    Parameters
    ----------
    chains : int array (n_filaments, n_per)
        gel node indices, ordered upwards; the last node of each chain is on the gel's
        top surface.
    kb : float
        bond stiffness, >= 0 (force per length in the gel's units kT/v0 L0)
    ka : float
        angle stiffness, >= 0 (energy, kT/v0 L0^3)
    delta : float
        rest bond length, > 0 (the gel's equilibrium lattice spacing at the start
        temperature, so that the start state is at rest)
    tip_length : float
        length of the part above the gel, > 0
    theta0 : float
        rest angle, pi (the review's choice; other values are allowed)
    """

    def __init__(self, chains, *, kb, ka, delta, tip_length, theta0=np.pi):
        chains = np.ascontiguousarray(chains, dtype=np.int64)
        if chains.ndim != 2 or chains.shape[0] < 1 or chains.shape[1] < 2:
            raise ParameterError("filaments.chains", chains.shape,
                                 "an array (n_filaments >= 1, nodes per filament >= 2)")
        if len(np.unique(chains)) != chains.size:
            raise ParameterError("filaments.chains", "repeated nodes",
                                 "every gel node in at most one filament, once")
        self.chains = chains
        keys = FilamentKeys(columns=None, kb=kb, ka=ka, delta=delta, tip_length=tip_length,
                            theta0=theta0)
        if keys.delta == "equilibrium":
            raise ParameterError("filaments.delta", delta, "a number > 0 (a scene's "
                                 "'equilibrium' is the start spacing, put in by its reader)")
        self.kb, self.ka, self.delta, self.tip_length = keys.kb, keys.ka, keys.delta, keys.tip_length
        self.theta0 = keys.theta0
        self._cos0 = float(np.cos(self.theta0))

    @property
    def n_filaments(self) -> int:
        return self.chains.shape[0]

    def check_mesh(self, n_nodes: int) -> None:
        if self.chains.min() < 0 or self.chains.max() >= n_nodes:
            raise ParameterError("filaments.chains", int(self.chains.max()),
                                 f"node indices in [0, {n_nodes})")

    def add_forces(self, positions, out) -> None:
        """``out += -dU_fil/dr`` for the gel's node positions."""
        filament_forces_kernel(positions, self.chains, self.kb, self.ka, self._cos0,
                               self.delta, out)

    def energy(self, positions) -> float:
        return filament_energy(positions, self.chains, self.kb, self.ka, self.theta0, self.delta)

    def tips(self, positions) -> np.ndarray:
        """Tip positions (n_filaments, 3)."""
        return tip_positions(positions, self.chains, self.tip_length)


def column_chains(mesh, columns) -> np.ndarray:
    """Chains of the vertical node columns at lattice ``(i, j)``, from k = 0 to the top.

    Each column must be complete (a node at every k from 0 to the top of the box).
    """
    lattice = np.rint(mesh.reference_positions).astype(np.int64)
    index = {tuple(x): n for n, x in enumerate(lattice)}
    top = int(lattice[:, 2].max())
    chains = []
    for col in columns:
        i, j = (int(c) for c in col)
        chain = [index.get((i, j, k)) for k in range(top + 1)]
        if any(n is None for n in chain):
            raise ParameterError("filaments.columns", [i, j],
                                 "lattice (i, j) of a full column of gel nodes")
        chains.append(chain)
    return np.array(chains, dtype=np.int64)
