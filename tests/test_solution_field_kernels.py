"""The numba kernels of solution_field agree with their numpy references on random input."""

import numba
import numpy as np
import pytest

from solution_field import kernels, reductions
from solution_field import reference as ref
from solution_field.walls import Walls

# Kernel and reference add the same terms in the same order per cell; only the slab-wise
# reductions are summed in a different order, so agreement is to a few ulp.  1e-12
# relative leaves ample margin for that round-off.
RTOL = 1e-12


def _random_case(seed, shape=(9, 7, 6), occupied_fraction=0.3):
    rng = np.random.default_rng(seed)
    u = rng.normal(size=shape) + 0.5
    active = (rng.random(shape) >= occupied_fraction).astype(np.uint8)
    fixed = rng.random(6) < 0.5
    wall_a = np.where(fixed, -1.0, 1.0)
    wall_b = np.where(fixed, 2.0 * rng.normal(size=6), 0.0)
    return u, active, wall_a, wall_b


def _close(a, b):
    scale = max(np.max(np.abs(b)), 1e-300)
    return np.max(np.abs(np.asarray(a) - np.asarray(b))) <= RTOL * scale


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_masked_laplacian_kernel_matches_reference(seed):
    u, active, wall_a, wall_b = _random_case(seed)
    inv_h2 = 1.0 / 0.7 ** 2
    out = np.empty_like(u)
    kernels.masked_laplacian(u, active, inv_h2, wall_a, wall_b, out)
    expected = ref.masked_laplacian_reference(u, active, inv_h2, wall_a, wall_b)
    assert _close(out, expected)
    assert np.all(out[active == 0] == 0.0)


@pytest.mark.parametrize("reaction_code,rate", [(0, 0.0), (1, 1.0), (1, 0.3), (2, 0.37)])
def test_explicit_step_kernel_matches_reference(reaction_code, rate):
    u, active, wall_a, wall_b = _random_case(10 + reaction_code)
    inv_h2, dt = 1.0 / 0.8 ** 2, 0.01
    u_new = np.empty_like(u)
    partial_r = np.empty(u.shape[0])
    r = ref.reaction_rate_reference(u, reaction_code, rate)
    flag = float(np.median(r))
    over = kernels.explicit_step(u, active, inv_h2, dt, wall_a, wall_b, reaction_code, rate,
                                 flag, u_new, partial_r)
    exp_u, exp_r, _ = ref.explicit_step_reference(u, active, inv_h2, dt, wall_a, wall_b,
                                                  reaction_code, rate)
    assert _close(u_new, exp_u)
    assert abs(partial_r.sum() - exp_r) <= RTOL * max(abs(exp_r), np.abs(u).max() ** 2)
    expected_over = int(np.count_nonzero(r[active != 0] <= flag))
    assert over == expected_over
    if reaction_code != 0:  # R = 0 everywhere for code 0: all or none are flagged
        assert 0 < over < active.sum()
    assert np.array_equal(u_new[active == 0], u[active == 0])


@pytest.mark.parametrize("seed", [3, 4])
def test_wall_loss_kernel_matches_reference(seed):
    u, active, wall_a, wall_b = _random_case(seed)
    loss = np.empty(6)
    kernels.wall_loss(u, active, 0.6, 0.02, wall_a, wall_b, loss)
    expected = ref.wall_loss_reference(u, active, 0.6, 0.02, wall_a, wall_b)
    assert _close(loss, expected)
    assert np.all(loss[(wall_a == 1.0) & (wall_b == 0.0)] == 0.0)


@pytest.mark.parametrize("reaction_code,rate", [(0, 0.0), (1, 1.0), (1, 0.3), (2, 1.3)])
def test_exact_reaction_kernel_matches_reference(reaction_code, rate):
    u, active, _, _ = _random_case(20 + reaction_code)
    dt = 0.9  # large enough that some negative cells have 1 + dt u <= 0 (guarded)
    u_new = np.empty_like(u)
    change = np.empty(u.shape[0])
    dmin = np.empty(u.shape[0])
    kernels.react_exact(u, active, dt, reaction_code, rate, u_new, change, dmin)
    exp_u, exp_change, exp_dmin = ref.react_exact_reference(u, active, dt, reaction_code, rate)
    assert _close(u_new, exp_u)
    assert abs(change.sum() - exp_change) <= RTOL * np.abs(exp_u - u).sum()
    assert dmin.min() == exp_dmin


def test_active_sum_and_absmax_kernels_match_reference():
    u, active, _, _ = _random_case(30)
    partial = np.empty(u.shape[0])
    reductions.active_sum(u, active, partial)
    assert abs(partial.sum() - ref.active_sum_reference(u, active)) <= RTOL * np.abs(u).sum()
    reductions.active_absmax(u, active, partial)
    assert partial.max() == ref.active_absmax_reference(u, active)


def test_kernels_accept_the_walls_encoding():
    a, b = Walls.from_mapping({"x-": ("fixed", 0.5), "floor": "no_flux"}).ghost_coefficients()
    assert a.dtype == np.float64 and a.shape == (6,) and a.flags.c_contiguous
    assert a.tolist() == [-1.0, -1.0, -1.0, -1.0, 1.0, 1.0]
    assert b.tolist() == [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]


@pytest.mark.parametrize("shape", [(16, 16, 16), (12, 10, 40)])  # runs; one or two rows
def test_explicit_step_is_independent_of_thread_count(shape):
    u, _, wall_a, wall_b = _random_case(40, shape=shape)
    active = np.ones(shape, dtype=np.uint8)  # mostly full rows, so every path runs
    active[shape[0] // 2, 3, 1] = 0
    results = []
    n_max = numba.config.NUMBA_NUM_THREADS
    for n_threads in sorted({1, n_max}):
        numba.set_num_threads(n_threads)
        u_new = np.empty_like(u)
        pr = np.empty(shape[0])
        over = kernels.explicit_step(u, active, 1.0, 0.1, wall_a, wall_b, 1, 1.0, -0.25,
                                     u_new, pr)
        results.append((u_new, pr.copy(), over))
    numba.set_num_threads(n_max)
    assert 0 < results[0][2] < active.sum()
    for u_new, pr, over in results[1:]:
        assert np.array_equal(u_new, results[0][0]) and np.array_equal(pr, results[0][1])
        assert over == results[0][2]


def test_active_sum_finite_is_active_sum_and_a_finiteness_check_of_every_cell():
    from solution_field.reductions import active_sum, active_sum_finite
    rng = np.random.default_rng(9)
    u = rng.standard_normal((9, 7, 5))
    active = (rng.uniform(size=u.shape) > 0.3).astype(np.uint8)
    ref, out = np.zeros(9), np.zeros(9)
    active_sum(u, active, ref)
    assert active_sum_finite(u, active, out)
    np.testing.assert_array_equal(out, ref)
    # the documented order: cell p = j nz + k of a slab into lane p mod SUM_LANES, in
    # increasing p, then the lanes in order (plain Python floats)
    lanes = reductions.SUM_LANES
    for i in range(9):
        lane = [0.0] * lanes
        for p, (x, a) in enumerate(zip(u[i].ravel(), active[i].ravel())):
            lane[p % lanes] += float(x) if a else 0.0
        total = 0.0
        for q in range(lanes):
            total += lane[q]
        assert out[i] == total
    for bad in (np.nan, np.inf, -np.inf):
        v = u.copy()
        v[3, 2, 1] = bad
        active[3, 2, 1] = 0  # an occupied cell counts too, as in all_finite
        assert not active_sum_finite(v, active, out)


def _full_rows_reference(active):
    """``full[i, j]``: row ``(i, j, :)`` is off the x and y walls and it and its four
    neighbour rows are all solution (the rows that skip the mask)."""
    rows = active.astype(bool).all(axis=2)
    full = np.zeros(rows.shape, dtype=bool)
    full[1:-1, 1:-1] = (rows[1:-1, 1:-1] & rows[:-2, 1:-1] & rows[2:, 1:-1]
                        & rows[1:-1, :-2] & rows[1:-1, 2:])
    return full


def _lane_order_sums(u, active, reaction_code, rate):
    """The per-slab sums of :func:`kernels.explicit_step` in its documented order.

    Per slab ``i``: for each ``k`` lane, ``R(u)`` summed over ``j`` in order (active cells,
    ``0.0`` added for occupied ones), then the lanes summed over ``k`` in order.  With
    ``nz < RUNS_BELOW_NZ`` the cells ``p = j nz + k`` of full rows go instead to lane
    ``p mod LANE`` of a second set, in increasing ``p``, whose sum in lane order is added
    last.  Plain Python floats, so the order is exactly this one.
    """
    r = ref.reaction_rate_reference(u, reaction_code, rate)
    nx, ny, nz = u.shape
    runs = _full_rows_reference(active) & (nz < kernels.RUNS_BELOW_NZ)
    partial_r = np.empty(nx)
    for i in range(nx):
        r_lane = [0.0] * nz
        run_lane = [0.0] * kernels.LANE
        for j in range(ny):
            for k in range(nz):
                x = float(r[i, j, k]) if active[i, j, k] else 0.0
                if runs[i, j]:
                    run_lane[(j * nz + k) % kernels.LANE] += x
                else:
                    r_lane[k] += x
        r_sum = 0.0
        for k in range(nz):
            r_sum += r_lane[k]
        if nz < kernels.RUNS_BELOW_NZ:
            r_runs = 0.0
            for q in range(kernels.LANE):
                r_runs += run_lane[q]
            r_sum += r_runs
        partial_r[i] = r_sum
    return partial_r


@pytest.mark.parametrize("shape", [(7, 8, 37), (6, 5, 3), (5, 9, 16), (5, 6, 70), (6, 12, 9)])
@pytest.mark.parametrize("walls", ["default", "mixed", "general"])
@pytest.mark.parametrize("reaction_code,rate", [(0, 0.0), (1, 1.0), (1, 0.3), (2, 0.37)])
def test_explicit_step_is_the_reference_to_the_last_bit(shape, walls, reaction_code, rate):
    # Grids of solution with three occupied cells, so that rows with a full
    # neighbourhood (the plain-difference path over the whole row, floor and ceiling cells
    # included) sit next to masked rows; nz = 37 and 70 run row by row (one or two rows a
    # loop), nz = 3, 9 and 16 in runs of full rows that cross the lane blocks of 64 cells.
    # Each cell adds the same terms in the same order as the reference, so
    # u_new agrees exactly (array_equal: up to the sign of a zero, as the reference adds
    # 0.0 for an occupied neighbour); the sums are exact in the kernel's lane order.
    rng = np.random.default_rng(sum(shape) + 7 * reaction_code + (walls == "general"))
    u = rng.normal(size=shape) + 0.5
    active = np.ones(shape, dtype=np.uint8)
    active.flat[rng.choice(active.size, 3, replace=False)] = 0
    if walls == "default":  # u = 0 on the sides, no flux through floor and ceiling; and
        # an infinite floor cell, NaN in the reference (0 inf) and in the kernel alike
        wall_a = np.array([-1.0, -1.0, -1.0, -1.0, 1.0, 1.0])
        wall_b = np.zeros(6)
        u[shape[0] // 2, shape[1] // 2, 0] = np.inf
    elif walls == "mixed":  # no-flux, u = 0 and fixed non-zero values, each kind on some face
        wall_a = np.array([-1.0, 1.0, -1.0, -1.0, 1.0, -1.0])
        wall_b = np.array([0.0, 0.0, 1.3, -0.4, 0.0, 2.2])
    else:  # arbitrary ghost coefficients, every face; and a NaN, which is never flagged
        wall_a = rng.normal(size=6)
        wall_b = rng.normal(size=6)
        u[shape[0] // 2, shape[1] // 2, 0] = np.nan
    inv_h2, dt = 1.0 / 0.8 ** 2, 0.01
    u_new = np.empty_like(u)
    partial_r = np.empty(shape[0])
    r = ref.reaction_rate_reference(u, reaction_code, rate)
    flag = float(np.nanmedian(r))  # about half the cells are flagged; a NaN never is
    over = kernels.explicit_step(u, active, inv_h2, dt, wall_a, wall_b, reaction_code, rate,
                                 flag, u_new, partial_r)
    with np.errstate(invalid="ignore"):  # the infinite cell: 0 inf and inf - inf
        exp_u, _, _ = ref.explicit_step_reference(u, active, inv_h2, dt, wall_a, wall_b,
                                                  reaction_code, rate)
    exp_r = _lane_order_sums(u, active, reaction_code, rate)
    assert np.array_equal(u_new, exp_u, equal_nan=True)
    assert np.array_equal(partial_r, exp_r, equal_nan=True)
    with np.errstate(invalid="ignore"):
        assert over == np.count_nonzero((r <= flag) & (active != 0))
