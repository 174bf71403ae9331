"""Geometry of closed gel surfaces for the contact and its stop check.

The closest point of a triangle to a point (with its barycentric weights), bounding
boxes of a gel and of its surface triangles, the exact ray winding number of a closed
surface at a point, and :func:`check_no_overlap`, the stop check "no node of one gel
inside another gel, no node below the floor or outside the walls" (docs/model.md,
"Time-step limits and checks").  Nothing here knows about a potential or forces: those
are in :mod:`chemotaxis.contact`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

import math

from chemotaxis.occupancy import edge_owns
from gel_errors import ParameterError, StabilityError, require_finite


def surface_nodes(triangles: np.ndarray) -> np.ndarray:
    """Sorted unique node indices (int64) used by the surface triangles."""
    return np.ascontiguousarray(np.unique(np.asarray(triangles, dtype=np.int64)), dtype=np.int64)


@njit(cache=True)
def closest_point_triangle(px, py, pz, ax, ay, az, bx, by, bz, cx, cy, cz):
    """Closest point of triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5).

    Returns ``(wa, wb, wc)``, the barycentric weights of the closest point.
    """
    abx = bx - ax
    aby = by - ay
    abz = bz - az
    acx = cx - ax
    acy = cy - ay
    acz = cz - az
    apx = px - ax
    apy = py - ay
    apz = pz - az
    d1 = abx * apx + aby * apy + abz * apz
    d2 = acx * apx + acy * apy + acz * apz
    if d1 <= 0.0 and d2 <= 0.0:
        return 1.0, 0.0, 0.0
    bpx = px - bx
    bpy = py - by
    bpz = pz - bz
    d3 = abx * bpx + aby * bpy + abz * bpz
    d4 = acx * bpx + acy * bpy + acz * bpz
    if d3 >= 0.0 and d4 <= d3:
        return 0.0, 1.0, 0.0
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        v = d1 / (d1 - d3)
        return 1.0 - v, v, 0.0
    cpx = px - cx
    cpy = py - cy
    cpz = pz - cz
    d5 = abx * cpx + aby * cpy + abz * cpz
    d6 = acx * cpx + acy * cpy + acz * cpz
    if d6 >= 0.0 and d5 <= d6:
        return 0.0, 0.0, 1.0
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        w = d2 / (d2 - d6)
        return 1.0 - w, 0.0, w
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        return 0.0, 1.0 - w, w
    total = va + vb + vc
    if not total > 0.0:  # degenerate (zero-area) triangle: fall back to vertex a
        return 1.0, 0.0, 0.0
    v = vb / total
    w = vc / total
    return 1.0 - v - w, v, w


@njit(cache=True)
def bounding_box(pos, out):
    """Bounding box of the nodes: out (6,) = (xmin, ymin, zmin, xmax, ymax, zmax)."""
    for ax in range(3):
        out[ax] = np.inf
        out[3 + ax] = -np.inf
    for n in range(pos.shape[0]):
        for ax in range(3):
            x = pos[n, ax]
            if x < out[ax]:
                out[ax] = x
            if x > out[3 + ax]:
                out[3 + ax] = x


@njit(cache=True)
def triangle_boxes(pos, tris, out):
    """Bounding box of every triangle: out (nt, 6) = (lo xyz, hi xyz)."""
    for t in range(tris.shape[0]):
        for ax in range(3):
            x0 = pos[tris[t, 0], ax]
            x1 = pos[tris[t, 1], ax]
            x2 = pos[tris[t, 2], ax]
            out[t, ax] = min(x0, x1, x2)
            out[t, 3 + ax] = max(x0, x1, x2)


@njit(cache=True, inline="always")
def box_distance_squared(px, py, pz, boxes, t):
    """The squared distance from ``p`` to the box ``boxes[t]`` (lo, hi), 0 inside it: a
    lower bound of the squared distance from ``p`` to anything in the box."""
    ex = max(boxes[t, 0] - px, 0.0, px - boxes[t, 3])
    ey = max(boxes[t, 1] - py, 0.0, py - boxes[t, 4])
    ez = max(boxes[t, 2] - pz, 0.0, pz - boxes[t, 5])
    return ex * ex + ey * ey + ez * ez


@njit(cache=True)
def ray_winding(points, pos_a, pos_b, tris_b, out):
    """Winding number of B's closed surface at the points of A by an upward ray.

    points (np,) int64 into pos_a; out (np,) int64.  Each triangle whose xy projection
    holds the point (half-open edges, the top-left rule of :mod:`chemotaxis.occupancy`,
    so a ray through a shared edge counts once) and crosses above it adds +1 if its
    outward normal points up (the ray leaves the gel) and -1 if down.  Exact for a closed
    surface: 1 inside, 0 outside; triangles seen edge-on carry no crossing.
    """
    for i in range(points.shape[0]):
        n = points[i]
        px = pos_a[n, 0]
        py = pos_a[n, 1]
        pz = pos_a[n, 2]
        wind = 0
        for t in range(tris_b.shape[0]):
            a = tris_b[t, 0]
            b = tris_b[t, 1]
            c = tris_b[t, 2]
            ax = pos_b[a, 0]
            ay = pos_b[a, 1]
            bx = pos_b[b, 0]
            by = pos_b[b, 1]
            cx = pos_b[c, 0]
            cy = pos_b[c, 1]
            if px < min(ax, bx, cx) or px > max(ax, bx, cx) or py < min(ay, by, cy) \
                    or py > max(ay, by, cy):
                continue
            area2 = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
            if area2 == 0.0:
                continue
            sign = 1 if area2 > 0.0 else -1
            if area2 < 0.0:
                bx, by, cx, cy = cx, cy, bx, by
                b, c = c, b
            if not (edge_owns(a, ax, ay, b, bx, by, px, py)
                    and edge_owns(b, bx, by, c, cx, cy, px, py)
                    and edge_owns(c, cx, cy, a, ax, ay, px, py)):
                continue
            area = abs(area2)
            wa = ((bx - px) * (cy - py) - (by - py) * (cx - px)) / area
            wb = ((cx - px) * (ay - py) - (cy - py) * (ax - px)) / area
            wc = 1.0 - wa - wb
            z = wa * pos_b[a, 2] + wb * pos_b[b, 2] + wc * pos_b[c, 2]
            if z > pz:
                wind += sign
        out[i] = wind


@njit(cache=True)
def ray_winding_binned(points, pos_a, pos_b, tris_b, out):
    """:func:`ray_winding` with B's triangles binned by their xy boxes into a grid over
    the points' xy extent: each point tests only the triangles of its cell, which holds
    every triangle whose xy box holds the point, the only ones :func:`ray_winding` counts
    (so the same integers; tested).  Linear in points plus triangles where the plain
    function is their product (the overlap check of touching gels)."""
    n_pts = points.shape[0]
    n_tri = tris_b.shape[0]
    if n_pts == 0:
        return
    xlo = ylo = np.inf
    xhi = yhi = -np.inf
    for i in range(n_pts):
        x = pos_a[points[i], 0]
        y = pos_a[points[i], 1]
        xlo = min(xlo, x)
        xhi = max(xhi, x)
        ylo = min(ylo, y)
        yhi = max(yhi, y)
    if not (xhi - xlo < np.inf and yhi - ylo < np.inf):  # a coordinate not finite
        ray_winding(points, pos_a, pos_b, tris_b, out)
        return
    side = math.sqrt(max((xhi - xlo) * (yhi - ylo), 1e-12) / max(1.0, 0.5 * n_tri))
    side = max(side, 1e-6 * (1.0 + abs(xlo) + abs(ylo)))
    nx = min(int((xhi - xlo) / side) + 1, 4096)
    ny = min(int((yhi - ylo) / side) + 1, 4096)
    start = np.zeros(nx * ny + 1, dtype=np.int64)
    span = np.empty((n_tri, 4), dtype=np.int64)
    for t in range(n_tri):
        a = pos_b[tris_b[t, 0]]
        b = pos_b[tris_b[t, 1]]
        c = pos_b[tris_b[t, 2]]
        i0 = int(math.floor((min(a[0], b[0], c[0]) - xlo) / side))
        i1 = int(math.floor((max(a[0], b[0], c[0]) - xlo) / side))
        j0 = int(math.floor((min(a[1], b[1], c[1]) - ylo) / side))
        j1 = int(math.floor((max(a[1], b[1], c[1]) - ylo) / side))
        # clipped into the grid at both ends: a triangle off the points' extent lands in
        # an edge cell (a test too many, never one too few)
        i0 = min(max(i0, 0), nx - 1)
        j0 = min(max(j0, 0), ny - 1)
        i1 = min(max(i1, 0), nx - 1)
        j1 = min(max(j1, 0), ny - 1)
        span[t, 0] = i0
        span[t, 1] = i1
        span[t, 2] = j0
        span[t, 3] = j1
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                start[i * ny + j + 1] += 1
    for k in range(nx * ny):
        start[k + 1] += start[k]
    fill = start[:-1].copy()
    cell = np.empty(start[nx * ny], dtype=np.int64)
    for t in range(n_tri):  # ascending within every cell
        for i in range(span[t, 0], span[t, 1] + 1):
            for j in range(span[t, 2], span[t, 3] + 1):
                k = i * ny + j
                cell[fill[k]] = t
                fill[k] += 1
    one = np.empty(1, dtype=np.int64)
    res = np.empty(1, dtype=np.int64)
    for i in range(n_pts):
        n = points[i]
        ci = min(int((pos_a[n, 0] - xlo) / side), nx - 1)
        cj = min(int((pos_a[n, 1] - ylo) / side), ny - 1)
        k = ci * ny + cj
        one[0] = n
        ray_winding(one, pos_a, pos_b, tris_b[cell[start[k]:start[k + 1]]], res)
        out[i] = res[0]


def check_no_overlap(gel_positions, gel_triangles, box, step=None, time=None,
                     tolerance: float = 1e-9) -> None:
    """Stop if a node of one gel lies inside another gel or outside the box.

    Raises :class:`StabilityError` ``"outside_box"`` for a node with ``z < -tolerance``,
    ``z > Lz + tolerance``, or outside the side walls by more than ``tolerance``, and
    ``"gel_overlap"`` for a node of gel A strictly inside the closed surface of gel B
    (bounding boxes first, then the exact ray winding number :func:`ray_winding` on the
    nodes of A inside B's box).  A node exactly on B's surface is not inside.
    """
    lx, ly, lz = check_box(box)
    hi = np.array([lx, ly, lz])
    boxes = []
    for g, pos in enumerate(gel_positions):
        if not np.isfinite(pos).all():
            n = int(np.flatnonzero(~np.isfinite(pos).all(axis=1))[0])
            raise StabilityError("non_finite_positions", where=f"gel {g} node {n}", step=step,
                                 time=time, value=pos[n].tolist(), limit="finite",
                                 hint="reduce dt (the mechanics went unstable)")
        below = (pos < -tolerance) | (pos > hi + tolerance)
        if below.any():
            n, ax = (int(v) for v in np.argwhere(below)[0])
            side = "floor" if (ax == 2 and pos[n, 2] < 0) else (
                "ceiling" if ax == 2 else f"wall {'xy'[ax]} = {0.0 if pos[n, ax] < 0 else hi[ax]:g}")
            raise StabilityError("outside_box", where=f"gel {g} node {n} beyond the {side}",
                                 step=step, time=time, value=pos[n].tolist(),
                                 limit=f"0 <= x <= {lx:g}, 0 <= y <= {ly:g}, 0 <= z <= {lz:g}",
                                 hint="stiffer contact (stiffness) or a smaller dt")
        bb = np.empty(6)
        bounding_box(pos, bb)
        boxes.append((bb[:3], bb[3:]))
    n_gels = len(gel_positions)
    for a in range(n_gels):
        for b in range(n_gels):
            if a == b:
                continue
            lo_b, hi_b = boxes[b]
            lo_a, hi_a = boxes[a]
            if (lo_a >= hi_b).any() or (lo_b >= hi_a).any():
                continue
            pa = gel_positions[a]
            inside_box = np.flatnonzero(((pa > lo_b) & (pa < hi_b)).all(axis=1)).astype(np.int64)
            if inside_box.size == 0:
                continue
            wind = np.empty(inside_box.size, dtype=np.int64)
            ray_winding(inside_box, pa, gel_positions[b], gel_triangles[b], wind)
            hit = np.flatnonzero(wind != 0)
            if hit.size:
                n = int(inside_box[hit[0]])
                raise StabilityError("gel_overlap", where=f"gel {a} node {n} inside gel {b}",
                                     step=step, time=time, value=pa[n].tolist(),
                                     limit="no node inside another gel",
                                     hint="stiffer contact (stiffness), a wider cutoff or a "
                                          "smaller mechanical dt")


def check_box(box):
    """``(Lx, Ly, Lz)`` as floats, or :class:`ParameterError` unless three finite lengths > 0."""
    try:
        dims = tuple(float(b) for b in box)
    except (TypeError, ValueError):
        raise ParameterError("box", box, "three finite lengths > 0 (Lx, Ly, Lz)") from None
    if len(dims) != 3:
        raise ParameterError("box", box, "three finite lengths > 0 (Lx, Ly, Lz)")
    for axis, value in zip("xyz", dims):
        if isinstance(value, bool) or require_finite(f"box[{axis}]", value) <= 0.0:
            raise ParameterError(f"box[{axis}]", value, "a finite length > 0")
    return dims


@njit(cache=True)
def boxes_near(positions, node_start, margin, lx, ly):
    """``(wall, pair)``: whether a gel's bounding box comes within ``margin`` of a side wall
    (x = 0, lx; y = 0, ly), and whether two gels' boxes come within ``margin`` of each
    other on every axis (:func:`near_gel_pairs`, linear in the gels): the world's cheap
    test of whether the contact can act in the next move."""
    n_gels = node_start.shape[0] - 1
    boxes = gel_boxes(positions, node_start)
    wall = False
    for g in range(n_gels):
        if (boxes[g, 0] < margin or boxes[g, 1] < margin or boxes[g, 3] > lx - margin
                or boxes[g, 4] > ly - margin):
            wall = True
    pairs, _ = near_gel_pairs(boxes, margin)
    return wall, pairs.shape[0] > 0


@njit(cache=True)
def gel_boxes(positions, node_start):
    """The bounding box of every gel's nodes, ``(n, 6)``."""
    n_gels = node_start.shape[0] - 1
    boxes = np.empty((n_gels, 6))
    for g in range(n_gels):
        bounding_box(positions[node_start[g]:node_start[g + 1]], boxes[g])
    return boxes


@njit(cache=True)
def near_gel_pairs(boxes, margin):
    """``(pairs (P, 2) int64, tests)``: the gel pairs ``a < b`` whose boxes ``(n, 6)``
    (lo xyz, hi xyz) come within ``margin`` of each other on every axis, ascending by
    ``(a, b)``, and the number of box tests made.  A gel with a non-finite box meets no
    other.  Cell list in the x-y plane (module docstring)."""
    n = boxes.shape[0]
    finite = np.zeros(n, dtype=np.bool_)
    side = 0.0
    xmin = np.inf
    ymin = np.inf
    for g in range(n):
        ok = True
        for ax in range(6):
            if not math.isfinite(boxes[g, ax]):
                ok = False
        finite[g] = ok
        if ok:
            side = max(side, boxes[g, 3] - boxes[g, 0], boxes[g, 4] - boxes[g, 1])
            xmin = min(xmin, 0.5 * (boxes[g, 0] + boxes[g, 3]))
            ymin = min(ymin, 0.5 * (boxes[g, 1] + boxes[g, 4]))
    side += margin
    if not side > 0.0:
        side = 1.0
    keys = np.empty(n, dtype=np.int64)
    ix = np.zeros(n, dtype=np.int64)
    iy = np.zeros(n, dtype=np.int64)
    ny = 1
    for g in range(n):
        if finite[g]:
            ix[g] = int(math.floor((0.5 * (boxes[g, 0] + boxes[g, 3]) - xmin) / side))
            iy[g] = int(math.floor((0.5 * (boxes[g, 1] + boxes[g, 4]) - ymin) / side))
            ny = max(ny, iy[g] + 2)
    for g in range(n):
        # gels without a finite box sort first, under a key no cell has
        keys[g] = (ix[g] + 1) * (ny + 2) + iy[g] + 1 if finite[g] else -1
    order = np.argsort(keys, kind="mergesort")
    sorted_keys = keys[order]
    found = np.empty((max(1, 4 * n), 2), dtype=np.int64)
    count = 0
    tests = 0
    for a in range(n):
        if not finite[a]:
            continue
        for dx in range(-1, 2):
            for dy in range(-1, 2):
                key = (ix[a] + dx + 1) * (ny + 2) + iy[a] + dy + 1
                i = np.searchsorted(sorted_keys, key)
                while i < n and sorted_keys[i] == key:
                    b = order[i]
                    i += 1
                    if b <= a:
                        continue
                    tests += 1
                    if (boxes[a, 0] > boxes[b, 3] + margin or boxes[a, 1] > boxes[b, 4] + margin
                            or boxes[a, 2] > boxes[b, 5] + margin
                            or boxes[b, 0] > boxes[a, 3] + margin
                            or boxes[b, 1] > boxes[a, 4] + margin
                            or boxes[b, 2] > boxes[a, 5] + margin):
                        continue
                    if count == found.shape[0]:
                        grown = np.empty((2 * count, 2), dtype=np.int64)
                        grown[:count] = found
                        found = grown
                    found[count, 0] = a
                    found[count, 1] = b
                    count += 1
    pairs = found[:count].copy()
    if count > 1:
        rank = np.empty(count, dtype=np.int64)
        for i in range(count):
            rank[i] = pairs[i, 0] * n + pairs[i, 1]
        pairs = pairs[np.argsort(rank, kind="mergesort")].copy()
    return pairs, tests


