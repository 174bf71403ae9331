"""A run branched from a dark run's saved state (issue 29, item 6): a light switched on at
or after the branch time gives the bits of a lit run from t = 0, for one run and for an
ensemble (``--branch-from``); any other difference is refused, naming it.

Replicas are "gel-in-solution" (one gel in its small box): dark to t = 1.5 (off the record
grid), lit (Phi = 3e-2, enough to stop its oscillation) from t_on = 1.5 to t = 3.
"""

import json

import numpy as np
import pytest
import xarray as xr

from chemotaxis.output.checkpoint import checkpoint_path, final_state_path
from experiments.cli import main
from experiments.ensembles.runner import read_manifest, run_ensemble
from experiments.runs.branch import branch_checkpoint, branch_problems
from experiments.runs.run import run_scene
from experiments.scenes import load_scene
from gel_errors import ParameterError

SCENE = "gel-in-solution"
LIGHT = ['light.kind="uniform"', "light.intensity=3e-2", "light.t_on=1.5"]
NAMES = [f"{SCENE}-seed{s:04d}.nc" for s in (0, 1)]


def _as_run(overrides, t_end):
    name, scene, _ = load_scene(SCENE, list(overrides) + [f"run.t_end={t_end!r}"])
    return name, scene


def _same_record(a_path, b_path):
    with xr.open_dataset(a_path) as a, xr.open_dataset(b_path) as b:
        assert set(a.data_vars) == set(b.data_vars) and len(a.data_vars) > 10
        for var in b.data_vars:
            np.testing.assert_array_equal(a[var].values, b[var].values, err_msg=var)
        np.testing.assert_array_equal(a.time.values, b.time.values)
        return dict(a.attrs)


@pytest.fixture(scope="module")
def dark_state(tmp_path_factory):
    out = tmp_path_factory.mktemp("dark") / "dark.nc"
    run_scene(SCENE, seed=2, out=out, t_end=1.5, keep_final_state=True)
    return final_state_path(out)


def test_a_run_branched_at_t_on_holds_the_bits_of_a_lit_run_from_the_start(dark_state,
                                                                           tmp_path):
    lit, _ = run_scene(SCENE, seed=2, overrides=LIGHT, out=tmp_path / "lit.nc", t_end=3.0)
    name, scene = _as_run(LIGHT, 3.0)
    out = tmp_path / "branched.nc"
    assert branch_checkpoint(dark_state, name, scene, 2, out) == checkpoint_path(out)
    run_scene(SCENE, seed=2, overrides=LIGHT, out=out, t_end=3.0, resume=True)
    attrs = _same_record(out, tmp_path / "lit.nc")
    assert attrs["branched_from"] == f"{dark_state.resolve()} at t = 1.5"
    assert attrs["resumed_at_t"] == 1.5 and "t_end_changed" not in attrs
    # the light acts after the branch: the lit run is not the dark one continued
    dark, _ = run_scene(SCENE, seed=2, out=tmp_path / "dark3.nc", t_end=3.0)
    late = lit.time.values > 2.0
    assert np.all(lit.mean_v.values[late] != dark.mean_v.values[late])
    assert np.array_equal(lit.mean_v.values[~late & (lit.time.values <= 1.5)],
                          dark.mean_v.values[~late & (dark.time.values <= 1.5)])


@pytest.mark.parametrize("overrides, problem", [
    (['light.kind="uniform"', "light.intensity=3e-2", "light.t_on=1.0"],
     "light.t_on = 1.0 is before the branch time 1.5"),
    (['light.kind="uniform"', "light.intensity=3e-2"], "light.t_on = 0.0 is before"),
    (LIGHT + ["chemistry.params.chi_star=0.07"], "[chemistry] differs"),
    (LIGHT + ["run.dt=0.0625"], "[run] differs")])
def test_a_branch_the_light_alone_does_not_explain_is_refused_naming_the_difference(
        dark_state, tmp_path, overrides, problem):
    name, scene = _as_run(overrides, 3.0)
    with pytest.raises(ParameterError) as err:
        branch_checkpoint(dark_state, name, scene, 2, tmp_path / "b.nc")
    assert err.value.name == "--branch-from" and problem in str(err.value)
    assert not checkpoint_path(tmp_path / "b.nc").exists()


def test_a_branch_that_would_end_before_its_start_is_refused(dark_state, tmp_path):
    name, scene = _as_run(LIGHT, 1.0)
    with pytest.raises(ParameterError) as err:
        branch_checkpoint(dark_state, name, scene, 2, tmp_path / "b.nc")
    assert err.value.name == "--t-end" and "a time >= 1.5" in str(err.value)
    assert not checkpoint_path(tmp_path / "b.nc").exists()


def test_the_rules_of_a_branch_cover_seed_labels_and_a_light_the_source_already_had():
    """Another title or description changes no bit: allowed (the shipped light scenes
    have their own titles); another seed, or a light the source had, is not."""
    values = {"box": {"h": 2.0}, "run": {"dt": 0.1}}
    lit = dict(values, light={"kind": "uniform", "t_on": 5.0}, title="lit", description="x")
    ok = {"scene": "a", "values": values, "seed": 1}
    assert branch_problems(ok, {"scene": "b", "values": lit, "seed": 1}, 5.0) == []
    assert branch_problems(ok, {"scene": "a", "values": values, "seed": 2}, 5.0) == ["seed 1 -> 2"]
    assert branch_problems({"scene": "a", "values": lit, "seed": 1},
                           {"scene": "b", "values": dict(values, light={"t_on": 6.0}),
                            "seed": 1}, 5.0) == [
        "the source already has a [light] (it cannot be changed)"]


# -- ensembles ----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def dark_ensemble(tmp_path_factory):
    out = tmp_path_factory.mktemp("dark-ensemble") / "e"
    run_ensemble(SCENE, "0:2", out, t_end=1.5, workers=1, progress=False)
    return out


def test_an_ensemble_branched_from_dark_final_states_is_the_lit_ensemble(dark_ensemble,
                                                                         tmp_path, capsys):
    straight = tmp_path / "straight"
    run_ensemble(SCENE, "0:2", straight, overrides=LIGHT, t_end=3.0, workers=1,
                 progress=False)
    out = tmp_path / "branched"
    sets = [a for o in LIGHT for a in ("--set", o)]
    code = main(["ensemble", SCENE, "--seeds", "0:2", *sets, "--t-end", "3", "--workers", "1",
                 "--quiet", "--branch-from", str(dark_ensemble), "--out", str(out)])
    assert code == 0, capsys.readouterr()
    manifest = read_manifest(out)
    assert manifest["branched_from"] == str(dark_ensemble.resolve())
    for s, name in enumerate(NAMES):
        attrs = _same_record(out / name, straight / name)
        assert attrs["resumed_at_t"] == 1.5
        entry = manifest["seeds"][str(s)]
        assert entry["state"] == "done" and entry["end_time"] == 3.0
        assert entry["branched_from"] == {"file": name, "state": name + ".final.checkpoint",
                                          "t": 1.5}
        # the dark segment's code and the lit one's, from t = 0
        assert [(g["t_start"], g["t_end"]) for g in entry["segments"]] == [(0, 1.5), (1.5, 3)]
    # a rerun touches nothing; a new seed the source lacks is refused before anything runs
    assert main(["ensemble", SCENE, "--seeds", "0:2", *sets, "--t-end", "3", "--workers", "1",
                 "--quiet", "--branch-from", str(dark_ensemble), "--out", str(out)]) == 0
    with pytest.raises(ParameterError) as err:
        run_ensemble(SCENE, "0:3", out, overrides=LIGHT, t_end=3.0, workers=1,
                     progress=False, branch_from=dark_ensemble)
    assert err.value.name == "--branch-from" and "seed 2 is not in it" in str(err.value)
    assert not (out / f"{SCENE}-seed0002.nc.checkpoint").exists()
    assert json.loads((out / "manifest.json").read_text())["seeds"].keys() == {"0", "1"}


def test_branching_from_a_folder_that_is_not_an_ensemble_is_refused(tmp_path):
    with pytest.raises(ParameterError) as err:
        run_ensemble(SCENE, "0:1", tmp_path / "e", overrides=LIGHT, t_end=3.0, workers=1,
                     progress=False, branch_from=tmp_path / "nothing")
    assert err.value.name == "--branch-from" and "manifest.json" in str(err.value)


def test_the_light_calibration_branches_and_a_faint_light_leaves_the_dark_run(dark_state,
                                                                              tmp_path):
    """studies.science.light_calibration: a light of 1e-12 from t_b changes mean v by round-off
    only against the dark run continued; 3e-2 lowers it (bromide inhibits the catalyst)."""
    from studies.science.light_calibration import calibrate

    dark_file = dark_state.with_name(dark_state.name.replace(".final.checkpoint", ""))
    cont, _ = run_scene(SCENE, seed=2, out=tmp_path / "cont.nc", t_end=3.0)
    faint = calibrate(dark_file, SCENE, 2, [], 1e-12, [0], 1.5, tmp_path)
    assert faint["t_b"] == 1.5 and faint["lit"].shape == (1,)
    with xr.open_dataset(tmp_path / f"{SCENE}-seed0002-phi1e-12.nc") as lit:
        np.testing.assert_allclose(lit.mean_v.values, cont.mean_v.values, rtol=1e-9)
        assert lit.attrs["branched_from"].endswith("at t = 1.5")
    calibrate(dark_file, SCENE, 2, [], 3e-2, [0], 1.5, tmp_path)
    with xr.open_dataset(tmp_path / f"{SCENE}-seed0002-phi0.03.nc") as bright:
        assert bright.mean_v.values[-1, 0] < cont.mean_v.values[-1, 0] - 1e-6


# -- the corner guard switched on at the branch (issue 38) ----------------------------------
GUARD = ["gel.params.corner_guard=0.005"]


def test_a_branch_may_switch_on_the_corner_guard_which_changes_no_bit_where_no_corner_folds(
        dark_state, tmp_path):
    name, scene = _as_run(GUARD, 3.0)
    out = tmp_path / "guarded.nc"
    branch_checkpoint(dark_state, name, scene, 2, out)
    run_scene(SCENE, seed=2, overrides=GUARD, out=out, t_end=3.0, resume=True)
    run_scene(SCENE, seed=2, out=tmp_path / "dark3.nc", t_end=3.0)
    attrs = _same_record(out, tmp_path / "dark3.nc")       # no corner near a fold here
    assert attrs["branched_from"] == (f"{dark_state.resolve()} at t = 1.5, "
                                      "corner guard on from t = 1.5")


def test_the_guard_is_the_only_change_to_the_gel_a_branch_allows():
    base = {"gel": {"shape": [9, 9, 9], "params": {"chi0": 0.34}}, "run": {"dt": 0.1}}
    ok = {"scene": "a", "values": base, "seed": 1}

    def target(gel):
        return {"scene": "a", "values": dict(base, gel=gel), "seed": 1}

    on = {"shape": [9, 9, 9], "params": {"chi0": 0.34, "corner_guard": 0.005}}
    assert branch_problems(ok, target(on), 5.0) == []
    assert branch_problems(ok, target(dict(on, params=dict(on["params"], corner_guard_below=0.2))),
                           5.0) == []
    for gel in ({"shape": [8, 8, 8], "params": on["params"]},            # another gel too
                {"shape": [9, 9, 9], "params": {"chi0": 0.30, "corner_guard": 0.005}},
                {"shape": [9, 9, 9], "params": {"chi0": 0.34, "corner_guard": 0.0}}):
        assert branch_problems(ok, target(gel), 5.0) == ["[gel] differs"]
    guarded = {"scene": "a", "values": dict(base, gel=on), "seed": 1}    # already on
    assert branch_problems(guarded, target(dict(on, params=dict(on["params"],
                                                                corner_guard=0.01))),
                           5.0) == ["[gel] differs"]


def test_a_seed_that_failed_branches_from_its_last_checkpoint(dark_state, tmp_path):
    from experiments.ensembles.branch import branch_replicas
    source = tmp_path / "failed"
    source.mkdir()
    stem = f"{SCENE}-seed0002.nc"
    manifest = {"seeds": {"2": {"state": "failed", "file": stem, "check": "inverted_element"},
                          "3": {"state": "failed", "file": f"{SCENE}-seed0003.nc"}}}
    (source / "manifest.json").write_text(json.dumps(manifest))
    (source / (stem + ".checkpoint")).write_bytes(dark_state.read_bytes())
    name, scene = _as_run(GUARD, 3.0)
    out = tmp_path / "on"
    out.mkdir()
    branched = branch_replicas(source, out, name, scene, [2], {})
    assert list(branched) == [2] and branched[2]["state"] == stem + ".checkpoint"
    assert checkpoint_path(out / stem).exists()
    with pytest.raises(ParameterError) as err:      # failed before any checkpoint: nothing
        branch_replicas(source, out, name, scene, [3], {})
    assert "or failed after a checkpoint (seed 3 is failed" in str(err.value)
