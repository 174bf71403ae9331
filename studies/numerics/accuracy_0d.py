"""Accuracy and cost of the two reaction integrators in 0-D (issue 3, "Measure").

One element at fixed phi, no transport.  For each integrator: the period error
against scipy's Radau (rtol 1e-10, atol 1e-14) versus dt, the steps per period
and the wall time per period at a period error of 1e-3, and the ratio of steps
explicit Euler / Rosenbrock.

    python -m studies.numerics.accuracy_0d [--quick]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from analysis.oscillation import upward_crossings
from gels.bz_params import BZParams
from gels.bz_reaction import (
    check_reaction_state,
    integrate_reaction,
    radau_reference_0d,
    reaction_dt_limit,
)
from gel_errors import StabilityError

THRESHOLD = 0.05       # u on the upstroke of the spike
T_TRANSIENT = 60.0     # the first period from (0.01, 0.01) is 0.5 % long
Y0 = (0.01, 0.01)
TARGET = 1e-3          # period error at which the cost is compared

DT_SCAN = {
    "explicit_euler": [5e-4, 1e-3, 1.5e-3, 2e-3, 2.5e-3, 3e-3, 3.5e-3, 4e-3, 4.5e-3,
                       5e-3, 6e-3, 8e-3, 1e-2],
    "rosenbrock": [5e-3, 0.01, 0.02, 0.04, 0.06, 0.08, 0.1, 0.12, 0.16, 0.2],
}


def reference(phi, params, t_end):
    sol = radau_reference_0d(phi, 0.0, params, Y0, t_end, threshold=THRESHOLD)
    crossings = sol.t_events[0]
    crossings = crossings[crossings > T_TRANSIENT]
    t = np.linspace(crossings[0], crossings[1], 20001)
    u, v = sol.sol(t)
    dt_limit = reaction_dt_limit(u, v, np.full_like(u, phi), None, params)
    return float(np.mean(np.diff(crossings))), len(crossings), dt_limit


def run(scheme, phi, params, dt, t_end):
    """Period, number of crossings, fallback count, min u / q a^2, or the StabilityError."""
    u, v, phi_arr = np.array([Y0[0]]), np.array([Y0[1]]), np.array([phi])
    n_steps = int(round(t_end / dt))
    u_hist, v_hist, n_fallback = integrate_reaction(u, v, phi_arr, None, dt, n_steps,
                                                    params, scheme)
    u_rec, v_rec = u_hist[:, 0], v_hist[:, 0]
    bad = ~(np.isfinite(u_rec) & np.isfinite(v_rec)) | (u_rec <= -params.q * (1 - phi) ** 2)
    try:
        if bad.any():   # report the first bad step, as a run with checks every step would
            k = int(np.argmax(bad))
            check_reaction_state(u_hist[k], v_hist[k], phi_arr, params.q, step=k, time=k * dt)
    except StabilityError as err:
        return None, 0, n_fallback, math.nan, err
    u_min = float(u_rec[int(T_TRANSIENT / dt):].min()) / (params.q * (1 - phi) ** 2)
    crossings = upward_crossings(np.arange(len(u_rec)) * dt, u_rec, THRESHOLD)
    crossings = crossings[crossings > T_TRANSIENT]
    if crossings.size < 2:
        return math.nan, crossings.size, n_fallback, u_min, None
    return float(np.mean(np.diff(crossings))), crossings.size, n_fallback, u_min, None


def usable(period, u_min, ref_period, err):
    """A run is usable if it passed the checks, kept u >= 0 (a concentration) and
    has a period error at most TARGET."""
    return (err is None and period is not None and math.isfinite(period)
            and u_min >= 0.0 and abs(period - ref_period) / ref_period <= TARGET)


def wall_time_per_period(scheme, phi, params, dt, period, n_elements=1, periods=10):
    """Best of 3 wall times of ``periods`` periods, per period (no recording)."""
    n_steps = int(round(periods * period / dt))
    best = math.inf
    for _ in range(3):
        u = np.full(n_elements, Y0[0])
        v = np.full(n_elements, Y0[1])
        phi_arr = np.full(n_elements, phi)
        t0 = time.perf_counter()
        integrate_reaction(u, v, phi_arr, None, dt, n_steps, params, scheme,
                           record_every=n_steps)
        best = min(best, time.perf_counter() - t0)
    return best / periods


def dt_at_target(scan, order):
    """dt at which ``|period error| = TARGET``, interpolated on log-log between the last
    stable scan point below TARGET and the first above it; None if no point exceeds
    TARGET before instability (then the cost is set by stability)."""
    below = None
    for dt, err in scan:
        if err is None or not math.isfinite(err):
            return None, below
        if abs(err) <= TARGET:
            below = (dt, abs(err))
        elif below is not None:
            (d0, e0), (d1, e1) = below, (dt, abs(err))
            slope = math.log(e1 / e0) / math.log(d1 / d0)
            return d0 * (TARGET / e0) ** (1.0 / slope), below
        else:
            return None, None
    return None, below


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one case, shorter runs")
    args = parser.parse_args(argv)
    cases = [(0.139, 0.7)] if args.quick else [(0.139, 0.7), (0.0685, 0.7), (0.1, 0.8)]
    t_end = 300.0 if args.quick else 400.0

    # compile outside the timings
    for scheme in DT_SCAN:
        integrate_reaction(np.array([0.01]), np.array([0.01]), np.array([0.1]), None,
                           1e-3, 10, BZParams(), scheme)

    ratios = []
    for phi, f in cases:
        params = BZParams(f=f)
        ref_period, n_ref, dt_limit = reference(phi, params, t_end)
        print(f"\n=== phi = {phi}, f = {f}: Radau period {ref_period:.6f} "
              f"({n_ref - 1} periods averaged); explicit Euler limit 2/max|lambda| = "
              f"{dt_limit:.3e} (max|lambda| = {2 / dt_limit:.0f})")
        chosen = {}
        for scheme, order in (("explicit_euler", 1), ("rosenbrock", 2)):
            print(f"  {scheme}:")
            print(f"    {'dt':>8} {'period':>11} {'rel. error':>11} {'steps/period':>12} "
                  f"{'min u/(q a^2)':>13} {'fallback elem-steps':>19}")
            scan = []
            first_bad = None
            for dt in DT_SCAN[scheme]:
                period, n_cross, n_fallback, u_min, err = run(scheme, phi, params, dt, t_end)
                if err is not None:
                    print(f"    {dt:8.4g} {'':>11} {'unstable':>11} {ref_period / dt:12.0f}  "
                          f"{err.check} at t = {err.time:.4g}")
                    scan.append((dt, None))
                    first_bad = first_bad or dt
                    break
                rel = (period - ref_period) / ref_period
                print(f"    {dt:8.4g} {period:11.6f} {rel:11.3e} {ref_period / dt:12.0f} "
                      f"{u_min:13.3f} {n_fallback:19d}")
                scan.append((dt, rel if u_min >= 0.0 else None))
                if not usable(period, u_min, ref_period, None) and first_bad is None:
                    first_bad = dt
            dt_target, last_ok = dt_at_target(scan, order)
            if dt_target is not None:
                how = f"interpolated dt at period error {TARGET:g}: {dt_target:.4g}"
                dt_used = dt_target
            else:
                # stability-bound: bisect between the largest usable and the first unusable dt
                lo, hi = last_ok[0], first_bad
                for _ in range(5):
                    mid = 0.5 * (lo + hi)
                    period, _, _, u_min, err = run(scheme, phi, params, mid, t_end)
                    lo, hi = (mid, hi) if usable(period, u_min, ref_period, err) else (lo, mid)
                dt_used = lo
                period, _, _, u_min, _ = run(scheme, phi, params, lo, t_end)
                how = (f"never reaches period error {TARGET:g} while usable (checks pass, "
                       f"u >= 0): cost set by stability; largest usable dt {lo:.4g} "
                       f"(bisected; error {abs(period - ref_period) / ref_period:.2e}, "
                       f"min u/(q a^2) {u_min:.3f}); unusable from {hi:.4g}")
            steps = ref_period / dt_used
            wall1 = wall_time_per_period(scheme, phi, params, dt_used, ref_period)
            wall1000 = wall_time_per_period(scheme, phi, params, dt_used, ref_period,
                                            n_elements=1000, periods=2)
            chosen[scheme] = steps
            print(f"    -> {how}")
            print(f"    -> {steps:.0f} steps per period; wall time per period "
                  f"{wall1 * 1e3:.3f} ms (1 element), {wall1000 * 1e3:.1f} ms "
                  f"(1000 elements, {wall1000 / steps / 1000 * 1e9:.1f} ns per element-step)")
        ratio = chosen["explicit_euler"] / chosen["rosenbrock"]
        ratios.append(ratio)
        print(f"  ratio of steps per period, explicit Euler / Rosenbrock: {ratio:.1f} "
              f"(target >= 10)")
        eul_at_limit = ref_period / dt_limit
        print(f"  (explicit Euler at its linear limit {dt_limit:.3e}: {eul_at_limit:.0f} "
              f"steps per period, ratio {eul_at_limit / chosen['rosenbrock']:.1f})")
    print(f"\nsmallest ratio over the cases: {min(ratios):.1f}")


if __name__ == "__main__":
    main()
