"""chemotaxis compact (experiments.compact): every N-th record as float32, the chosen variables, the manifest."""

import json

import numpy as np
import pytest
import xarray as xr

from experiments.cli import main
from experiments.compact import compact_folder
from gel_errors import ParameterError


@pytest.fixture
def ensemble(tmp_path):
    src = tmp_path / "ens"
    src.mkdir()
    t = np.arange(0.0, 10.5, 0.5)
    ds = xr.Dataset({"mean_v": (("time", "gel"), np.random.default_rng(0).random((t.size, 2))),
                     "volume": (("time", "gel"), np.ones((t.size, 2))),
                     "steps_done": ((), 7)},
                    coords={"time": t}, attrs={"title": "fake"})
    ds.to_netcdf(src / "a-seed0000.nc")
    manifest = {"seeds": {"0": {"state": "done", "file": "a-seed0000.nc"},
                          "1": {"state": "running", "file": "a-seed0001.nc"}}}
    (src / "manifest.json").write_text(json.dumps(manifest))
    return src, ds


def test_compacts_done_replicas_to_every_nth_record_in_float32(ensemble, tmp_path):
    src, ds = ensemble
    [out] = compact_folder(src, tmp_path / "small", every=4, keep=["mean_v"])
    small = xr.open_dataset(out)
    assert list(small.data_vars) == ["mean_v"]
    np.testing.assert_array_equal(small.time.values, ds.time.values[::4])
    assert small.mean_v.dtype == np.float32
    np.testing.assert_allclose(small.mean_v.values, ds.mean_v.values[::4], rtol=1e-7)
    assert small.attrs["compacted_every"] == 4 and small.attrs["title"] == "fake"
    assert (tmp_path / "small" / "manifest.json").read_text() == (src / "manifest.json").read_text()


def test_keep_names_a_missing_variable(ensemble, tmp_path):
    src, _ = ensemble
    with pytest.raises(ParameterError, match="'keep' = \\['centroid'\\].*among"):
        compact_folder(src, tmp_path / "small", every=2, keep=["mean_v", "centroid"])


def test_digits_round_a_variable_and_a_bad_one_is_named(ensemble, tmp_path):
    src, ds = ensemble
    [out] = compact_folder(src, tmp_path / "small", every=1, digits={"mean_v": 2})
    small = xr.open_dataset(out)
    np.testing.assert_allclose(small.mean_v.values, ds.mean_v.values, atol=0.5 * 2.0 ** -6)
    assert not np.allclose(small.mean_v.values, ds.mean_v.values, atol=1e-4)
    np.testing.assert_array_equal(small.volume.values, 1.0)
    with pytest.raises(ParameterError, match="'digits' = \\['centroid'\\]"):
        compact_folder(src, tmp_path / "other", every=1, digits={"centroid": 2})
    assert not (tmp_path / "other").exists()  # refused before anything is written
    assert main(["compact", str(src), str(tmp_path / "third"), "--digits", "mean_v=x"]) == 2
    assert main(["compact", str(src), str(tmp_path / "third"), "--digits", "mean_v=9"]) == 2
    assert not (tmp_path / "third").exists()


def test_clip_stores_large_values_as_the_bound(ensemble, tmp_path):
    src, ds = ensemble
    [out] = compact_folder(src, tmp_path / "small", every=1, clip={"mean_v": 0.5})
    small = xr.open_dataset(out)
    expected = np.minimum(ds.mean_v.values, 0.5).astype(np.float32)
    np.testing.assert_array_equal(small.mean_v.values, expected)
    assert small.mean_v.attrs["clipped_at"] == 0.5
    assert main(["compact", str(src), str(tmp_path / "other"), "--clip", "mean_v=big"]) == 2


def test_since_keeps_the_records_from_that_time_on(ensemble, tmp_path):
    src, ds = ensemble
    [out] = compact_folder(src, tmp_path / "small", every=2, since=4.0)
    small = xr.open_dataset(out)
    np.testing.assert_array_equal(small.time.values, ds.time.values[ds.time.values >= 4.0][::2])
    assert small.time.values[0] == 4.0 and small.attrs["compacted_since"] == 4.0
    with pytest.raises(ParameterError, match="'since' = 11.0.*the end of a-seed0000.nc, 10"):
        compact_folder(src, tmp_path / "other", every=1, since=11.0)
    assert main(["compact", str(src), str(tmp_path / "third"), "--since", "nan"]) == 2


def test_a_compact_copy_compacted_again_keeps_its_provenance(ensemble, tmp_path):
    src, ds = ensemble
    compact_folder(src, tmp_path / "small", every=2)
    [out] = compact_folder(tmp_path / "small", tmp_path / "smaller", every=3)
    small = xr.open_dataset(out)
    np.testing.assert_array_equal(small.time.values, ds.time.values[::6])
    assert small.attrs["compacted_every"] == 6
    assert small.attrs["compacted_from"] == "a-seed0000.nc"


def test_the_command_compacts_a_folder_and_says_where(ensemble, tmp_path, capsys):
    src, _ = ensemble
    assert main(["compact", str(src), str(tmp_path / "small"), "--every", "3"]) == 0
    assert capsys.readouterr().out.startswith(f"1 replicas -> {tmp_path / 'small'} (")
    assert xr.open_dataset(tmp_path / "small" / "a-seed0000.nc").attrs["compacted_every"] == 3


@pytest.mark.parametrize("argv, named", [
    (["--every", "0"], "argument --every: got '0', allowed an integer >= 1"),
    (["--since", "x"], "argument --since: got 'x', allowed a finite time (T0)"),
    (["--digits", "=2"], "parameter 'digits' = '=2' is invalid: allowed NAME=N"),
    (["--clip", "mean_v=inf"], "parameter 'clip.mean_v' = inf is invalid: allowed a finite"),
    (["--keep", "nothing"], "parameter 'keep' = ['nothing'] is invalid: allowed variables of"),
])
def test_a_bad_option_is_one_line_naming_it_and_writes_nothing(ensemble, tmp_path, capsys,
                                                               argv, named):
    src, _ = ensemble
    assert main(["compact", str(src), str(tmp_path / "out"), *argv]) == 2
    err = capsys.readouterr().err
    assert named in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_a_folder_without_a_readable_manifest_is_refused(tmp_path, capsys):
    (tmp_path / "bare").mkdir()
    assert main(["compact", str(tmp_path / "bare"), str(tmp_path / "out")]) == 2
    assert "parameter 'src'" in capsys.readouterr().err
    (tmp_path / "bare" / "manifest.json").write_text("{not json")
    assert main(["compact", str(tmp_path / "bare"), str(tmp_path / "out")]) == 2
    assert "a readable JSON manifest" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
