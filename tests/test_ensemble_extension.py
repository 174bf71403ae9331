"""Extending a finished ensemble to a later end time: the same bits as one long run.

Replicas are "gel-in-solution" (its small box) on one local worker: run to t = 1.5 (off
the record grid, so no extra record may appear), extended to t = 3, against a straight
run to t = 3.
"""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from experiments.cli import main
from experiments.ensembles.runner import read_manifest, run_ensemble
from experiments.runs.run import run_scene
from gel_errors import ParameterError

SCENE = "gel-in-solution"
SEEDS = "0:2"
NAMES = [f"{SCENE}-seed{s:04d}.nc" for s in (0, 1)]
LEGACY = Path(__file__).parents[1] / "results/four-gel/four-square-random-phase-long"


def _mtimes(path):
    return {p.name: p.stat().st_mtime_ns for p in path.iterdir() if p.name != ".lock"}


@pytest.fixture(scope="module")
def straight(tmp_path_factory):
    out = tmp_path_factory.mktemp("straight") / "e"
    run_ensemble(SCENE, SEEDS, out, t_end=3.0, workers=1, progress=False)
    return out


@pytest.fixture(scope="module")
def short(tmp_path_factory):
    out = tmp_path_factory.mktemp("short") / "e"
    run_ensemble(SCENE, SEEDS, out, t_end=1.5, workers=1, progress=False)
    return out


def test_a_finished_replica_keeps_its_final_state_and_the_manifest_says_so(short):
    manifest = read_manifest(short)
    assert manifest["end_time"] == 1.5
    for s, name in enumerate(NAMES):
        entry = manifest["seeds"][str(s)]
        assert entry["state"] == "done" and entry["end_time"] == 1.5
        assert entry["final_state"] == name + ".final.checkpoint"
        assert (short / entry["final_state"]).is_file()
        assert not (short / (name + ".checkpoint")).exists()


def test_an_extended_ensemble_holds_the_bits_of_one_long_run(short, straight, tmp_path, capsys):
    out = tmp_path / "extended"
    shutil.copytree(short, out)
    code = main(["ensemble", str(out), "--t-end", "3", "--workers", "1", "--quiet"])
    printed = capsys.readouterr().out
    assert code == 0 and "2 extended from their final states" in printed, printed
    manifest = read_manifest(out)
    assert manifest["end_time"] == 3.0 and manifest["seeds"]["0"]["extended_from"] == 1.5
    assert [e["from_end_time"] for e in manifest["extensions"]] == [1.5]
    assert "version" in manifest["extensions"][0] and "commit" in manifest["extensions"][0]
    for s, name in enumerate(NAMES):
        entry = manifest["seeds"][str(s)]
        assert entry["state"] == "done" and entry["end_time"] == 3.0
        assert entry["resumed_from"] == name + ".final.checkpoint"
        assert (out / entry["final_state"]).is_file()  # renewed, at t = 3
        with xr.open_dataset(out / name) as a, xr.open_dataset(straight / name) as b:
            assert set(a.data_vars) == set(b.data_vars) and len(a.data_vars) > 10
            for var in b.data_vars:
                np.testing.assert_array_equal(a[var].values, b[var].values, err_msg=var)
            np.testing.assert_array_equal(a.time.values, b.time.values)
            assert float(a.time[-1]) == 3.0
            assert a.attrs["t_end_changed"] == "started with t_end = 1.5, resumed to 3"
        # the first run and the extension, each with the code that made it
        assert [(g["t_start"], g["t_end"]) for g in entry["segments"]] == [(0, 1.5), (1.5, 3)]
        assert all(g["version"] and "commit" in g for g in entry["segments"])
    assert not list(out.glob(".*.tmp"))

    # the same command again: everything is done, nothing is rewritten
    before = _mtimes(out)
    assert main(["ensemble", str(out), "--t-end", "3", "--workers", "1", "--quiet"]) == 0
    assert _mtimes(out) == before
    # an ensemble is never shortened
    with pytest.raises(ParameterError, match="never shortened"):
        run_ensemble(SCENE, SEEDS, out, t_end=2.0, workers=1, progress=False)


def test_replicas_without_final_states_are_refused_before_anything_changes(short, tmp_path):
    out = tmp_path / "no-final"
    shutil.copytree(short, out)
    (out / (NAMES[1] + ".final.checkpoint")).unlink()
    before = _mtimes(out)
    with pytest.raises(ParameterError, match=r"1 of its done replicas \(seed 1\) keep no "
                                             r"final state.*rerun the ensemble"):
        run_ensemble(SCENE, SEEDS, out, t_end=3.0, workers=1, progress=False)
    assert _mtimes(out) == before and read_manifest(out)["end_time"] == 1.5


def test_a_compacted_results_folder_says_it_cannot_be_extended_and_what_to_do(tmp_path, capsys):
    """The committed four-square-random-phase-long: compacted files, no final states.  A
    copy of its manifest beside empty stand-ins of its files is enough: the refusal comes
    before any file is read."""
    out = tmp_path / "long"
    out.mkdir()
    manifest = json.loads((LEGACY / "manifest.json").read_text())
    (out / "manifest.json").write_text(json.dumps(manifest))
    for entry in manifest["seeds"].values():
        (out / entry["file"]).touch()
    before = _mtimes(out)
    code = main(["ensemble", str(out), "--t-end", "30000", "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    n = len(manifest["seeds"])  # 32 when this was written
    assert f"{n} of its done replicas (seeds 0-{n - 1}) keep no final state" in err
    assert "rerun the ensemble into a new folder (--out NEW --t-end 30000)" in err
    assert _mtimes(out) == before


def test_an_ensemble_folder_as_the_scene_argument_needs_no_seeds_but_a_scene_does(tmp_path,
                                                                                 capsys):
    assert main(["ensemble", SCENE, "--out", str(tmp_path / "x")]) == 2
    assert "'--seeds'" in capsys.readouterr().err
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["ensemble", str(empty), "--t-end", "3"]) == 2
    assert "has no manifest.json" in capsys.readouterr().err


def test_a_lone_gel_keeps_no_final_state(tmp_path):
    with pytest.raises(ParameterError, match="keep_final_state"):
        run_scene("bz-gel", out=tmp_path / "g.nc", keep_final_state=True)
    assert not list(tmp_path.iterdir())


def test_a_folder_resumes_every_seed_it_was_asked_for_even_those_never_started(tmp_path):
    """A runner stopped before its last seeds began leaves manifest entries for the started
    ones only; the folder alone as the scene argument still runs every seed asked of it."""
    out = tmp_path / "e"
    run_ensemble(SCENE, SEEDS, out, t_end=1.5, workers=1, progress=False)
    manifest = read_manifest(out)
    assert manifest["requested_seeds"] == [0, 1]
    (out / manifest["seeds"]["1"]["file"]).unlink()
    del manifest["seeds"]["1"]  # as if seed 1 had never started
    (out / "manifest.json").write_text(json.dumps(manifest))
    assert main(["ensemble", str(out), "--workers", "1", "--quiet"]) == 0
    again = read_manifest(out)
    assert sorted(again["seeds"]) == ["0", "1"]
    assert all(e["state"] == "done" for e in again["seeds"].values())
