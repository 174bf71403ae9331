"""Writing run datasets: CF-style attributes and atomic netCDF files.

A file is written to a temporary name in the destination folder and renamed
into place only when complete (``os.replace`` is atomic on one file system), so
a reader never sees half a file and an interrupted run leaves nothing behind.

:func:`write_dataset` with ``replace=False`` never replaces a file: when the name was
taken while the run computed, the dataset goes to the first free ``NAME-2.nc``,
``NAME-3.nc``, ... (a hard link, which fails rather than replaces) and the path
used is returned.  A write that fails (disk full, quota, I/O error, or the netCDF
library's error for them) removes its temporary file and raises
:class:`~gel_errors.WriteError` naming the path and the reason.

Test hook: with the environment variable ``CHEMOTAXIS_TEST_FAIL_WRITE`` set to an errno
name (``ENOSPC``, ``EIO``, ``EDQUOT``) every netCDF write first puts a few bytes into
its temporary file and then fails with that ``OSError``, as a full disk would.  It
exists for the tests of the failure path and is never set otherwise.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import errno
import itertools
import os
import shutil
import platform
import tempfile
from importlib import metadata
from pathlib import Path

import numba
import xarray as xr

from gel_errors import WriteError

FAIL_WRITE_VARIABLE = "CHEMOTAXIS_TEST_FAIL_WRITE"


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


def _injected_failure(tmp) -> None:
    """The documented test hook (module docstring): fail as a full disk would."""
    name = os.environ.get(FAIL_WRITE_VARIABLE)
    if not name:
        return
    code = getattr(errno, name, errno.EIO)
    with open(tmp, "wb") as fh:
        fh.write(b"\x89HDF\r\n\x1a\n partial")
    raise OSError(code, os.strerror(code), str(tmp))


def _reason(err: BaseException, folder: Path) -> str:
    if isinstance(err, OSError) and err.errno is not None:
        return f"{err.strerror} ({errno.errorcode.get(err.errno, err.errno)})"
    try:  # the netCDF library reports a full disk as "NetCDF: HDF error"
        free = f"{shutil.disk_usage(folder).free / 1e6:.3g} MB free there"
    except OSError:
        free = "free space unknown"
    return f"{err} ({free})"


def _release_space(tmp) -> None:
    """Give back the space of the removed temporary file ``tmp``.

    When the disk fills, the netCDF library's close fails and it keeps the file open, so
    the removed file would hold its blocks until the process ends (an ensemble worker
    lives on).  Truncating that descriptor frees them; it is not closed, since the
    library still owns it.  (Linux: found through /proc/self/fd; elsewhere nothing.)"""
    gone = f"{os.path.abspath(tmp)} (deleted)"
    try:
        fds = os.listdir("/proc/self/fd")
    except OSError:
        return
    for fd in fds:
        try:
            if os.readlink(f"/proc/self/fd/{fd}") == gone:
                os.ftruncate(int(fd), 0)
        except OSError:
            continue


def _link_free_name(tmp, path: Path) -> Path:
    """Give ``tmp`` the name ``path``, or the first free ``stem-N.suffix``, never
    replacing a file."""
    names = itertools.chain([path], (path.with_name(f"{path.stem}-{n}{path.suffix}")
                                     for n in itertools.count(2)))
    for name in names:
        try:
            os.link(tmp, name)
        except FileExistsError:
            continue
        except OSError as err:  # no hard links here: check, then rename (a small race)
            if err.errno not in (errno.EPERM, errno.EOPNOTSUPP, errno.ENOTSUP, errno.EMLINK):
                raise
            if name.exists():
                continue
            os.replace(tmp, name)
            return name
        os.unlink(tmp)
        return name
    raise AssertionError("unreachable")


def write_dataset(ds: xr.Dataset, path, groups: dict | None = None, *,
                  replace: bool = True) -> Path:
    """Write ``ds`` (and optional netCDF groups) to ``path`` atomically; return the path
    written (another one only with ``replace=False``, see the module docstring)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        _injected_failure(tmp)
        ds.to_netcdf(tmp, mode="w", engine="netcdf4")
        for name, group in (groups or {}).items():
            group.to_netcdf(tmp, mode="a", group=name, engine="netcdf4")
        os.chmod(tmp, 0o644)  # mkstemp makes 0600; results are meant to be shared
        if replace:
            os.replace(tmp, path)
            return path
        return _link_free_name(tmp, path)
    except (OSError, RuntimeError) as err:
        if os.path.exists(tmp):
            os.unlink(tmp)
        _release_space(tmp)
        raise WriteError(path, _reason(err, path.parent)) from err
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
