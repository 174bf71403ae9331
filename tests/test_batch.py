"""The batched world step (all gels in one kernel call per part) against the lone-gel
functions and the numpy oracles; pickling, outside changes and thread counts."""

import copy
import pickle

import numpy as np
import pytest

from chemotaxis.batch import batch_handover, gel_amounts
from chemotaxis.contact import Contact
from chemotaxis.reference import handover_reference
from chemotaxis.world import World
from gels import Gel, GelParams, box_mesh
from gels.bz import BZChemistry
from gels.equilibrium import equilibrium_stretch
from solution_field import SolutionGrid

PARAMS = GelParams()
STRETCH = equilibrium_stretch(PARAMS)
BOX = (26.0, 16.0, 9.0)


def test_gel_amounts_add_each_gels_sum():
    rng = np.random.default_rng(4)
    values = rng.uniform(0.5, 2.0, 300)
    start = np.array([0, 10, 10, 300], dtype=np.int64)
    assert gel_amounts(values, start) == pytest.approx(values.sum(), rel=1e-13)


def _gels(light=None):
    """Three gels of different meshes; the first two 0.3 apart (contact, touching faces)."""
    out = []
    for i, (shape, x, y) in enumerate((((5, 5, 5), 8.0, 8.0), ((4, 5, 3), 8.0, 8.0),
                                       ((5, 4, 4), 19.5, 8.0))):
        gel = Gel(box_mesh(shape), PARAMS, BZChemistry(noise=0.05, seed=10 + i,
                                                    light=light if i == 2 else None), stretch=STRETCH)
        pos = gel.node_positions
        lo, hi = pos.min(axis=0), pos.max(axis=0)
        offset = [x - (lo[0] if i == 1 else hi[0] if i == 0 else 0.5 * (lo[0] + hi[0])),
                  y - 0.5 * (lo[1] + hi[1]), 0.0]
        gel.node_positions = np.ascontiguousarray(pos + offset)
        gel.update_geometry()
        out.append(gel)
    # gel 0 ends at x = 8 and gel 1 starts at 8.3: their surfaces face each other
    out[1].node_positions[:, 0] += 0.3
    out[1].update_geometry()
    return out


def _world(*, light=None, advection=(True, True, True)):
    gels = _gels(light)
    for g, adv in zip(gels, advection):
        g.chemistry.advection = adv
    return World(gels, SolutionGrid((26, 16, 9), 1.0), Contact(box=BOX), dt=0.02)


def _state(world):
    out = {"u": world.grid.u.copy(), "labels": world.labels.copy(),
           **{f"budget_{k}": np.array(v) for k, v in world.budget.items()}}
    for i, g in enumerate(world.gels):
        chem = g.chemistry
        out.update({f"pos{i}": g.node_positions.copy(), f"vel{i}": g.node_velocity.copy(),
                    f"U{i}": chem.U.copy(), f"W{i}": chem.W.copy(),
                    f"phi{i}": g.element_phi.copy(), f"vol{i}": g.element_volume.copy(),
                    f"inflow{i}": np.array(chem.last_surface_inflow),
                    f"change{i}": np.array(chem.last_reaction_change),
                    f"fallback{i}": np.array(chem.fallback_elements)})
    return out


def _assert_bitwise(a, b):
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


def test_batch_chemistry_is_each_gels_own_chemistry_step():
    """One lit gel and one without advection: the batch's transport and reaction give what
    each gel's lone-gel :meth:`BZChemistry.step` gives from the same exchange."""
    from gels.light import UniformLight
    world = _world(light=UniformLight(1e-4), advection=(True, False, True))
    for _ in range(40):
        world.step()
    world.exchange()  # this step's fluxes and direct sources, as the step would compute them
    lone = [copy.deepcopy(g) for g in world.gels]  # own arrays, no views into the stacks
    change = world._batch.chemistry(world.dt, world.time)
    total = 0.0
    for g, own in zip(world.gels, lone):
        own.chemistry.step(own, world.dt, world.time)
        total += own.chemistry.last_reaction_change
        np.testing.assert_allclose(g.chemistry.U, own.chemistry.U, rtol=1e-12, atol=0)
        np.testing.assert_allclose(g.chemistry.W, own.chemistry.W, rtol=1e-12, atol=0)
        assert g.chemistry.last_surface_inflow == pytest.approx(
            own.chemistry.last_surface_inflow, rel=1e-12, abs=1e-300)
    assert change == pytest.approx(total, rel=1e-9)
    assert world.gels[2].chemistry.light is not None and not world.gels[1].chemistry.advection


def test_batch_handover_is_the_numpy_hand_over():
    world = _world()
    for _ in range(30):
        world.step()
    rng = np.random.default_rng(3)
    shape, h = world.grid.shape, world.grid.h
    n_cells = int(np.prod(shape))
    u = rng.uniform(0.0, 0.1, n_cells)
    b = world._batch
    es = b.element_start
    new, old, new_start, old_start = [], [], [0], [0]
    for g in world.gels:  # cells near each gel: some covered, some uncovered
        cells = rng.choice(n_cells, 12, replace=False)
        new.append(cells[:7])
        old.append(cells[7:])
        new_start.append(new_start[-1] + 7)
        old_start.append(old_start[-1] + 5)
    new, old = np.concatenate(new).astype(np.int64), np.concatenate(old).astype(np.int64)
    covered, uncovered = rng.random(new.size) < 0.6, rng.random(old.size) < 0.8
    u_ref, U_ref = u.copy(), b.U.copy()
    batch_handover(es, b.U, b.element_volume, b.element_phi, b.element_centroid, new,
                   np.array(new_start), covered, old, np.array(old_start), uncovered, u, h,
                   shape[1], shape[2], h ** 3)
    for gi in range(len(world.gels)):
        e0, e1 = es[gi], es[gi + 1]
        sl = slice(new_start[gi], new_start[gi + 1])
        so = slice(old_start[gi], old_start[gi + 1])
        handover_reference(U_ref[e0:e1], b.element_volume[e0:e1], b.element_phi[e0:e1],
                           b.element_centroid[e0:e1], new[sl][covered[sl]],
                           old[so][uncovered[so]], u_ref, h, shape)
    np.testing.assert_allclose(b.U, U_ref, rtol=1e-12, atol=0)
    np.testing.assert_allclose(u, u_ref, rtol=1e-12, atol=0)


def test_a_world_refuses_gels_the_batch_cannot_step():
    from gels.chemistry import PassiveChemistry
    from gel_errors import ParameterError
    gels = _gels()
    gels[1] = Gel(box_mesh((4, 4, 4)), PARAMS, PassiveChemistry(), stretch=STRETCH)
    with pytest.raises(ParameterError, match="SingleGelStepper"):
        World(gels, SolutionGrid((26, 16, 9), 1.0), Contact(box=BOX), dt=0.02)
    with pytest.raises(ParameterError, match="grid"):
        World(_gels(), None, Contact(box=BOX), dt=0.02)


def test_batched_world_picks_up_replaced_arrays_and_parameters():
    """Arrays and parameter sets replaced from outside (then invalidate_state) are taken
    over into the stacks, as if written in place."""
    worlds = [_world(), _world()]
    for step in range(60):
        for i, w in enumerate(worlds):
            w.step()
            if step == 20:
                g = w.gels[2]
                g.params = g.params.replace(chi0=g.params.chi0 + 0.02)
                if i == 0:  # new arrays
                    g.node_positions = np.ascontiguousarray(g.node_positions + [0.05, 0.0, 0.0])
                    g.chemistry.W = g.chemistry.W * 1.01
                else:  # the same values in place
                    g.node_positions += [0.05, 0.0, 0.0]
                    g.chemistry.W *= 1.01
                w.invalidate_state()
    _assert_bitwise(_state(worlds[0]), _state(worlds[1]))
    b = worlds[0]._batch
    assert all(g.node_positions.base is b.node_positions for g in worlds[0].gels)
    assert all(g.chemistry.W.base is b.W for g in worlds[0].gels)


def test_pickled_batched_world_continues_bitwise():
    world = _world()
    for _ in range(30):
        world.step()
    copy = pickle.loads(pickle.dumps(world))
    assert copy._batch is not None and copy._batch is not world._batch
    assert all(g.node_positions.base is copy._batch.node_positions for g in copy.gels)
    for _ in range(40):
        world.step()
        copy.step()
    _assert_bitwise(_state(world), _state(copy))


def test_a_non_finite_grid_stops_the_next_step_whether_assigned_or_written_in_place():
    from gel_errors import StabilityError
    for how in ("assigned", "in_place"):
        world = _world()
        for _ in range(3):
            world.step()
        u = world.grid.u.copy()
        u[1, 1, 1] = np.nan
        if how == "assigned":
            world.grid.u = u
        else:
            world.grid.u[...] = u
            world.invalidate_state()
        with pytest.raises(StabilityError, match="non_finite"):
            world.step()


def test_batched_world_is_bitwise_the_same_on_one_and_on_all_threads(monkeypatch):
    import numba
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    one, most = _world(), _world()
    monkeypatch.setattr(most, "_largest_gel", lambda: 10**9)  # gels' kernels on all threads
    for _ in range(60):
        one.step()
        most.step()
    _assert_bitwise(_state(one), _state(most))
    # run() with the thread chooser (it probes both counts) against one thread throughout
    fixed = _world()
    fixed.adaptive_threads = False
    adaptive = _world()
    fixed.run(1.6)
    adaptive.run(1.6)
    _assert_bitwise(_state(fixed), _state(adaptive))


def test_thread_chooser_takes_the_faster_count_and_probes_less_while_one_thread_wins():
    from chemotaxis.batch.threads import ThreadChooser

    def drive(chooser, times, steps):
        used = []
        for _ in range(steps):
            n = chooser.threads()
            used.append(n)
            chooser.record(times[n])
        return used

    fast = ThreadChooser(2, probe=4, period=40, window=5)
    used = drive(fast, {1: 1.0, 2: 0.5}, 40)
    assert used[:4] == [1] * 4 and used[4:8] == [2] * 4 and set(used[8:]) == {2}
    slow = ThreadChooser(2, probe=4, period=40, max_period=160, window=5)
    used = drive(slow, {1: 1.0, 2: 2.0}, 40 + 80 + 160 + 160)
    assert used.count(2) == 4 * 4  # one probe per period, periods 40, 80, 160, 160
    assert slow.period == 160
    # a machine that becomes busy: the next window on two threads switches to one
    turning = ThreadChooser(2, probe=4, period=400, window=5)
    drive(turning, {1: 1.0, 2: 0.5}, 20)
    assert turning.choice == 2
    drive(turning, {1: 1.0, 2: 3.0}, 5)
    assert turning.threads() == 1
    single = ThreadChooser(1)
    assert drive(single, {1: 1.0}, 10) == [1] * 10


def test_batched_power_iteration_gives_each_gels_mechanical_rate():
    from gels.checks import mechanical_rate
    world = _world()
    for _ in range(20):
        world.step()
    before = _state(world)
    per_gel = [mechanical_rate(s.gel, s.extra_force) for s in world.slots]
    after_per_gel = _state(world)
    batched = world._batch.mechanical_rates(True)
    np.testing.assert_allclose(batched, per_gel, rtol=1e-12)
    assert all(r > 0.0 for r in batched)
    # both leave the current state computed
    for key, value in _state(world).items():
        np.testing.assert_allclose(value, after_per_gel[key], rtol=1e-12, atol=1e-300,
                                   err_msg=key)
    _assert_bitwise(after_per_gel, before)


def test_direct_exchange_kernel_is_the_numpy_loop_and_conserves():
    """Two gels whose faces touch (0.3 apart): after an exchange, the compiled direct
    exchange adds what the numpy loop adds, to round-off; some faces exchange; the amounts
    moved sum to zero."""
    from chemotaxis.batch.exchange import batch_direct_exchange
    from chemotaxis.reference import direct_exchange_reference
    world = _world()
    world.run(0.2)
    b = world._batch
    rng = np.random.default_rng(5)
    b.ut[:] = rng.uniform(0.0, 0.2, b.ut.shape)  # unequal concentrations on both sides
    got = np.zeros_like(b.direct)
    batch_direct_exchange(b.face_start, b.element_start, b.surface_faces, b.status,
                          b.probe_cell, world.labels, b.node_positions, b.element_nodes,
                          b.element_centroid, b.element_phi, b.face_area_vectors, b.ut, got)
    expect = np.zeros_like(b.direct)
    direct_exchange_reference(world, expect)
    assert np.count_nonzero(expect) >= 4
    scale = np.abs(expect).max()
    assert np.abs(got - expect).max() <= 1e-12 * scale
    assert abs(got.sum()) <= 1e-13 * np.abs(got).sum()
