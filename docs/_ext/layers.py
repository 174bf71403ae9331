"""The picture of the layers and folders on the development page, drawn from the code's
imports, so that it cannot drift: ``tests/test_layers.py`` fails when the page's picture
is not the one this script draws.

    python docs/_ext/layers.py            print the picture
    python docs/_ext/layers.py --write    write it into docs/development.md

A package's floor is one above the highest floor it imports (every import counts, at
module level or inside a function, except that of a module by name, as the command line
reaches the studies); a folder's line says what it holds (:data:`FOLDERS`) and what it
imports.  A new folder without a line is an error.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "development.md"
BEGIN = "<!-- layers: drawn by docs/_ext/layers.py from the imports; do not edit by hand -->"
END = "<!-- /layers -->"

#: every package folder of the project and what it holds, one line each
FOLDERS = {
    "gel_errors": "the error types every package raises, the key declarations (keys), the "
                  "ranges of numbers (ranges) and the old module names' finder (moved)",
    "gels": "one gel: mesh, geometry, pressure, forces, chemistries, filaments, the lone-gel "
            "stepper and the run loop",
    "gels/bz_reaction": "the BZ reaction per element: rates, steps, implicit stage, checks, 0-D",
    "solution_field": "the outer-solution grid for u: walls, reactions, explicit and spectral "
                      "diffusion",
    "solution_field/kernels": "the grid's numba kernels: stencil, rows, explicit step, exact "
                              "reaction",
    "chemotaxis": "the multi-gel world in folders; the per-face exchange, the occupancy, the "
                  "tests' references, the old module names (MOVED)",
    "chemotaxis/batch": "the batched kernels: the stacks, mechanics, chemistry, exchange, "
                        "hand-over, checks, the RKC2 move, their thread choice",
    "chemotaxis/contact": "the contact: model, neighbour list (search), geometry, kernels",
    "chemotaxis/output": "every run's recording, snapshots, frames, surface gaps, the writer, "
                         "checkpoints",
    "chemotaxis/steppers": "the world's time steppers: symmetric (RKC2 move, IMEX chemistry), "
                           "heun, euler",
    "chemotaxis/world": "the world: state, limits, checks, exchange, occupancy labels",
    "experiments": "the command line and its tables, screens, compact copies, provenance, file "
                   "safety (files), the old module names (MOVED)",
    "experiments/scenes": "the shipped scenes, their reading, keys, chemistry tables, world "
                          "builder, key docs",
    "experiments/runs": "one run, lone gel or world: checks, resume, stopping, progress, wall "
                        "estimate",
    "experiments/ensembles": "the ensemble runner, folder, replica, cluster, extension, "
                             "progress, status",
    "analysis": "measurements on run datasets and the Results page's tables (reads datasets "
                "only)",
    "studies": "the studies by kind, and the old names of four checkpoint tools (moved)",
    "studies/bench": "benchmarks: gel, solution, world, scaling, checkpoints, profiles, the "
                     "suite of chemotaxis bench",
    "studies/numerics": "accuracy and stability studies: error against run time, order, "
                        "work-precision, a checkpoint's errors, the stiff cases",
    "studies/science": "scientific studies: bath frequency, four-gel field, gradient drift, "
                       "homeostat, SP swelling, light calibration",
}


def package_of(folder: str) -> str:
    return folder.split("/")[0]


def project_folders() -> list[str]:
    """Every folder of the packages that holds Python modules, as ``pkg/sub``."""
    found = set()
    for package in {package_of(f) for f in FOLDERS}:
        for path in (ROOT / package).rglob("*.py"):
            found.add(path.parent.relative_to(ROOT).as_posix())
    return sorted(found)


def moved() -> dict[str, str]:
    """``experiments.MOVED`` and ``chemotaxis.MOVED``, the old module names and where they
    are now, read from the source (a module imported by an old name counts as the new
    one)."""
    table = {}
    for package in ("experiments", "chemotaxis"):
        tree = ast.parse((ROOT / package / "__init__.py").read_text())
        for node in tree.body:
            if isinstance(node, ast.Assign) and getattr(node.targets[0], "id", "") == "MOVED":
                table.update(ast.literal_eval(node.value))
    return table


def _renamed(name: str, table: dict[str, str]) -> str:
    for old, new in table.items():
        if name == old or name.startswith(old + "."):
            return new + name[len(old):]
    return name


def imported_modules(path: Path) -> set[str]:
    """The project modules a module imports (``import x.y``, ``from x.y import z``)."""
    packages = {package_of(f) for f in FOLDERS}
    tree = ast.parse(path.read_text(), filename=str(path))
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module] + [f"{node.module}.{alias.name}" for alias in node.names]
        else:
            continue
        out |= {name for name in names if name.split(".")[0] in packages}
    table = moved()
    return {_renamed(name, table) for name in out}


def _inside(package: str, name: str) -> str | None:
    """The part of ``package`` that the module ``name`` is in (a subfolder or a top-level
    module of it), or None when that is not a file or folder of the package."""
    parts = name.split(".")
    if parts[0] != package or len(parts) < 2:
        return None
    here = ROOT / package / parts[1]
    return parts[1] if here.is_dir() or here.with_suffix(".py").is_file() else None


def folder_imports() -> dict[str, set[str]]:
    """``{folder: packages it imports}``, its own package left out."""
    return {folder: {name.split(".")[0] for name in names} - {package_of(folder)}
            for folder, names in _modules_by_folder().items()}


def _modules_by_folder() -> dict[str, set[str]]:
    out = {}
    for folder in project_folders():
        out[folder] = set()
        for path in (ROOT / folder).glob("*.py"):
            out[folder] |= imported_modules(path)
    return out


def parts_imported(folder: str) -> set[str]:
    """The other parts of its own package (subfolders, top-level modules) ``folder``
    imports."""
    package = package_of(folder)
    own = folder.split("/")[1] if "/" in folder else None
    names = _modules_by_folder()[folder]
    found = {_inside(package, name) for name in names} - {None, own, "__init__"}
    if own is None:  # the package's own top level: its modules name each other
        found = {p for p in found if (ROOT / package / p).is_dir()}
    return found


def floors(graph: dict[str, set[str]]) -> dict[str, int]:
    """Floor of each node of ``graph`` (node -> nodes it imports): 0 for a node that
    imports none, else one above its highest import.  A cycle is an error."""
    out, open_ = {}, set()

    def floor(node):
        if node in out:
            return out[node]
        if node in open_:
            raise ValueError(f"import cycle through {node}")
        open_.add(node)
        out[node] = 1 + max((floor(other) for other in graph.get(node, ())), default=-1)
        open_.discard(node)
        return out[node]

    for node in sorted(graph):
        floor(node)
    return out


def package_graph(imports: dict[str, set[str]]) -> dict[str, set[str]]:
    graph = {}
    for folder, names in imports.items():
        graph.setdefault(package_of(folder), set()).update(names)
    return graph


def picture() -> str:
    imports = folder_imports()
    missing = sorted(set(imports) - set(FOLDERS))
    if missing:
        raise KeyError(f"folders without a line in docs/_ext/layers.py FOLDERS: {missing}")
    level = floors(package_graph(imports))
    width = max(len(f) for f in imports) + 2
    lines = ["floor  folder" + " " * (width - 6) + "holds; imports"]
    for folder in sorted(imports, key=lambda f: (-level[package_of(f)], f)):
        names = ", ".join(sorted(imports[folder])) or "nothing of the project"
        parts = sorted(parts_imported(folder))
        if parts:
            names += f"; of {package_of(folder)}: " + ", ".join(parts)
        floor = str(level[package_of(folder)]) if "/" not in folder else ""
        lines.append(f"{floor:>5}  {folder + '/':<{width}}{FOLDERS[folder]}")
        lines.append(f"{'':>5}  {'':<{width}}imports: {names}")
    return "\n".join(lines)


def page_block(text: str) -> str:
    """The picture as it stands between the markers of the page."""
    start, end = text.index(BEGIN) + len(BEGIN), text.index(END)
    return text[start:end].strip().removeprefix("```").removesuffix("```").strip("\n")


def write() -> None:
    text = PAGE.read_text()
    start, end = text.index(BEGIN) + len(BEGIN), text.index(END)
    PAGE.write_text(text[:start] + "\n```\n" + picture() + "\n```\n" + text[end:])


if __name__ == "__main__":
    if "--write" in sys.argv[1:]:
        write()
    else:
        print(picture())
