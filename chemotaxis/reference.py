"""Plain numpy references of the chemotaxis kernels, used only as test oracles.

Contact (:mod:`chemotaxis.contact.model`, brute force): every surface node of every gel against every surface triangle of every other gel, no
bounding boxes, no cell grid.  The point-triangle distance is computed independently of
the kernel's (Ericson) branch logic: projection onto the plane with barycentric
coordinates from the Gram system when it falls inside the triangle, otherwise the
nearest of the three clamped edge projections.  Same potential and conventions as the
module docstring of :mod:`chemotaxis.contact.model`.  Cost O(all nodes x all triangles):
small test scenes only.

Occupancy: :func:`winding_number_reference` (solid angles).  Hand-over:
:func:`handover_reference`, the numpy form of :func:`chemotaxis.batch.batch_handover`.
"""

from __future__ import annotations

import numpy as np


def point_triangle_contacts(points, node_positions, triangles):
    """Distance, unit direction away from the triangle and weights of the closest point.

    points (m, 3); returns ``s (m, nt)``, ``n (m, nt, 3)``, ``w (m, nt, 3)``.
    """
    a = node_positions[triangles[:, 0]][None]  # (1, nt, 3)
    b = node_positions[triangles[:, 1]][None]
    c = node_positions[triangles[:, 2]][None]
    p = points[:, None, :]  # (m, 1, 3)
    m, nt = points.shape[0], triangles.shape[0]
    normal = np.cross(b - a, c - a)
    normal = normal / np.linalg.norm(normal, axis=2, keepdims=True)
    v0, v1, v2 = b - a, c - a, p - a
    d00 = (v0 * v0).sum(2)
    d01 = (v0 * v1).sum(2)
    d11 = (v1 * v1).sum(2)
    d20 = (v2 * v0).sum(2)
    d21 = (v2 * v1).sum(2)
    den = d00 * d11 - d01 * d01
    wb = (d11 * d20 - d01 * d21) / den
    wc = (d00 * d21 - d01 * d20) / den
    wa = 1.0 - wb - wc
    inside = (wa >= 0) & (wb >= 0) & (wc >= 0)
    best_d = np.full((m, nt), np.inf)
    best_w = np.zeros((m, nt, 3))
    face_q = wa[..., None] * a + wb[..., None] * b + wc[..., None] * c
    face_d = np.linalg.norm(p - face_q, axis=2)
    best_d = np.where(inside, face_d, best_d)
    best_w = np.where(inside[..., None], np.stack([wa, wb, wc], axis=2), best_w)
    for i, j in ((0, 1), (1, 2), (2, 0)):
        e0 = (a, b, c)[i]
        e1 = (a, b, c)[j]
        e = e1 - e0
        t = np.clip(((p - e0) * e).sum(2) / (e * e).sum(2), 0.0, 1.0)
        q = e0 + t[..., None] * e
        d = np.linalg.norm(p - q, axis=2)
        take = ~inside & (d < best_d)
        w = np.zeros((m, nt, 3))
        w[..., i] = 1.0 - t
        w[..., j] = t
        best_d = np.where(take, d, best_d)
        best_w = np.where(take[..., None], w, best_w)
    q = (best_w[..., 0, None] * a + best_w[..., 1, None] * b + best_w[..., 2, None] * c)
    diff = p - q
    dist = np.linalg.norm(diff, axis=2)
    safe = np.where(dist > 0, dist, 1.0)[..., None]
    direction = np.where(dist[..., None] > 0, diff / safe, np.broadcast_to(normal, diff.shape))
    return dist, direction, best_w


def reference_forces(gel_positions, gel_triangles, gel_surface_nodes, box, cutoff, stiffness,
                     walls=True, ceiling=False, depth=0.0, width=1.0):
    """Contact forces per gel, number of active contacts, and energy (brute force); with
    ``depth > 0`` the adhesive well of :func:`chemotaxis.contact.pair_force` between gels."""
    forces = [np.zeros_like(p) for p in gel_positions]
    n_active = 0
    energy = 0.0
    for a, (pa, nodes_a) in enumerate(zip(gel_positions, gel_surface_nodes)):
        for b, (pb, tris_b) in enumerate(zip(gel_positions, gel_triangles)):
            if a == b:
                continue
            s, direction, w = point_triangle_contacts(pa[nodes_a], pb, tris_b)
            best = np.argmin(s, axis=1)
            rows = np.arange(nodes_a.size)
            sb = s[rows, best]
            reach = cutoff + width if depth > 0 else cutoff
            act = sb < reach
            core = sb[act] < cutoff
            gap = cutoff - sb[act]
            x = np.clip((sb[act] - cutoff) / width, 0.0, 1.0)
            magnitude = np.where(core, stiffness * gap, -4.0 * depth * x * (1 - x * x) / width)
            f = magnitude[:, None] * direction[rows, best][act]
            np.add.at(forces[a], nodes_a[act], f)
            wt = w[rows, best][act]
            for j in range(3):
                np.add.at(forces[b], tris_b[best[act], j], -wt[:, j, None] * f)
            n_active += int(core.sum())
            energy += float(np.where(core, 0.5 * stiffness * gap**2 - depth,
                                     -depth * (1 - x * x) ** 2).sum())
    hi = np.asarray(box, dtype=np.float64)
    for g, (pos, nodes) in enumerate(zip(gel_positions, gel_surface_nodes)):
        p = pos[nodes]
        planes = []
        if walls:
            planes += [(0, 1.0, p[:, 0]), (0, -1.0, hi[0] - p[:, 0]),
                       (1, 1.0, p[:, 1]), (1, -1.0, hi[1] - p[:, 1])]
        if ceiling:
            planes.append((2, -1.0, hi[2] - p[:, 2]))
        for axis, sign, s in planes:
            act = s < cutoff
            gap = cutoff - s[act]
            np.add.at(forces[g][:, axis], nodes[act], sign * stiffness * gap)
            n_active += int(act.sum())
            energy += float((0.5 * stiffness * gap**2).sum())
    return forces, n_active, energy


def reference_energy(gel_positions, gel_triangles, gel_surface_nodes, box, cutoff, stiffness,
                     walls=True, ceiling=False):
    """Total contact energy sum k/2 (r_c - s)^2 (brute force)."""
    return reference_forces(gel_positions, gel_triangles, gel_surface_nodes, box, cutoff,
                            stiffness, walls, ceiling)[2]


def winding_number_reference(points, node_positions, triangles):
    """Generalised winding number of a closed triangle surface at each point (numpy).

    Sum of the signed solid angles (Van Oosterom and Strackee, IEEE Trans. Biomed.
    Eng. 30, 125, 1983) over 4 pi: 1 inside, 0 outside.
    """
    a = node_positions[triangles[:, 0]][None] - points[:, None]
    b = node_positions[triangles[:, 1]][None] - points[:, None]
    c = node_positions[triangles[:, 2]][None] - points[:, None]
    la, lb, lc = (np.linalg.norm(x, axis=2) for x in (a, b, c))
    num = np.einsum("pti,pti->pt", a, np.cross(b, c))
    den = (la * lb * lc + np.einsum("pti,pti->pt", a, b) * lc
           + np.einsum("pti,pti->pt", b, c) * la + np.einsum("pti,pti->pt", c, a) * lb)
    return (2.0 * np.arctan2(num, den)).sum(axis=1) / (4.0 * np.pi)


def handover_reference(U, element_volume, element_phi, element_centroid, covered, uncovered,
                       u_flat, h, shape):
    """One gel's hand-over of u (docs/model.md, "Occupancy and hand-over"), in place.

    ``covered`` and ``uncovered`` are flat cell indices.  Each covered cell gives
    ``u h^3`` to its nearest element and is emptied; then each uncovered cell receives
    ``max(min(ut h^3, U / (2 k)), 0)`` from its nearest element (``k`` the uncovered
    cells that element serves), taken from the U after the gifts.
    """
    cv = h ** 3
    ny, nz = shape[1], shape[2]

    def nearest(cells):
        i, rem = np.divmod(cells, ny * nz)
        j, k = np.divmod(rem, nz)
        centres = (np.stack([i, j, k], axis=1) + 0.5) * h
        d = ((element_centroid[None, :, :] - centres[:, None, :]) ** 2).sum(axis=2)
        return np.argmin(d, axis=1)

    if covered.size:
        elem = nearest(covered)
        np.add.at(U, elem, u_flat[covered] * cv)
        u_flat[covered] = 0.0
    if uncovered.size:
        elem = nearest(uncovered)
        ut = U[elem] / (element_volume[elem] * (1.0 - element_phi[elem]))
        counts = np.bincount(elem, minlength=U.size)[elem]
        amount = np.maximum(np.minimum(ut * cv, 0.5 * U[elem] / counts), 0.0)
        np.subtract.at(U, elem, amount)
        u_flat[uncovered] = amount / cv


def direct_exchange_reference(world, direct):
    """The direct exchange between touching gels in numpy, gel by gel and face by face:
    the oracle of :func:`chemotaxis.batch.exchange.batch_direct_exchange`.  Adds into
    ``direct`` (the stacked per-element source) from the world's last exchange (its
    statuses, probe cells, labels, ``ut`` and geometry), the conductance times the world's
    ``direct_exchange``."""
    from chemotaxis.exchange import STATUS_BLOCKED
    from gels.mesh import FACE_NODES
    b = world._batch
    es, fs = b.element_start, b.face_start
    for gi, g in enumerate(world.gels):
        status = b.status[fs[gi]:fs[gi + 1]]
        probe = b.probe_cell[fs[gi]:fs[gi + 1]]
        for face in np.flatnonzero((status == STATUS_BLOCKED) & (probe >= 0)):
            other = int(world.labels[probe[face]])
            if other < 0 or other == gi:
                continue
            m, f = g.mesh.surface_faces[face]
            centre = g.node_positions[g.mesh.element_nodes[m][FACE_NODES[f]]].mean(axis=0)
            point = 2.0 * centre - g.element_centroid[m]
            centres = world.gels[other].element_centroid
            mb = int(np.argmin(((centres - point) ** 2).sum(axis=1)))
            d = centres[mb] - g.element_centroid[m]
            phi = 0.5 * (g.element_phi[m] + world.gels[other].element_phi[mb])
            cond = world.direct_exchange * max(
                (1.0 - phi) * float(g.face_area_vectors[m, f] @ d) / float(d @ d), 0.0)
            q = cond * (b.ut[es[other] + mb] - b.ut[es[gi] + m])
            direct[es[gi] + m] += q
            direct[es[other] + mb] -= q


def near_pairs_reference(boxes, margin):
    """Every gel pair ``a < b`` whose boxes ``(n, 6)`` come within ``margin`` on every axis,
    by comparing all pairs (the numpy form of :func:`chemotaxis.contact.geometry.near_gel_pairs`);
    a box that is not finite meets none."""
    boxes = np.asarray(boxes, dtype=np.float64)
    n = boxes.shape[0]
    finite = np.isfinite(boxes).all(axis=1)
    a, b = np.triu_indices(n, 1)
    lo_a, hi_a, lo_b, hi_b = boxes[a, :3], boxes[a, 3:], boxes[b, :3], boxes[b, 3:]
    near = ~((lo_a > hi_b + margin) | (lo_b > hi_a + margin)).any(axis=1)
    keep = near & finite[a] & finite[b]
    return np.stack([a[keep], b[keep]], axis=1).astype(np.int64)


def _core_pairs(world, y):
    """The repulsive core's node-triangle pairs and wall contacts at stacked positions
    ``y`` (brute force): ``(pairs, walls)``, each pair ``(node, (v0, v1, v2), w, n, s)``,
    each wall ``(node, axis, sign, s)``, in stacked numbering."""
    b, c = world._batch, world.contact
    ns = b.node_start
    pairs, walls = [], []
    for a, slot_a in enumerate(world.slots):
        for gb, slot_b in enumerate(world.slots):
            if a == gb:
                continue
            nodes = slot_a.surface_nodes
            s, d, w = point_triangle_contacts(y[ns[a] + nodes], y[ns[gb]:ns[gb + 1]],
                                              slot_b.triangles)
            best = np.argmin(s, axis=1)
            for i, t in enumerate(best):
                if s[i, t] < c.cutoff:
                    pairs.append((ns[a] + nodes[i], ns[gb] + slot_b.triangles[t], w[i, t],
                                  d[i, t], s[i, t]))
    hi = np.asarray(c.box, dtype=np.float64)
    for g, slot in enumerate(world.slots):
        for n in ns[g] + slot.surface_nodes:
            planes = []
            if c.walls:
                planes += [(0, 1.0, y[n, 0]), (0, -1.0, hi[0] - y[n, 0]),
                           (1, 1.0, y[n, 1]), (1, -1.0, hi[1] - y[n, 1])]
            if c.ceiling:
                planes.append((2, -1.0, hi[2] - y[n, 2]))
            walls += [(n, ax, sign, s) for ax, sign, s in planes if s < c.cutoff]
    return pairs, walls


def core_forces_reference(world, y):
    """The repulsive core's share of the contact forces (gel pairs within the cutoff and
    the walls) at stacked positions ``y``, brute force."""
    k, rc = world.contact.stiffness, world.contact.cutoff
    out = np.zeros_like(y)
    pairs, walls = _core_pairs(world, y)
    for p, vs, w, n, s in pairs:
        f = k * (rc - s) * n
        out[p] += f
        for j in range(3):
            out[vs[j]] -= w[j] * f
    for p, ax, sign, s in walls:
        out[p, ax] += sign * k * (rc - s)
    return out


def implicit_stage_reference(world, r, c, mob, tol=1e-13, rounds=4, iterations=40):
    """``z`` with ``z = r + c D F_core(z)``, ``D = mob``: the algorithm of
    :func:`chemotaxis.batch.move.rkc_move`'s stage solve in numpy, brute force and dense.
    Rounds of Newton's iteration with the pairs of the last brute-force search held (each
    node with its closest triangle, the force a smooth function of the nodes), the
    Gauss-Newton matrix ``I + c D K`` assembled densely on the nodes the pairs touch and
    solved exactly; a round ends when no residual exceeds ``tol``, the search is repeated
    at the result and another round runs when its pairs changed."""
    k, rc = world.contact.stiffness, world.contact.cutoff
    z = r.copy()
    pairs, walls = _core_pairs(world, r)
    for _ in range(rounds):
        held = [(p, vs) for p, vs, _, _, _ in pairs]
        wall_nodes = sorted({p for p, _, _, _ in _core_pairs_walls_all(world, z)} |
                            {p for p, _, _, _ in walls})
        nodes = sorted({p for p, _ in held} | {v for _, vs in held for v in vs} | set(wall_nodes))
        index = {n: i for i, n in enumerate(nodes)}
        others = np.ones(z.shape[0], dtype=bool)
        others[nodes] = False
        z[others] = r[others]
        for _ in range(iterations):
            force = np.zeros((len(nodes), 3))
            jac = np.zeros((3 * len(nodes), 3 * len(nodes)))
            for p, vs in held:
                s, n, w = _one_triangle(z[p], z[vs])
                if not s < rc:
                    continue
                ids = [index[p]] + [index[v] for v in vs]
                coef = np.array([1.0, -w[0], -w[1], -w[2]])
                f = k * (rc - s) * n
                for i, cf in zip(ids, coef):
                    force[i] += cf * f
                    for jj, cg in zip(ids, coef):
                        jac[3 * i:3 * i + 3, 3 * jj:3 * jj + 3] += k * cf * cg * np.outer(n, n)
            hi = np.asarray(world.contact.box, dtype=np.float64)
            for p in wall_nodes:
                for ax, sign, s in _wall_planes(world.contact, z[p], hi):
                    if s < rc:
                        force[index[p], ax] += sign * k * (rc - s)
                        jac[3 * index[p] + ax, 3 * index[p] + ax] += k
            d = mob[nodes].reshape(-1)
            g = (z[nodes] - r[nodes] - c * mob[nodes] * force).reshape(-1)
            if np.abs(g).max() <= tol:
                break
            a = np.eye(d.size) + c * d[:, None] * jac
            z[nodes] += np.linalg.solve(a, -g).reshape(-1, 3)
        new_pairs, walls = _core_pairs(world, z)
        same = [(p, tuple(vs)) for p, vs, _, _, _ in new_pairs] == [
            (p, tuple(vs)) for p, vs in held if _one_triangle(z[p], z[vs])[0] < rc]
        pairs = new_pairs
        if same:
            break
    return z


def _core_pairs_walls_all(world, y):
    """Every (node, wall) within the cutoff plus a skin of the walls: the nodes a wall
    may touch during a stage solve."""
    c = world.contact
    hi = np.asarray(c.box, dtype=np.float64)
    out = []
    for g, slot in enumerate(world.slots):
        for n in world._batch.node_start[g] + slot.surface_nodes:
            out += [(n, ax, sign, s) for ax, sign, s in _wall_planes(c, y[n], hi)
                    if s < c.cutoff + c.skin]
    return out


def _wall_planes(contact, p, hi):
    planes = []
    if contact.walls:
        planes += [(0, 1.0, p[0]), (0, -1.0, hi[0] - p[0]), (1, 1.0, p[1]), (1, -1.0, hi[1] - p[1])]
    if contact.ceiling:
        planes.append((2, -1.0, hi[2] - p[2]))
    return planes


def _one_triangle(p, vertices):
    """Distance, direction away and weights of the closest point of one triangle."""
    s, d, w = point_triangle_contacts(p[None], vertices, np.array([[0, 1, 2]]))
    return s[0, 0], d[0, 0], w[0, 0]
