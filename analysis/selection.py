"""Which files ``analyze`` counts as results, and which it leaves out and why.

A result is a readable netCDF run file that reached its end time.  Left out, each with
its reason: in a folder with an ensemble ``manifest.json``, every replica the manifest
does not mark ``done`` (failed, still running, or its partial file); any file that is
not readable netCDF (a truncated or foreign file is skipped with a warning and does not
abort the folder); and any run whose ``stop_reason`` says it stopped early (a failed
check, an interrupt).  Reads files and the manifest's JSON only.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import xarray as xr

from gel_errors import ParameterError

MANIFEST = "manifest.json"
FINISHED = "t_end reached"


def _manifest_exclusions(folder: Path) -> dict[str, str]:
    """Files of a manifest's replicas that are not ``done``, with the reason."""
    path = folder / MANIFEST
    if not path.is_file():
        return {}
    try:
        seeds = json.loads(path.read_text()).get("seeds", {})
    except (OSError, ValueError) as err:
        raise ParameterError("paths", str(path), f"a readable ensemble manifest ({err})") from None
    out = {}
    for seed, entry in seeds.items():
        state = entry.get("state")
        if state != "done":
            why = f"seed {seed} is {state} in the manifest"
            if entry.get("error"):
                why += f" ({entry.get('error_type', 'error')}: {entry['error']})"
            for key in ("file", "partial_file"):
                if entry.get(key):
                    out[entry[key]] = why
    return out


def candidate_files(paths) -> tuple[list[Path], list[tuple[Path, str]]]:
    """Files named by ``paths`` (files, or folders searched for ``*.nc``) in order, and
    the ones left out by their folder's manifest."""
    if isinstance(paths, (str, Path)):
        paths = [paths]
    files, left_out = [], []
    for item in map(Path, paths):
        if item.is_dir():
            excluded = _manifest_exclusions(item)
            for p in sorted(item.glob("*.nc")):
                if p.name.startswith(".") or not p.is_file():
                    continue
                if p.name in excluded:
                    left_out.append((p, excluded[p.name]))
                else:
                    files.append(p)
        elif item.is_file():
            files.append(item)
        else:
            raise ParameterError("paths", str(item), "existing netCDF files or folders")
    return files, left_out


def open_result(path: Path) -> tuple[xr.Dataset | None, str]:
    """The loaded dataset of a finished run, or ``(None, why it is left out)``."""
    try:
        with xr.open_dataset(path) as ds:
            ds = ds.load()
    except Exception as err:  # noqa: BLE001 - any unreadable file is skipped, not fatal
        return None, f"not a readable netCDF run file ({type(err).__name__}: {err})"
    reason = ds.attrs.get("stop_reason")
    if reason is not None and str(reason) != FINISHED:
        return None, f"stopped early: {reason}"
    return ds, ""


def check_figure_folder(folder, name: str = "--figures", value=None) -> Path:
    """``folder`` for the figures, once it is known to be (or to become) a writable folder
    (a refusal names ``name`` and ``value``, by default the folder)."""
    folder = Path(folder)
    value = str(folder if value is None else value)
    base = folder
    while not base.exists() and base != base.parent:
        base = base.parent
    if not base.is_dir():
        raise ParameterError(name, value, f"a folder ({base} is a file)")
    try:
        fd, probe = tempfile.mkstemp(prefix=".analysis-probe-", dir=base)
    except OSError as err:
        raise ParameterError(name, value,
                             f"a folder this process can write to ({err.strerror})") from None
    os.close(fd)
    os.unlink(probe)
    return folder


def left_out_text(left_out, total: int) -> str:
    if not left_out:
        return ""
    lines = [f"left out {len(left_out)} of {total} file(s):"]
    lines += [f"  {path.name}: {why}" for path, why in left_out]
    return "\n".join(lines)
