"""Error against run time from saved precision runs, old code beside new on one figure.

Reads the ``.npz`` files that :mod:`studies.numerics.precision_checkpoint` writes (one run each: its
records and its wall time) and a reference run, and plots, for each code, the period error
of gel 0's mean v and the centroid error against the wall time of the run, one marker per
dt, the points of one code joined.  Prints the table it plots::

    python -m studies.numerics.precision_figure --reference ref.npz \\
        --run "6359544=old_0.125.npz" --run "6359544=old_0.0625.npz" \\
        --run "now=new_0.125.npz" --run "now=new_0.0625.npz" \\
        --out docs/work-precision-gathered-n8.png --title "..."

Wall times come from the runs themselves, so take them side by side on an idle machine.
"""

from __future__ import annotations

import argparse
import itertools

import numpy as np

from studies.numerics.precision_checkpoint import errors


def rows_of(runs, ref):
    """``(code, dt, wall, period error, centroid error)`` per run, sorted by code, then by
    dt from the largest down."""
    out = []
    for code, path in runs:
        r = dict(np.load(path))
        period_err, drift, _ = errors(r, ref)
        out.append((code, float(r["dt"]), float(r["wall"]), period_err, drift))
    return sorted(out, key=lambda row: (row[0], -row[1]))


def table(rows) -> str:
    lines = ["| code | dt | wall [s] | period error | centroid error [L0] |",
             "|---|---|---|---|---|"]
    for code, dt, wall, pe, ce in rows:
        lines.append(f"| {code} | {dt:g} | {wall:.1f} | {pe:.2e} | {ce:.2e} |")
    return "\n".join(lines)


def plot(rows, path, title=""):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
    codes = list(dict.fromkeys(row[0] for row in rows))
    for code, marker in zip(codes, itertools.cycle("osd^v")):
        mine = [row for row in rows if row[0] == code]
        wall = [row[2] for row in mine]
        for ax, col in zip(axes, (3, 4)):
            ax.plot(wall, [row[col] for row in mine], marker=marker, label=code)
            for row in mine:
                ax.annotate(f"dt {row[1]:g}", (row[2], row[col]), textcoords="offset points",
                            xytext=(4, 4), fontsize=7)
    for ax, name in zip(axes, ("period error of gel 0's mean v", "centroid error [L0]")):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall time of the run [s]")
        ax.set_ylabel(name)
        ax.legend(fontsize=8)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reference", required=True)
    ap.add_argument("--run", action="append", required=True, metavar="CODE=PATH")
    ap.add_argument("--out", required=True)
    ap.add_argument("--title", default="")
    args = ap.parse_args(argv)
    runs = []
    for item in args.run:
        code, sep, path = item.partition("=")
        if not sep or not code or not path:
            ap.error(f"--run {item!r}: expected CODE=PATH")
        runs.append((code, path))
    rows = rows_of(runs, dict(np.load(args.reference)))
    print(table(rows))
    plot(rows, args.out, args.title)
    print(f"figure: {args.out}")


if __name__ == "__main__":
    main()
