"""Stability suite: stiff and extreme cases, each run briefly with every check on.

Each case either runs stably with sane physics (phi in (0, 1), u >= -1e-9, all values
finite and bounded, the activator budget closed) or stops at the first bad step with
a :class:`gel_errors.StabilityError` naming the check.  Nothing may run on silently.
The expected outcome of every case is stated here and asserted by the test suite.

    python -m studies.numerics.stability        (prints the table)
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from gels import Gel, GelParams, box_mesh
from gels.bz import BZChemistry
from gels.bz_params import BZParams
from gels.equilibrium import equilibrium_stretch
from gel_errors import StabilityError
from gels.light import UniformLight
from gels.sp import DELTA_H_K, DELTA_S_K
from gels.stepping import SingleGelStepper


@dataclass
class Case:
    name: str
    expect: str  # "stable" or the name of the check that must stop it ("a|b": either)
    gel_params: dict = field(default_factory=dict)
    bz_params: dict = field(default_factory=dict)
    chem: dict = field(default_factory=dict)
    shape: tuple = (4, 4, 4)
    dt: float = 0.02
    t_end: float = 100.0
    world: str | None = None  # "contact" or "wall": a two-gel or wall world
    scene: str | None = None  # a lone-gel scene, run with its own [run] settings
    overrides: tuple = ()


CASES = [
    Case("default", "stable"),
    Case("eps_0.01", "stable", bz_params={"eps": 0.01}),
    Case("q_1e-6", "stable", bz_params={"q": 1e-6}),
    Case("f_near_onset_0.62", "stable", bz_params={"f": 0.62}),
    Case("f_near_upper_end_2.0", "stable", bz_params={"f": 2.0}),
    Case("very_swollen_chi0_0", "stable", gel_params={"chi0": 0.0}),
    Case("nearly_collapsed_chi0_0.7", "stable", gel_params={"chi0": 0.7}),
    Case("hot_T_320K", "stable", gel_params={"temperature": 320.0, "delta_h": DELTA_H_K,
                                             "delta_s": DELTA_S_K}),
    Case("large_chi_star_0.5", "stable", bz_params={"chi_star": 0.5}),
    Case("strong_light_0.05", "stable", chem={"light": 0.05}),
    Case("high_initial_u_1.0", "stable", chem={"u0": 1.0}),
    Case("one_element_thick", "stable", shape=(6, 6, 2)),
    Case("explicit_euler_dt_above_limit", "dt_above_reaction_limit",
         chem={"integrator": "explicit_euler"}, dt=0.01),
    Case("explicit_euler_at_its_limit", "stable", chem={"integrator": "explicit_euler"},
         dt=0.0025, t_end=30.0),
    Case("dt_above_transport_limit", "dt_above_transport_limit", dt=0.5),
    Case("gels_pressed_into_contact", "stable", world="contact", t_end=40.0),
    Case("gel_against_side_wall", "stable", world="wall", t_end=40.0),
    # heating 5x faster collapses the gel within a few steps: with the limit estimated
    # every 200 steps only, an element is crushed (the check stops the run near t = 12);
    # whether its corner Jacobian or its phi fails first is decided by round-off (a start
    # stretch 2 ulp away turns one into the other); re-estimating the limit whenever an
    # element's phi moved 10 % keeps the run stable
    Case("homeostat_fast_heating_1.0", "inverted_element|phi_range", scene="thermal-filaments",
         overrides=("chemistry.heating_rate=1.0",), t_end=200.0),
    Case("homeostat_fast_heating_1.0_limit_phi_change", "stable", scene="thermal-filaments",
         overrides=("chemistry.heating_rate=1.0", "run.limit_phi_change=0.1"), t_end=200.0),
    Case("homeostat_stiff_filaments_0.01", "inverted_element", scene="thermal-filaments",
         overrides=("filaments.kb=0.01", "filaments.ka=0.01"), t_end=200.0),
    Case("homeostat_dt_above_collapsed_limit", "dt_above_mechanical_limit",
         scene="thermal-filaments",
         overrides=("run.dt=0.1", "run.mechanics_substeps=1", "run.limit_every=50"),
         t_end=200.0),
]


def _scene_gel(case):
    from experiments.scenes import load_scene
    from experiments.single_gel import build_gel
    _, scene, _ = load_scene(case.scene, case.overrides)
    run = scene.get("run", {})
    stepper = SingleGelStepper(build_gel(scene), run.get("dt", case.dt),
                               mechanics_substeps=run.get("mechanics_substeps", "auto"),
                               limit_every=run.get("limit_every", 200),
                               limit_phi_change=run.get("limit_phi_change") or None)
    return stepper


def _lone_gel(case):
    params = GelParams(**case.gel_params)
    chem = dict(case.chem)
    light = chem.pop("light", None)
    chemistry = BZChemistry(BZParams(**case.bz_params), seed=0,
                            light=UniformLight(light) if light else None, **chem)
    return Gel(box_mesh(case.shape), params, chemistry, stretch=equilibrium_stretch(params))


def _world(case):
    from chemotaxis.contact import Contact
    from chemotaxis.world import World
    from solution_field import SolutionGrid
    params = GelParams()
    stretch = equilibrium_stretch(params)
    width = (case.shape[0] - 1) * stretch

    def gel_at(x, y):
        g = Gel(box_mesh(case.shape), params, BZChemistry(seed=int(x)), stretch=stretch)
        g.node_positions = np.ascontiguousarray(g.node_positions + np.array([x - width / 2, y - width / 2, 0]))
        g.update_geometry()
        return g

    box = (20.0, 12.0, 8.0)
    if case.world == "contact":
        gels = [gel_at(10 - width / 2 - 0.15, 6.0), gel_at(10 + width / 2 + 0.15, 6.0)]
    else:
        gels = [gel_at(width / 2 + 1.05, 6.0), gel_at(15.0, 6.0)]
    grid = SolutionGrid(tuple(int(b) for b in box), 1.0)
    return World(gels, grid, Contact(box=box), dt=case.dt)


def _sane(gels, world=None):
    problems = []
    for gi, g in enumerate(gels):
        g.ensure_geometry()
        if not np.isfinite(g.node_positions).all():
            problems.append(f"gel {gi}: non-finite positions")
        if not (0 < g.element_phi.min() and g.element_phi.max() < 1):
            problems.append(f"gel {gi}: phi outside (0, 1)")
        if getattr(g.chemistry, "U", None) is None:
            continue
        u = g.chemistry.U / g.element_volume
        v = g.chemistry.W / g.element_volume
        if not (np.isfinite(u).all() and np.isfinite(v).all()):
            problems.append(f"gel {gi}: non-finite u or v")
        if u.min() < -1e-9 or v.min() < -1e-9:
            problems.append(f"gel {gi}: negative u {u.min():.3g} or v {v.min():.3g}")
        if max(u.max(), v.max()) > 10.0:
            problems.append(f"gel {gi}: u or v above 10")
    if world is not None and world.budget["max_step_residual"] > 1e-12:
        problems.append(f"budget residual {world.budget['max_step_residual']:.3g}")
    return problems


def run_case(case: Case) -> dict:
    start = time.perf_counter()
    outcome, detail = "stable", ""
    try:
        if case.world:
            world = _world(case)
            world.run(case.t_end)
            gels = world.gels
        elif case.scene:
            world = None
            stepper = _scene_gel(case)
            gels = [stepper.gel]
            stepper.run(case.t_end)
        else:
            world = None
            gel = _lone_gel(case)
            SingleGelStepper(gel, case.dt, mechanics_substeps="auto").run(case.t_end)
            gels = [gel]
        problems = _sane(gels, world)
        if problems:
            outcome, detail = "insane", "; ".join(problems)
        else:
            phi = np.concatenate([g.element_phi for g in gels])
            detail = f"phi in [{phi.min():.4f}, {phi.max():.4f}]"
    except StabilityError as err:
        outcome, detail = err.check, str(err)
    return {"case": case.name, "expect": case.expect, "outcome": outcome, "detail": detail,
            "wall_s": time.perf_counter() - start, "ok": outcome in case.expect.split("|")}


def main():
    print(f"{'case':34s} {'expected':26s} {'outcome':26s} {'s':>6}  detail")
    for case in CASES:
        r = run_case(case)
        mark = "ok" if r["ok"] else "MISMATCH"
        print(f"{r['case']:34s} {r['expect']:26s} {r['outcome']:26s} {r['wall_s']:6.1f}  "
              f"{mark}: {r['detail'][:110]}")


if __name__ == "__main__":
    main()
