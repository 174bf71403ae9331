"""Dependencies point one way: no runtime package imports the studies, and the simulation
and analysis packages import neither the studies nor experiments (README, "What it does" and "Design")."""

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


def test_experiments_loads_a_study_only_lazily_from_the_command_line():
    for path in sorted((ROOT / "experiments").rglob("*.py")):
        for name, at_module_level in _imports(path):
            if name == "studies":
                where = path.relative_to(ROOT)
                assert path.name == "cli.py" and not at_module_level, f"{where} imports studies"


def test_the_command_line_still_reaches_every_study_it_names():
    from experiments.cli import build_parser

    commands = build_parser()._subparsers._group_actions[0].choices
    for name in ("bench", "accuracy", "stability"):
        assert name in commands
    import studies.accuracy
    import studies.bench
    import studies.stability

    for module in (studies.accuracy, studies.bench, studies.stability):
        assert callable(module.main)
