"""The light's answer of a turning ring (analysis.light_response, studies.light_table)."""

import numpy as np
import pytest

from analysis.light_response import (STILL_RATE, TURNING_RATE, answer, answer_counts,
                                     light_response)
from analysis.synthetic import bz_like_wave, run_dataset
from gel_errors import ParameterError
from studies.light_table import main

T_ON = 6000.0
CORNERS = np.array([[-1.0, -1.0], [1.0, -1.0], [-1.0, 1.0], [1.0, 1.0]])


def _ring(rate_before, rate_after, t_end=10000.0, dt=4.0, seed=0):
    """Four gels on a square of half side 6 turning at ``rate_before`` rad per 1000 T0 up
    to T_ON and at ``rate_after`` from then on (the angle continuous)."""
    t = np.arange(0.0, t_end + 0.5 * dt, dt)
    angle = np.where(t <= T_ON, rate_before * t, rate_before * T_ON + rate_after * (t - T_ON))
    angle = angle / 1000.0
    c, s = np.cos(angle)[:, None], np.sin(angle)[:, None]
    xy = 6.0 * np.stack([c * CORNERS[:, 0] - s * CORNERS[:, 1],
                         s * CORNERS[:, 0] + c * CORNERS[:, 1]], axis=-1) + 22.0
    mean_v = bz_like_wave(2 * np.pi * t[:, None] / 40.0 - np.array([0.0, 0.5, 1.5, 1.0]) * np.pi)
    ds = run_dataset(t, xy, mean_v=mean_v)
    ds.attrs["seed"] = seed
    return ds


@pytest.mark.parametrize("before, after, expected", [
    (0.3, 0.0, "stopped"), (0.3, 0.05, "slowed"), (0.3, 0.2, "kept"), (-0.3, 0.2, "reversed"),
    (0.0, -0.3, "started"), (0.05, 0.0, "still")])
def test_the_answer_reads_the_rates_against_the_assembly_rules_thresholds(before, after,
                                                                           expected):
    assert TURNING_RATE == pytest.approx(0.125) and STILL_RATE == pytest.approx(0.025)
    assert answer(before, after) == expected


@pytest.mark.parametrize("before, after, expected", [
    (0.3, 0.0, "stopped"), (0.3, 0.3, "kept"), (0.3, -0.3, "reversed"), (-0.4, 0.06, "slowed")])
def test_a_synthetic_ring_gives_its_rates_and_answer(before, after, expected):
    r = light_response(_ring(before, after), T_ON)
    assert r.rate_before == pytest.approx(before, abs=1e-9)
    assert r.rate_after == pytest.approx(after, abs=1e-9)
    assert r.answer == expected and r.t_end == 10000.0


def test_a_light_without_records_around_it_is_refused_naming_t_on():
    with pytest.raises(ParameterError, match="t_on"):
        light_response(_ring(0.3, 0.0, t_end=6500.0), T_ON)
    with pytest.raises(ParameterError, match="t_on"):
        light_response(_ring(0.3, 0.0), 1000.0)


def test_counts_and_the_table_of_a_dark_and_a_lit_folder(tmp_path, capsys):
    dark, lit = tmp_path / "dark", tmp_path / "lit"
    for folder, afters in ((dark, (0.3, -0.3, 0.3, 0.3)), (lit, (0.0, 0.0, 0.3))):
        folder.mkdir()  # seed 3 has no lit twin: it does not count
        for seed, (before, after) in enumerate(zip((0.3, -0.3, 0.3, 0.3), afters)):
            _ring(before, after, seed=seed).to_netcdf(folder / f"ring-seed{seed:04d}.nc")
    main([str(dark), str(lit), "--t-on", str(T_ON)])
    text = capsys.readouterr().out
    assert "| 1 | not_assembled | -0.300 | -0.300 | kept |" in text
    assert "0.000 | stopped | not_assembled |" in text
    assert "Over the 3 seeds finished in every folder." in text
    assert "| dark | 0 | 0 | 3 | 0 | 0 | 0 | 2 / 1" in text
    assert "| lit | 2 | 0 | 1 | 0 | 0 | 0 | 1 / 0" in text
    assert "the 3 rings that turned before the light: stopped or slowed 2 lit, 0 dark; 2 seeds" in text
    assert "McNemar exact p = 0.5" in text
    counts = answer_counts([light_response(_ring(0.3, 0.0), T_ON)])
    assert counts["stopped"] == 1 and sum(counts.values()) == 1


def test_two_sets_of_rings_pool_their_pairs(tmp_path, capsys):
    """A second set lit at another time (here 4000 T0): its own table, then the pairs of
    both sets together; 2 + 2 rings stopped lit, none dark: McNemar p = 2 / 2^4."""
    folders = {}
    for name, t_on, afters in (("dark", T_ON, (0.3, -0.3)), ("lit", T_ON, (0.0, 0.0)),
                               ("dark8", 4000.0, (0.3, 0.3)), ("lit8", 4000.0, (0.0, 0.0))):
        folders[name] = tmp_path / name
        folders[name].mkdir()
        for seed, after in enumerate(afters):
            ring = _ring(0.3, after, seed=seed)
            if t_on != T_ON:  # the same ring, its light 2000 T0 earlier
                ring = _ring(0.3, after, t_end=8000.0, seed=seed).assign_coords(
                    time=lambda d: d.time - 2000.0).sel(time=slice(0, None))
            ring.to_netcdf(folders[name] / f"ring-seed{seed:04d}.nc")
    main([str(folders["dark"]), str(folders["lit"]), "--t-on", str(T_ON),
          "--and", "4000", str(folders["dark8"]), str(folders["lit8"])])
    text = capsys.readouterr().out
    assert "## The light from t = 4000 T0" in text
    assert ("- lit + lit8: the 4 rings that turned before the light: stopped or slowed 4 lit, "
            "0 dark; 4 seeds only lit, 0 only dark, McNemar exact p = 0.125") in text
    with pytest.raises(SystemExit):
        main([str(folders["dark"]), str(folders["lit"]), "--t-on", str(T_ON),
              "--and", "4000", str(folders["dark8"])])
