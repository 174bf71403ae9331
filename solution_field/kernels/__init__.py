"""Numba kernels of the solution grid: the stencil, its fast explicit step, the exact
reaction and the occupancy mask (the sums over cells are in :mod:`solution_field.reductions`).

Equation (docs/model.md, "Solution"): ``du_s/dt = lap(u_s) + R(u_s)`` with ``D = 1`` on a
cell-centred grid of spacing ``h``.  The discrete Laplacian of an active cell ``c`` is::

    lap_c = (1/h^2) sum_{n in 6 neighbours} d_n,
    d_n = u_n - u_c              if n is an active cell,
    d_n = 0                      if n is an occupied cell (no flux from the grid's side),
    d_n = (a_f - 1) u_c + b_f    if n is the ghost beyond wall face f
                                 (u_ghost = a_f u_c + b_f, see :mod:`solution_field.walls`),

summed in the fixed order x-, x+, y-, y+, z-, z+.  Occupied cells have ``lap = 0`` and do
not react: their values are left untouched.

Array conventions: ``u`` float64 C-contiguous ``(nx, ny, nz)``; ``active`` uint8 of the
same shape (1 = solution cell, 0 = occupied by a gel); ``wall_a``, ``wall_b`` float64
``(6,)`` in the face order of :data:`solution_field.walls.FACES`; reaction code 0 none,
1 disproportionation ``-rate u^2``, 2 linear decay ``-rate u``.

Parallel loops run over ``i`` (x slabs, or fixed chunks of them); every iteration writes
only its own cells and its own entries of the ``partial_*`` arrays of length ``nx`` (no
scatter-add), and the caller reduces those in a fixed order, so results do not depend on
the thread count.  No ``fastmath``.  The plain numpy twins are in
:mod:`solution_field.reference`.

Modules: :mod:`~solution_field.kernels.stencil` (the stencil as written above, the masked
Laplacian and the loss through the walls), :mod:`~solution_field.kernels.explicit` (the
explicit step, the hot path, slab by slab) with its row loops in
:mod:`~solution_field.kernels.rows`, :mod:`~solution_field.kernels.exact_reaction` (the
split reaction of the spectral method) and :mod:`~solution_field.kernels.mask` (marking
cells occupied or free).
"""

from solution_field.kernels.stencil import masked_laplacian, wall_loss
from solution_field.kernels.rows import LANE
from solution_field.kernels.explicit import RUNS_BELOW_NZ, SLABS_PER_CHUNK, explicit_step
from solution_field.kernels.exact_reaction import react_exact
from solution_field.kernels.mask import mark_cells

__all__ = ["masked_laplacian", "wall_loss", "explicit_step", "RUNS_BELOW_NZ", "LANE",
           "SLABS_PER_CHUNK", "react_exact", "mark_cells"]
