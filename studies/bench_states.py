"""Moved to ``studies/bench/states.py`` (``studies.bench.states``); this file keeps the old name working, imported,
with ``python -m studies.bench_states`` and run by path (:mod:`studies.moved`)."""

import runpy
from pathlib import Path

runpy.run_path(str(Path(__file__).with_name("moved.py")))["moved"](__name__, "studies.bench.states")
