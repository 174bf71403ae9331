"""SP gels: swelling curves against R 20, photomask patterning, inputs."""

import numpy as np
import pytest

from gels import Gel, GelParams, ParameterError, box_mesh
from gels.equilibrium import swelling_equilibria
from gels.light import MaskLight, UniformLight
from gels.sp import DELTA_H_K, DELTA_S_K, SPChemistry, photostationary
from gels.stepping import SingleGelStepper


def _params(temperature):
    return GelParams(temperature=temperature, delta_h=DELTA_H_K, delta_s=DELTA_S_K)


def _analytic_stretch(temperature, c, alpha=0.01, start=None):
    params = _params(temperature)
    roots = swelling_equilibria(params, pi_coeff=-alpha * c)
    phi = roots[0] if start is None else min(roots, key=lambda r: abs(r - start))
    return (params.phi0 / phi) ** (1 / 3), phi


def test_chi0_of_the_sp_enthalpy_and_entropy_is_the_bz_default_at_20_c():
    # the issue quotes 0.338, rounded: the exact value is 0.33747
    assert _params(293.15).chi0 == pytest.approx(0.33747, abs=1e-5)


@pytest.mark.parametrize("intensity", [0.0, 0.25, 1.0])  # dark and two light levels
@pytest.mark.parametrize("temperature", [296.0, 302.0, 306.0])
def test_small_sample_swells_to_the_exact_solution_of_r20(temperature, intensity):
    chem = SPChemistry(light=UniformLight(intensity) if intensity else None,
                       c0=float(photostationary(0.5 * intensity, 0.05)))
    stretch, phi = _analytic_stretch(temperature, chem.c0)
    gel = Gel(box_mesh((3, 3, 3)), _params(temperature), chem, stretch=1.02 * stretch)
    SingleGelStepper(gel, 0.1, mechanics_substeps="auto").run(600.0)
    lam = (gel.params.phi0 / gel.element_phi) ** (1 / 3)
    # relaxation is exponential; 600 T0 leaves far less than the 1e-3 asked for
    np.testing.assert_allclose(lam, stretch, rtol=1e-3)


def test_light_shrinks_the_gel_most_near_the_transition_and_smooths_it():
    temps = np.arange(295.0, 315.0, 0.5)
    dark = np.array([_analytic_stretch(t, 0.0)[0] for t in temps])
    lit = np.array([_analytic_stretch(t, 0.909)[0] for t in temps])
    assert np.all(lit < dark)
    shrink = 1 - lit / dark
    t_transition = temps[np.argmax(-np.gradient(dark))]
    assert abs(temps[np.argmax(shrink)] - t_transition) <= 3.0
    assert np.max(-np.gradient(lit)) < np.max(-np.gradient(dark))  # smoother under light


def test_photomask_collapses_lit_regions_with_sharp_edges_and_dark_restores():
    mask = np.zeros((24, 12))
    mask[12:, :] = 1.0  # light on x >= 12
    chem = SPChemistry(light=MaskLight(mask, spacing=1.0), alpha=0.02)
    params = _params(298.15)
    stretch, _ = _analytic_stretch(298.15, 0.0)
    gel = Gel(box_mesh((16, 8, 3)), params, chem, stretch=stretch)
    stepper = SingleGelStepper(gel, 0.1, mechanics_substeps="auto")
    stepper.run(300.0)
    gel.ensure_geometry()
    x = gel.element_centroid[:, 0]
    lit, dark = chem.c > 0.5, chem.c < 0.05
    assert gel.element_phi[lit].mean() > 1.3 * gel.element_phi[dark].mean()
    # sharp edge: c jumps between neighbouring element columns
    order = np.argsort(x)
    assert np.max(np.abs(np.diff(chem.c[order]))) > 0.5
    chem.light = None
    stepper.run(1800.0)  # 1500 T0 more, in the dark (run stops at an absolute time)
    gel.ensure_geometry()
    # flat again: back to the uniform dark equilibrium
    np.testing.assert_allclose(gel.element_phi, gel.element_phi.mean(), rtol=1e-2)


def test_bad_sp_inputs_name_the_parameter():
    for kwargs, name in [({"alpha": -1}, "alpha"), ({"k_dark": 0}, "k_dark"),
                         ({"k_light": -0.1}, "k_light"), ({"c0": 1.5}, "c0")]:
        with pytest.raises(ParameterError, match=name):
            SPChemistry(**kwargs)
    with pytest.raises(ParameterError, match="intensity"):
        UniformLight(-1.0)


def test_swept_stripe_moves_the_sample_against_the_light_more_with_every_pass():
    """Frictionless floor (the bottom layer slides freely): the motion comes from the
    polymer-solvent interdiffusion alone.  Measured: -0.97 after one pass, -2.91 after two."""
    from gels.equilibrium import equilibrium_stretch
    from gels.light import MovingStripe
    params = _params(298.15)
    light = MovingStripe(width=6.0, speed=0.1, intensity=1.0, start=-6.0, period=40.0)
    gel = Gel(box_mesh((20, 6, 3)), params, SPChemistry(light=light, alpha=0.02),
              stretch=equilibrium_stretch(params), fix_floor=True)
    stepper = SingleGelStepper(gel, 0.1, mechanics_substeps="auto")
    x0 = gel.centroid[0]
    shifts = []
    for t_end in (400.0, 1200.0):  # the times of the measurements above (absolute)
        stepper.run(t_end)
        gel.ensure_geometry()
        shifts.append(gel.centroid[0] - x0)
    assert shifts[0] < -0.3  # against the light (which moves along +x)
    assert shifts[1] < 1.5 * shifts[0]  # and further with the second pass
    np.testing.assert_array_equal(gel.node_positions[gel.mesh.bottom_nodes, 2], 0.0)


def test_photomask_scene_runs_from_the_command_line_and_draws_a_top_view(tmp_path):
    import xarray as xr
    from analysis.plots import plot_top_view
    from experiments.runs.run import run_scene
    ds, path = run_scene("sp-photomask", overrides=["gel.shape=[20,20,3]", "run.t_end=60",
                                                    "run.snapshot_every=30"], out=tmp_path / "f.nc")
    snap = xr.open_dataset(path, group="snapshots")
    phi = snap.element_phi.values[-1]
    c = snap.element_c.values[-1]
    assert phi[c > 0.5].mean() > phi[c < 0.05].mean()  # lit squares collapse
    assert ds.attrs["time_scale_s"] == 5.0 and ds.attrs["length_scale_m"] == 30e-6
    out = tmp_path / "top.png"
    plot_top_view(path, out)
    assert out.stat().st_size > 1000


def test_temperature_outside_liquid_water_is_refused():
    with pytest.raises(ParameterError, match="373.15"):
        _params(400.0)


def test_unknown_mask_file_is_refused():
    from experiments.scenes.chemistry import light_from_table
    with pytest.raises(ParameterError, match="light.mask"):
        light_from_table({"kind": "mask", "mask": "/no/such/mask.npy"})


def test_scenes_give_the_measured_dh_and_ds_and_the_code_divides_by_k():
    from experiments.scenes import load_scene
    from gels.params import GelParams
    for name in ("sp-photomask", "sp-stripe", "sp-small-sample", "thermal-filaments"):
        _, scene, _ = load_scene(name)
        assert {"dh", "ds"} <= set(scene["gel"]["params"]), name
        assert not {"delta_h", "delta_s"} & set(scene["gel"]["params"]), name
        params = GelParams.from_mapping(scene["gel"]["params"])
        assert params.delta_h == DELTA_H_K == -12.462e-21 / 1.380649e-23, name
        assert params.delta_s == DELTA_S_K, name
    assert round(DELTA_H_K, 3) == -902.619


def test_dh_and_delta_h_together_are_refused():
    from gel_errors import ParameterError
    from gels.params import GelParams
    with pytest.raises(ParameterError, match="either dh or delta_h"):
        GelParams.from_mapping({"temperature": 300.0, "dh": -1e-20, "delta_h": -900.0,
                                "delta_s": -3.0})
