"""The narrow phase's cell grid: gel A's surface nodes near gel B, B's triangles near them,
and those triangles binned into a uniform grid over the nodes' box.

Both contact searches use it: the full search at every call
(:func:`chemotaxis.contact.kernels.points_against_surface`) and the neighbour list's
build (:func:`chemotaxis.contact.neighbour_list.build_list`).  With ``pad`` the reach of
the search (the cutoff, with the adhesive well's width; for the list, plus twice its skin):

1. :func:`points_near_box` keeps A's nodes inside B's bounding box grown by ``pad``, and
   their own box ``[plo, phi]``;
2. :func:`triangles_near_points` keeps B's triangles whose box grown by ``pad`` meets
   ``[plo, phi]``, and the largest extent ``e`` of their own boxes along any axis;
3. :func:`bin_triangles` lays cubic cells of side ``h = CELL_FACTOR (pad + e)`` over
   ``[plo, phi]`` (grown by 1.5 while the grid has more than ``8 (points + triangles) + 8``
   cells, so that its size stays linear in the search) and lists each kept triangle in
   every cell that its grown box touches, ascending within a cell (compressed rows:
   ``cell_rows[start[c]:start[c + 1]]``, rows into the kept list);
4. :func:`cell_of` gives a node's cell.

A triangle within ``pad`` of a node has a grown box holding the node, and so is listed in
the node's cell: each search then looks only there.  The neighbour list's test
(``tests/test_contact_list.py``) and the contact's (``tests/test_contact.py``) compare the
result with measuring every triangle.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: Cell size of the narrow-phase grid in units of (reach + largest triangle extent).
CELL_FACTOR = 0.5


@njit(cache=True)
def points_near_box(pos_a, points, box_b, pad):
    """A's nodes ``points`` (indices into ``pos_a`` (na, 3)) within B's box ``box_b`` (6,)
    (lo, hi) grown by ``pad``: returns ``(kept, n_kept, plo, phi)``, the first ``n_kept``
    entries of ``kept`` the nodes in the order of ``points``, ``[plo, phi]`` their box."""
    n_pts = points.shape[0]
    kept = np.empty(n_pts, dtype=np.int64)
    n_kept = 0
    plo = np.full(3, np.inf)
    phi = np.full(3, -np.inf)
    for i in range(n_pts):
        n = points[i]
        inside = True
        for ax in range(3):
            x = pos_a[n, ax]
            if not (box_b[ax] - pad <= x <= box_b[3 + ax] + pad):
                inside = False
        if inside:
            kept[n_kept] = n
            n_kept += 1
            for ax in range(3):
                x = pos_a[n, ax]
                if x < plo[ax]:
                    plo[ax] = x
                if x > phi[ax]:
                    phi[ax] = x
    return kept, n_kept, plo, phi


@njit(cache=True)
def triangles_near_points(tri_box_b, pad, plo, phi):
    """B's triangles (their boxes ``tri_box_b`` (nt, 6)) whose box grown by ``pad`` meets
    ``[plo, phi]``: returns ``(kept, n_kept, extent)``, the kept triangles ascending and the
    largest edge of their own boxes."""
    n_tri = tri_box_b.shape[0]
    kept = np.empty(n_tri, dtype=np.int64)
    n_kept = 0
    extent = 0.0
    for t in range(n_tri):
        keep = True
        for ax in range(3):
            if tri_box_b[t, 3 + ax] + pad < plo[ax] or tri_box_b[t, ax] - pad > phi[ax]:
                keep = False
        if keep:
            kept[n_kept] = t
            n_kept += 1
            for ax in range(3):
                extent = max(extent, tri_box_b[t, 3 + ax] - tri_box_b[t, ax])
    return kept, n_kept, extent


@njit(cache=True)
def bin_triangles(tri_box_b, kept, n_kept, pad, plo, phi, extent, n_points):
    """Bin the kept triangles (``kept[:n_kept]``, rows of ``tri_box_b``), each grown by
    ``pad``, into the cells over ``[plo, phi]`` (module docstring, step 3).  ``n_points`` is
    the number of nodes that will be searched.  Returns ``(h, dims, start, cell_rows)``:
    cell side, cells per axis (3,) int64, and the compressed rows, ``cell_rows`` holding
    positions in ``kept`` (ascending within every cell)."""
    h = CELL_FACTOR * (pad + extent)
    if not h > 0.0:
        h = 1.0
    dims = np.empty(3, dtype=np.int64)
    while True:
        total = 1
        for ax in range(3):
            dims[ax] = int((phi[ax] - plo[ax]) / h) + 1
            total *= dims[ax]
        if total <= 8 * (n_points + n_kept) + 8:
            break
        h *= 1.5
    n_cells = dims[0] * dims[1] * dims[2]
    start = np.zeros(n_cells + 1, dtype=np.int64)
    lohi = np.empty((n_kept, 6), dtype=np.int64)
    for r in range(n_kept):
        t = kept[r]
        for ax in range(3):
            lo = int(math.floor((tri_box_b[t, ax] - pad - plo[ax]) / h))
            hi = int(math.floor((tri_box_b[t, 3 + ax] + pad - plo[ax]) / h))
            lohi[r, ax] = max(lo, 0)
            lohi[r, 3 + ax] = min(hi, dims[ax] - 1)
        for i in range(lohi[r, 0], lohi[r, 3] + 1):
            for j in range(lohi[r, 1], lohi[r, 4] + 1):
                for k in range(lohi[r, 2], lohi[r, 5] + 1):
                    start[(i * dims[1] + j) * dims[2] + k + 1] += 1
    for c in range(n_cells):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    cell_rows = np.empty(start[n_cells], dtype=np.int64)
    for r in range(n_kept):
        for i in range(lohi[r, 0], lohi[r, 3] + 1):
            for j in range(lohi[r, 1], lohi[r, 4] + 1):
                for k in range(lohi[r, 2], lohi[r, 5] + 1):
                    c = (i * dims[1] + j) * dims[2] + k
                    cell_rows[fill[c]] = r
                    fill[c] += 1
    return h, dims, start, cell_rows


@njit(cache=True, inline="always")
def cell_of(px, py, pz, plo, h, dims):
    """The cell of a node at ``(px, py, pz)`` inside ``[plo, phi]`` (its index into
    ``start``)."""
    ci = min(int((px - plo[0]) / h), dims[0] - 1)
    cj = min(int((py - plo[1]) / h), dims[1] - 1)
    ck = min(int((pz - plo[2]) / h), dims[2] - 1)
    return (ci * dims[1] + cj) * dims[2] + ck
