"""Benchmark of a world from a checkpoint: the state a campaign spends its time in.

Loads a checkpoint (``chemotaxis ensemble ... --checkpoint-every``), optionally sets
another time step, runs ``warmup`` T0 (compilation, first limits), then ``span`` T0
timed, ``repeats`` times, each from a fresh load of the same checkpoint.  Prints the
simulated T0 per wall-clock minute (median and spread), the split into the world's parts
(gels: mechanics and chemistry; contact; exchange; solution; the rest is checks, limits
and the budget), the mechanics passes per step (full geometry and force-only, when the
code has both), the contact force calls per step and the mean RKC2 stages per half move.
The load average is printed with every timing, and the process's CPU time beside the
wall time (less sensitive to a loaded machine, which takes the CPU away from a run).  With the compiled move (issue 40) its
own mechanics passes and contact evaluations are counted in, and the line adds the share
of implicit-contact moves, the Newton iterations per stage, the conjugate-gradient
iterations per Newton iteration, the force jumps accepted and the neighbour-list builds
per step; ``--explicit-contact`` runs the explicit move instead.

It uses only :func:`chemotaxis.checkpoint.load_checkpoint` (by its name before issue 41,
which every checkout has) and :meth:`World.run`, so the same file times an older checkout
side by side (``PYTHONPATH=/path/to/old python
studies/bench_checkpoint.py CKPT``, the file that runs this one by path)::

    python -m studies.bench.checkpoint CKPT [--span 20] [--dt 0.125] [--repeats 3]
        [--threads 1] [--label new] [--explicit-contact]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numba

#: GelBatch methods that run one mechanics pass over every gel (those the code has)
PASS_METHODS = ("velocity", "forces_only", "pressure_only")


def _count_stages(world, counts):
    """Count the RKC2 move's stages in ``counts["stages"]``: the symmetric stepper's move,
    or, in a checkout from before the steppers (issue 31; :mod:`studies.bench.versus` runs
    this file against an old checkout), the world's own ``_move_rkc``."""
    if not hasattr(type(world), "stepper"):
        inner_old = world._move_rkc

        def move_old(h):
            inner_old(h)
            counts["stages"] += world.n_sub
        world._move_rkc = move_old
        return
    stepper_move = getattr(world.stepper, "move", None)  # None: not the symmetric step
    if stepper_move is None:
        return
    inner = stepper_move.advance

    def move(w, h):
        inner(w, h)
        counts["stages"] += w.n_sub
    stepper_move.advance = move


def _counting(obj, name, counts, key):
    """Wrap ``obj.name`` so each call adds one to ``counts[key]``."""
    inner = getattr(obj, name)

    def counted(*args, **kwargs):
        counts[key] += 1
        return inner(*args, **kwargs)

    setattr(obj, name, counted)


def load_world(path, dt=None):
    """The world of a checkpoint, at ``dt`` when given (its clock kept: the step count is
    the checkpoint's time over the new dt)."""
    from chemotaxis.checkpoint import load_checkpoint  # the old name: any checkout has it
    world, _, _ = load_checkpoint(path)
    if dt is not None and dt != world.dt:
        world.step_count = int(round(world.time / dt))
        world.dt = float(dt)
        world.time = world.step_count * world.dt
        world.invalidate_state()
    return world


def _move_counts(world):
    """The compiled move's counters (:data:`chemotaxis.batch.move.N_COUNTS`) and its
    moves by kind, or None in code without them."""
    move = getattr(getattr(world, "stepper", None), "move", None)
    counts = getattr(move, "counts", None)
    if counts is None:
        return None
    return counts.copy(), list(move.moves or [0, 0, 0])


def one_run(path, span, warmup, dt=None, explicit_contact=False):
    """One timed run from a fresh load of ``path``: a dict of figures.  With
    ``explicit_contact`` the move's contact is explicit (code that has the choice)."""
    world = load_world(path, dt)
    if explicit_contact:
        move = getattr(getattr(world, "stepper", None), "move", None)
        if not hasattr(move, "implicit_contact"):
            raise SystemExit("--explicit-contact: this code's move has no implicit contact")
        move.implicit_contact = False
    t_start = world.time + warmup
    world.run(t_start)
    counts = {name: 0 for name in PASS_METHODS}
    counts["contact"] = 0
    counts["stages"] = 0
    for name in PASS_METHODS:
        if hasattr(world._batch, name):
            _counting(world._batch, name, counts, name)
    if world.contact is not None:
        _counting(world.contact, "forces", counts, "contact")
    _count_stages(world, counts)
    for key in world.timers:
        world.timers[key] = 0.0
    steps0 = world.step_count
    before = _move_counts(world)
    start = time.perf_counter()
    cpu = time.process_time()
    world.run(t_start + span)
    wall = time.perf_counter() - start
    cpu = time.process_time() - cpu
    steps = world.step_count - steps0
    out = {"T0_per_min": 60.0 * span / wall, "ms_per_step": 1e3 * wall / steps,
           "T0_per_cpu_min": 60.0 * span / cpu, "cpu_ms_per_step": 1e3 * cpu / steps,
           "dt": world.dt, "time": world.time, "steps": steps,
           **{f"passes_{n}": counts[n] / steps for n in PASS_METHODS},
           "contact_per_step": counts["contact"] / steps,
           "stages_per_half": counts["stages"] / (2 * steps),
           **{f"frac_{k}": v / wall for k, v in world.timers.items()},
           "load": os.getloadavg()[0]}
    after = _move_counts(world)
    if after is not None:  # the compiled move's passes and contact evaluations are its own
        from chemotaxis.move_kernel import (COUNT_BUILDS, COUNT_CG, COUNT_CONTACT,
                                            COUNT_JUMPS, COUNT_NEWTON, COUNT_PASSES,
                                            COUNT_STAGES)
        c0, m0 = before if before is not None else (0.0 * after[0], [0, 0, 0])
        c, m = after[0] - c0, [a - b for a, b in zip(after[1], m0)]
        implicit_stages = max(1.0, c[COUNT_STAGES])
        out.update({"passes_forces_only": out["passes_forces_only"] + c[COUNT_PASSES] / steps,
                    "contact_per_step": out["contact_per_step"] + c[COUNT_CONTACT] / steps,
                    "list_builds_per_step": c[COUNT_BUILDS] / steps,
                    "implicit_moves": m[1] / max(1, sum(m[:2])), "fallbacks": m[2],
                    "newton_per_stage": c[COUNT_NEWTON] / implicit_stages,
                    "cg_per_newton": c[COUNT_CG] / max(1.0, c[COUNT_NEWTON]),
                    "jumps_per_step": c[COUNT_JUMPS] / steps})
    return out


def summary(runs):
    """Median run (by T0/min) with the spread of T0/min over all runs."""
    rates = sorted(r["T0_per_min"] for r in runs)
    med = statistics.median(rates)
    best = min(runs, key=lambda r: abs(r["T0_per_min"] - med))
    return dict(best, T0_per_min=med, T0_per_min_min=rates[0], T0_per_min_max=rates[-1])


def describe(label, r):
    parts = " ".join(f"{k[5:]} {100 * v:4.1f}%" for k, v in r.items() if k.startswith("frac_"))
    passes = " ".join(f"{k[7:]} {v:.2f}" for k, v in r.items()
                      if k.startswith("passes_") and v)
    move = ""
    if "implicit_moves" in r:
        move = (f" | implicit moves {100 * r['implicit_moves']:.0f}% (fallbacks "
                f"{r['fallbacks']}), Newton/stage {r['newton_per_stage']:.2f}, CG/Newton "
                f"{r['cg_per_newton']:.2f}, jumps/step {r['jumps_per_step']:.2f}, list "
                f"builds/step {r['list_builds_per_step']:.3f}")
    return (f"{label:>8} dt {r['dt']:.4g} t {r['time']:.0f}: {r['T0_per_min']:.0f} T0/min "
            f"[{r['T0_per_min_min']:.0f}, {r['T0_per_min_max']:.0f}], {r['ms_per_step']:.2f} "
            f"ms/step ({r['T0_per_cpu_min']:.0f} T0 per CPU minute, {r['cpu_ms_per_step']:.2f} "
            f"CPU ms/step) | passes/step {passes} | contact/step {r['contact_per_step']:.2f} | "
            f"stages/half {r['stages_per_half']:.2f} | {parts} | load {r['load']:.2f}{move}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint")
    ap.add_argument("--span", type=float, default=20.0)
    ap.add_argument("--warmup", type=float, default=2.0)
    ap.add_argument("--dt", type=float, default=None)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--label", default="")
    ap.add_argument("--explicit-contact", action="store_true",
                    help="the move's contact explicit, its stages covering the contact's rate "
                         "(the move before issue 40; code that has the choice)")
    ap.add_argument("--profile", type=float, default=0.0,
                    help="then this many T0 under cProfile: the kernels' shares")
    args = ap.parse_args(argv)
    if args.span <= 0 or args.warmup < 0 or args.repeats < 1 or args.threads < 1:
        ap.error("--span > 0, --warmup >= 0, --repeats >= 1 and --threads >= 1")
    numba.set_num_threads(args.threads)
    print(f"load average {os.getloadavg()[0]:.2f} at the start, {args.threads} thread(s)")
    runs = [one_run(args.checkpoint, args.span, args.warmup, args.dt, args.explicit_contact)
            for _ in range(args.repeats)]
    r = summary(runs)
    print(describe(args.label, r), flush=True)
    ceiling_line(args.checkpoint)
    if args.profile > 0:
        profile_kernels(args.checkpoint, args.profile, args.dt)
    return r


def ceiling_line(path):
    """The mechanics pass against the ceiling of :mod:`studies.numerics.mechanics_ceiling` (only
    with code that has it)."""
    try:
        from studies.numerics.mechanics_ceiling import ceiling, pass_rate
    except ImportError:
        return
    from chemotaxis.checkpoint import load_checkpoint  # the old name: any checkout has it
    world, _, _ = load_checkpoint(path)
    if not hasattr(world._batch, "forces_only"):  # code from before the one-pass kernels
        return
    world._mechanics_state()
    for full, kind in ((False, "force-only"), (True, "full")):
        rate, best = pass_rate(world, full)
        top = ceiling(kind)
        print(f"  {kind} pass: {1e6 * best:.0f} us, {rate:.2f} GFlop/s, {100 * rate / top:.0f} % "
              f"of a plain kernel of its intensity ({top:.2f} GFlop/s), load "
              f"{os.getloadavg()[0]:.2f}", flush=True)


def profile_kernels(path, span, dt=None):
    """``span`` T0 from the checkpoint under cProfile: the compiled kernels' own times per
    step (:func:`studies.bench.profile_world.kernel_rows`)."""
    import cProfile
    import pstats
    from studies.bench.profile_world import kernel_rows
    world = load_world(path, dt)
    world.run(world.time + 1.0)
    steps0, t_end = world.step_count, world.time + span
    profile = cProfile.Profile()
    profile.enable()
    world.run(t_end)
    profile.disable()
    steps = world.step_count - steps0
    stats = pstats.Stats(profile)
    total, rows = kernel_rows(stats)
    print(f"profiled {total:.3f} s over {steps} steps (load {os.getloadavg()[0]:.2f}):")
    for own, calls, name in rows[:14]:
        print(f"  {name:52s} {calls / steps:6.2f} calls/step {1e6 * own / steps:8.1f} us/step "
              f"{100 * own / total:5.1f} %")
    stats.sort_stats("tottime").print_stats(12)


if __name__ == "__main__":
    main()
