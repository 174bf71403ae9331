"""Studies, benchmarks and one-off scripts of the project, outside the runtime packages.

Each module is a script (``python -m studies.NAME``) that measures something: speed
(``bench*``), accuracy against run time (``accuracy``, ``accuracy_0d``), the stability
suite (``stability``), a scientific study (``study_*``), or prepares results for the
repository (``compact_results``).  The ``chemotaxis`` command runs the main ones
(``chemotaxis bench``, ``accuracy``, ``stability``).  Studies may import the runtime
packages (``experiments``, ``chemotaxis``, ``gels``, ``solution_field``, ``analysis``);
none of those imports a study, except the command line, lazily.
"""
