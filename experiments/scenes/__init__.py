"""Scenes: the TOML files shipped in this folder, and their reading.

* :mod:`experiments.scenes.reading`: a scene by name or path, ``--set`` overrides;
* :mod:`experiments.scenes.keys`: every scene key, declared once;
* :mod:`experiments.scenes.chemistry`: a ``[chemistry]`` table to a chemistry of
  :mod:`gels`;
* :mod:`experiments.scenes.world`: the world builder;
* :mod:`experiments.scenes.key_docs`: the key reference of the documentation.

The reading's names import from here, as from the module ``experiments.scenes`` before
issue 31.
"""

from experiments.scenes.reading import (DEFAULT_SCENE, SCENE_TABLES, apply_overrides,
                                        list_scenes, load_scene, load_scene_text,
                                        parse_override, parse_scene, require_keys,
                                        scene_dir)

__all__ = ["DEFAULT_SCENE", "SCENE_TABLES", "apply_overrides", "list_scenes", "load_scene",
           "load_scene_text", "parse_override", "parse_scene", "require_keys", "scene_dir"]
