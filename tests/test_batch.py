"""The batched world step (all gels in one kernel call per part) is bitwise the per-gel one."""

import pickle

import numpy as np

import chemotaxis.world as world_module
from chemotaxis.batch import gel_amounts, numpy_sum
from chemotaxis.contact import Contact
from chemotaxis.world import World
from gels import Gel, GelParams, box_mesh
from gels.bz import BZChemistry
from gels.equilibrium import equilibrium_stretch
from solution_field import SolutionGrid

PARAMS = GelParams()
STRETCH = equilibrium_stretch(PARAMS)
BOX = (26.0, 16.0, 9.0)


def test_numpy_sum_is_numpys_pairwise_sum_bitwise():
    rng = np.random.default_rng(4)
    for n in list(range(0, 700)) + [1023, 1024, 1025, 5000, 8192, 8193, 40_001]:
        values = rng.standard_normal(n) * 10.0 ** rng.uniform(-6, 6, n)
        assert numpy_sum(values, 0, n) == values.sum(), n
    values = rng.standard_normal(300)
    assert numpy_sum(values, 17, 250) == values[17:250].sum()
    start = np.array([0, 10, 10, 300], dtype=np.int64)
    assert gel_amounts(values, start) == sum(values[a:b].sum() for a, b in
                                             zip(start[:-1], start[1:]))


def _gels():
    """Three gels of different meshes; the first two 0.3 apart (contact, touching faces)."""
    out = []
    for i, (shape, x, y) in enumerate((((5, 5, 5), 8.0, 8.0), ((4, 5, 3), 8.0, 8.0),
                                       ((5, 4, 4), 19.5, 8.0))):
        gel = Gel(box_mesh(shape), PARAMS, BZChemistry(noise=0.05, seed=10 + i), stretch=STRETCH)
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


def _world(batched, monkeypatch):
    with monkeypatch.context() as m:
        if not batched:
            m.setattr(world_module, "batchable", lambda gels: False)
        world = World(_gels(), SolutionGrid((26, 16, 9), 1.0), Contact(box=BOX), dt=0.02)
    assert (world._batch is not None) == batched
    return world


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


def test_batched_world_of_different_meshes_steps_bitwise_as_the_per_gel_world(monkeypatch):
    batched, per_gel = _world(True, monkeypatch), _world(False, monkeypatch)
    handovers = []
    python_handover = per_gel._handover
    monkeypatch.setattr(per_gel, "_handover", lambda *args: (handovers.append(args[0]),
                                                             python_handover(*args)))
    for _ in range(150):
        batched.step()
        per_gel.step()
    _assert_bitwise(_state(batched), _state(per_gel))
    assert len(set(handovers)) == 3  # every gel covered or uncovered cells (the numpy form)
    # the gels' arrays are views into the stacks and stayed so
    b = batched._batch
    assert all(g.node_positions.base is b.node_positions for g in batched.gels)
    assert all(g.chemistry.U.base is b.U for g in batched.gels)
    assert batched.contact.last_gel_pairs > 0 or batched.work["contact_items"] > 0


def test_batched_world_picks_up_replaced_arrays_and_parameters(monkeypatch):
    worlds = [_world(True, monkeypatch), _world(False, monkeypatch)]
    for step in range(60):
        for w in worlds:
            w.step()
            if step == 20:  # a new parameter set and new arrays, without invalidate_state
                g = w.gels[2]
                g.params = g.params.replace(chi0=g.params.chi0 + 0.02)
                g.node_positions = np.ascontiguousarray(g.node_positions + [0.05, 0.0, 0.0])
                g.chemistry.W = g.chemistry.W * 1.01
    _assert_bitwise(_state(worlds[0]), _state(worlds[1]))


def test_pickled_batched_world_continues_bitwise(monkeypatch):
    world = _world(True, monkeypatch)
    for _ in range(30):
        world.step()
    copy = pickle.loads(pickle.dumps(world))
    assert copy._batch is not None and copy._batch is not world._batch
    assert all(g.node_positions.base is copy._batch.node_positions for g in copy.gels)
    for _ in range(40):
        world.step()
        copy.step()
    _assert_bitwise(_state(world), _state(copy))


def test_a_non_finite_grid_stops_the_next_step_whether_assigned_or_written_in_place(monkeypatch):
    import pytest
    from gels.errors import StabilityError
    for how in ("assigned", "in_place"):
        world = _world(True, monkeypatch)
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
    one, most = _world(True, monkeypatch), _world(True, monkeypatch)
    monkeypatch.setattr(most, "_largest_gel", lambda: 10**9)  # gels' kernels on all threads
    for _ in range(60):
        one.step()
        most.step()
    _assert_bitwise(_state(one), _state(most))
    # run() with the thread chooser (it probes both counts) against one thread throughout
    fixed = _world(True, monkeypatch)
    fixed.adaptive_threads = False
    adaptive = _world(True, monkeypatch)
    fixed.run(1.6)
    adaptive.run(1.6)
    _assert_bitwise(_state(fixed), _state(adaptive))


def test_thread_chooser_takes_the_faster_count_and_probes_less_while_one_thread_wins():
    from gels.threads import ThreadChooser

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


def test_batched_power_iteration_gives_each_gels_mechanical_rate_bitwise(monkeypatch):
    from gels.checks import mechanical_rate
    world = _world(True, monkeypatch)
    for _ in range(20):
        world.step()
    before = _state(world)
    per_gel = [mechanical_rate(s.gel, s.extra_force) for s in world.slots]
    after_per_gel = _state(world)
    batched = world._batch.mechanical_rates(True)
    assert batched == per_gel
    assert all(r > 0.0 for r in batched)
    _assert_bitwise(_state(world), after_per_gel)  # both leave the current state computed
    _assert_bitwise(after_per_gel, before)


def test_stacked_contact_forces_are_the_per_gel_forces_bitwise(monkeypatch):
    world = _world(True, monkeypatch)
    for _ in range(10):
        world.step()
    b, c = world._batch, world.contact
    # press gel 1 against gel 0 and gel 2 against the wall x = 26
    world.gels[1].node_positions[:, 0] -= 0.25
    gap = BOX[0] - world.gels[2].node_positions[:, 0].max()
    world.gels[2].node_positions[:, 0] += gap - 0.05
    lists = [np.zeros_like(g.node_positions) for g in world.gels]
    n_list = c.forces([g.node_positions for g in world.gels], [s.triangles for s in world.slots],
                      [s.surface_nodes for s in world.slots], lists)
    attrs = (c.last_gel_pairs, c.last_close_work, c.last_wall_contacts, c.last_energy)
    n_stacked = c.forces_stacked(b.node_positions, b.node_start, b.triangles, b.triangle_start,
                                 b.surface_nodes, b.surface_node_start, b.extra_force)
    assert n_stacked == n_list and attrs == (c.last_gel_pairs, c.last_close_work,
                                             c.last_wall_contacts, c.last_energy)
    assert c.last_gel_pairs > 0 and c.last_wall_contacts > 0
    np.testing.assert_array_equal(b.extra_force, np.concatenate(lists))
