"""Compact copies of an ensemble folder for the repository's results folders (what
``chemotaxis compact SRC DST`` writes).

Keeps what the analysis reads and drops the bulk: every ``every``-th record of the root
group's time series (centroid, orientation, mean u, v, phi, volume, the activator budget,
surface gaps when recorded), stored as float32 except the time; the floor u snapshots as
float32; no ``snapshots`` or ``frames`` group.  The manifest is copied unchanged, so
``chemotaxis analyze DST`` classifies the compact replicas as it would the originals (at the
coarser cadence: keep ``every`` small enough to resolve the oscillation, 2 T0 for periods
near 40 T0).  ``--keep NAME ...`` keeps only those data variables (for long replicas,
where the whole set would outgrow a results folder).  ``--digits NAME=N`` stores that
variable rounded to N decimal digits (netCDF's ``least_significant_digit``, which lets
zlib pack it several times tighter): for the surface gaps of many gels, which the
analysis compares with a 1 L0 contact gap, two digits are plenty.  ``--clip NAME=MAX``
stores values above MAX as MAX: in a colony most pairs of gels are far apart, their gaps
say only "not in contact", and clipped they cost almost nothing.  ``--since T`` keeps
the records from time T on only: for runs whose question starts late (the light's table
reads a light switched on at 6000 T0 over the 2000 T0 before it and the span after it).
Each file records ``compacted_every``, ``compacted_from`` and, with ``--since``,
``compacted_since`` in its attributes; a compact copy compacted again records its cadence
against the original record (the product of the two) and the original file's name.

    chemotaxis compact SRC_DIR DST_DIR [--every 2] [--keep centroid ...]
        [--digits surface_gap=2] [--clip surface_gap=4] [--since T]

Every refusal is a :class:`gel_errors.ParameterError` naming the option and what it allows,
given before anything is written.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import xarray as xr

from chemotaxis.output import write_dataset
from gel_errors import ParameterError


def check_replica(ds, name: str, keep=None, digits=None, clip=None, since=None) -> None:
    """Refuse options that the replica ``ds`` (file ``name``) cannot be compacted with: a
    variable to keep, round or clip that it lacks, a start after its end."""
    if keep:
        missing = sorted(set(keep) - set(ds.data_vars))
        if missing:
            raise ParameterError("keep", missing, f"variables of {name}, among "
                                 f"{sorted(ds.data_vars)}")
    if since is not None and not ds.time.values[-1] >= since:
        raise ParameterError("since", since, f"a time <= the end of {name}, "
                             f"{float(ds.time[-1]):g}")
    kept = sorted(keep) if keep else sorted(ds.data_vars)
    for option, names in (("digits", digits or {}), ("clip", clip or {})):
        missing = sorted(set(names) - set(kept))
        if missing:
            raise ParameterError(option, missing, f"variables {name} keeps, among {kept}")


def compact_replica(src: Path, dst: Path, every: int, keep=None, digits=None,
                    clip=None, since=None) -> Path:
    with xr.open_dataset(src) as ds:
        check_replica(ds, src.name, keep, digits, clip, since)
        if keep:
            ds = ds[list(keep)]
        if since is not None:
            ds = ds.isel(time=ds.time.values >= since)
        small = ds.isel(time=slice(0, None, every)).load()
        # a compact copy compacted again keeps its provenance: the cadence relative to the
        # original record, and the original file's name
        every_total = int(every) * int(ds.attrs.get("compacted_every", 1))
        origin = str(ds.attrs.get("compacted_from", src.name))
    for name, var in small.data_vars.items():
        if var.dtype == np.float64:
            small[name] = var.astype(np.float32)
            small[name].attrs.update(var.attrs)
    small.attrs.update({"compacted_every": every_total, "compacted_from": origin})
    if since is not None:
        small.attrs["compacted_since"] = float(since)
    digits, clip = dict(digits or {}), dict(clip or {})
    for name, top in clip.items():
        attrs = small[name].attrs
        small[name] = small[name].clip(max=np.float32(top))
        small[name].attrs.update(attrs, clipped_at=float(top))
    for name in list(small.data_vars):
        small[name].encoding = {"zlib": True, "complevel": 4}
        if name in digits:
            small[name].encoding["least_significant_digit"] = int(digits[name])
    return write_dataset(small, dst)


def check_options(every: int = 2, digits=None, clip=None, since=None) -> None:
    """Refuse a cadence, digits, clip or start that cannot be stored."""
    if isinstance(every, bool) or not isinstance(every, int) or every < 1:
        raise ParameterError("every", every, "an integer >= 1")
    if since is not None and not np.isfinite(since):
        raise ParameterError("since", since, "a finite time (T0)")
    for name, n in dict(digits or {}).items():
        if isinstance(n, bool) or not isinstance(n, int) or not 0 <= n <= 7:
            raise ParameterError(f"digits.{name}", n, "an integer from 0 to 7")
    for name, top in dict(clip or {}).items():
        if not np.isfinite(top):
            raise ParameterError(f"clip.{name}", top, "a finite number")


def parse_pairs(option: str, items, convert, allowed: str) -> dict:
    """``{NAME: value}`` of ``NAME=VALUE`` items (``--digits``, ``--clip``), each value
    converted by ``convert``; a malformed item is refused naming ``option``."""
    out = {}
    for item in items:
        name, _, text = item.partition("=")
        try:
            if not name:
                raise ValueError(item)
            out[name] = convert(text)
        except ValueError:
            raise ParameterError(option, item, allowed) from None
    return out


def compact_folder(src_dir, dst_dir, every: int = 2, keep=None, digits=None,
                   clip=None, since=None) -> list[Path]:
    check_options(every, digits, clip, since)
    src_dir, dst_dir = Path(src_dir), Path(dst_dir)
    if not (src_dir / "manifest.json").is_file():
        raise ParameterError("src", str(src_dir), "an ensemble folder holding manifest.json")
    try:
        manifest = json.loads((src_dir / "manifest.json").read_text())
    except (OSError, ValueError) as err:
        raise ParameterError("src", str(src_dir / "manifest.json"),
                             f"a readable JSON manifest ({err})") from None
    if src_dir.resolve() == dst_dir.resolve():
        raise ParameterError("dst", str(dst_dir), "a folder other than the source")
    files = [entry["file"] for entry in manifest.get("seeds", {}).values()
             if entry.get("state") == "done"]
    for name in files:  # every refusal before anything is written
        with xr.open_dataset(src_dir / name) as ds:
            check_replica(ds, name, keep, digits, clip, since)
    dst_dir.mkdir(parents=True, exist_ok=True)
    written = [compact_replica(src_dir / name, dst_dir / name, every, keep, digits, clip, since)
               for name in files]
    shutil.copyfile(src_dir / "manifest.json", dst_dir / "manifest.json")
    return written
