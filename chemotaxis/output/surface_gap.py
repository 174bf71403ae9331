"""The gap between the surfaces of two gels, for the run record and the contact rule.

``surface_gap`` of gels A and B is the smallest distance from a surface node of either
gel to the other gel's closed triangulated surface (:func:`gels.mesh.surface_triangles`):
the same node-to-surface distance the contact repulsion acts on
(:mod:`chemotaxis.contact`, cutoff 0.5 L0), so gels pressed together sit below that
cutoff.  A node-to-node distance alone would overstate the gap of two flat faces whose
lattices are shifted by half a node spacing by up to 0.7 spacings (1.3 L0 for swollen
gels), more than the analysis's contact threshold.

Cost, per record and pair: the bounding boxes of the two gels' surface nodes first.  If
they are ``EXACT_RANGE`` = 4 L0 or more apart, the record holds the distance between the
boxes, a lower bound of the gap that is itself at least 4 L0 (far from any contact rule).
Otherwise one numba call takes, as an upper bound of the gap, the distance from the node
of A nearest to B's box to its nearest node of B (and the same from B), then the exact
node-to-surface distance for the nodes closer than that bound to the other gel's box, skipping triangles whose boxes are farther than the best distance
found so far.  So every recorded value below 4 L0 is exact.  Measured on the shipped
scenes (minimum of 3 x 20 calls, loaded 2-core machine): 0.02 ms per record for the
four-gel square at its start, 0.1 ms squeezed to 0.8 L0 gaps; 0.05 and 0.8 ms for the
sixteen-gel colony; against 20-100 ms of stepping per T0.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from gels.mesh import surface_triangles

#: gels whose bounding boxes are closer than this (L0) get the exact gap, others the box gap
EXACT_RANGE = 4.0


class GelSurface:
    """Surface triangles and surface node indices of one gel mesh (fixed topology)."""

    def __init__(self, mesh):
        self.triangles = surface_triangles(mesh)
        self.nodes = np.unique(self.triangles)


@njit(cache=True)
def _segment_sq(px, py, pz, ax, ay, az, bx, by, bz):
    """Squared distance from p to the segment a-b."""
    ex, ey, ez = bx - ax, by - ay, bz - az
    length = ex * ex + ey * ey + ez * ez
    t = 0.0
    if length > 0.0:
        t = min(1.0, max(0.0, ((px - ax) * ex + (py - ay) * ey + (pz - az) * ez) / length))
    dx, dy, dz = px - ax - t * ex, py - ay - t * ey, pz - az - t * ez
    return dx * dx + dy * dy + dz * dz


@njit(cache=True)
def _left_of(px, py, pz, ax, ay, az, bx, by, bz, nx, ny, nz):
    """Whether p is on the inner side of edge a-b of a triangle with normal n."""
    ex, ey, ez = bx - ax, by - ay, bz - az
    qx, qy, qz = px - ax, py - ay, pz - az
    return (ey * qz - ez * qy) * nx + (ez * qx - ex * qz) * ny + (ex * qy - ey * qx) * nz >= 0.0


@njit(cache=True)
def point_surface_distance(points, positions, triangles, bound=math.inf):
    """Smallest distance from ``points`` (m, 3) to the triangles (n, 3) of ``positions``,
    or ``bound`` if none is closer.

    The closest point of a triangle is the foot of the perpendicular when that lies inside
    it, otherwise a point of one of its edges.  A triangle whose bounding box is farther
    than the best distance so far is skipped.
    """
    best = bound * bound
    for i in range(points.shape[0]):
        px, py, pz = points[i, 0], points[i, 1], points[i, 2]
        for k in range(triangles.shape[0]):
            t0, t1, t2 = triangles[k, 0], triangles[k, 1], triangles[k, 2]
            ax, ay, az = positions[t0, 0], positions[t0, 1], positions[t0, 2]
            bx, by, bz = positions[t1, 0], positions[t1, 1], positions[t1, 2]
            cx, cy, cz = positions[t2, 0], positions[t2, 1], positions[t2, 2]
            ox = max(min(ax, bx, cx) - px, px - max(ax, bx, cx), 0.0)
            oy = max(min(ay, by, cy) - py, py - max(ay, by, cy), 0.0)
            oz = max(min(az, bz, cz) - pz, pz - max(az, bz, cz), 0.0)
            if ox * ox + oy * oy + oz * oz >= best:
                continue
            ux, uy, uz = bx - ax, by - ay, bz - az
            vx, vy, vz = cx - ax, cy - ay, cz - az
            nx, ny, nz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
            norm = math.sqrt(nx * nx + ny * ny + nz * nz)
            sq = math.inf
            if norm > 0.0:
                nx, ny, nz = nx / norm, ny / norm, nz / norm
                h = (px - ax) * nx + (py - ay) * ny + (pz - az) * nz
                fx, fy, fz = px - h * nx, py - h * ny, pz - h * nz
                if (_left_of(fx, fy, fz, ax, ay, az, bx, by, bz, nx, ny, nz)
                        and _left_of(fx, fy, fz, bx, by, bz, cx, cy, cz, nx, ny, nz)
                        and _left_of(fx, fy, fz, cx, cy, cz, ax, ay, az, nx, ny, nz)):
                    sq = h * h
            if sq == math.inf:
                sq = min(_segment_sq(px, py, pz, ax, ay, az, bx, by, bz),
                         _segment_sq(px, py, pz, bx, by, bz, cx, cy, cz),
                         _segment_sq(px, py, pz, cx, cy, cz, ax, ay, az))
            best = min(best, sq)
    return math.sqrt(best)


@njit(cache=True)
def _near_points(positions, nodes, low, high, limit):
    """Positions of ``nodes`` closer than ``limit`` to the box [low, high]: (m, 3)."""
    keep = np.zeros(nodes.size, dtype=np.bool_)
    for k in range(nodes.size):
        sq = 0.0
        for d in range(3):
            x = positions[nodes[k], d]
            out = max(low[d] - x, x - high[d], 0.0)
            sq += out * out
        keep[k] = sq < limit * limit
    chosen = nodes[keep]
    out = np.empty((chosen.size, 3))
    for k in range(chosen.size):
        out[k] = positions[chosen[k]]
    return out


@njit(cache=True)
def _box_sq(x, y, z, box):
    ox = max(box[0, 0] - x, x - box[1, 0], 0.0)
    oy = max(box[0, 1] - y, y - box[1, 1], 0.0)
    oz = max(box[0, 2] - z, z - box[1, 2], 0.0)
    return ox * ox + oy * oy + oz * oz


@njit(cache=True)
def _node_bound(pos_a, nodes_a, pos_b, nodes_b, box_b):
    """Distance from A's node nearest to B's box to B's nearest node: an upper bound."""
    first, nearest = nodes_a[0], math.inf
    for i in nodes_a:
        sq = _box_sq(pos_a[i, 0], pos_a[i, 1], pos_a[i, 2], box_b)
        if sq < nearest:
            first, nearest = i, sq
    best = math.inf
    for j in nodes_b:
        dx = pos_a[first, 0] - pos_b[j, 0]
        dy = pos_a[first, 1] - pos_b[j, 1]
        dz = pos_a[first, 2] - pos_b[j, 2]
        best = min(best, dx * dx + dy * dy + dz * dz)
    return math.sqrt(best)


@njit(cache=True)
def _near_points(positions, nodes, box, limit):
    """Positions of ``nodes`` closer than ``limit`` to ``box`` (2, 3): (m, 3)."""
    count = 0
    out = np.empty((nodes.size, 3))
    for k in nodes:
        if _box_sq(positions[k, 0], positions[k, 1], positions[k, 2], box) < limit * limit:
            out[count] = positions[k]
            count += 1
    return out[:count]


@njit(cache=True)
def _pair_gap(pos_a, nodes_a, tris_a, box_a, pos_b, nodes_b, tris_b, box_b):
    """Node-to-surface gap of two gels: a node-to-node distance bounds the search, then
    each gel's nodes near the other's box are tried against the other's triangles."""
    bound = min(_node_bound(pos_a, nodes_a, pos_b, nodes_b, box_b),
                _node_bound(pos_b, nodes_b, pos_a, nodes_a, box_a))
    bound = point_surface_distance(_near_points(pos_a, nodes_a, box_b, bound), pos_b, tris_b, bound)
    return point_surface_distance(_near_points(pos_b, nodes_b, box_a, bound), pos_a, tris_a, bound)


@njit(cache=True)
def _boxes(positions, nodes):
    box = np.empty((2, 3))
    for d in range(3):
        box[0, d] = box[1, d] = positions[nodes[0], d]
    for k in nodes:
        for d in range(3):
            box[0, d] = min(box[0, d], positions[k, d])
            box[1, d] = max(box[1, d], positions[k, d])
    return box


def surface_gaps(positions, surfaces) -> np.ndarray:
    """Symmetric (gel, gel) matrix of surface gaps (L0), NaN on the diagonal
    (module docstring)."""
    boxes = np.array([_boxes(p, s.nodes) for p, s in zip(positions, surfaces)])  # (gel, 2, 3)
    low, high = boxes[:, 0], boxes[:, 1]
    apart = np.maximum(0.0, np.maximum(low[:, None] - high[None], low[None] - high[:, None]))
    out = np.linalg.norm(apart, axis=-1)
    np.fill_diagonal(out, np.nan)
    for i, j in zip(*np.nonzero(np.triu(out < EXACT_RANGE, 1))):
        out[i, j] = out[j, i] = _pair_gap(positions[i], surfaces[i].nodes, surfaces[i].triangles,
                                          boxes[i], positions[j], surfaces[j].nodes,
                                          surfaces[j].triangles, boxes[j])
    return out
