"""The regime map of a screen of four-gel ensembles, one row per point (issue 26, item 3):
the command line of :mod:`analysis.screen_table`, which computes it.

Prints the Markdown table and, with ``--figure``, draws R against time, one panel per
point (``chemotaxis screen`` writes the same for a screen it ran).

    python -m studies.screen_table DIR [DIR ...] [--window 2000] [--figure PATH]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from analysis.screen_table import (CLOSED_FRACTION, CLOSED_GAP, closed_assembly,  # noqa: F401
                                   plot, point_rows, radius, replica_row, table)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+")
    ap.add_argument("--window", type=float, default=2000.0)
    ap.add_argument("--figure", default=None)
    args = ap.parse_args(argv)
    points = [(Path(f).name, point_rows(f, args.window)) for f in args.folders]
    print(table(points, args.window))
    if args.figure:
        plot(args.folders, args.figure)


if __name__ == "__main__":
    main()
