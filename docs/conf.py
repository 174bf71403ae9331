"""Sphinx configuration of the chemotaxis-gels documentation (build: python -m sphinx -W docs docs/_build)."""

import os
import sys
from importlib import metadata
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))

project = "chemotaxis-gels"
author = "the chemotaxis-gels developers"
release = metadata.version("chemotaxis-gels")
version = release

extensions = [
    "myst_nb",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "project_refs",
]
templates_path = ["_templates"]
exclude_patterns = ["_build", "jupyter_execute", ".jupyter_cache", "guide/_*.md"]
html_theme = "furo"
html_title = f"chemotaxis-gels {release}"

myst_enable_extensions = ["dollarmath", "colon_fence"]
myst_heading_anchors = 3
nb_execution_mode = "cache"
nb_execution_timeout = 600
nb_execution_raise_on_error = True
nb_execution_cache_path = str(HERE / "_build" / ".jupyter_cache")
os.environ.setdefault("MPLBACKEND", "Agg")

autosummary_generate = True
autodoc_default_options = {"members": True, "show-inheritance": True, "ignore-module-all": True,
                           "undoc-members": True}
autodoc_typehints = "none"
autodoc_member_order = "bysource"
numpydoc_show_class_members = False
numpydoc_validation_checks = set()

# Every cross-reference must resolve (a broken one fails the -W build), except those to
# other projects (no intersphinx: the build works offline) and to private helpers,
# which the API reference does not list.
nitpicky = True
nitpick_ignore_regex = [
    (r"py:.*", r"(np|numpy|xr|xarray|numba|scipy|dask|distributed|matplotlib|typing|"
               r"collections|pathlib|datetime|concurrent|abc|enum|argparse|importlib)(\..*)?"),
    (r"py:.*", r"(.*\.)?_[A-Za-z0-9].*"),
    (r"py:.*", r"(int|float|str|bool|dict|list|tuple|set|bytes|object|None|callable|"
               r"optional|array|ndarray|Path|Mapping|Sequence|Iterable|Any|dataclass)"),
]
