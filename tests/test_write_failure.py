"""A failed write loses nothing that can be kept (issue 24, 3).

The disk is made to fail in two ways: the documented test hook of
:mod:`chemotaxis.output` (``CHEMOTAXIS_TEST_FAIL_WRITE``, an injected ``OSError`` after a
partial temporary file), and, where this process may mount one, a real 150 kB tmpfs.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import uuid

import numpy as np
import pytest
import xarray as xr

import experiments.files as output_size
import experiments.runs.common as run_common
from chemotaxis.output import FAIL_WRITE_VARIABLE
from experiments.cli import main
from experiments.runs.run import run_scene
from gel_errors import WRITE_FAILED_STATUS


def one_line(err: str) -> str:
    assert err.count("\n") == 1, err
    return err


@pytest.mark.parametrize("code, words", [("ENOSPC", "No space left on device"),
                                         ("EIO", "Input/output error"),
                                         ("EDQUOT", "Disk quota exceeded")])
def test_a_failed_write_says_path_and_reason_and_leaves_no_file(code, words, tmp_path,
                                                                 monkeypatch, capsys):
    out = tmp_path / "x.nc"
    monkeypatch.setenv(FAIL_WRITE_VARIABLE, code)
    assert main(["run", "--t-end", "2", "--quiet", "--out", str(out)]) == WRITE_FAILED_STATUS
    err = one_line(capsys.readouterr().err)
    assert f"cannot write {out}: {words} ({code})" in err
    assert "the result of this run is lost" in err and "a lone gel has no checkpoints" in err
    assert list(tmp_path.iterdir()) == []  # no partial temporary file, no lock


def test_a_world_without_checkpoints_says_how_to_keep_the_next_one(tmp_path, monkeypatch,
                                                                   capsys):
    monkeypatch.setenv(FAIL_WRITE_VARIABLE, "ENOSPC")
    assert main(["run", "two-gels", "--t-end", "0.1", "--quiet",
                 "--out", str(tmp_path / "x.nc")]) == WRITE_FAILED_STATUS
    err = one_line(capsys.readouterr().err)
    assert "lost" in err and "--checkpoint-every" in err
    assert list(tmp_path.iterdir()) == []


def test_with_checkpoints_the_output_is_rewritten_elsewhere_without_computing(
        tmp_path, monkeypatch, capsys):
    out, other = tmp_path / "full" / "x.nc", tmp_path / "other" / "x.nc"
    args = ["run", "two-gels", "--t-end", "1", "--seed", "3", "--quiet"]
    monkeypatch.setenv(FAIL_WRITE_VARIABLE, "ENOSPC")
    assert main(args + ["--checkpoint-every", "0.4", "--out", str(out)]) == WRITE_FAILED_STATUS
    err = one_line(capsys.readouterr().err)
    checkpoint = out.with_name("x.nc.checkpoint")
    assert f"the run's state is kept in {checkpoint}" in err and "--resume --out OTHER" in err
    assert sorted(p.name for p in out.parent.iterdir()) == ["x.nc.checkpoint"]
    monkeypatch.delenv(FAIL_WRITE_VARIABLE)

    other.parent.mkdir()
    shutil.move(checkpoint, other.with_name("x.nc.checkpoint"))
    steps = []
    monkeypatch.setattr(run_common, "WallEstimate", lambda *a, **k: steps.append)
    assert main(args + ["--resume", "--out", str(other)]) == 0
    assert steps == []  # no step was taken: the state was already at t_end
    assert main(args + ["--out", str(tmp_path / "straight.nc")]) == 0
    with xr.open_dataset(other) as resumed, xr.open_dataset(tmp_path / "straight.nc") as straight:
        assert resumed.attrs["resumed_at_t"] == pytest.approx(1.0)
        np.testing.assert_array_equal(resumed.centroid.values, straight.centroid.values)
        np.testing.assert_array_equal(resumed.mean_u.values, straight.mean_u.values)
    assert not other.with_name("x.nc.checkpoint").exists()


def test_a_run_whose_output_exceeds_the_free_space_is_refused_with_both_figures(
        tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(output_size, "free_bytes", lambda out: 10_000)
    out = tmp_path / "x.nc"
    assert main(["run", "--t-end", "2", "--quiet", "--out", str(out)]) == 2
    err = one_line(capsys.readouterr().err)
    assert "'--out'" in err and "MB estimated, 0.01 MB free" in err and "--no-space-check" in err
    assert list(tmp_path.iterdir()) == []
    assert main(["run", "--t-end", "2", "--quiet", "--no-space-check", "--out", str(out)]) == 0
    assert out.exists()


@pytest.mark.parametrize("scene, t_end, sets", [
    (None, 20, ["run.snapshot_every=1"]),
    ("two-gels", 2, []),
    ("two-gels", 2, ["run.snapshot_every=0.5", "run.frame_every=0.2"]),
])
def test_the_size_estimate_is_close_to_the_file_and_not_below_it(scene, t_end, sets, tmp_path,
                                                                  monkeypatch):
    estimates = []

    def spy(*args):
        estimates.append(output_size.estimate_bytes(*args))
        return estimates[-1]

    monkeypatch.setattr(run_common, "estimate_bytes", spy)
    _, path = run_scene(scene, t_end=t_end, overrides=sets, out=tmp_path / "x.nc")
    assert 0.8 <= os.path.getsize(path) / estimates[0] <= 1.0


@pytest.fixture
def small_disk(tmp_path):
    """A 150 kB tmpfs, when this process may mount one (root in a container)."""
    where = tmp_path / f"disk-{uuid.uuid4().hex[:6]}"
    where.mkdir()
    if shutil.which("mount") is None or subprocess.run(
            ["mount", "-t", "tmpfs", "-o", "size=150k", "tmpfs", str(where)],
            capture_output=True).returncode != 0:
        pytest.skip("cannot mount a tmpfs here")
    try:
        yield where
    finally:
        # lazily: the netCDF library keeps the failed file's descriptor until exit
        subprocess.run(["umount", "-l", str(where)], check=True)


def test_a_real_full_disk(small_disk, capsys):
    out = small_disk / "x.nc"
    args = ["run", "--t-end", "20", "--set", "run.snapshot_every=1", "--quiet", "--out", str(out)]
    assert main(args) == 2  # the estimate (about 250 kB) does not fit
    assert "MB free" in one_line(capsys.readouterr().err)
    assert main(args + ["--no-space-check"]) == WRITE_FAILED_STATUS
    err = one_line(capsys.readouterr().err)
    assert f"cannot write {out}: " in err and "MB free there" in err and "lost" in err
    assert list(small_disk.iterdir()) == []
    assert shutil.disk_usage(small_disk).used < 20_000  # the space of the failed file is back
    assert main(["run", "--t-end", "2", "--quiet", "--out", str(out)]) == 0  # a small one fits
