"""Dependencies point one way: no runtime package imports the studies (the command line
reaches its three study commands by module name), the simulation and analysis packages
import neither the studies nor experiments, the modules of experiments and of chemotaxis
import each other without a cycle, and the folders of chemotaxis import each other one
way (docs/development.md, "Layout" and "Design")."""

import ast
from pathlib import Path

import pytest

import chemotaxis
import experiments

ROOT = Path(__file__).resolve().parents[1]
LOWER = ("gel_errors", "gels", "solution_field", "chemotaxis", "analysis")


def _imports(path: Path):
    """(top-level package imported, at module level?) for every import in the file."""
    tree = ast.parse(path.read_text(), filename=str(path))
    module_level = {id(node) for node in tree.body}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
        else:
            continue
        for name in names:
            yield name.split(".")[0], id(node) in module_level


@pytest.mark.parametrize("package", LOWER)
def test_simulation_and_analysis_packages_import_neither_experiments_nor_studies(package):
    for path in sorted((ROOT / package).rglob("*.py")):
        for name, _ in _imports(path):
            assert name not in ("experiments", "studies"), f"{path.relative_to(ROOT)} imports {name}"


def test_experiments_never_imports_studies():
    """Not even lazily: the command line reaches a study by its module name
    (``experiments.cli.STUDY_COMMANDS``), so studies sit on top of everything."""
    for path in sorted((ROOT / "experiments").rglob("*.py")):
        for name, _ in _imports(path):
            assert name != "studies", f"{path.relative_to(ROOT)} imports studies"


def test_the_command_line_reaches_every_study_it_names():
    import importlib

    from experiments.cli import STUDY_COMMANDS, build_parser

    commands = build_parser()._subparsers._group_actions[0].choices
    assert set(STUDY_COMMANDS) == {"bench", "accuracy", "stability"} <= set(commands)
    for module in STUDY_COMMANDS.values():
        assert module.startswith("studies.")
        assert callable(importlib.import_module(module).main)


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _cycle(graph: dict) -> list:
    """One cycle of ``graph`` (module -> modules it imports), or [] when it has none."""
    state, path = {}, []

    def visit(node):
        state[node] = "open"
        path.append(node)
        for other in sorted(graph[node]):
            if state.get(other) == "open":
                return path[path.index(other):] + [other]
            if other not in state:
                found = visit(other)
                if found:
                    return found
        state[node] = "done"
        path.pop()
        return []

    for node in sorted(graph):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return []


@pytest.mark.parametrize("package", [experiments, chemotaxis], ids=lambda p: p.__name__)
def test_the_modules_of_a_package_import_each_other_without_a_cycle(package):
    """Every import counts, module-level or inside a function (the runs' shared helpers
    live in experiments.runs.common, below experiments.runs.run and the two run loops),
    across the folders (scenes, runs and ensembles; batch, contact, output, steppers and
    world)."""
    MOVED, name = package.MOVED, package.__name__
    paths = sorted((ROOT / name).rglob("*.py"))
    modules = {_module_name(p) for p in paths}
    graph = {}
    for path in paths:
        tree = ast.parse(path.read_text(), filename=str(path))
        names = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names.update(alias.name for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module)
                names.update(f"{node.module}.{alias.name}" for alias in node.names)
        names = {MOVED.get(n, n) for n in names}  # an old module name is the new module
        graph[_module_name(path)] = {n for n in names if n in modules and n != name}
    cycle = _cycle(graph)
    assert not cycle, "import cycle: " + " -> ".join(cycle)
    # the rule can fail: a cycle is found when there is one
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]


RUNTIME = ("gel_errors", "gels", "solution_field", "chemotaxis", "experiments", "analysis")


def _private_imports(path: Path):
    """``module.name`` for every ``from module import _name`` of a project module in the
    file (``import x as _x`` of the standard library is not one)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            if node.module.split(".")[0] in RUNTIME + ("studies",):
                for alias in node.names:
                    if alias.name.startswith("_") and not alias.name.startswith("__"):
                        yield f"{node.module}.{alias.name}"


@pytest.mark.parametrize("package", RUNTIME)
def test_no_private_name_crosses_a_module_boundary(package):
    """A name with a leading underscore stays in its module (issue 31: the solution
    kernels' rows imported the stencil's ``_reaction_rate``)."""
    found = [f"{path.relative_to(ROOT)}: {name}" for path in sorted((ROOT / package).rglob("*.py"))
             for name in _private_imports(path)]
    assert found == []


def test_the_private_import_rule_can_fail(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("from solution_field.kernels.stencil import _stencil_sum\n"
                   "import time as _time\nfrom gels import __version__\n")
    assert list(_private_imports(bad)) == ["solution_field.kernels.stencil._stencil_sum"]


def _layers_script():
    import importlib.util

    spec = importlib.util.spec_from_file_location("layers", ROOT / "docs" / "_ext" / "layers.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_development_page_shows_the_layers_the_imports_draw():
    """docs/development.md's picture is the one docs/_ext/layers.py draws from the code
    (redraw with ``python docs/_ext/layers.py --write``)."""
    layers = _layers_script()
    assert layers.page_block(layers.PAGE.read_text()) == layers.picture()


def test_each_package_imports_only_packages_on_lower_floors():
    layers = _layers_script()
    graph = layers.package_graph(layers.folder_imports())
    level = layers.floors(graph)
    for package, names in graph.items():
        for name in names:
            assert level[name] < level[package], f"{package} imports {name}"
    assert level["gel_errors"] == 0 and level["studies"] == max(level.values())
    # the rules can fail: a cycle has no floors, a folder without a line is named
    with pytest.raises(ValueError, match="cycle"):
        layers.floors({"a": {"b"}, "b": {"a"}})


def test_a_folder_without_a_line_on_the_page_is_named(monkeypatch):
    layers = _layers_script()
    monkeypatch.delitem(layers.FOLDERS, "gels/bz_reaction")
    with pytest.raises(KeyError, match="gels/bz_reaction"):
        layers.picture()


@pytest.mark.parametrize("package", [experiments, chemotaxis], ids=lambda p: p.__name__)
def test_every_old_module_name_imports_as_the_module_that_holds_it_now(package):
    """experiments.MOVED (issue 31), chemotaxis.MOVED (issue 41): the flat layout's names
    still import, as the same module object, whatever else is installed."""
    import importlib

    for old, new in package.MOVED.items():
        assert importlib.import_module(old) is importlib.import_module(new), old
        assert importlib.import_module(new).__spec__.name == new
    from experiments.world_scene import build_world
    from experiments.scenes.world import build_world as moved
    assert build_world is moved
    from chemotaxis.contact_list import list_forces
    from chemotaxis.contact.neighbour_list import list_forces as listed
    assert list_forces is listed


def _defined(path: Path) -> list[str]:
    """The names a module defines at its top level (functions, classes, assignments)."""
    names = []
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.append(node.name)
        elif isinstance(node, ast.Assign):
            names += [n.id for target in node.targets for n in ast.walk(target)
                      if isinstance(n, ast.Name)]
    return names


def test_an_old_module_that_is_now_a_folder_offers_its_names():
    """chemotaxis.PACKAGED (issue 41): ``chemotaxis.world``, ``contact``, ``batch`` and
    ``output`` were modules and are folders; each offers the public names of the old module
    (its ``__all__``, or what it defined), the same objects, so old imports and the classes
    a checkpoint names (``chemotaxis.world.World``, ``GelSlot``, ``chemotaxis.contact.Contact``)
    are found."""
    import importlib

    for folder, home in chemotaxis.PACKAGED.items():
        package, module = importlib.import_module(folder), importlib.import_module(home)
        defined = [name for name in _defined(Path(module.__file__)) if not name.startswith("_")]
        assert defined, home
        for name in getattr(module, "__all__", []) + defined:
            assert getattr(package, name) is getattr(module, name), f"{folder}.{name}"
        assert set(package.__all__) >= set(getattr(module, "__all__", [])), folder
    from chemotaxis.world import GelSlot, World
    assert World.__module__ == "chemotaxis.world.state" and GelSlot is chemotaxis.world.GelSlot


#: the folders of chemotaxis and the ones each may import (the top-level modules, the
#: shared per-face exchange, occupancy and references, import none)
CHEMOTAXIS_FOLDERS = {
    "contact": set(),
    "output": set(),  # records and writes a lone gel or a world: imports neither
    "batch": {"contact"},  # the RKC2 move and the overlap check use the contact's kernels
    "steppers": {"batch", "contact"},
    "world": {"batch", "contact", "steppers"},
}


def test_the_folders_of_chemotaxis_import_each_other_one_way():
    layers = _layers_script()
    folders = {f.split("/")[1] for f in layers.project_folders() if f.startswith("chemotaxis/")}
    assert folders == set(CHEMOTAXIS_FOLDERS)
    for folder in ["chemotaxis"] + [f"chemotaxis/{f}" for f in sorted(folders)]:
        own = folder.partition("/")[2]
        imported = {p for p in layers.parts_imported(folder) if (ROOT / "chemotaxis" / p).is_dir()}
        assert imported <= CHEMOTAXIS_FOLDERS.get(own, set()), f"{folder} imports {imported}"
    assert layers.floors(CHEMOTAXIS_FOLDERS)  # one way: the rule has no cycle
