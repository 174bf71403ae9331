"""The old module names of the studies that moved into folders and are still run by them:
each old file (``studies/bench_checkpoint.py``, ``bench_states.py``, ``bench_versus.py``,
``precision_checkpoint.py``) is one call of :func:`moved`, which it loads by path.

Imported under its old name, the old module is the new one (the same object).  Run as a
script (``python -m studies.bench_checkpoint``, or ``python studies/bench_checkpoint.py``,
which :mod:`studies.bench.versus` runs with an older checkout first on ``PYTHONPATH``), it
runs the new module as ``__main__``: the studies of this checkout, whatever checkout the
simulation code is imported from.  Imports nothing of the project.
"""

from __future__ import annotations

import importlib
import importlib.util
import runpy
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def _this_checkouts_studies() -> None:
    """Make ``studies`` this folder's package unless it is already (the simulation
    packages still come from ``sys.path``)."""
    known = sys.modules.get("studies")
    if known is not None and Path(getattr(known, "__file__", "")).resolve().parent == HERE:
        return
    for name in [n for n in sys.modules if n == "studies" or n.startswith("studies.")]:
        del sys.modules[name]
    spec = importlib.util.spec_from_file_location("studies", HERE / "__init__.py",
                                                  submodule_search_locations=[str(HERE)])
    package = importlib.util.module_from_spec(spec)
    sys.modules["studies"] = package
    spec.loader.exec_module(package)


def moved(old: str, new: str) -> None:
    """Answer the old module name ``old`` (its ``__name__``) with the module ``new``."""
    if old == "__main__":
        _this_checkouts_studies()
        runpy.run_module(new, run_name="__main__", alter_sys=True)
    else:
        sys.modules[old] = importlib.import_module(new)
