"""A scene path that does not exist, a folder, and a file that is not TOML each get their
own one-line message (issue 24, 5)."""

from __future__ import annotations

import pytest

from experiments.cli import main
from experiments.scenes import load_scene
from gel_errors import ParameterError


def refusal(arg) -> str:
    with pytest.raises(ParameterError) as err:
        load_scene(arg)
    assert err.value.name == "scene"
    return err.value.allowed


def test_each_bad_scene_path_has_its_own_message(tmp_path):
    (tmp_path / "notes.txt").write_text("this is prose, [not toml\n")
    (tmp_path / "data.nc").write_bytes(b"\x89HDF\r\n\x1a\n\x00\xff\xfe")
    (tmp_path / "broken.toml").write_text("title = \n")
    messages = {
        "missing": refusal(str(tmp_path / "missing.toml")),
        "missing, no suffix": refusal(str(tmp_path / "sub" / "scene")),
        "folder": refusal(str(tmp_path)),
        "text, not TOML": refusal(str(tmp_path / "notes.txt")),
        "binary": refusal(str(tmp_path / "data.nc")),
        "malformed TOML": refusal(str(tmp_path / "broken.toml")),
        "unknown name": refusal("no-such-scene"),
    }
    assert "there is no file" in messages["missing"] and "missing.toml" in messages["missing"]
    assert "there is no file" in messages["missing, no suffix"]
    assert "is a folder" in messages["folder"]
    assert "is not TOML" in messages["text, not TOML"]
    assert "not text" in messages["binary"]
    assert messages["malformed TOML"].startswith("valid TOML (")
    assert messages["unknown name"].startswith("a shipped scene (")


def test_a_toml_file_without_the_suffix_is_read(tmp_path):
    scene = tmp_path / "myscene"
    scene.write_text('title = "x"\n[gel]\nshape = [3, 3, 3]\n')
    name, table, _ = load_scene(str(scene))
    assert name == "myscene" and table["gel"]["shape"] == [3, 3, 3]


def test_the_command_line_prints_one_line_and_exits_2(tmp_path, capsys):
    assert main(["run", str(tmp_path / "missing.toml"), "--out", str(tmp_path / "x.nc")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "there is no file" in err
    assert not (tmp_path / "x.nc").exists()
