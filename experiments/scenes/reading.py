"""Scenes: TOML files shipped in ``experiments/scenes``, loadable by name or path.

``--set key=value`` overrides use dotted keys (``gel.params.chi0=0.35``,
``run.t_end=100``); the value is read as a TOML literal (numbers, strings in
quotes or bare words, arrays), so ``--set gel.shape=[6,6,6]`` works.
"""

from __future__ import annotations

import copy
import os
import tomllib
from importlib import resources
from pathlib import Path

from gel_errors import ParameterError
from gel_errors.keys import refuse_unknown

DEFAULT_SCENE = "bz-gel"


def scene_dir():
    return resources.files("experiments") / "scenes"


def list_scenes() -> dict:
    """Map of scene name to its title."""
    out = {}
    for entry in sorted(scene_dir().iterdir(), key=lambda p: p.name):
        if entry.name.endswith(".toml"):
            data = tomllib.loads(entry.read_text())
            out[entry.name[:-5]] = data.get("title", "")
    return out


def load_scene_text(name_or_path: str | None) -> tuple[str, str]:
    """Return (scene name, TOML text) for a shipped name or a file path.

    A shipped name wins over a file of the same name in the working folder.  A path
    that does not exist, a folder and a file that is not text each get their own
    message; a file whose text is not TOML is refused by :func:`parse_scene`.
    """
    name = name_or_path or DEFAULT_SCENE
    shipped = scene_dir() / f"{name}.toml"
    candidate = Path(name)
    if candidate.name == name and shipped.is_file():
        return name, shipped.read_text()
    if candidate.is_dir():
        raise ParameterError("scene", name_or_path, "a scene name or a .toml file; this path "
                             "is a folder")
    if candidate.is_file():
        try:
            return candidate.stem, candidate.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            raise ParameterError("scene", name_or_path, "a TOML scene file; this file is not "
                                 "text (not UTF-8)") from None
        except OSError as err:
            raise ParameterError("scene", name_or_path,
                                 f"a readable scene file ({err.strerror})") from None
    if candidate.suffix == ".toml" or candidate.name != name:  # meant as a path
        raise ParameterError("scene", name_or_path, f"an existing scene file; there is no file "
                             f"{Path(os.path.abspath(candidate))}")
    raise ParameterError("scene", name_or_path,
                         f"a shipped scene ({', '.join(list_scenes())}) or a path to a .toml file")


def parse_override(text: str) -> tuple[list[str], object]:
    if "=" not in text:
        raise ParameterError("--set", text, "key=value with a dotted key, e.g. run.t_end=50")
    key, raw = text.split("=", 1)
    keys = key.strip().split(".")
    if not all(keys):
        raise ParameterError("--set", text, "a dotted key such as gel.params.chi0")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()  # a bare word: take it as a string
    return keys, value


def apply_overrides(scene: dict, overrides) -> dict:
    scene = copy.deepcopy(scene)
    for text in overrides or ():
        keys, value = parse_override(text)
        node = scene
        for k in keys[:-1]:
            node = node.setdefault(k, {})
            if not isinstance(node, dict):
                raise ParameterError("--set", text, f"a key inside a table; {k!r} is a value")
        node[keys[-1]] = value
    return scene


SCENE_TABLES = ("gel", "box", "gels")


def parse_scene(name: str, text: str) -> dict:
    """The scene table of a TOML text; malformed TOML, or a file describing no gel, is
    refused as bad input (an empty file would otherwise run a default passive gel).  A
    file not named ``.toml`` that does not parse is said to be no TOML file at all."""
    try:
        scene = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        if Path(name).suffix != ".toml" and Path(name).is_file():
            raise ParameterError("scene", name, f"a TOML scene file; this file is not TOML "
                                 f"({err})") from None
        raise ParameterError("scene", name, f"valid TOML ({err})") from None
    if not any(key in scene for key in SCENE_TABLES):
        raise ParameterError("scene", name, "a scene with a [gel] table, or a [box] with "
                             "[[gels]] (this file has neither)")
    return scene


def load_scene(name_or_path: str | None = None, overrides=()) -> tuple[str, dict, str]:
    """Return (name, scene dict with overrides applied, TOML text of the original)."""
    name, text = load_scene_text(name_or_path)
    scene = apply_overrides(parse_scene(name_or_path or name, text), overrides)
    return name, scene, text


def require_keys(table: dict, allowed, where: str) -> None:
    """Refuse a ``table`` that is not a table or has a key outside ``allowed``, naming the
    key by its dotted path (:func:`gel_errors.keys.refuse_unknown`; the scene readers read
    whole tables with :func:`gel_errors.keys.read_table` instead)."""
    refuse_unknown(table, allowed, where)
