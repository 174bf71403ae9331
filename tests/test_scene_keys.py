"""Every shipped scene refuses an unknown key at every level of its table (issue 24).

Each case adds ``nonsense_key = 3`` to one table of a shipped scene (a ``--set`` for a
table, a line in the TOML text for an entry of an array of tables such as ``[[gels]]``)
and expects the bad-input error naming the key by its dotted path, before any step and
with no file written.
"""

from __future__ import annotations

import re
import tomllib

import pytest

from experiments.runs.run import run_scene
from experiments.scenes import list_scenes, load_scene_text
from gel_errors import ParameterError

KEY = "nonsense_key"


def table_paths(node, path=()):
    """Dotted paths of every table in ``node``: dict keys, and ``name[i]`` for the first
    and last entry of an array of tables."""
    if isinstance(node, dict):
        yield path
        for key, value in node.items():
            yield from table_paths(value, path + (key,))
    elif isinstance(node, list) and node and all(isinstance(v, dict) for v in node):
        for i in sorted({0, len(node) - 1}):
            yield from table_paths(node[i], path[:-1] + (f"{path[-1]}[{i}]",))


def cases():
    for name in list_scenes():
        scene = tomllib.loads(load_scene_text(name)[1])
        for path in table_paths(scene):
            yield pytest.param(name, path, id=f"{name}:{'.'.join(path) or 'top'}")


def with_key_in_array(text: str, path: tuple) -> str:
    """The TOML text with the unknown key in the ``[[array]]`` entry that ``path`` names
    (only top-level arrays of tables occur in the shipped scenes)."""
    array, index = re.fullmatch(r"(\w+)\[(\d+)\]", path[0]).groups()
    headers = [m.end() for m in re.finditer(rf"^\[\[{array}\]\][^\n]*\n", text, re.M)]
    assert len(path) == 1 and int(index) < len(headers)
    at = headers[int(index)]
    return text[:at] + f"{KEY} = 3\n" + text[at:]


@pytest.mark.parametrize("name, path", list(cases()))
def test_unknown_key_refused_at_every_level(name, path, tmp_path):
    out = tmp_path / "out.nc"
    if any("[" in part for part in path):
        scene = tmp_path / f"{name}.toml"
        scene.write_text(with_key_in_array(load_scene_text(name)[1], path))
        args, overrides = str(scene), []
    else:
        args, overrides = name, [".".join(path + (KEY,)) + "=3"]
    with pytest.raises(ParameterError) as err:
        run_scene(args, overrides=overrides, out=out, t_end=0.1)
    expected = ".".join(path) if path else "scene"
    assert err.value.name == f"{expected}.{KEY}"
    assert "a known key" in err.value.allowed
    assert list(tmp_path.glob("out.nc*")) == []


def test_default_scene_refuses_top_level_key_from_the_command_line(capsys, tmp_path):
    from experiments.cli import main
    assert main(["run", "--set", f"{KEY}=3", "--out", str(tmp_path / "x.nc")]) == 2
    assert f"'scene.{KEY}'" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
