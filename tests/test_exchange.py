"""Exchange of u between gels and the solution: conservation, uniform states, emission."""

import numpy as np
import pytest

from chemotaxis.occupancy import cells_inside_surface
from chemotaxis.reference import winding_number_reference
from chemotaxis.world import World
from gels import Gel, GelParams, box_mesh
from gels.bz import BZChemistry
from gels.bz_params import BZParams
from gels.equilibrium import equilibrium_stretch
from gels.mesh import surface_triangles
from solution_field import SolutionGrid, Walls
from tests.conftest import distorted_positions

STRETCH = equilibrium_stretch(GelParams())


def _world(walls, reaction=True, stretch=STRETCH, shape=(5, 5, 5), grid_shape=(20, 20, 10),
           origin=(7.0, 7.0, 0.0), grid_reaction=None, params=None, **chem):
    chemistry = BZChemistry(params or BZParams(), seed=3, reaction=reaction, **chem)
    gel = Gel(box_mesh(shape), GelParams(), chemistry, stretch=stretch, origin=origin)
    grid = SolutionGrid(grid_shape, 1.0, walls=walls,
                        reaction=grid_reaction or ("disproportionation" if reaction else "none"))
    return World([gel], grid, dt=0.05), gel, grid


def test_occupancy_matches_winding_number_on_a_distorted_turned_gel():
    mesh = box_mesh((6, 5, 4))
    tri = surface_triangles(mesh)
    pos = distorted_positions(mesh, 0.2, seed=5) * 1.27
    angle = 0.4
    rot = np.array([[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]])
    pos = np.ascontiguousarray((pos - pos.mean(axis=0)) @ rot.T + np.array([8.0, 8.0, 3.0]))
    h, shape = 0.7, (25, 25, 12)
    inside = np.sort(cells_inside_surface(pos, tri, h, *shape))
    grid = np.stack(np.meshgrid(*[(np.arange(n) + 0.5) * h for n in shape], indexing="ij"), -1)
    winding = winding_number_reference(grid.reshape(-1, 3), pos, tri)
    np.testing.assert_array_equal(inside, np.flatnonzero(winding > 0.5))
    assert inside.size > 100
    # a bounding box would over-mask the turned gel
    lo, hi = pos.min(axis=0), pos.max(axis=0)
    in_box = np.all((grid.reshape(-1, 3) > lo) & (grid.reshape(-1, 3) < hi), axis=1).sum()
    assert in_box > 1.2 * inside.size


@pytest.mark.parametrize("node", [0, 5, 30])
def test_a_gel_with_a_nan_node_covers_no_cell(node):
    # as numpy's min and max: a NaN coordinate makes the box NaN, and the next check stops
    # the run; the one-pass extent must not skip it
    mesh = box_mesh((4, 4, 4))
    pos = mesh.reference_positions.astype(float) + np.array([3.0, 3.0, 0.5])
    tri = surface_triangles(mesh)
    assert cells_inside_surface(pos, tri, 1.0, 12, 12, 8).size > 0
    pos[node, 0] = np.nan
    assert cells_inside_surface(pos, tri, 1.0, 12, 12, 8).size == 0


def test_occupancy_of_a_stack_of_six_surfaces_matches_winding_number():
    # twelve crossings per column: more than the first crossing buffer holds (8)
    mesh = box_mesh((4, 4, 2))
    tri1 = surface_triangles(mesh)
    parts, tris = [], []
    for layer in range(6):
        pos = distorted_positions(mesh, 0.1, seed=layer) * [1.3, 1.3, 0.6]
        tris.append(tri1 + layer * mesh.n_nodes)
        parts.append(pos + [2.0, 2.0, 0.2 + 1.3 * layer])
    pos, tri = np.ascontiguousarray(np.concatenate(parts)), np.concatenate(tris)
    h, shape = 0.25, (28, 28, 40)
    inside = np.sort(cells_inside_surface(pos, tri, h, *shape))
    grid = np.stack(np.meshgrid(*[(np.arange(n) + 0.5) * h for n in shape], indexing="ij"), -1)
    winding = winding_number_reference(grid.reshape(-1, 3), pos, tri)
    np.testing.assert_array_equal(inside, np.flatnonzero(winding > 0.5))
    assert inside.size > 1000


@pytest.mark.slow
def test_total_u_is_conserved_over_ten_thousand_steps_while_gel_swells_shrinks_and_moves():
    world, gel, grid = _world(Walls.all_no_flux(), reaction=False, stretch=1.0,
                              shape=(4, 4, 4), grid_shape=(18, 16, 8), origin=(4.0, 5.0, 0.0))
    total0 = world.amount_in_gels() + world.amount_in_solution()
    worst = 0.0
    vol = []
    for step in range(10_000):
        world.step()
        if step == 3000:  # now shrink: make the gel collapse by raising chi
            gel.params = gel.params.replace(chi0=0.55)
        # drift the gel across cells (a rigid push the world does not know about)
        gel.node_positions[:, 0] += 8e-4
        if step % 50 == 0:
            total = world.amount_in_gels() + world.amount_in_solution()
            worst = max(worst, abs(total / total0 - 1))
            vol.append(gel.volume)
    total = world.amount_in_gels() + world.amount_in_solution()
    worst = max(worst, abs(total / total0 - 1))
    assert max(vol) > 2.0 * 27 and min(vol[-20:]) < 0.8 * max(vol)  # swelled, then shrank
    assert gel.centroid[0] > 4.0 + 6.0  # moved across several cells
    assert worst < 1e-12  # round-off accumulated over 1e4 steps
    assert world.budget["max_step_residual"] < 1e-14


def test_budget_closes_every_step_with_absorbing_walls_and_reaction():
    world, gel, grid = _world(None, reaction=True, grid_shape=(18, 18, 9), origin=(6.0, 6.0, 0.0))
    residuals = []
    for _ in range(400):
        world.step()
        residuals.append(world.budget["max_step_residual"])
    b = world.budget
    assert b["wall_loss"] > 0 and b["reaction_solution"] < 0  # walls absorb, -u^2 consumes
    assert max(residuals) < 1e-13  # round-off of one step's sums


def test_uniform_u_in_gel_and_solution_stays_uniform():
    c = 0.05
    params = BZParams(chi_star=0.0)  # no catalyst swelling: the gel stays at rest
    world, gel, grid = _world(Walls.all_no_flux(), reaction=False, params=params,
                              u0=c, v0=0.0, noise=0.0)
    chem = gel.chemistry
    chem.U[:] = c * (1 - gel.element_phi) * gel.element_volume  # ut = c
    grid.u = np.where(grid.occupied, 0.0, c)
    for _ in range(200):
        world.step()
    ut = chem.U / (gel.element_volume * (1 - gel.element_phi))
    np.testing.assert_allclose(ut, c, rtol=1e-10)  # gel at rest: only round-off moves it
    np.testing.assert_allclose(grid.u[~grid.occupied], c, rtol=1e-10)


def test_lone_gel_emits_u_that_raises_the_solution_around_it():
    world, gel, grid = _world(None, grid_shape=(24, 24, 10), origin=(9.0, 9.0, 0.0))
    world.run(60.0)
    assert world.amount_in_solution() > 0
    centre = gel.centroid
    xc, yc, zc = grid.cell_centres()
    dist = np.hypot(*np.meshgrid(xc - centre[0], yc - centre[1], indexing="ij"))
    floor = np.where(grid.occupied[:, :, 0], np.nan, grid.u[:, :, 0])
    near = np.nanmean(floor[(dist > 4) & (dist < 6)])
    far = np.nanmean(floor[dist > 10])
    assert near > 3 * far > 0  # u spreads from the gel and falls towards the u = 0 walls


@pytest.mark.slow
def test_higher_bath_activator_makes_the_0d_oscillator_faster():
    """The chemotaxis mechanism: with the exchange rate of a mm-size gel (k = 0.05),
    the period falls steadily as the bath u rises (measured 45.4, 38.1, 35.6, 32.0, 29.3)."""
    from studies.science.bath_frequency import zero_d_period
    periods = [zero_d_period(ub, 0.0685, 0.05, t_end=800.0) for ub in (0.0, 0.01, 0.02, 0.05, 0.1)]
    assert np.all(np.isfinite(periods))
    assert np.all(np.diff(periods) < -0.5)  # strictly faster, by more than the 1e-9 Radau error


def test_nearest_element_kernel_matches_a_kd_tree():
    from scipy.spatial import cKDTree
    from chemotaxis.occupancy import nearest_points
    rng = np.random.default_rng(4)
    centres, points = rng.uniform(0, 10, (300, 3)), rng.uniform(0, 10, (50, 3))
    np.testing.assert_array_equal(nearest_points(centres, points), cKDTree(centres).query(points)[1])


def test_batch_exchange_equals_the_separate_kernels_and_counts_faces_into_other_gels():
    from chemotaxis.contact import Contact
    from chemotaxis.exchange import STATUS_BLOCKED, probe_stencils, solution_fluxes
    from gels.transport import solvent_concentration
    box = (24.0, 14.0, 9.0)
    gels_ = []
    for x in (9.3, 14.7):  # two 4^3-element gels 0.34 apart: faces see the other gel
        gel = Gel(box_mesh((5, 5, 5)), GelParams(), BZChemistry(seed=int(x)), stretch=STRETCH)
        pos = gel.node_positions
        centre = 0.5 * (pos.min(axis=0) + pos.max(axis=0))
        gel.node_positions = np.ascontiguousarray(pos - [centre[0] - x, centre[1] - 7.0, 0.0])
        gel.update_geometry()
        gels_.append(gel)
    world = World(gels_, SolutionGrid((24, 14, 9), 1.0), Contact(box=box), dt=0.02)
    for _ in range(20):
        world.step()
    grid = world.grid
    u_flat = grid.u.reshape(-1).copy()
    refs = []
    for g in world.gels:
        ns = g.mesh.surface_faces.shape[0]
        ref = dict(ut=np.empty(g.mesh.n_elements), cells=np.empty((ns, 8), np.int64),
                   weights=np.empty((ns, 8)), conductance=np.empty(ns), rate=np.empty(ns),
                   probe=np.empty(ns, np.int64), status=np.empty(ns, np.int64), flux=np.empty(ns))
        solvent_concentration(g.chemistry.U, g.element_volume, g.element_phi, ref["ut"])
        probe_stencils(g.node_positions, g.mesh.element_nodes, g.element_centroid, g.element_phi,
                       g.face_area_vectors, g.node_velocity, g.mesh.surface_faces, world.labels,
                       grid.h, *grid.shape, ref["cells"], ref["weights"], ref["conductance"],
                       ref["rate"], ref["probe"], ref["status"])
        solution_fluxes(u_flat, ref["cells"], ref["weights"], ref["status"], ref["conductance"],
                        ref["rate"], ref["ut"], g.mesh.surface_faces, True, ref["flux"])
        refs.append(ref)
    n = world._batch.exchange(world.labels, grid.h, grid.shape, u_flat.copy(), world.dt, 1.0)
    n_into_other = 0
    for gi, (s, ref) in enumerate(zip(world.slots, refs)):
        got = dict(ut=s.ut, cells=s.cells, weights=s.weights, conductance=s.conductance,
                   rate=s.solvent_rate, probe=s.probe_cell, status=s.status,
                   flux=s.gel.chemistry.surface.flux)
        for key in ref:
            np.testing.assert_allclose(got[key], ref[key], rtol=1e-12, atol=0, err_msg=key)
        assert not s.direct.any()
        blocked = (ref["status"] == STATUS_BLOCKED) & (ref["probe"] >= 0)
        owners = world.labels[ref["probe"][blocked]]
        n_into_other += int(((owners >= 0) & (owners != gi)).sum())
    assert n == n_into_other > 0  # the gels are close enough for direct exchange
