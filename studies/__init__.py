"""Studies, benchmarks and one-off scripts of the project, outside the runtime packages,
in folders by kind: :mod:`studies.bench` (speed), :mod:`studies.numerics` (accuracy and
stability) and :mod:`studies.science` (scientific studies).  Each module is a script
(``python -m studies.KIND.NAME``); the ``chemotaxis`` command runs the main ones
(``chemotaxis bench``, ``accuracy``, ``stability``).  The tables of the Results page are
commands of their own (``chemotaxis table``, ``chemotaxis compact``), made in
:mod:`analysis` and :mod:`experiments`.

The four checkpoint tools that runs in progress call by their old names keep them
(``studies.bench_checkpoint``, ``bench_states``, ``bench_versus``,
``precision_checkpoint``; :mod:`studies.moved`).  Studies may import the runtime packages
(``experiments``, ``chemotaxis``, ``gels``, ``solution_field``, ``analysis``); none of those
imports a study: the command line reaches its three by module name.
"""
