"""The version is written once (pyproject.toml) and read by --version and every output file."""

import subprocess
import sys
import tomllib
from pathlib import Path

import xarray as xr

from experiments.runs.run import run_scene

ROOT = Path(__file__).resolve().parents[1]


def _pyproject_version():
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]


def test_version_flag_prints_the_pyproject_version():
    out = subprocess.run([sys.executable, "-m", "experiments.cli", "--version"],
                         capture_output=True, text=True, check=True).stdout
    assert out.split()[-1] == _pyproject_version()


def test_every_output_file_carries_the_version(tmp_path):
    _, path = run_scene("bz-gel", t_end=1.0, out=tmp_path / "v.nc")
    attrs = xr.open_dataset(path).attrs
    assert attrs["chemotaxis_gels_version"] == _pyproject_version()
    assert attrs["source"] == f"chemotaxis-gels {_pyproject_version()}"


def test_citation_and_changelog_name_the_same_version():
    version = _pyproject_version()
    assert f"version: {version}" in (ROOT / "CITATION.cff").read_text()
    assert f"## {version}" in (ROOT / "CHANGELOG.md").read_text()
