"""Benchmarks: the speed of the gel, the solution grid, the world and their scaling, a
checkpoint's run (alone, against an older checkout, over saved states), profiles, and the
suite that ``chemotaxis bench`` runs (:mod:`studies.bench.suite`)."""
