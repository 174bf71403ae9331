"""Short-range contact between gels and with the box walls (docs/model.md, "Contact"):
repulsive, with an optional adhesive well between gels (a sensitivity, off by default).

What this module holds
----------------------
* :class:`Contact`: contact forces between the surfaces of different gels and between
  gels and the four side walls (optionally the ceiling), and the explicit-Euler step
  limit of the contact stiffness.
* The numba kernels behind it; the surface geometry they use (closest points, boxes) and
  the overlap stop check are in :mod:`chemotaxis.contact_geometry`.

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
:func:`chemotaxis.contact_geometry.check_no_overlap` stops, and the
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

Kernels
-------
The broad phase compares gel bounding boxes grown by the cutoff; the narrow phase
(:func:`_points_against_surface`) keeps the points of A inside B's grown box and the
triangles of B whose grown box meets the points' box, bins those triangles into a
uniform cell grid (every cell their grown box touches; cell size half of ``r_c`` + the
largest triangle extent) and tests each point against the triangles of its own cell whose
grown box holds it.  The cost is linear in the surface elements near the contact
(measured: 4 gels of 10^3 nodes, 2 x 2 square 0.3 apart, 840 active pairs: 0.4 ms a call
on one core; 8 gel widths apart: 20 us, the bounding boxes only).  Everything is serial: the
scatter of reactions into triangle nodes runs in a fixed order, so results do not depend
on the thread count.  The plain numpy reference is :mod:`chemotaxis.reference`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from chemotaxis.contact_geometry import (bounding_box, check_box, closest_point_triangle,
                                         triangle_boxes)
from gel_errors import ParameterError

#: Default contact cutoff r_c (L0) and stiffness k (kT/v0 per L0^2); see the module docstring.
DEFAULT_CUTOFF = 0.5
DEFAULT_STIFFNESS = 0.015
#: Cell size of the narrow-phase grid in units of (cutoff + largest triangle extent).
CELL_FACTOR = 0.5
#: k_eff / k: bound on the largest contact Hessian eigenvalue per unit stiffness.
K_EFF_FACTOR = 4.5
#: the deepest adhesive well allowed (five times the repulsive core's k r_c^2 / 2 at the defaults)
MAX_ADHESION_DEPTH = 0.01


# --------------------------------------------------------------------------------------
# Kernels
# --------------------------------------------------------------------------------------


@njit(cache=True)
def _contact_with_triangle(px, py, pz, pos, t0, t1, t2):
    """Distance of p to one triangle, the unit direction away from it, the weights.

    Returns ``(s, nx, ny, nz, wa, wb, wc)`` with ``s = |p - c|``, ``n = (p - c)/s``;
    at ``s = 0`` (p on the triangle) ``n`` is the triangle's outward unit normal.
    """
    ax = pos[t0, 0]
    ay = pos[t0, 1]
    az = pos[t0, 2]
    bx = pos[t1, 0]
    by = pos[t1, 1]
    bz = pos[t1, 2]
    cx = pos[t2, 0]
    cy = pos[t2, 1]
    cz = pos[t2, 2]
    wa, wb, wc = closest_point_triangle(px, py, pz, ax, ay, az, bx, by, bz,
                                       cx, cy, cz)
    dx = px - (wa * ax + wb * bx + wc * cx)
    dy = py - (wa * ay + wb * by + wc * cy)
    dz = pz - (wa * az + wb * bz + wc * cz)
    d = math.sqrt(dx * dx + dy * dy + dz * dz)
    if d > 0.0:
        return d, dx / d, dy / d, dz / d, wa, wb, wc
    nx = (by - ay) * (cz - az) - (bz - az) * (cy - ay)
    ny = (bz - az) * (cx - ax) - (bx - ax) * (cz - az)
    nz = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    nn = math.sqrt(nx * nx + ny * ny + nz * nz)
    if nn > 0.0:
        return 0.0, nx / nn, ny / nn, nz / nn, wa, wb, wc
    return 0.0, 0.0, 0.0, 0.0, wa, wb, wc


@njit(cache=True, inline="always")
def pair_force(s, cutoff, stiffness, depth, width):
    """Force along ``n`` (positive: apart) and energy of a point at distance ``s`` from the
    other gel's surface: the repulsive core ``k/2 (r_c - s)^2`` for ``s < r_c`` and, when
    ``depth > 0``, the adhesive well ``-depth (1 - x^2)^2``, ``x = (s - r_c) / width``, for
    ``r_c <= s < r_c + width`` (``-depth`` inside the core): continuous with a continuous
    force, the largest pull ``1.54 depth / width`` at ``x = 1/sqrt(3)``, none beyond.

    Equation: docs/model.md, "Contact".
    """
    if s < cutoff:
        gap = cutoff - s
        return stiffness * gap, 0.5 * stiffness * gap * gap - depth
    x = (s - cutoff) / width
    if depth == 0.0 or x >= 1.0:
        return 0.0, 0.0
    one = 1.0 - x * x
    return -4.0 * depth * x * one / width, -depth * one * one


@njit(cache=True)
def _points_against_surface(pos_a, points, pos_b, tris_b, box_b, tri_box_b, cutoff, stiffness,
                            depth, width, force_a, force_b, pair_stats):
    """Repel the points of gel A from the surface of gel B (and, with ``depth > 0``,
    pull those within ``cutoff + width`` towards it, :func:`pair_force`); add forces into
    both gels.

    pos_a (na, 3), points (np,) node indices into pos_a, pos_b (nb, 3), tris_b (nt, 3)
    int64, box_b (6,) B's bounding box (lo, hi), tri_box_b (nt, 6) the triangles' boxes
    (:func:`triangle_boxes`), force_a (na, 3) and force_b (nb, 3) accumulate.  ``pair_stats`` (2,) or
    (3,) float64 gets ``+= (active pairs, energy)``: the pairs within r_c of B's surface, the
    energy of :func:`pair_force` (module docstring; docs/model.md, "Contact"); a third entry
    is lowered to the smallest point-surface distance found within the search's reach
    (``cutoff``, or ``cutoff + width`` with the well).  Serial scatter.
    """
    reach = cutoff + width if depth > 0.0 else cutoff
    cutoff_core = cutoff
    cutoff = reach  # the search below reaches as far as any force
    n_tri = tris_b.shape[0]
    n_pts = points.shape[0]
    if n_tri == 0 or n_pts == 0:
        return
    inf = np.inf
    blo = np.empty(3)
    bhi = np.empty(3)
    for ax in range(3):
        blo[ax] = box_b[ax] - cutoff
        bhi[ax] = box_b[3 + ax] + cutoff
    # points of A inside that box, and their own box
    cand = np.empty(n_pts, dtype=np.int64)
    nc = 0
    plo = np.full(3, inf)
    phi = np.full(3, -inf)
    for i in range(n_pts):
        n = points[i]
        x = pos_a[n, 0]
        y = pos_a[n, 1]
        z = pos_a[n, 2]
        if blo[0] <= x <= bhi[0] and blo[1] <= y <= bhi[1] and blo[2] <= z <= bhi[2]:
            cand[nc] = n
            nc += 1
            if x < plo[0]:
                plo[0] = x
            if x > phi[0]:
                phi[0] = x
            if y < plo[1]:
                plo[1] = y
            if y > phi[1]:
                phi[1] = y
            if z < plo[2]:
                plo[2] = z
            if z > phi[2]:
                phi[2] = z
    if nc == 0:
        return
    # triangles of B whose grown box meets the points' box
    tsel = np.empty(n_tri, dtype=np.int64)
    tlo = np.empty((n_tri, 3))
    thi = np.empty((n_tri, 3))
    nts = 0
    extent = 0.0
    for t in range(n_tri):
        keep = True
        for ax in range(3):
            if (tri_box_b[t, 3 + ax] + cutoff < plo[ax]
                    or tri_box_b[t, ax] - cutoff > phi[ax]):
                keep = False
                break
        if keep:
            tsel[nts] = t
            for ax in range(3):
                tlo[nts, ax] = tri_box_b[t, ax] - cutoff
                thi[nts, ax] = tri_box_b[t, 3 + ax] + cutoff
                e = tri_box_b[t, 3 + ax] - tri_box_b[t, ax]
                if e > extent:
                    extent = e
            nts += 1
    if nts == 0:
        return
    # uniform cell grid over the points' box
    h = CELL_FACTOR * (cutoff + extent)
    if not h > 0.0:
        h = 1.0
    dims = np.empty(3, dtype=np.int64)
    while True:
        total = 1
        for ax in range(3):
            dims[ax] = int((phi[ax] - plo[ax]) / h) + 1
            total *= dims[ax]
        if total <= 8 * (nc + nts) + 8:
            break
        h *= 1.5
    n_cells = dims[0] * dims[1] * dims[2]
    start = np.zeros(n_cells + 1, dtype=np.int64)
    lohi = np.empty((nts, 6), dtype=np.int64)
    for r in range(nts):
        for ax in range(3):
            lo = int(math.floor((tlo[r, ax] - plo[ax]) / h))
            hi = int(math.floor((thi[r, ax] - plo[ax]) / h))
            lo = max(lo, 0)
            hi = min(hi, dims[ax] - 1)
            lohi[r, ax] = lo
            lohi[r, 3 + ax] = hi
        for i in range(lohi[r, 0], lohi[r, 3] + 1):
            for j in range(lohi[r, 1], lohi[r, 4] + 1):
                for k in range(lohi[r, 2], lohi[r, 5] + 1):
                    start[(i * dims[1] + j) * dims[2] + k + 1] += 1
    for c in range(n_cells):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    cell_tris = np.empty(start[n_cells], dtype=np.int64)
    for r in range(nts):  # ascending triangle index within every cell
        for i in range(lohi[r, 0], lohi[r, 3] + 1):
            for j in range(lohi[r, 1], lohi[r, 4] + 1):
                for k in range(lohi[r, 2], lohi[r, 5] + 1):
                    c = (i * dims[1] + j) * dims[2] + k
                    cell_tris[fill[c]] = r
                    fill[c] += 1
    # narrow phase: each point against the triangles of its cell
    n_pairs = 0
    energy = 0.0
    nearest = np.inf  # the smallest point-surface distance found within the reach
    for i in range(nc):
        n = cand[i]
        px = pos_a[n, 0]
        py = pos_a[n, 1]
        pz = pos_a[n, 2]
        ci = min(int((px - plo[0]) / h), dims[0] - 1)
        cj = min(int((py - plo[1]) / h), dims[1] - 1)
        ck = min(int((pz - plo[2]) / h), dims[2] - 1)
        c = (ci * dims[1] + cj) * dims[2] + ck
        best_s = cutoff
        best_t = -1
        bnx = 0.0
        bny = 0.0
        bnz = 0.0
        bwa = 0.0
        bwb = 0.0
        bwc = 0.0
        for q in range(start[c], start[c + 1]):
            r = cell_tris[q]
            if (px < tlo[r, 0] or px > thi[r, 0] or py < tlo[r, 1] or py > thi[r, 1]
                    or pz < tlo[r, 2] or pz > thi[r, 2]):
                continue
            t = tsel[r]
            s, nx, ny, nz, wa, wb, wc = _contact_with_triangle(px, py, pz, pos_b, tris_b[t, 0],
                                                               tris_b[t, 1], tris_b[t, 2])
            if s < best_s or (s == best_s and best_t >= 0 and t < best_t):
                best_s = s
                best_t = t
                bnx = nx
                bny = ny
                bnz = nz
                bwa = wa
                bwb = wb
                bwc = wc
        if best_t < 0:
            continue
        if best_s < nearest:
            nearest = best_s
        f, e = pair_force(best_s, cutoff_core, stiffness, depth, width)
        energy += e
        if best_s < cutoff_core:
            n_pairs += 1
        fx = f * bnx
        fy = f * bny
        fz = f * bnz
        force_a[n, 0] += fx
        force_a[n, 1] += fy
        force_a[n, 2] += fz
        v0 = tris_b[best_t, 0]
        v1 = tris_b[best_t, 1]
        v2 = tris_b[best_t, 2]
        force_b[v0, 0] -= bwa * fx
        force_b[v0, 1] -= bwa * fy
        force_b[v0, 2] -= bwa * fz
        force_b[v1, 0] -= bwb * fx
        force_b[v1, 1] -= bwb * fy
        force_b[v1, 2] -= bwb * fz
        force_b[v2, 0] -= bwc * fx
        force_b[v2, 1] -= bwc * fy
        force_b[v2, 2] -= bwc * fz
    pair_stats[0] += n_pairs
    pair_stats[1] += energy
    if pair_stats.shape[0] > 2 and nearest < pair_stats[2]:
        pair_stats[2] = nearest


@njit(cache=True)
def _wall_forces(pos, points, lo, hi, active, cutoff, stiffness, force, pair_stats):
    """Walls ``x = lo[0], x = hi[0], y = lo[1], y = hi[1], z = hi[2]`` (each if ``active``).

    pos (nn, 3), points (np,) int64, lo/hi (3,), active (5,) bool for the walls in that
    order.  A point at signed distance ``s < r_c`` from an active wall gets ``k (r_c - s)``
    along the wall's inward normal; ``pair_stats += (contacts, energy)``.

    Equation: docs/model.md, "Contact".
    """
    n_pairs = 0
    energy = 0.0
    for i in range(points.shape[0]):
        n = points[i]
        for w in range(5):
            if not active[w]:
                continue
            ax = w // 2 if w < 4 else 2
            if w == 4 or w % 2 == 1:
                s = hi[ax] - pos[n, ax]
                sign = -1.0
            else:
                s = pos[n, ax] - lo[ax]
                sign = 1.0
            if s < cutoff:
                gap = cutoff - s
                force[n, ax] += sign * stiffness * gap
                energy += 0.5 * stiffness * gap * gap
                n_pairs += 1
    pair_stats[0] += n_pairs
    pair_stats[1] += energy


# --------------------------------------------------------------------------------------
# Python layer
# --------------------------------------------------------------------------------------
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

    def __init__(self, box, cutoff: float = DEFAULT_CUTOFF, stiffness: float = DEFAULT_STIFFNESS,
                 walls: bool = True, ceiling: bool = False, adhesion_depth: float = 0.0,
                 adhesion_range: float = 1.0):
        self.box = check_box(box)
        self.cutoff = _positive("cutoff", cutoff)
        if self.cutoff > 0.5 * min(self.box[0], self.box[1]):
            raise ParameterError("cutoff", cutoff,
                                 f"0 < cutoff <= half the smaller side of the box "
                                 f"({0.5 * min(self.box[0], self.box[1]):g})")
        self.stiffness = _positive("stiffness", stiffness)
        try:
            depth = math.nan if isinstance(adhesion_depth, bool) else float(adhesion_depth)
        except (TypeError, ValueError):
            depth = math.nan
        if not 0.0 <= depth <= MAX_ADHESION_DEPTH:
            raise ParameterError("adhesion_depth", adhesion_depth,
                                 f"0 <= adhesion_depth <= {MAX_ADHESION_DEPTH:g} (0: no adhesion)")
        self.adhesion_depth = depth
        self.adhesion_range = _positive("adhesion_range", adhesion_range,
                                        "0 < adhesion_range <= 5 (L0)")
        if self.adhesion_range > 5.0:
            raise ParameterError("adhesion_range", adhesion_range, "0 < adhesion_range <= 5 (L0)")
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

    # -- forces --------------------------------------------------------------
    def forces(self, positions, node_start, triangles, triangle_start, surface,
               surface_start, out) -> int:
        """Fill ``out`` with the contact force on every node (:func:`contact_forces`).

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
        n_gel, close_work = contact_forces(
            positions, node_start, triangles, triangle_start, surface, surface_start,
            float(self.cutoff), float(self.stiffness), self.walls, self.ceiling, self._lo,
            self._hi, out, stats, self.adhesion_depth, self.adhesion_range)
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


@njit(cache=True)
def contact_forces(positions, node_start, triangles, triangle_start, surface,
                           surface_start, cutoff, stiffness, walls, ceiling, lo, hi, out,
                           stats, depth=0.0, width=1.0):
    """The contact forces of docs/model.md ("Contact") on stacked arrays.

    The layout of :meth:`Contact.forces`.  Gel pairs whose bounding boxes (grown by the
    cutoff) overlap search each other's surfaces: each surface node of one against the
    triangles of the other (:func:`_points_against_surface`), then every gel near a wall
    against it (:func:`_wall_forces`).  ``stats`` (3,) receives the contact count, the
    energy and the smallest node-surface distance between gels within the search's reach
    (inf when none is that near).  Returns ``(gel contacts, close work)``.
    """
    n_gels = node_start.shape[0] - 1
    out[...] = 0.0
    stats[0] = 0.0
    stats[1] = 0.0
    if stats.shape[0] > 2:
        stats[2] = np.inf
    rc = cutoff + width if depth > 0.0 else cutoff  # the broad phase's reach
    boxes = np.empty((n_gels, 6))
    for g in range(n_gels):
        bounding_box(positions[node_start[g]:node_start[g + 1]], boxes[g])
    tri_boxes = np.empty((triangles.shape[0], 6))
    have_box = np.zeros(n_gels, dtype=np.bool_)
    close_work = 0
    for a in range(n_gels):
        for b in range(a + 1, n_gels):
            if (boxes[a, 0] > boxes[b, 3] + rc or boxes[a, 1] > boxes[b, 4] + rc
                    or boxes[a, 2] > boxes[b, 5] + rc or boxes[b, 0] > boxes[a, 3] + rc
                    or boxes[b, 1] > boxes[a, 4] + rc or boxes[b, 2] > boxes[a, 5] + rc):
                continue
            pa = positions[node_start[a]:node_start[a + 1]]
            pb = positions[node_start[b]:node_start[b + 1]]
            ta = triangles[triangle_start[a]:triangle_start[a + 1]]
            tb = triangles[triangle_start[b]:triangle_start[b + 1]]
            sa = surface[surface_start[a]:surface_start[a + 1]]
            sb = surface[surface_start[b]:surface_start[b + 1]]
            close_work += sa.shape[0] + tb.shape[0] + sb.shape[0] + ta.shape[0]
            if not have_box[b]:
                triangle_boxes(pb, tb, tri_boxes[triangle_start[b]:triangle_start[b + 1]])
                have_box[b] = True
            if not have_box[a]:
                triangle_boxes(pa, ta, tri_boxes[triangle_start[a]:triangle_start[a + 1]])
                have_box[a] = True
            oa = out[node_start[a]:node_start[a + 1]]
            ob = out[node_start[b]:node_start[b + 1]]
            _points_against_surface(pa, sa, pb, tb, boxes[b],
                                    tri_boxes[triangle_start[b]:triangle_start[b + 1]], cutoff,
                                    stiffness, depth, width, oa, ob, stats)
            _points_against_surface(pb, sb, pa, ta, boxes[a],
                                    tri_boxes[triangle_start[a]:triangle_start[a + 1]], cutoff,
                                    stiffness, depth, width, ob, oa, stats)
    n_gel = int(stats[0])
    rc = cutoff  # the walls only repel
    if walls or ceiling:
        lx = hi[0]
        ly = hi[1]
        lz = hi[2]
        near = np.zeros(5, dtype=np.bool_)
        for g in range(n_gels):
            near[0] = walls and boxes[g, 0] < rc
            near[1] = walls and lx - boxes[g, 3] < rc
            near[2] = walls and boxes[g, 1] < rc
            near[3] = walls and ly - boxes[g, 4] < rc
            near[4] = ceiling and lz - boxes[g, 5] < rc
            if near[0] or near[1] or near[2] or near[3] or near[4]:
                _wall_forces(positions[node_start[g]:node_start[g + 1]],
                             surface[surface_start[g]:surface_start[g + 1]], lo, hi, near, rc,
                             stiffness, out[node_start[g]:node_start[g + 1]], stats)
    return n_gel, close_work


