"""Dependencies point one way: no runtime package imports the studies (the command line
reaches its three study commands by module name), the simulation and analysis packages
import neither the studies nor experiments, and the modules of experiments import each
other without a cycle (docs/development.md, "Layout" and "Design")."""

import ast
from pathlib import Path

import pytest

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


def test_the_modules_of_experiments_import_each_other_without_a_cycle():
    """Every import counts, module-level or inside a function (the runs' shared helpers
    live in experiments.run_common, below experiments.run and the two run loops)."""
    paths = sorted((ROOT / "experiments").rglob("*.py"))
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
        graph[_module_name(path)] = {n for n in names if n in modules and n != "experiments"}
    cycle = _cycle(graph)
    assert not cycle, "import cycle: " + " -> ".join(cycle)
    # the rule can fail: a cycle is found when there is one
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
