"""Runs from scenes and the command line: determinism, errors, atomic output."""

import signal
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from experiments.cli import main
from experiments.runs.run import run_scene
from experiments.scenes import list_scenes


def _files(path):
    return sorted(p.name for p in path.iterdir())


def test_every_shipped_scene_loads_and_builds(tmp_path):
    from experiments.scenes import load_scene
    from experiments.scenes.world import build_world, is_world_scene
    from experiments.runs.lone_gel import build_gel
    for name in list_scenes():
        _, scene, _ = load_scene(name)
        if is_world_scene(scene):
            world, _ = build_world(scene, seed=0)
            assert len(world.gels) == len(scene["gels"])
        else:
            build_gel(scene, seed=0)


def test_same_seed_gives_identical_output_and_another_seed_differs(tmp_path):
    over = ["run.t_end=4.0", "run.snapshot_every=2.0"]
    a, pa = run_scene("gel-in-solution", seed=5, overrides=over, out=tmp_path / "a.nc")
    b, pb = run_scene("gel-in-solution", seed=5, overrides=over, out=tmp_path / "b.nc")
    c, pc = run_scene("gel-in-solution", seed=6, overrides=over, out=tmp_path / "c.nc")
    for name in ("mean_u", "mean_v", "centroid", "amount_u_in_solution"):
        np.testing.assert_array_equal(a[name].values, b[name].values)
    assert not np.array_equal(a.mean_u.values, c.mean_u.values)
    snap_a = xr.open_dataset(pa, group="snapshots")
    snap_b = xr.open_dataset(pb, group="snapshots")
    np.testing.assert_array_equal(snap_a.solution_u.values, snap_b.solution_u.values)
    assert a.attrs["seed"] == 5 and "entropy" not in a.attrs["seed_entropy"]


#: the output contract (docs/guide/output.md): what every run with u writes, and its dims
ROOT_LAYOUT = {"centroid": ("time", "gel", "axis"), "orientation": ("time", "gel"),
               "mean_u": ("time", "gel"), "mean_v": ("time", "gel"),
               "mean_phi": ("time", "gel"), "min_phi": ("time", "gel"),
               "max_phi": ("time", "gel"), "volume": ("time", "gel"),
               "min_corner_jacobian": ("time", "gel"),
               "amount_u_in_gels": ("time",), "amount_u_in_solution": ("time",),
               "reaction_u_in_gels": ("time",), "reaction_u_in_solution": ("time",),
               "u_lost_at_walls": ("time",), "budget_residual": ("time",),
               "budget_max_step_residual": ("time",),
               "surface_gap": ("time", "gel", "gel_other")}
SNAPSHOT_LAYOUT = {"node_positions": ("snap_time", "gel", "node", "axis"),
                   "element_u": ("snap_time", "gel", "element"),
                   "element_v": ("snap_time", "gel", "element"),
                   "element_phi": ("snap_time", "gel", "element"),
                   "element_nodes": ("gel", "element", "corner"),
                   "element_centroid_lattice": ("gel", "element", "axis")}
ATTRIBUTES = ("Conventions", "title", "source", "history", "scene", "scene_toml",
              "scene_overrides", "seed", "seed_entropy", "seed_spawn_key", "chemistry",
              "integrator", "dt", "steps", "wall_time_s", "stop_reason", "dt_limits",
              "binding_limit", "max_mechanics_substeps", "n_gels", "n_elements",
              "fallback_elements", "numba_version", "time_scale_s", "length_scale_m")


@pytest.mark.parametrize("scene", ["gel-in-solution", "gel-in-bath"])
def test_world_output_has_the_documented_layout(tmp_path, scene):
    """One writer, one schema: a world and a lone BZ gel write the same variables."""
    ds, path = run_scene(scene, overrides=["run.t_end=2.0", "run.snapshot_every=1.0",
                                           "run.record_every=0.5"], out=tmp_path / "w.nc")
    back = xr.open_dataset(path)
    for var, dims in ROOT_LAYOUT.items():
        assert back[var].dims == dims, var
    assert back.sizes["time"] == 5 and back.sizes["gel"] == back.attrs["n_gels"]
    snaps = xr.open_dataset(path, group="snapshots")
    for var, dims in SNAPSHOT_LAYOUT.items():
        assert snaps[var].dims == dims, var
    assert snaps.sizes["snap_time"] == 3
    for attr in ATTRIBUTES:
        assert attr in back.attrs, attr
    assert abs(back.budget_max_step_residual.values[-1]) < 1e-13
    # the smallest corner Jacobian at the last record is the final nodes' (the last snapshot)
    from gels.reference import min_corner_jacobian
    nodes = snaps.node_positions.values[-1].astype(float)
    corners = snaps.element_nodes.values
    for g in range(back.sizes["gel"]):
        expected = min_corner_jacobian(nodes[g], corners[g]).min()
        assert back.min_corner_jacobian.values[-1, g] == pytest.approx(expected, rel=1e-5)
    assert back.min_corner_jacobian.attrs["units_model"] == "L0^3"
    world = scene == "gel-in-solution"
    assert ("snapshot_u_floor" in back) == ("solution_u" in snaps) == ("grid_shape" in back.attrs) \
        == world
    if world:
        assert back["snapshot_u_floor"].dims == ("snap_time", "x", "y")
    else:  # a lone gel's budget: no solution; what the bath takes is the loss at the walls
        assert (back.amount_u_in_solution.values == 0).all()
        change = back.amount_u_in_gels.values - back.amount_u_in_gels.values[0]
        assert back.u_lost_at_walls.values[-1] > 0  # the gel loses u to its bath
        np.testing.assert_allclose(change, back.reaction_u_in_gels - back.u_lost_at_walls,
                                   rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("argv,fragment", [
    (["run", "nosuch"], "scene"),
    (["run", "--set", "gel.shape=[1,6,6]"], "shape"),
    (["run", "--set", "chemistry.integrator=magic"], "integrator"),
    (["run", "gel-in-solution", "--set", "box.sise=[1,2,3]"], "box.sise"),
    (["run", "gel-in-solution", "--set", "box.size=[8,8,8]"], "box"),
    (["run", "gel-in-solution", "--set", "gels=[{position=[1,2,3]}]"], "position"),
    (["run", "--set", "run.dt=-1"], "dt"),
    (["run", "--set", "noequals"], "--set"),
])
def test_bad_input_gives_one_line_exit_2_and_no_file(tmp_path, capsys, argv, fragment):
    out = tmp_path / "out.nc"
    code = main(argv + ["--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2
    assert fragment in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert _files(tmp_path) == []


def test_failed_check_still_writes_what_was_recorded(tmp_path, capsys):
    out = tmp_path / "stop.nc"
    # explicit Euler bypassing nothing: the up-front limit check refuses dt = 0.01
    code = main(["run", "gel-in-solution", "--set", "chemistry.integrator=explicit_euler",
                 "--set", "run.dt=0.01", "--out", str(out), "--quiet"])
    assert code == 2 and "dt_above_reaction_limit" in capsys.readouterr().err
    ds = xr.open_dataset(out)
    assert "stopped by a failed check" in ds.attrs["stop_reason"]
    assert _files(tmp_path) == ["stop.nc"]


def test_command_line_entry_point_runs_the_default_scene(tmp_path):
    out = tmp_path / "default.nc"
    res = subprocess.run([sys.executable, "-m", "experiments.cli", "run", "--t-end", "5",
                          "--out", str(out)], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert str(out) in res.stdout and out.exists()


def _signal_mid_step(monkeypatch, at_step, signum=signal.SIGINT):
    """Deliver ``signum`` to this process inside world step ``at_step``, after the
    solution step and before the node move (the middle of the step), once: the Heun
    coupling runs two solution stages per world step."""
    from solution_field import SolutionGrid
    original = SolutionGrid.step
    fired = []

    def step(self, dt, step_index=0, **kwargs):
        original(self, dt, step_index=step_index, **kwargs)
        if step_index == at_step and not fired:
            fired.append(step_index)
            signal.raise_signal(signum)

    monkeypatch.setattr(SolutionGrid, "step", step)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_run_resumed_after_a_signal_mid_step_is_bit_identical(tmp_path, monkeypatch, signum):
    from chemotaxis.output.checkpoint import checkpoint_path
    from experiments.runs.stopping import RunInterrupted
    # dt pinned: the step numbers below are times at dt = 0.02
    over = ["run.t_end=3.0", "run.snapshot_every=1.0", "run.record_every=0.5", "run.dt=0.02"]
    straight, _ = run_scene("gel-in-solution", seed=2, overrides=over, out=tmp_path / "s.nc")
    out2 = tmp_path / "k.nc"
    with monkeypatch.context() as patch:
        _signal_mid_step(patch, 65, signum)  # t = 1.3, after the scheduled checkpoint at 1.2
        with pytest.raises(RunInterrupted) as stop:
            run_scene("gel-in-solution", seed=2, overrides=over, out=out2, checkpoint_every=0.6)
    assert stop.value.exit_code == 128 + signum
    partial = xr.open_dataset(out2)
    assert partial.attrs["stop_reason"].startswith("interrupted") and partial.attrs["steps"] == 66
    partial.close()
    resumed, _ = run_scene("gel-in-solution", seed=2, overrides=over, out=out2,
                           checkpoint_every=0.6, resume=True)
    for name in ("mean_u", "mean_v", "centroid", "orientation", "amount_u_in_solution",
                 "budget_residual", "volume"):
        np.testing.assert_array_equal(resumed[name].values, straight[name].values)
    assert np.abs(resumed.budget_max_step_residual.values).max() < 1e-13
    snap_r = xr.open_dataset(out2, group="snapshots")
    snap_s = xr.open_dataset(tmp_path / "s.nc", group="snapshots")
    np.testing.assert_array_equal(snap_r.solution_u.values, snap_s.solution_u.values)
    assert not checkpoint_path(out2).exists()
    assert resumed.attrs["resumed_at_t"] == pytest.approx(1.32)


@pytest.mark.parametrize("scene", ["gel-in-solution", "sp-small-sample"])
def test_every_variable_has_cf_units_and_a_long_name(tmp_path, scene):
    """CF tools parse "1", "rad" and "K"; the model scale goes in ``units_model``."""
    _, path = run_scene(scene, overrides=["run.t_end=1.0", "run.snapshot_every=0.5"],
                        out=tmp_path / "u.nc")
    for group in (None, "snapshots"):
        with xr.open_dataset(path, group=group) as ds:
            for name, var in {**ds.data_vars, **ds.coords}.items():
                if name in ("gel", "axis"):
                    continue
                assert var.attrs.get("units") in ("1", "rad", "K"), (group, name, var.attrs)
                assert var.attrs.get("long_name"), (group, name)
            if "time" in ds.coords:
                assert ds.time.attrs["units_model"] == "T0"
    with xr.open_dataset(path) as ds:
        if "budget_max_step_residual" in ds:
            assert "units_model" not in ds.budget_max_step_residual.attrs


def test_ensemble_interrupted_in_the_parent_says_how_to_resume(monkeypatch, tmp_path, capsys):
    import experiments.ensembles.runner as ensemble

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(ensemble, "run_ensemble", interrupted)
    assert main(["ensemble", "gel-in-solution", "--seeds", "0:2", "--out", str(tmp_path)]) == 130
    err = capsys.readouterr().err
    assert "interrupted" in err and "the same command resumes" in err and "Traceback" not in err
