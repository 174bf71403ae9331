"""The states the campaigns spend their time in, as benchmarks: make them, then time them.

``make`` writes a checkpoint of one scene and seed at a time (a fresh run from t = 0, or
the final state an ensemble kept, copied); ``time`` runs
:func:`studies.bench.checkpoint.one_run` on each checkpoint it is given and prints one
line per state: T0 per minute, ms per step, the RKC2 stages per half move, the mechanics
passes per step by kind, the contact force calls per step, the step split by part
(gels, contact, exchange, solution, the rest), the share of the step spent outside
compiled kernels (the interpreter, :func:`compiled_share`), and the cost per gel per T0.
The load average is printed with every timing.  The states of the many-gel campaign::

    # a settled pinwheel and a settled still assembly, 21 L0 apart, at t = 4000: the final
    # states the dt 0.25 check's ensemble keeps (seeds 0 and 1 of point 2)
    python -m studies.bench.states make runs/bench/pinwheel-p2.ckpt \\
        --from runs/i40/dt0.25/four-square-random-phase-n8-seed0000.nc.final.checkpoint
    python -m studies.bench.states make runs/bench/still-p2.ckpt \\
        --from runs/i40/dt0.25/four-square-random-phase-n8-seed0001.nc.final.checkpoint
    # the colony early (t = 100) and the row early (t = 100), from a fresh run
    python -m studies.bench.states make runs/bench/colony-early.ckpt --scene sixteen-colony-n8 --t 100
    python -m studies.bench.states make runs/bench/row-early.ckpt --scene eight-row-n8 --t 100
    # the colony gathered: the final state (t = 4000) of a colony screen replica
    python -m studies.bench.states make runs/bench/colony-gathered.ckpt \\
        --from runs/i38/screen-colony/pitch18/sixteen-colony-n8-seed0000.nc.final.checkpoint
    python -m studies.bench.states time runs/bench/*.ckpt --dt 0.125 --span 10

Timings move with the load and the machine (about 2x between machines): a speed claim is
a ratio of two codes timed in turns on one machine (``studies.bench.checkpoint`` with
``PYTHONPATH`` of the other checkout).
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import numba
from numba.core.registry import CPUDispatcher

PACKAGES = ("chemotaxis", "gels", "solution_field")


def _dispatcher_slots():
    """Every (module, name) of the project's packages whose global is a compiled kernel
    (a kernel imported by name into another module is a global there too)."""
    slots = []
    for name, module in list(sys.modules.items()):
        if module is None or name.split(".")[0] not in PACKAGES:
            continue
        for attr, value in list(vars(module).items()):
            if isinstance(value, CPUDispatcher):
                slots.append((module, attr, value))
    return slots


@contextmanager
def compiled_share(counter):
    """Within the block, every call from Python into a compiled kernel of the project adds
    its wall time to ``counter["compiled"]`` and one to ``counter["calls"]``.  Kernels
    called from other kernels are compiled into them and are not seen (their time is the
    caller's).  The wrapper's own cost per call is measured first
    (``counter["overhead_per_call"]``), so the caller can take it out."""
    perf = time.perf_counter
    slots = _dispatcher_slots()
    counter.setdefault("compiled", 0.0)
    counter.setdefault("calls", 0)

    def wrap(kernel):
        def timed(*args, **kwargs):
            t = perf()
            try:
                return kernel(*args, **kwargs)
            finally:
                counter["compiled"] += perf() - t
                counter["calls"] += 1
        return timed

    # the wrapper's cost: a Python function around a no-op, timed as the kernels are
    def nothing():
        return None
    probe = wrap(nothing)
    saved = dict(counter)
    t = perf()
    for _ in range(20000):
        probe()
    counter["overhead_per_call"] = (perf() - t) / 20000
    counter.update(saved)
    for module, attr, kernel in slots:
        setattr(module, attr, wrap(kernel))
    try:
        yield counter
    finally:
        for module, attr, kernel in slots:
            setattr(module, attr, kernel)


def time_state(path, span, warmup, dt, threads):
    """One timed run of the checkpoint (:func:`studies.bench.checkpoint.one_run`), then a
    second of the same span under :func:`compiled_share`: a dict of figures."""
    from studies.bench.checkpoint import load_world, one_run
    numba.set_num_threads(threads)
    r = one_run(path, span, warmup, dt)
    world = load_world(path, dt)
    n_gels = len(world.gels)
    world.run(world.time + warmup)
    counter = {}
    with compiled_share(counter):
        start = time.perf_counter()
        world.run(world.time + span)
        wall = time.perf_counter() - start
    compiled = counter["compiled"] - counter["calls"] * counter["overhead_per_call"]
    r["interpreter_share"] = max(0.0, 1.0 - compiled / wall)
    r["kernel_calls_per_step"] = counter["calls"] / max(1, round(span / world.dt))
    r["gels"] = n_gels
    r["ms_per_gel_T0"] = 60e3 / (r["T0_per_min"] * n_gels)
    r["cells"] = int(world.grid.u.size)
    return r


def describe(label, r):
    parts = " ".join(f"{k[5:]} {100 * v:.0f}%" for k, v in r.items() if k.startswith("frac_"))
    rest = 1.0 - sum(v for k, v in r.items() if k.startswith("frac_"))
    passes = " ".join(f"{k[7:]} {v:.2f}" for k, v in r.items()
                      if k.startswith("passes_") and v)
    return (f"{label}: {r['gels']} gels, {r['cells']} cells, dt {r['dt']:.4g}, t {r['time']:.0f}: "
            f"{r['T0_per_min']:.0f} T0/min, {r['ms_per_step']:.2f} ms/step, "
            f"{r['ms_per_gel_T0']:.2f} ms per gel per T0 | stages/half {r['stages_per_half']:.2f} | "
            f"passes/step {passes} | contact/step {r['contact_per_step']:.2f} | {parts} "
            f"rest {100 * rest:.0f}% | outside kernels {100 * r['interpreter_share']:.0f}% "
            f"({r['kernel_calls_per_step']:.0f} kernel calls/step) | load {r['load']:.2f}")


def make(out, scene=None, seed=0, t=None, source=None, overrides=()):
    """Write the benchmark checkpoint ``out``: a copy of ``source`` (an ensemble's kept
    state), or ``scene`` at ``seed`` run from t = 0 to ``t``."""
    from chemotaxis.checkpoint import save_checkpoint  # the old name: any checkout has it
    from experiments.scenes import load_scene
    from experiments.scenes.world import build_world
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if source is not None:
        shutil.copyfile(source, out)
        return out
    _, spec, _ = load_scene(scene, list(overrides))
    world, _ = build_world(spec, seed)
    world.run(float(t))
    save_checkpoint(out, world, None, {"scene": scene, "seed": seed, "overrides": list(overrides),
                                       "made_by": "studies.bench.states make"})
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)
    mk = sub.add_parser("make", help="write a benchmark checkpoint")
    mk.add_argument("out")
    mk.add_argument("--from", dest="source", help="copy this kept state (a .checkpoint file)")
    mk.add_argument("--scene")
    mk.add_argument("--seed", type=int, default=0)
    mk.add_argument("--t", type=float, help="the state's time (T0), run from t = 0")
    mk.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    tm = sub.add_parser("time", help="time benchmark checkpoints")
    tm.add_argument("checkpoints", nargs="+")
    tm.add_argument("--span", type=float, default=10.0)
    tm.add_argument("--warmup", type=float, default=2.0)
    tm.add_argument("--dt", type=float, default=None)
    tm.add_argument("--threads", type=int, default=1)
    args = ap.parse_args(argv)
    if args.command == "make":
        if (args.source is None) == (args.scene is None):
            ap.error("make needs either --from FILE or --scene NAME with --t T")
        if args.scene is not None and (args.t is None or args.t <= 0):
            ap.error(f"--t must be a time > 0 (T0) with --scene, not {args.t}")
        if args.source is not None and not Path(args.source).is_file():
            ap.error(f"--from {args.source}: no such file")
        path = make(args.out, args.scene, args.seed, args.t, args.source, args.set)
        print(f"wrote {path}")
        return
    if args.span <= 0 or args.warmup < 0 or args.threads < 1:
        ap.error("--span > 0, --warmup >= 0 and --threads >= 1")
    print(f"load average {os.getloadavg()} at the start, {args.threads} thread(s)")
    for path in args.checkpoints:
        r = time_state(path, args.span, args.warmup, args.dt, args.threads)
        print(describe(Path(path).stem, r), flush=True)


if __name__ == "__main__":
    main()
