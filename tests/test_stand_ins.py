"""Seeds a campaign lacks, read from a folder that ran them on (analysis.stand_ins): the
colony's folded seeds, run on with the corner guard in a folder of their own."""

import json

import pytest

from analysis.campaign import load_replicas
from analysis.stand_ins import fill_replicas
from analysis.synthetic import grouped_row
from gel_errors import ParameterError

EIGHT = [list(range(8))]
ALONE = [[g] for g in range(8)]
BASE = ["box.size=[160.0,34.0,20.0]"]
GUARD = BASE + ["gel.params.corner_guard=0.005"]


def _folder(path, scene, overrides, seeds, failed=(), branched=None):
    """An ensemble folder: the seeds ``seeds`` done (a row that gathers; seed 9 stays
    apart), those of ``failed`` marked failed, as the runner's manifest does."""
    path.mkdir()
    entries = {}
    for seed in seeds:
        ds = grouped_row([ALONE, EIGHT] if seed != 9 else [ALONE, ALONE])
        ds.attrs["seed"] = seed
        if branched:
            ds.attrs["branched_from"] = (f"/runs/colony/x-seed{seed:04d}.nc.checkpoint at "
                                         f"t = {branched}, corner guard on from t = {branched}")
        name = f"row-seed{seed:04d}.nc"
        ds.to_netcdf(path / name)
        entries[str(seed)] = {"state": "done", "file": name}
    for seed in failed:
        entries[str(seed)] = {"state": "failed", "file": f"row-seed{seed:04d}.nc",
                              "check": "inverted_element",
                              "stop_reason": "stopped by a failed check at t = 1500.5: "
                                             "stability check 'inverted_element' failed"}
    (path / "manifest.json").write_text(json.dumps(
        {"scene": scene, "overrides": overrides, "seeds": entries}))
    return path


def test_the_seeds_a_folder_lacks_stand_in_from_the_fill_and_the_note_says_how_they_differ(
        tmp_path):
    base = _folder(tmp_path / "colony", "row", BASE, [1, 9], failed=[0, 2])
    fill = _folder(tmp_path / "colony-guard", "row", GUARD, [0, 2, 9], branched=1500)
    replicas, notes = fill_replicas(load_replicas(base), base, [fill])
    assert [s for s, _ in replicas] == [0, 1, 2, 9]
    # seed 9, held by both, keeps the base's replica (its own file)
    nine = dict(replicas)[9]
    assert nine.attrs.get("branched_from") is None
    assert notes == ["seeds 0,2 stand in from colony-guard (adds gel.params.corner_guard=0.005): "
                     "seed 0 from t = 1500, corner guard on from t = 1500; seed 2 from "
                     "t = 1500, corner guard on from t = 1500"]


def test_a_fill_of_another_scene_is_refused_and_one_with_nothing_new_adds_no_note(tmp_path):
    base = _folder(tmp_path / "colony", "row", BASE, [1])
    other = _folder(tmp_path / "square", "square", BASE, [0])
    same = _folder(tmp_path / "again", "row", BASE, [1])
    with pytest.raises(ParameterError, match="fill_from.*scene 'row'"):
        fill_replicas(load_replicas(base), base, [other])
    replicas, notes = fill_replicas(load_replicas(base), base, [same])
    assert [s for s, _ in replicas] == [1] and notes == []


def test_the_campaign_table_reads_the_stand_ins_beside_the_base(tmp_path, capsys):
    from experiments.tables import run
    base = _folder(tmp_path / "colony", "row", BASE, [1], failed=[0])
    fill = _folder(tmp_path / "colony-guard", "row", GUARD, [0], branched=1500)
    run(["campaign", str(base), "--fill-from", str(fill)])
    out = capsys.readouterr().out
    assert "## colony: 2 replica(s) of 8 gels" in out
    assert ("- 1 seed(s) stopped by a failed check or an error, read from a stand-in below: "
            "seed 0 (inverted_element, t = 1500.5)") in out
    assert "- seeds 0 stand in from colony-guard (adds gel.params.corner_guard=0.005)" in out
    assert "| seed 0 | 8 |" in out and "| seed 1 | 8 |" in out
    assert run(["campaign", "--compare", str(base), str(fill), "--fill-from", str(fill)]) == 2
    assert "--fill-from goes with FOLDERs" in capsys.readouterr().err
