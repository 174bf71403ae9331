"""Accuracy of a world's step from a checkpoint: one run, its records, and its errors
against a reference run.

Runs ``span`` T0 from a checkpoint at ``--dt`` (the checkpoint's step when not given),
recording gel 0's mean v and centroid every ``record_every`` T0, and saves them to
``--out`` (``.npz``).  With ``--reference FILE`` (an ``.npz`` of the same kind at a small
dt) it prints the errors of :mod:`studies.numerics.work_precision`: the period of gel 0's mean v
(:func:`studies.numerics.work_precision.period_of`) and the largest distance
between the two centroid paths, with the wall time and the load average.  The world is
loaded by :func:`studies.bench.checkpoint.load_world` and run by :meth:`World.run` only, so
an older checkout runs the same file (``PYTHONPATH=/old python studies/precision_checkpoint.py
...``, the file that runs this one by path)::

    python -m studies.numerics.precision_checkpoint CKPT --dt 0.015625 --out ref.npz
    python -m studies.numerics.precision_checkpoint CKPT --dt 0.125 --out new.npz --reference ref.npz

``--explicit-contact`` runs the explicit move (code with the implicit contact of issue 40).
"""

from __future__ import annotations

import argparse
import os
import time

import numba
import numpy as np

from studies.bench.checkpoint import load_world
from studies.numerics.work_precision import period_of


def run(path, span, dt=None, record_every=0.25, explicit_contact=False):
    world = load_world(path, dt)
    if explicit_contact:  # the move before issue 40: its stages cover the contact's rate
        move = getattr(world.stepper, "move", None)
        if not hasattr(move, "implicit_contact"):
            raise SystemExit("--explicit-contact: this code's move has no implicit contact")
        move.implicit_contact = False
    rows = []

    def rec(w):
        g = w.gels[0]
        rows.append((w.time, g.chemistry.record(g)["mean_v"], *g.centroid))

    start = time.perf_counter()
    world.run(world.time + span, max(world.dt, record_every), rec)
    wall = time.perf_counter() - start
    a = np.array(rows)
    return {"t": a[:, 0], "v": a[:, 1], "centroid": a[:, 2:5], "wall": wall,
            "steps": world.step_count, "dt": world.dt}


def errors(run_, ref):
    n = min(len(run_["t"]), len(ref["t"]))
    assert np.allclose(run_["t"][:n], ref["t"][:n]), "records at different times"
    p, p_ref = period_of(run_["t"][:n], run_["v"][:n]), period_of(ref["t"][:n], ref["v"][:n])
    drift = np.linalg.norm(run_["centroid"][:n] - ref["centroid"][:n], axis=1).max()
    return abs(p - p_ref) / p_ref, float(drift), p_ref


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint")
    ap.add_argument("--span", type=float, default=200.0)
    ap.add_argument("--dt", type=float, default=None)
    ap.add_argument("--out", required=True)
    ap.add_argument("--reference", default=None)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--label", default="")
    ap.add_argument("--explicit-contact", action="store_true",
                    help="the move's contact explicit (code that has the choice)")
    args = ap.parse_args(argv)
    numba.set_num_threads(args.threads)
    r = run(args.checkpoint, args.span, args.dt, explicit_contact=args.explicit_contact)
    np.savez(args.out, **r)
    line = (f"{args.label:>8} dt {r['dt']:.5g}: {args.span:.0f} T0 in {r['wall']:.1f} s "
            f"({60 * args.span / r['wall']:.0f} T0/min), load {os.getloadavg()[0]:.2f}")
    if args.reference:
        ref = dict(np.load(args.reference))
        rel, drift, p_ref = errors(r, ref)
        line += f" | period error {rel:.2e} (ref period {p_ref:.3f}), centroid error {drift:.2e} L0"
    print(line, flush=True)


if __name__ == "__main__":
    main()
