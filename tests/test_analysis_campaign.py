"""The campaign's tables (analysis.campaign, chemotaxis table campaign): settled seeds,
Wilson intervals and the binomial test against hand-computed values, the frequency ratio,
the classes against time and the seed-by-seed comparison of item 2."""

import json
import math

import numpy as np
import pytest
import xarray as xr

from analysis.assembly import AssemblyVerdict
from analysis.campaign import (SeedResult, chirality_split, class_timeline, compare_ensembles,
                               comparison_text, folder_replicas, frequency_ratio, group_counts,
                               load_replicas, means_agree, mean_and_spread, seed_result,
                               seed_results, summary_text, timeline_ends, timeline_text)
from gel_errors import ParameterError
from tests.test_analysis_assembly import _square, _steady


def _verdict(cls, chirality="none", frequency=0.02, R=10.0, cycle_touch=1.0, wave="none",
             opposite=None):
    v = AssemblyVerdict(cls, 2000.0, (1000.0, 2000.0), assembled=cls != "not_assembled",
                        frequency=frequency, R=R, cycle_touch=cycle_touch, record_touch=0.3,
                        chirality=chirality, wave=wave, wave_opposite_rotation=opposite)
    v.turn = {"ccw": 0.5, "cw": -0.5}.get(chirality, 0.0)
    return v


def _results(classes, **kwargs):
    return [SeedResult(k, _verdict(c, **kwargs), _verdict(c, **kwargs)) for k, c in enumerate(classes)]


def _wilson(k, n, z=1.959963984540054):
    """The closed form: (k + z^2/2 +- z sqrt(k (n - k) / n + z^2 / 4)) / (n + z^2)."""
    centre = k + z * z / 2.0
    half = z * math.sqrt(k * (n - k) / n + z * z / 4.0)
    return (centre - half) / (n + z * z), (centre + half) / (n + z * z)


def test_the_counts_carry_wilson_intervals_that_match_the_closed_form():
    results = _results(["pinwheel"] * 9 + ["still"] * 5 + ["assembled_unsteady"] * 3
                       + ["not_assembled"] * 15)
    counts = group_counts(results)
    k, fraction, lo, hi = counts["pinwheel"]
    assert (k, fraction) == (9, 9 / 32)
    assert (lo, hi) == pytest.approx(_wilson(9, 32), abs=1e-9)
    assert (lo, hi) == pytest.approx((0.1556, 0.4537), abs=5e-4)   # by hand, z = 1.96
    assert counts["still"][0] == 5 and counts["other"][0] == 18
    assert counts["other"][2:] == pytest.approx(_wilson(18, 32), abs=1e-9)
    # 0 of n and n of n stay inside [0, 1]
    none = group_counts(_results(["still"] * 8))
    assert none["pinwheel"][2] == 0.0 and none["pinwheel"][3] == pytest.approx(_wilson(0, 8)[1])
    assert none["still"][3] == pytest.approx(1.0)


def test_the_chirality_split_is_tested_against_an_even_split():
    results = _results(["pinwheel"] * 7, chirality="ccw") + _results(["pinwheel"] * 2, chirality="cw")
    ccw, cw, p = chirality_split(results)
    # two-sided: 2 P(X >= 7) for X ~ Bin(9, 1/2) = 2 (36 + 9 + 1) / 512
    assert (ccw, cw) == (7, 2) and p == pytest.approx(92 / 512, rel=1e-9)
    assert chirality_split(_results(["pinwheel"] * 2, chirality="cw")
                           + _results(["pinwheel"] * 2, chirality="ccw"))[2] == pytest.approx(1.0)
    assert math.isnan(chirality_split(_results(["still"]))[2])


def test_the_frequency_ratio_is_the_ratio_of_means_with_a_reproducible_bootstrap():
    pins = [SeedResult(k, _verdict("pinwheel", "cw", frequency=f), None)
            for k, f in enumerate([0.024, 0.0236, 0.025, 0.0244])]
    still = [SeedResult(10 + k, _verdict("still", frequency=f), None)
             for k, f in enumerate([0.0204, 0.0205, 0.0203, 0.0206])]
    ratio, lo, hi = frequency_ratio(pins + still)
    assert ratio == pytest.approx(np.mean([0.024, 0.0236, 0.025, 0.0244])
                                  / np.mean([0.0204, 0.0205, 0.0203, 0.0206]))
    assert lo < ratio < hi and hi - lo < 0.1
    assert frequency_ratio(pins + still) == (ratio, lo, hi)   # fixed seed
    assert all(math.isnan(x) for x in frequency_ratio(pins))


def test_a_seed_is_settled_when_its_class_is_the_same_now_and_1000_T0_before():
    # the square touches until t ~ 1250 and drifts apart after: pinwheel at 1000, other later
    drifting = _square(_steady(-0.7), drift=4e-4)
    early = seed_result(0, drifting.sel(time=slice(None, 2000.0)))
    assert early.end.cls == "not_assembled" and early.before.cls == "pinwheel"
    assert not early.settled
    late = seed_result(1, drifting)
    assert late.before.cls == late.end.cls == "not_assembled" and late.settled
    short = seed_result(2, drifting.sel(time=slice(None, 900.0)))
    assert short.before is None and not short.settled


def test_the_classes_against_time_show_when_a_replica_changes():
    replicas = [(0, _square(_steady(-0.7), drift=4e-4)), (1, _square(_steady(0.7)))]
    ends, rows = class_timeline(replicas)
    np.testing.assert_array_equal(ends, np.arange(1000.0, 3001.0, 500.0))
    assert rows[0] == ["P", "n", "n", "n", "n"]
    assert rows[1] == ["P", "P", "P", "P", "P"]
    text = timeline_text(ends, rows)
    assert "| P count | 2 | 1 | 1 | 1 | 1 |" in text and "| n count | 0 | 1 | 1 | 1 | 1 |" in text
    np.testing.assert_array_equal(timeline_ends(0.0, 1800.0), [1000.0, 1500.0, 1800.0])
    with pytest.raises(ParameterError):
        timeline_ends(0.0, 1800.0, step=0.0)


def test_the_summary_names_each_pinwheel_and_its_wave():
    results = (_results(["pinwheel"], chirality="cw", wave="ccw", opposite=True)
               + _results(["still", "not_assembled"]))
    text = summary_text(results)
    assert "| pinwheel | 1 | 0.333 |" in text and "| other | 1 | 0.333 |" in text
    assert "seed 0: cw" in text and "against its rotation: True" in text
    assert "settled (same class at the end and 1000 T0 before): 3 of 3" in text


def test_mean_and_spread_and_the_agreement_of_means():
    assert mean_and_spread([1.0, 2.0, 3.0]) == pytest.approx((2.0, 1.0))
    assert math.isnan(mean_and_spread([4.0])[1])
    assert means_agree((10.0, 0.5), (10.4, 0.2))
    assert not means_agree((10.0, 0.5), (10.6, 0.2))
    assert means_agree((10.0, float("nan")), (10.1, 0.2))
    assert not means_agree((10.0, float("nan")), (10.1, float("nan")))


def _ensemble(classes, R):
    return [SeedResult(k, _verdict(c, R=r), None) for k, (c, r) in enumerate(zip(classes, R))]


def test_item_2_takes_the_larger_dt_when_7_of_8_classes_and_the_means_agree():
    base = ["pinwheel", "still", "still", "not_assembled", "pinwheel", "still", "still", "still"]
    R = [10.0, 11.0, 11.5, 12.0, 10.2, 11.2, 11.4, 11.6]
    seven = list(base)
    seven[3] = "still"
    c = compare_ensembles(_ensemble(base, R), _ensemble(seven, [r + 0.1 for r in R]))
    assert c.agree == 7 and c.use_larger
    six = list(seven)
    six[0] = "still"
    c = compare_ensembles(_ensemble(base, R), _ensemble(six, R))
    assert c.agree == 6 and not c.use_larger
    # classes all agree but R moves by more than its spread (sd 0.66)
    c = compare_ensembles(_ensemble(base, R), _ensemble(base, [r + 1.0 for r in R]))
    assert c.agree == 8 and not c.quantities["R"][2] and not c.use_larger
    text = comparison_text(c, ("dt0.125", "dt0.0625"))
    assert "classes agree in 8 of 8 seeds" in text and "use the smaller step (dt0.0625)" in text
    # only the seeds both hold are compared
    c = compare_ensembles(_ensemble(base, R), _ensemble(base[:5], R[:5]))
    assert c.seeds == [0, 1, 2, 3, 4]
    with pytest.raises(ParameterError):
        compare_ensembles(_ensemble(base, R), [])


def test_a_folder_is_read_through_its_manifest(tmp_path):
    ds = _square(_steady(0.7), t_end=1200.0)
    ds.attrs["seed"] = 3
    ds.to_netcdf(tmp_path / "x-seed0003.nc")
    ds.to_netcdf(tmp_path / "x-seed0004.nc")
    assert [s for s, _ in folder_replicas(tmp_path)] == [3, 3]      # no manifest: attributes
    manifest = {"seeds": {"3": {"state": "done", "file": "x-seed0003.nc"},
                          "4": {"state": "running", "file": "x-seed0004.nc"}}}
    (tmp_path / "manifest.json").write_text(json.dumps(manifest))
    replicas = load_replicas(tmp_path)
    assert [s for s, _ in replicas] == [3] and replicas[0][1].sizes["time"] == 601
    with pytest.raises(ParameterError):
        folder_replicas(tmp_path / "missing")


def test_the_seeds_a_failed_check_stopped_are_named_with_their_check_and_time(tmp_path, capsys):
    from analysis.campaign import failures_note, folder_failures
    from experiments.tables import run
    assert failures_note(tmp_path) is None                        # no manifest
    ds = _square(_steady(0.7), t_end=1200.0)
    ds.to_netcdf(tmp_path / "x-seed0003.nc")
    reason = ("stopped by a failed check at t = 812.5: stability check 'inverted_element' "
              "failed, at gel 1 element 7, step 6500, t = 812.5: value -0.02")
    manifest = {"seeds": {"3": {"state": "done", "file": "x-seed0003.nc"},
                          "5": {"state": "failed", "check": "inverted_element",
                                "stop_reason": reason},
                          "4": {"state": "failed", "error_type": "MemoryError"},
                          "6": {"state": "running"}}}
    (tmp_path / "manifest.json").write_text(json.dumps(manifest))
    assert [(s, c) for s, c, _ in folder_failures(tmp_path)] == [(4, "MemoryError"),
                                                                  (5, "inverted_element")]
    note = ("2 seed(s) stopped by a failed check or an error, left out of the tables: "
            "seed 4 (MemoryError), "
            "seed 5 (inverted_element, t = 812.5)")
    assert failures_note(tmp_path) == note
    # seed 5 run on elsewhere and read from there (analysis.stand_ins): only seed 4 left out
    assert failures_note(tmp_path, replaced=[5]) == (
        "2 seed(s) stopped by a failed check or an error, read from a stand-in below, except "
        "seed(s) 4, left out of the tables: seed 4 (MemoryError), seed 5 (inverted_element, "
        "t = 812.5)")
    run(["campaign", str(tmp_path)])
    assert f"- {note}" in capsys.readouterr().out


def test_the_study_prints_the_tables_and_draws_the_figure(tmp_path, capsys):
    from experiments.tables import run
    main = lambda argv: run(["campaign", *argv])  # noqa: E731 (chemotaxis table campaign)
    folder = tmp_path / "point"
    folder.mkdir()
    for seed, total in ((0, -0.7), (1, 0.0)):
        ds = _square(_steady(total))
        ds.attrs["seed"] = seed
        ds.to_netcdf(folder / f"x-seed{seed:04d}.nc")
    main([str(folder), "--figures", str(tmp_path / "fig")])
    out = capsys.readouterr().out
    assert "| 0 | pinwheel | pinwheel | True |" in out and "| 1 | still | still | True |" in out
    assert "old: ring state" in out
    assert "extension (item 3): settled 2 of 2 (need 2): stop; not settled: none" in out
    assert (tmp_path / "fig" / "point_classes.png").stat().st_size > 1000
    main(["--compare", str(folder), str(folder)])
    assert "classes agree in 2 of 2 seeds" in capsys.readouterr().out
    main(["--versus", str(folder), str(folder)])
    assert "| pinwheel | 1 of 2 " in capsys.readouterr().out
    with pytest.raises(ParameterError):
        main([str(folder), "--assembled-fraction", "2"])


def test_analyze_prints_the_assembly_rule_for_squares_with_gaps(tmp_path):
    from analysis import analyze
    for seed, total in ((0, -0.7), (1, 0.0)):
        ds = _square(_steady(total))
        ds.attrs["seed"] = seed
        ds.to_netcdf(tmp_path / f"x-seed{seed:04d}.nc")
    text, _ = analyze([tmp_path], figures=False, echo=False)
    rows = [line.split() for line in text.splitlines() if line.startswith("assembly x-seed")]
    assert [r[2] for r in rows] == ["pinwheel", "still"]
    assert "assembly | pinwheel | 1 | 0.500 |" in text
    no_gaps = tmp_path / "old"
    no_gaps.mkdir()
    _square().drop_vars("surface_gap").to_netcdf(no_gaps / "y.nc")
    text, _ = analyze([no_gaps], figures=False, echo=False)
    assert "assembly replica" not in text and "assembly rule" not in text


def test_the_extension_plan_lists_the_seeds_not_settled():
    from analysis.campaign import extension_plan, extension_text
    results = [SeedResult(k, _verdict("still"), _verdict("still" if k < 30 else "pinwheel"))
               for k in range(32)]
    assert extension_plan(results) == ([30, 31], True)
    assert extension_plan(results, need=31) == ([30, 31], False)
    assert extension_plan(results[:29], need=30) == ([], True)     # fewer than 30: all settled
    assert extension_text(results) == "settled 30 of 32 (need 30): stop; not settled: 30,31"
    with pytest.raises(ParameterError):
        extension_plan(results, need=-1)


def test_two_scenes_are_contrasted_with_fishers_exact_test():
    from analysis.campaign import contrast_ensembles, contrast_text
    walls = _results(["pinwheel"] * 10 + ["still"] * 6, chirality="cw")
    open_box = _results(["pinwheel"] * 2 + ["still"] * 14)
    c = contrast_ensembles(walls, open_box)
    (ka, na, lo, hi), (kb, nb, _, _), p = c["pinwheel"]
    assert (ka, na, kb, nb) == (10, 16, 2, 16)
    assert (lo, hi) == pytest.approx(_wilson(10, 16), abs=1e-9)
    # hypergeometric by hand: 12 pinwheels among 32, 16 in each scene; the two-sided p sums
    # the tables at most as likely as the one seen (10 or more, or 2 or fewer, in the walls)
    def h(k):
        return math.comb(12, k) * math.comb(20, 16 - k) / math.comb(32, 16)
    assert p == pytest.approx(sum(h(k) for k in (0, 1, 2, 10, 11, 12)), rel=1e-9)
    assert c["chirality"][0][:2] == (0, 10) and c["chirality"][0][2] == pytest.approx(2 / 1024)
    assert "| pinwheel | 10 of 16 " in contrast_text(walls, open_box, ("walls", "open"))


def _late_turn(t):
    """Still until t = 2500, then turning by 0.5 rad per 1000 T0."""
    return np.where(t > 2500.0, 5e-4 * (t - 2500.0), 0.0)


def _folder(path, seeds, t_end, scene="x", theta=_late_turn):
    path.mkdir()
    entries = {}
    for seed in seeds:
        ds = _square(theta, t_end=t_end)
        ds.attrs["seed"] = seed
        ds.to_netcdf(path / f"x-seed{seed:04d}.nc")
        entries[str(seed)] = {"state": "done", "file": f"x-seed{seed:04d}.nc"}
    (path / "manifest.json").write_text(json.dumps(
        {"scene": scene, "overrides": [], "scene_toml": "", "seeds": entries}))
    return path


def test_an_extension_replaces_the_seeds_it_runs_further_and_nothing_else(tmp_path):
    from analysis.extensions import extend_replicas, load_extended
    base = _folder(tmp_path / "base", [0, 1], 3000.0)
    later = _folder(tmp_path / "later", [1], 5000.0)
    replicas, notes = load_extended(base, [later])
    ends = {seed: float(ds["time"].values[-1]) for seed, ds in replicas}
    assert ends == {0: 3000.0, 1: 5000.0}
    assert notes == ["seeds 1 extended to 5000 T0 by later"]
    results = {r.seed: r for r in seed_results(replicas)}
    assert results[0].end.cls != "pinwheel" and results[1].end.cls == "pinwheel"
    # another scene's folder is not an extension of this one
    other = _folder(tmp_path / "other", [1], 5000.0, scene="y")
    assert load_extended(base, [other])[1] == []
    short = load_replicas(base)
    # a variable on another clock (the floor snapshots) is not compared
    snap = [(s, ds.assign(floor=(("snap_time", "x"), np.full((len(ds.time) // 100, 2), s))))
            for s, ds in short]
    longer = load_replicas(later)[0][1]
    merged, seeds = extend_replicas(snap, [(1, longer.assign(
        floor=(("snap_time", "x"), np.zeros((len(longer.time) // 100, 2)))))])
    assert seeds == [1] and float(merged[1][1]["time"][-1]) == 5000.0
    # a different run, a seed the base lacks, an end no later, unmatched records: refused
    turned = [(1, _square(_steady(0.7), t_end=5000.0))]
    with pytest.raises(ParameterError, match="'mean_v'|'centroid'"):
        extend_replicas(short, turned)
    with pytest.raises(ParameterError, match="a seed the base holds"):
        extend_replicas(short, [(7, _square(_late_turn, t_end=5000.0))])
    with pytest.raises(ParameterError, match="ends after"):
        extend_replicas(short, short[:1])
    sparse = [(1, _square(_late_turn, t_end=5000.0).isel(time=slice(None, None, 3)))]
    with pytest.raises(ParameterError, match="every record time"):
        extend_replicas(short, sparse)


def test_an_extension_that_begins_later_reads_as_the_whole_run(tmp_path):
    from analysis.extensions import extend_replicas
    short = load_replicas(_folder(tmp_path / "base", [0, 1], 3000.0))
    full = load_replicas(_folder(tmp_path / "later", [1], 5000.0))
    tail = [(1, full[0][1].isel(time=full[0][1]["time"].values >= 2000.0))]
    assert float(tail[0][1]["time"][0]) == 2000.0
    merged, seeds = extend_replicas(short, tail)
    whole = dict(merged)[1]
    xr.testing.assert_identical(whole[list(full[0][1].data_vars)], full[0][1])
    by_seed = {r.seed: r for r in seed_results(merged)}
    assert by_seed[1] == {r.seed: r for r in seed_results(full)}[1]
    # an extension that begins after the base's end, or between its record times: refused
    with pytest.raises(ParameterError, match="begin by the base's end"):
        extend_replicas(short, [(1, full[0][1].isel(time=full[0][1]["time"].values > 3000.0))])
    late = full[0][1].isel(time=full[0][1]["time"].values >= 2000.0)
    late = late.assign_coords(time=late["time"].values + 0.25)
    with pytest.raises(ParameterError, match="one of the base's record times"):
        extend_replicas(short, [(1, late)])
    # the base's records go in front only when it records every variable the extension does
    bare = [(seed, ds.drop_vars("mean_v")) for seed, ds in short]
    with pytest.raises(ParameterError, match="base lacks \\['mean_v'\\]"):
        extend_replicas(bare, tail)
    # a different run that begins later differs at the records both hold
    turned = _square(_steady(0.7), t_end=5000.0)
    with pytest.raises(ParameterError, match="differs"):
        extend_replicas(short, [(1, turned.isel(time=turned["time"].values >= 2000.0))])


def test_the_study_reads_a_folder_through_its_extension(tmp_path, capsys):
    from experiments.tables import run
    main = lambda argv: run(["campaign", *argv])  # noqa: E731 (chemotaxis table campaign)
    base = _folder(tmp_path / "base", [0, 1], 3000.0)
    later = _folder(tmp_path / "later", [1], 5000.0)
    main([str(base), "--extended-by", str(later), "--no-timeline"])
    out = capsys.readouterr().out
    assert "- seeds 1 extended to 5000 T0 by later" in out
    assert "| 1 | pinwheel |" in out and "up to 5000 T0" in out
    main(["--versus", str(base), str(base), "--extended-by", str(later)])
    assert "| pinwheel | 1 of 2 " in capsys.readouterr().out
    with pytest.raises(ParameterError, match="extended_by"):
        main([str(base), "--extended-by", str(_folder(tmp_path / "y", [1], 5000.0, scene="y"))])
