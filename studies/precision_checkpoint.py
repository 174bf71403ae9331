"""Moved to ``studies/numerics/precision_checkpoint.py`` (``studies.numerics.precision_checkpoint``); this file keeps the old name working, imported,
with ``python -m studies.precision_checkpoint`` and run by path (:mod:`studies.moved`)."""

import runpy
from pathlib import Path

runpy.run_path(str(Path(__file__).with_name("moved.py")))["moved"](__name__, "studies.numerics.precision_checkpoint")
