"""Scenes (TOML files shipped here), single runs, the ensemble runner and the ``chemotaxis``
command line.  The studies and benchmarks live in :mod:`studies`."""
