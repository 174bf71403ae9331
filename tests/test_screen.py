"""A screen is one command (issue 29, item 7): ``chemotaxis screen FILE --out DIR`` runs
every point as a resumable ensemble, writes the regime table and figure, resumes without
rerunning finished replicas, extends with ``--t-end``, and refuses a changed screen.

The tiny screen: two 4^3-node gels in the box of "gel-in-solution", 2 points x 1 seed,
to t = 8 T0 (the breathing rule of the table needs a record in each of its 8 blocks)
and extended to 10 T0, on one local worker.
"""

import json
from pathlib import Path

import pytest
import xarray as xr

from experiments.cli import main
from experiments.ensembles.runner import read_manifest
from experiments.screen import read_screen, run_screen
from gel_errors import ParameterError

ROOT = Path(__file__).resolve().parents[1]
SCREEN = """\
title = "A tiny screen"
scene = "gel-in-solution"
seeds = [0]
t_end = 8.0
checkpoint_every = 2.0
workers = 1
window = 4.0
set = ["gel.shape=[4,4,4]", "gels=[{position=[8.0,15.0]},{position=[22.0,15.0]}]"]

[[points]]
name = "base"

[[points]]
name = "sticky"
label = "adhesion 1e-4"
set = ["contact.adhesion_depth=1e-4", "contact.adhesion_range=1.0"]
"""
NAME = "gel-in-solution-seed0000.nc"


def _write(tmp_path, text=SCREEN, name="screen.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _mtimes(folder):
    return {p.relative_to(folder).as_posix(): p.stat().st_mtime_ns
            for p in folder.rglob("*.nc")}


@pytest.fixture(scope="module")
def screened(tmp_path_factory):
    """The screen run once by the command line: (its file, its folder, the output)."""
    tmp = tmp_path_factory.mktemp("screen")
    path = _write(tmp)
    out = tmp / "out"
    code = main(["screen", str(path), "--out", str(out), "--quiet"])
    return path, out, code


def test_a_screen_runs_every_point_and_writes_the_table_and_figure(screened, capsys):
    path, out, code = screened
    assert code == 0
    for point in ("base", "sticky"):
        manifest = read_manifest(out / point)
        assert manifest["end_time"] == 8.0 and manifest["seeds"]["0"]["state"] == "done"
        assert manifest["overrides"][-1:] == (["contact.adhesion_range=1.0"]
                                              if point == "sticky" else
                                              ["gels=[{position=[8.0,15.0]},"
                                               "{position=[22.0,15.0]}]"])
    table = (out / "regime_table.md").read_text()
    assert "# A tiny screen" in table and "breathing rule (issue 29)" in table
    rows = [line for line in table.splitlines() if line.startswith("| base")
            or line.startswith("| adhesion 1e-4")]
    assert len(rows) == 2 and all(row.split("|")[2].strip() == "1" for row in rows)
    assert (out / "regime_R.png").stat().st_size > 1000
    record = json.loads((out / "screen.json").read_text())
    assert record["identity"]["points"]["sticky"] == ["contact.adhesion_depth=1e-4",
                                                      "contact.adhesion_range=1.0"]
    assert record["end_time"] == 8.0 and record["spec_toml"] == SCREEN


def test_a_rerun_resumes_without_rerunning_and_t_end_extends(screened, tmp_path, capsys):
    import shutil

    path, out0, _ = screened
    out = tmp_path / "copy"
    shutil.copytree(out0, out)
    before = _mtimes(out)
    result = run_screen(path, out, progress=False)
    assert all(r.ran == [] and r.skipped == [0] for r in result.ensembles.values())
    assert _mtimes(out) == before  # no replica rewritten
    assert (out / "regime_table.md").is_file()

    code = main(["screen", str(path), "--out", str(out), "--t-end", "10", "--quiet"])
    printed = capsys.readouterr().out
    assert code == 0 and printed.count("(1 extended)") == 2, printed
    for point in ("base", "sticky"):
        entry = read_manifest(out / point)["seeds"]["0"]
        assert entry["end_time"] == 10.0 and entry["extended_from"] == 8.0
        assert [(g["t_start"], g["t_end"]) for g in entry["segments"]] == [(0, 8), (8, 10)]
        with xr.open_dataset(out / point / NAME) as ds:
            assert float(ds.time[-1]) == 10.0
    assert json.loads((out / "screen.json").read_text())["end_time"] == 10.0
    # without --t-end the screen now runs to the end it reached, not back to the file's
    again = run_screen(path, out, progress=False)
    assert all(r.ran == [] for r in again.ensembles.values())

    # (that an extended replica holds the bits of one long run is
    # tests/test_ensemble_extension.py's)


@pytest.mark.parametrize("change, named", [
    (('"contact.adhesion_depth=1e-4"', '"contact.adhesion_depth=3e-5"'),
     "point 'sticky' set"),
    (('name = "base"', 'name = "plain"'), "points added: plain; points removed: base"),
    (('set = ["gel.shape=[4,4,4]", ', 'set = ["gel.shape=[4,4,4]", "box.rate=0.1", '),
     "set ["),
])
def test_a_changed_screen_over_an_existing_folder_is_refused_naming_the_change(
        screened, tmp_path, capsys, change, named):
    _, out, _ = screened
    before = _mtimes(out)
    path = _write(tmp_path, SCREEN.replace(*change))
    assert main(["screen", str(path), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "bad input" in err and named in err, err
    assert _mtimes(out) == before


def test_more_seeds_run_into_the_same_screen(screened, tmp_path):
    import shutil

    path, out0, _ = screened
    out = tmp_path / "more"
    shutil.copytree(out0, out)
    more = _write(tmp_path, SCREEN.replace("seeds = [0]", "seeds = [0, 1]"), "more.toml")
    result = run_screen(more, out, progress=False, figure=False)
    assert all(r.ran == [1] and r.skipped == [0] for r in result.ensembles.values())
    table = (out / "regime_table.md").read_text()
    assert all(line.split("|")[2].strip() == "2" for line in table.splitlines()
               if line.startswith("| base") or line.startswith("| adhesion"))


@pytest.mark.parametrize("text, key, allowed", [
    ('scene = "gel-in-solution"\nseeds = [0]\n', "points", "at least one [[points]]"),
    ('scene = "gel-in-solution"\nseeds = "a:b"\n[[points]]\nname = "x"\n', "seeds",
     "non-negative integer seeds"),
    ('scene = "gel-in-solution"\n[[points]]\nname = "x"\n', "seeds", "the screen's seeds"),
    ('scene = "gel-in-solution"\nseeds = [0]\nsead = 1\n[[points]]\nname = "x"\n', "sead",
     "a known key, one of ['checkpoint_every', 'points', 'scene', 'seeds', 'set', 't_end', "
     "'title', 'window', 'workers']"),
    ('scene = "gel-in-solution"\nseeds = [0]\n[[points]]\nname = "x"\nsett = []\n',
     "points[0].sett", "a known key, one of ['label', 'name', 'set']"),
    ('scene = "gel-in-solution"\nseeds = [0]\n[[points]]\nname = "x"\n[[points]]\nname = "x"\n',
     "points[1].name", "a name no other point has"),
    ('scene = "gel-in-solution"\nseeds = [0]\n[[points]]\nname = "../x"\n', "points[0].name",
     "a folder name"),
    ('scene = "gel-in-solution"\nseeds = [0]\n[[points]]\nname = "x"\nset = ["run.dt"]\n',
     "points[0].set[0]", "KEY=VALUE"),
    ('scene = "gel-in-solution"\nseeds = [0]\nt_end = -1\n[[points]]\nname = "x"\n', "t_end",
     "a time > 0"),
    ('scene = "gel-in-solution"\nseeds = [0]\nworkers = 0\n[[points]]\nname = "x"\n',
     "workers", "an integer >= 1"),
])
def test_a_bad_screen_file_names_the_dotted_key_and_what_is_allowed(tmp_path, text, key,
                                                                     allowed):
    with pytest.raises(ParameterError) as caught:
        read_screen(_write(tmp_path, text))
    assert caught.value.name == key and allowed in caught.value.allowed


def test_a_bad_override_of_any_point_is_refused_before_the_first_point_runs(tmp_path,
                                                                            capsys):
    path = _write(tmp_path, SCREEN.replace('"contact.adhesion_range=1.0"',
                                           '"contact.adhesion_rnage=1.0"'))
    out = tmp_path / "out"
    assert main(["screen", str(path), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "points[1] (sticky): contact.adhesion_rnage" in err
    assert not out.exists()


def test_the_shipped_screen_of_the_campaign_is_a_valid_screen():
    screen = read_screen(ROOT / "experiments/screens/four-gel-n8-second-point.toml")
    assert screen.scene == "four-square-random-phase-n8" and screen.seeds == [0, 1]
    assert screen.t_end == 4000.0
    assert [p.name for p in screen.points] == ["wide", "shallow", "chi-low"]
    assert "contact.adhesion_depth=1e-4" in screen.common
    assert "contact.adhesion_depth=3e-5" in screen.points[1].overrides
