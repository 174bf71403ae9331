"""Short-range contact between gels and with the box walls (docs/model.md, "Contact"):
repulsive, with an optional adhesive well between gels (a sensitivity, off by default).

What this module holds
----------------------
* :class:`Contact`: contact forces between the surfaces of different gels and between
  gels and the four side walls (optionally the ceiling), and the explicit-Euler step
  limit of the contact stiffness.
* The compiled search and force kernels behind it are in :mod:`chemotaxis.contact.kernels`
  (:func:`~chemotaxis.contact.kernels.contact_forces`,
  :func:`~chemotaxis.contact.kernels.pair_force`, importable from here too); the surface geometry they use (closest points, boxes) and
  the overlap stop check are in :mod:`chemotaxis.contact.geometry`.

It knows node positions and surface triangles only: nothing about elements, chemistry,
the solution field or how the world steps.  The world adds the forces through
``Gel.compute_velocity(extra_force)``.

The potential
-------------
Node-node repulsion lets a node slip through a face of the other gel (surface nodes are
1.3 to 2 units apart, more than any sensible cutoff), so every surface node ``p`` of gel
A is repelled from the *surface* of gel B: with ``s`` the distance from ``p`` to the
closest point ``c`` of B's closed triangulated surface (:func:`gels.mesh.surface_triangles`),

    U(p, B) = k/2 (r_c - s)^2   for s < r_c,   0 beyond,

summed over all surface nodes of A and all other gels B near A, in both directions
(A's nodes against B's triangles and B's nodes against A's triangles, so a corner of B
cannot poke between A's nodes either).  The force on ``p`` is ``k (r_c - s) n`` along
``n = (p - c)/s``, away from B: never an attraction.  Its reaction ``-w_i k (r_c - s) n``
goes to the closest triangle's three nodes with the barycentric weights ``w_i`` of
``c``; it is the exact gradient of ``U`` with respect to those nodes (envelope theorem),
so the contact force sums to zero (momentum) and, being along ``p - c``, exerts no
torque either.

Why the closest triangle only (``s`` is the distance to B's surface, not a sum over its
triangles): a sum over all triangles within the cutoff counts a node above a vertex six
times and one above a face centre once, an egg-carton potential whose lateral force is
as large as the normal one, i.e. a contact *friction* that would pin touching gels.  The
distance to the surface is uniform over a flat face, continuous with a continuous
gradient everywhere except on the medial axis of a concave fold (equidistant from two
separate parts of B), and shared vertices and edges give the same closest point and
weights from either triangle.  Exact ties are broken by the lower triangle index.

Unsigned distance on purpose: a "behind the face" sign flip (to push a node that has
crossed a face back out) misfires near the acute convex edges and corners of a deformed
gel, where a node outside B lies behind the plane of a face it projects onto; measured:
it flipped an approaching corner node to s = -0.5 and blew the step up.  A node that
has crossed into another gel is a failure that
:func:`chemotaxis.contact.geometry.check_no_overlap` stops, and the
shell r_c is wider than a node's step so that it is not reached (see Defaults).

Walls: a surface node at distance ``s`` from a side wall (``x = 0``, ``x = Lx``, ``y = 0``,
``y = Ly``, optionally ``z = Lz``) gets ``k (r_c - s)`` along the inward wall normal, ``s``
signed (negative outside), with energy ``k/2 (r_c - s)^2``.  The floor is not a contact:
the bottom layer is held at ``z = 0`` by the gel's ``fix_floor`` constraint.

Defaults and why
----------------
``cutoff = 0.5`` (20 um for L0 = 40 um): below the surface node spacing (1.27 at the
passive swelling, at least 1 unless strongly compressed), so a node interacts with the
nearby patch of the other surface only and touching gels sit less than half a grid cell
(h = 1) apart, i.e. they touch at the resolution of the solution field; and wider than
the distance a surface node moves in one step under gel forces (M F dt = 1300 * 1e-2 *
0.02 = 0.26), so no node jumps the contact shell in one step.

``stiffness = 0.015``: about the largest that keeps the contact from forcing sub-cycling
at the chemistry step dt = 0.02: the contact rate M k_eff = 1060 * 4.5 * 0.015 = 72 for
the passive swelling (88 at M = 1300) plus the gel's own rate (10 to 14 for 4^3 to 10^3
passive gels) gives a stable step 2 / 86 = 0.023 (0.02 at M = 1300).  The largest
force per node pair, k r_c = 7.5e-3, exceeds the net force a gel exerts per surface node
(elastic ~1e-3, swelling pressure times node area ~2e-3) several times; a node in
face-to-face contact is both a point and a triangle vertex and is held by ``2 k (r_c - s)``.
Measured (tests): two 4^3 gels pushed together by 3e-4 on every node rest 0.44 apart,
one pushed against a wall 0.38 from it.  What a gel itself can bear is the real limit
(its moduli are ~c0v0 = 1.3e-3): 5e-3 per node inverts a 4^3 gel's elements within
2 T0 even against a wall of stiffness 0.1 at dt = 0.002; 1e-3 per node inverts them
within 10 T0 against the default contact (gel or wall), 5e-4 gel against gel within
11 T0 (a stiffer contact, k = 0.04, delays it; a soft contact lets the loaded face wrinkle).

Time-step limit
---------------
Explicit Euler ``r += dt M F`` is stable while ``dt < 2 / lambda_max(M H)``, ``H`` the contact
Hessian.  One node-triangle pair contributes ``k g g^T`` with ``g = n (1, -w_a, -w_b,
-w_c)``; by Gershgorin a node's row sum is ``2 k (sum over its pairs of its weight)``: 1 as the
point plus about 1 as a vertex of the triangles the other gel's nodes are closest to, so
``4 k`` (the exact value for two flat lattices in register: the mode pushing the two
faces together has Rayleigh quotient 4k).  The distance's curvature terms at edges and
vertices only lower the eigenvalues; the rotation of a face's normal adds a little
(measured 4.06 k on two pushed, deformed 4^3 gels), so ``k_eff = 4.5 k``.
``dt_limit(M_max) = 2 / (M_max k_eff)``; with the gel's own rate ``lambda_gel`` (:func:`gels.checks.mechanical_rate`)
the world uses ``2 / (lambda_gel + contact.rate(M_max))``.
"""

from __future__ import annotations

import math

import numpy as np

from chemotaxis.contact.geometry import check_box
from chemotaxis.contact.kernels import CELL_FACTOR, contact_forces, pair_force
from chemotaxis.contact.neighbour_list import DEFAULT_SKIN, empty_list, ensure_list, list_forces
from gel_errors import ParameterError
from gel_errors.ranges import Range

#: the kernels, importable from here as before the split
__all__ = ["Contact", "contact_forces", "pair_force", "CELL_FACTOR", "DEFAULT_CUTOFF",
           "DEFAULT_STIFFNESS", "K_EFF_FACTOR", "MAX_ADHESION_DEPTH", "CUTOFF", "STIFFNESS",
           "ADHESION_DEPTH", "ADHESION_RANGE", "HALF_BOX"]

#: Default contact cutoff r_c (L0) and stiffness k (kT/v0 per L0^2); see the module docstring.
DEFAULT_CUTOFF = 0.5
DEFAULT_STIFFNESS = 0.015
#: k_eff / k: bound on the largest contact Hessian eigenvalue per unit stiffness.
K_EFF_FACTOR = 4.5
#: the deepest adhesive well allowed (five times the repulsive core's k r_c^2 / 2 at the defaults)
MAX_ADHESION_DEPTH = 0.01
#: the box's half side that bounds the cutoff, as the range names it
HALF_BOX = "half the smaller side of the box"
#: the ranges of the keys, declared once: the constructor checks them and the scene's
#: ``[contact]`` keys (:mod:`experiments.scenes.keys`) are declared with them
CUTOFF = Range("cutoff", low=0.0, high=HALF_BOX, low_open=True, unit="L0")
STIFFNESS = Range("stiffness", low=0.0, low_open=True)
ADHESION_DEPTH = Range("adhesion_depth", low=0.0, high=MAX_ADHESION_DEPTH,
                       suffix=" (0: no adhesion)")
ADHESION_RANGE = Range("adhesion_range", low=0.0, high=5.0, low_open=True, unit="L0")


def _positive(name, value, allowed="a finite number > 0"):
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, allowed) from None
    if isinstance(value, bool) or not math.isfinite(x) or x <= 0.0:
        raise ParameterError(name, value, allowed)
    return x


class Contact:
    """Repulsive gel-gel and gel-wall contact (module docstring for the potential).

    Parameters
    ----------
    box : (Lx, Ly, Lz), the box of solution; side walls at x = 0, Lx and y = 0, Ly.
    cutoff : range r_c of the repulsion (L0), > 0; default 0.5.
    stiffness : k of U = k/2 (r_c - s)^2 (kT/v0 per L0^2), > 0; default 0.015.
    walls : repel from the four side walls.
    ceiling : also repel from the ceiling z = Lz.
    adhesion_depth : depth of the adhesive well between gels (kT/v0 L0^3 per surface node),
        in [0, 0.01]; default 0, purely repulsive (a sensitivity, docs/model.md "Contact").
    adhesion_range : its width beyond the cutoff (L0), in (0, 5]; default 1.

    After :meth:`forces`, ``last_gel_pairs``, ``last_wall_contacts`` and ``last_energy``
    hold the counts and the contact energy of that call.
    """

    #: a contact pickled before the adhesive well existed has none
    adhesion_depth = 0.0
    adhesion_range = 1.0
    #: the smallest node-surface distance between gels of the last :meth:`forces`, within
    #: :attr:`reach` (inf: none that near; None: no forces computed yet)
    last_nearest = None
    #: how far (L0) a node may move before the neighbour list is rebuilt
    #: (:mod:`chemotaxis.contact.neighbour_list`); the list is work, left out of checkpoints
    skin = DEFAULT_SKIN
    _list = _list_key = _assign = None
    _at = _total = _core = _at_list = None  # the last evaluation: positions, forces, core
    #: neighbour lists built so far, and the gel-pair box tests of the last build
    list_builds = 0
    last_pair_tests = 0

    def __init__(self, box, cutoff: float = DEFAULT_CUTOFF, stiffness: float = DEFAULT_STIFFNESS,
                 walls: bool = True, ceiling: bool = False, adhesion_depth: float = 0.0,
                 adhesion_range: float = 1.0):
        self.box = check_box(box)
        self.cutoff = CUTOFF.check(cutoff, bounds={HALF_BOX: 0.5 * min(self.box[0], self.box[1])})
        self.stiffness = STIFFNESS.check(stiffness)
        self.adhesion_depth = ADHESION_DEPTH.check(adhesion_depth)
        self.adhesion_range = ADHESION_RANGE.check(adhesion_range)
        for name, flag in (("walls", walls), ("ceiling", ceiling)):
            if not isinstance(flag, (bool, np.bool_)):
                raise ParameterError(name, flag, "True or False")
        self.walls = bool(walls)
        self.ceiling = bool(ceiling)
        self._lo = np.zeros(3)
        self._hi = np.array(self.box, dtype=np.float64)
        self._stats = np.zeros(3)
        self.last_gel_pairs = 0
        self.last_wall_contacts = 0
        self.last_energy = 0.0
        self.last_close_work = 0  # surface nodes + triangles of the gel pairs searched in detail

    # -- stability ---------------------------------------------------------
    @property
    def effective_stiffness(self) -> float:
        """k_eff = 4.5 (k + 4 depth / width^2), a bound on the largest contact Hessian
        eigenvalue (module docstring; the well's curvature is at most 4 depth / width^2)."""
        return K_EFF_FACTOR * (self.stiffness + 4.0 * self.adhesion_depth
                               / self.adhesion_range ** 2)

    @property
    def reach(self) -> float:
        """How far from another gel's surface a node feels a force: the cutoff, plus the
        well's width when there is a well (the search of :meth:`forces` reaches as far)."""
        return self.cutoff + (self.adhesion_range if self.adhesion_depth > 0.0 else 0.0)

    def well_rate(self, max_mobility: float) -> float:
        """``M_max 4.5 (4 depth / width^2)``: the part of :meth:`rate` that the adhesive well
        alone adds, for nodes within its width but outside the repulsive core."""
        m = _positive("max_mobility", max_mobility)
        return m * K_EFF_FACTOR * 4.0 * self.adhesion_depth / self.adhesion_range ** 2

    def rate(self, max_mobility: float) -> float:
        """``M_max k_eff`` (1/time): add it to the gel's own rate for the joint step limit."""
        m = _positive("max_mobility", max_mobility)
        return m * self.effective_stiffness

    def dt_limit(self, max_mobility: float) -> float:
        """Explicit-Euler stable step of the contact alone, ``2 / (M_max k_eff)``."""
        return 2.0 / self.rate(max_mobility)

    def __getstate__(self):
        state = self.__dict__.copy()
        for name in ("_list", "_list_key", "_assign", "_at", "_total", "_core", "_at_list"):
            # work, rebuilt on first use
            state.pop(name, None)
        return state

    # -- the neighbour list ----------------------------------------------------
    def kernel_args(self, node_start, triangles, triangle_start, surface, surface_start):
        """The topology and parameters the compiled list kernels take (in the order of
        :func:`chemotaxis.batch.move.rkc_move`'s ``con``)."""
        return (node_start, triangles, triangle_start, surface, surface_start,
                float(self.cutoff), float(self.stiffness), float(self.adhesion_depth),
                float(self.adhesion_range), bool(self.walls), bool(self.ceiling), self._hi,
                float(self.reach), float(self.skin))

    def neighbour_list(self, node_start, triangles, triangle_start, surface, surface_start):
        """The current neighbour list (:mod:`chemotaxis.contact.neighbour_list`) for this
        topology and these parameters, or one valid nowhere (built on its first use)."""
        key = (node_start, triangles, triangle_start, surface, surface_start, self.cutoff,
               self.reach, self.skin, self.walls, self.ceiling, tuple(self.box))
        old = self._list_key
        if (self._list is None or old is None or len(old) != len(key)
                or any(a is not b for a, b in zip(old[:5], key[:5])) or old[5:] != key[5:]):
            self._list = empty_list()
            self._list_key = key
        return self._list

    def keep_list(self, nl):
        """Keep ``nl`` (built or kept by a compiled move) as the current list."""
        if nl is not self._list:
            old = self._list[0]
            if nl[0].shape != old.shape or nl[0].ctypes.data != old.ctypes.data:
                self.list_builds += 1  # a new list (not the same arrays handed back)
                self.last_pair_tests = int(nl[8][0])
            self._list = nl

    def _remember(self, positions, forces, nl):
        """Keep the evaluation just made (its core forces and pairs are in ``_core`` and
        ``_assign``): the nodes, the forces and the list it used."""
        if self._at is None or self._at.shape != positions.shape:
            self._at = np.empty(positions.shape)
            self._total = np.empty(positions.shape)
        np.copyto(self._at, positions)
        np.copyto(self._total, forces)
        self._at_list = nl[3]

    def evaluated_at(self, positions, node_start, triangles, triangle_start, surface,
                     surface_start):
        """True when the last evaluation was at exactly these nodes with the current list
        (so its forces, core forces and pairs stand)."""
        return (self._at is not None and self._at.shape == positions.shape
                and self._list is not None and self._at_list is self._list[3]
                and self._list_key is not None
                and all(a is b for a, b in zip(self._list_key[:5], (
                    node_start, triangles, triangle_start, surface, surface_start)))
                and np.array_equal(self._at, positions))

    def start_state(self, positions, topology):
        """``(core, assign, given)`` for a compiled move from ``positions``: the core's forces
        and the pairs of the last evaluation when it was at these nodes with the current
        list, else work arrays and False."""
        if self.evaluated_at(positions, *topology):
            return self._core, self._assign, True
        return np.zeros(positions.shape), np.zeros(0, dtype=np.int64), False

    def remember_move(self, positions, forces, core, assign, stats, nl):
        """After a compiled implicit move: its last evaluation, at the final ``positions``
        with ``forces``, ``core``, ``assign`` and ``stats`` (contacts, energy, nearest, gel
        contacts, close work), stands as this contact's last :meth:`forces`."""
        self.keep_list(nl)
        if self._core is None or self._core.shape != positions.shape:
            self._core = np.zeros(positions.shape)
        np.copyto(self._core, core)
        self._assign = assign.copy()
        self._remember(positions, forces, nl)
        n_gel = int(stats[3])
        self._stats[:3] = stats[:3]
        self.last_gel_pairs = n_gel
        self.last_close_work = int(stats[4])
        self.last_wall_contacts = int(stats[0]) - n_gel
        self.last_energy = float(stats[1])
        self.last_nearest = float(stats[2])

    # -- forces --------------------------------------------------------------
    def forces(self, positions, node_start, triangles, triangle_start, surface,
               surface_start, out) -> int:
        """Fill ``out`` with the contact force on every node (the numbers of
        :func:`contact_forces`, from the neighbour list:
        :func:`chemotaxis.contact.neighbour_list.list_forces`).

        Stacked arrays: gel g's nodes are rows ``node_start[g]:node_start[g+1]`` of
        ``positions (N, 3)`` and ``out (N, 3)``; its closed outward surface triangles
        (int64, in its own node numbering) rows ``triangle_start[g]:...`` of ``triangles``;
        its surface nodes rows ``surface_start[g]:...`` of ``surface``.  Returns the number
        of active contacts: node-gel pairs within the cutoff plus node-wall contacts.
        Deterministic and independent of the thread count.
        """
        stats = self._stats
        if stats.shape[0] < 3:  # a contact pickled before the nearest distance was kept
            stats = self._stats = np.zeros(3)
        if self.evaluated_at(positions, node_start, triangles, triangle_start, surface,
                             surface_start):
            np.copyto(out, self._total)  # the forces of these very nodes (a compiled move's)
            return int(stats[0])
        nl = self.neighbour_list(node_start, triangles, triangle_start, surface, surface_start)
        nl, rebuilt = ensure_list(positions, nl, node_start, triangles, triangle_start, surface,
                                  surface_start, float(self.reach), float(self.cutoff),
                                  float(self.skin), bool(self.walls), bool(self.ceiling),
                                  self._hi)
        self.keep_list(nl)
        assign = self._assign
        if assign is None or assign.shape[0] != nl[3].shape[0]:
            assign = self._assign = np.empty(nl[3].shape[0], dtype=np.int64)
        core = self._core
        if core is None or core.shape != positions.shape:
            core = self._core = np.zeros(positions.shape)
        n_gel, close_work = list_forces(
            positions, nl, node_start, triangles, triangle_start, surface, surface_start,
            float(self.cutoff), float(self.stiffness), float(self.adhesion_depth),
            float(self.adhesion_range), self._hi, out, core, assign, stats)
        self._remember(positions, out, nl)
        if node_start.shape[0] - 1 < 2 and not (self.walls or self.ceiling):
            self.last_gel_pairs = self.last_wall_contacts = self.last_close_work = 0
            self.last_energy = 0.0
            self.last_nearest = math.inf
            return 0
        self.last_gel_pairs = int(n_gel)
        self.last_close_work = int(close_work)
        self.last_wall_contacts = int(stats[0]) - int(n_gel)
        self.last_energy = float(stats[1])
        self.last_nearest = float(stats[2])
        return int(stats[0])


_NO_CORE = np.zeros((0, 3))
