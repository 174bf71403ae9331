"""The ensemble runner: one file per seed, a manifest, resuming, faults, the combined dataset.

Replicas are "gel-in-solution" to t = 2 T0 (about 0.1 s each once the numba cache is
warm) on 2 local worker processes.
"""

import json

import numpy as np
import pytest
import xarray as xr

from ensemble_faults import DieAfterCheckpoint, DieWhileWriting
from experiments.cli import main
from experiments.ensembles.runner import open_ensemble, parse_seeds, read_manifest, run_ensemble
from gel_errors import ParameterError

SCENE = "gel-in-solution"
OVERRIDES = ["run.t_end=2"]


def _nc_files(path):
    return sorted(p.name for p in path.glob("*.nc"))


def _mtimes(path):
    """Modification times of the results and the manifest (not the runner's lock file)."""
    return {p.name: p.stat().st_mtime_ns for p in path.iterdir() if p.name != ".lock"}


def _states(path):
    return {int(k): v["state"] for k, v in read_manifest(path)["seeds"].items()}


def _assert_same_data(a: xr.Dataset, b: xr.Dataset):
    assert set(a.data_vars) == set(b.data_vars)
    for name in a.data_vars:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)


@pytest.fixture(scope="module")
def cluster():
    """Two single-thread worker processes shared by the tests that pass ``scheduler=``,
    configured as the runner configures its own (a killed worker's task is not retried)."""
    import dask
    from distributed import LocalCluster

    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=None) as shared:
            yield shared


@pytest.fixture(scope="module")
def ensemble4(tmp_path_factory):
    out = tmp_path_factory.mktemp("ens") / "a"
    result = run_ensemble(SCENE, "0:4", out, overrides=OVERRIDES, workers=2, progress=False)
    return out, result


def test_ensemble_writes_one_file_per_seed_and_a_rerun_rewrites_nothing(ensemble4):
    out, result = ensemble4
    assert _nc_files(out) == [f"{SCENE}-seed{s:04d}.nc" for s in range(4)]
    manifest = read_manifest(out)
    assert _states(out) == {0: "done", 1: "done", 2: "done", 3: "done"}
    for s in range(4):
        entry = manifest["seeds"][str(s)]
        assert entry["entropy"] == s and entry["spawn_key"] == []
        assert entry["stop_reason"] == "t_end reached" and entry["wall_time_s"] > 0
        assert entry["numba_threads"] == 1
    assert sorted(result.ran) == [0, 1, 2, 3] and result.skipped == []
    before = _mtimes(out)
    again = run_ensemble(SCENE, "0:4", out, overrides=OVERRIDES, workers=2, progress=False)
    assert again.ran == [] and again.skipped == [0, 1, 2, 3]
    assert _mtimes(out) == before  # nothing rewritten, not even the manifest


def test_two_ensembles_of_the_same_seeds_give_identical_data(ensemble4, tmp_path, capsys):
    out_a, _ = ensemble4
    out_b = tmp_path / "b"
    status = main(["ensemble", SCENE, "--seeds", "0:4", "--out", str(out_b), "--workers", "2",
                   "--quiet"] + [f"--set={o}" for o in OVERRIDES])
    assert status == 0
    printed = capsys.readouterr().out
    assert "4/4 done, 0 failed" in printed and str(out_b.resolve()) in printed
    for name in _nc_files(out_a):
        with xr.open_dataset(out_a / name) as a, xr.open_dataset(out_b / name) as b:
            _assert_same_data(a, b)
    # another seed gives another replica
    with xr.open_dataset(out_a / _nc_files(out_a)[0]) as a, \
            xr.open_dataset(out_a / _nc_files(out_a)[1]) as b:
        assert not np.array_equal(a.mean_u.values, b.mean_u.values)


def test_open_ensemble_has_one_lazy_entry_per_finished_seed(ensemble4):
    out, _ = ensemble4
    ds = open_ensemble(out)
    assert list(ds.seed.values) == [0, 1, 2, 3]
    assert ds.mean_u.dims[0] == "seed" and ds.mean_u.chunks is not None  # dask-backed
    with xr.open_dataset(out / f"{SCENE}-seed0002.nc") as one:
        np.testing.assert_array_equal(ds.mean_u.sel(seed=2).values, one.mean_u.values)
        np.testing.assert_array_equal(ds.centroid.sel(seed=2).values, one.centroid.values)
    ds.close()


def test_killed_worker_fails_only_its_replica_and_a_retry_completes_it(ensemble4, tmp_path):
    out = tmp_path / "faulty"
    # the runner's own local cluster here; the other fault tests share one
    # seed 2's worker dies writing; with max_resumes=0 the runner does not resume it
    result = run_ensemble(SCENE, "0:4", out, overrides=OVERRIDES, workers=2, progress=False,
                          replica_setup=DieWhileWriting(2), max_resumes=0)
    assert _states(out) == {0: "done", 1: "done", 2: "failed", 3: "done"}
    entry = read_manifest(out)["seeds"]["2"]
    assert entry["error_type"] in ("KilledWorker", "CommError")
    assert sorted(result.failed) == [2] and sorted(result.done) == [0, 1, 3]
    # no half-written file is left or counted: only complete replicas carry the .nc name
    assert _nc_files(out) == [f"{SCENE}-seed{s:04d}.nc" for s in (0, 1, 3)]
    assert not list(out.glob("*.tmp")) and not list(out.glob(".*.tmp"))
    for name in _nc_files(out):
        xr.open_dataset(out / name).close()
    assert list(open_ensemble(out).seed.values) == [0, 1, 3]

    # a plain rerun keeps the failed seed as failed and touches nothing
    before = _mtimes(out)
    plain = run_ensemble(SCENE, "0:4", out, overrides=OVERRIDES, workers=2, progress=False)
    assert plain.ran == [] and _mtimes(out) == before

    retry = run_ensemble(SCENE, "0:4", out, overrides=OVERRIDES, workers=1, progress=False,
                         retry_failed=True)
    assert retry.ran == [2]
    assert _states(out) == {s: "done" for s in range(4)}
    manifest = read_manifest(out)
    assert [manifest["seeds"][str(s)]["attempt"] for s in range(4)] == [1, 1, 2, 1]
    after = _mtimes(out)
    for s in (0, 1, 3):  # finished replicas were neither lost nor rewritten
        name = f"{SCENE}-seed{s:04d}.nc"
        assert after[name] == before[name]
    assert _nc_files(out) == [f"{SCENE}-seed{s:04d}.nc" for s in range(4)]
    combined = open_ensemble(out)
    assert list(combined.seed.values) == [0, 1, 2, 3]
    reference = open_ensemble(ensemble4[0])
    _assert_same_data(combined.load(), reference.load())


def test_numerical_stop_is_recorded_as_failed_with_the_check_name(cluster, tmp_path, capsys):
    out = tmp_path / "unstable"
    # explicit Euler above its reaction limit (dt <= ~3e-3): the first step's check stops it
    argv = ["ensemble", SCENE, "--seeds", "0:2", "--out", str(out), "--quiet",
            "--scheduler", cluster.scheduler_address,
            "--set", "run.t_end=2", "--set", "chemistry.integrator=explicit_euler",
            "--set", "run.dt=0.01"]
    assert main(argv) == 1  # ran, but not every seed is done
    printed = capsys.readouterr().out
    assert "0/2 done, 2 failed" in printed and "--retry-failed" in printed
    manifest = read_manifest(out)
    for s in (0, 1):
        entry = manifest["seeds"][str(s)]
        assert entry["state"] == "failed" and entry["error_type"] == "StabilityError"
        assert entry["check"] == "dt_above_reaction_limit"
        assert entry["attempt"] == 1 and "resumed" not in entry  # a failure, not a loss
        assert "dt_above_reaction_limit" in entry["stop_reason"]
        with xr.open_dataset(out / entry["partial_file"]) as partial:  # kept, readable
            assert "failed check" in partial.attrs["stop_reason"]
    with pytest.raises(ParameterError, match="finished replica"):
        open_ensemble(out)


def test_existing_scheduler_runs_replicas_and_a_left_running_seed_is_rerun(cluster, ensemble4,
                                                                          tmp_path):
    out = tmp_path / "sched"
    # the shared cluster stands for one started elsewhere (e.g. SLURM)
    address = cluster.scheduler_address
    run_ensemble(SCENE, [0, 3], out, overrides=OVERRIDES, scheduler=address, progress=False)
    manifest = read_manifest(out)
    assert _states(out) == {0: "done", 3: "done"}
    assert manifest["seeds"]["0"]["numba_threads"] == 1  # set in the task itself
    # a parent killed mid-run leaves "running" in the manifest: the next run reruns it
    manifest["seeds"]["3"]["state"] = "running"
    (out / "manifest.json").write_text(json.dumps(manifest))
    before = _mtimes(out)
    again = run_ensemble(SCENE, [0, 3], out, overrides=OVERRIDES, scheduler=address,
                         progress=False)
    assert again.ran == [3] and again.skipped == [0]
    assert _states(out) == {0: "done", 3: "done"}
    assert _mtimes(out)[f"{SCENE}-seed0000.nc"] == before[f"{SCENE}-seed0000.nc"]
    for s in (0, 3):
        name = f"{SCENE}-seed{s:04d}.nc"
        with xr.open_dataset(out / name) as a, xr.open_dataset(ensemble4[0] / name) as b:
            _assert_same_data(a, b)


def test_seeds_are_parsed_from_ranges_and_lists():
    assert parse_seeds("0:4") == [0, 1, 2, 3]
    assert parse_seeds("2:10:4") == [2, 6]
    assert parse_seeds("5,1,3") == [1, 3, 5]
    assert parse_seeds([3, 1]) == [1, 3]
    assert parse_seeds(7) == [7]


@pytest.mark.parametrize("bad", ["0:x", "4:2", "-1:3", "", "1,1", "0:4:0", "1:2:3:4"])
def test_bad_seeds_raise_a_parameter_error_naming_the_argument(bad, tmp_path):
    with pytest.raises(ParameterError, match="seeds"):
        run_ensemble(SCENE, bad, tmp_path / "x", overrides=OVERRIDES)
    assert not (tmp_path / "x").exists()


def test_bad_command_line_arguments_exit_with_status_2(tmp_path, capsys):
    base = ["ensemble", SCENE, "--out", str(tmp_path / "x"), "--set", "run.t_end=2"]
    assert main(base + ["--seeds", "a:b"]) == 2
    assert "seeds" in capsys.readouterr().err
    assert main(base + ["--seeds", "0:2", "--workers", "0"]) == 2
    assert "--workers" in capsys.readouterr().err
    with pytest.raises(ParameterError, match="workers"):
        run_ensemble(SCENE, "0:2", tmp_path / "x", workers=0)
    with pytest.raises(ParameterError, match="workers"):
        run_ensemble(SCENE, "0:2", tmp_path / "x", workers=2, scheduler="tcp://127.0.0.1:1")
    with pytest.raises(ParameterError, match="replica_setup"):
        run_ensemble(SCENE, "0:2", tmp_path / "x", replica_setup="not callable")


def test_a_folder_holding_another_ensemble_is_refused(ensemble4):
    out, _ = ensemble4
    with pytest.raises(ParameterError, match="same ensemble"):
        run_ensemble(SCENE, "0:4", out, overrides=["run.t_end=3"], progress=False)


def test_a_replica_killed_after_a_checkpoint_resumes_to_the_same_data(cluster, ensemble4,
                                                                      tmp_path):
    out = tmp_path / "ckpt"
    options = dict(overrides=OVERRIDES, scheduler=cluster, progress=False, checkpoint_every=1.0)
    # without resumes after a lost worker (tests/test_ensemble_lost_worker.py has those)
    run_ensemble(SCENE, [1, 2], out, replica_setup=DieAfterCheckpoint(2), max_resumes=0,
                 **options)
    assert _states(out) == {1: "done", 2: "failed"}
    assert (out / f"{SCENE}-seed0002.nc.checkpoint").exists()
    run_ensemble(SCENE, [1, 2], out, retry_failed=True, **options)
    entry = read_manifest(out)["seeds"]["2"]
    assert entry["state"] == "done" and entry["resumed_from_checkpoint"]
    assert not (out / f"{SCENE}-seed0002.nc.checkpoint").exists()
    name = f"{SCENE}-seed0002.nc"
    with xr.open_dataset(out / name) as a, xr.open_dataset(ensemble4[0] / name) as b:
        _assert_same_data(a, b)
