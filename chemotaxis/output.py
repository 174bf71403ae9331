"""Writing run datasets: CF-style attributes and atomic netCDF files.

A file is written to a temporary name in the destination folder and renamed
into place only when complete (``os.replace`` is atomic on one file system), so
a reader never sees half a file and an interrupted run leaves nothing behind.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import os
import platform
import tempfile
from importlib import metadata
from pathlib import Path

import numba
import xarray as xr


def package_version() -> str:
    """The installed package's version: the ``version`` of pyproject.toml, its one place
    (``chemotaxis --version`` reads the same)."""
    try:
        return metadata.version("chemotaxis-gels")
    except metadata.PackageNotFoundError:  # running from a source tree
        return "0+unknown"


def standard_attributes(title: str, **extra) -> dict:
    """Attributes every run dataset carries (CF ``Conventions``, provenance, scales)."""
    now = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    attrs = {
        "Conventions": "CF-1.10",
        "title": title,
        "source": f"chemotaxis-gels {package_version()}",
        "chemotaxis_gels_version": package_version(),
        "history": f"{now} created by chemotaxis-gels on {platform.node() or 'unknown host'}",
        "numba_version": numba.__version__,
        "time_scale_s": 1.0,
        "length_scale_m": 40e-6,
    }
    for key, value in extra.items():
        if value is None:
            continue
        attrs[key] = value if isinstance(value, (str, int, float)) else str(value)
    return attrs


def scaled(model_unit: str, long_name: str) -> dict:
    """CF attributes of a quantity measured in the model's scales.

    Values are numbers in units of T0 (time), L0 (length) and their powers; CF tools
    cannot parse "T0", so ``units`` is "1" (a pure number), ``units_model`` names the
    scale, and the dataset's ``time_scale_s`` and ``length_scale_m`` convert to SI.
    """
    return {"units": "1", "units_model": model_unit, "long_name": long_name}


def dimensionless(long_name: str) -> dict:
    return {"units": "1", "long_name": long_name}


@contextlib.contextmanager
def atomic_target(path):
    """Yield a temporary name beside ``path``; rename it to ``path`` if the block succeeds.

    The temporary file starts with a dot and ends with ``.tmp`` (readers skip those);
    on any exception it is removed, so no half-written file is ever left behind.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        yield tmp
        os.chmod(tmp, 0o644)  # mkstemp makes 0600; results are meant to be shared
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_dataset(ds: xr.Dataset, path, groups: dict | None = None) -> Path:
    """Write ``ds`` (and optional netCDF groups) to ``path`` atomically; return the path."""
    with atomic_target(path) as tmp:
        ds.to_netcdf(tmp, mode="w", engine="netcdf4")
        for name, group in (groups or {}).items():
            group.to_netcdf(tmp, mode="a", group=name, engine="netcdf4")
    return Path(path)
