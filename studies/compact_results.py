"""Compact copies of an ensemble folder for the repository's results folders.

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
the records from time T on only: for runs whose question starts late (issue 29, item 6
reads a light switched on at 6000 T0 over the 2000 T0 before it and the span after it).
Each file records ``compacted_every``, ``compacted_from`` and, with ``--since``,
``compacted_since`` in its attributes; a compact copy compacted again records its cadence
against the original record (the product of the two) and the original file's name.

    python -m studies.compact_results SRC_DIR DST_DIR [--every 2] [--keep centroid ...]
        [--digits surface_gap=2] [--clip surface_gap=4] [--since T]
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

import numpy as np
import xarray as xr

from chemotaxis.output import write_dataset


def compact_replica(src: Path, dst: Path, every: int, keep=None, digits=None,
                    clip=None, since=None) -> Path:
    with xr.open_dataset(src) as ds:
        if keep:
            missing = sorted(set(keep) - set(ds.data_vars))
            if missing:
                raise SystemExit(f"--keep: {src.name} has no variable(s) {missing}; it has "
                                 f"{sorted(ds.data_vars)}")
            ds = ds[list(keep)]
        if since is not None:
            if not ds.time.values[-1] >= since:
                raise SystemExit(f"--since: {src.name} ends at {float(ds.time[-1]):g}, "
                                 f"before {since:g}; allowed a time <= its end")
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
    for option, names in (("--digits", digits), ("--clip", clip)):
        missing = sorted(set(names) - set(small.data_vars))
        if missing:
            raise SystemExit(f"{option}: {src.name} keeps no variable(s) {missing}")
    for name, top in clip.items():
        attrs = small[name].attrs
        small[name] = small[name].clip(max=np.float32(top))
        small[name].attrs.update(attrs, clipped_at=float(top))
    for name in list(small.data_vars):
        small[name].encoding = {"zlib": True, "complevel": 4}
        if name in digits:
            small[name].encoding["least_significant_digit"] = int(digits[name])
    return write_dataset(small, dst)


def compact_folder(src_dir, dst_dir, every: int = 2, keep=None, digits=None,
                   clip=None, since=None) -> list[Path]:
    src_dir, dst_dir = Path(src_dir), Path(dst_dir)
    manifest = json.loads((src_dir / "manifest.json").read_text())
    dst_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for entry in manifest["seeds"].values():
        if entry.get("state") != "done":
            continue
        written.append(compact_replica(src_dir / entry["file"], dst_dir / entry["file"], every,
                                       keep, digits, clip, since))
    shutil.copyfile(src_dir / "manifest.json", dst_dir / "manifest.json")
    return written


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("src", help="ensemble folder with manifest.json")
    ap.add_argument("dst", help="folder for the compact copies")
    ap.add_argument("--every", type=int, default=2, help="keep every N-th record")
    ap.add_argument("--keep", nargs="+", default=None, metavar="NAME",
                    help="keep only these data variables (default: all)")
    ap.add_argument("--digits", nargs="+", default=[], metavar="NAME=N",
                    help="store NAME rounded to N decimal digits (N from 0 to 7)")
    ap.add_argument("--clip", nargs="+", default=[], metavar="NAME=MAX",
                    help="store values of NAME above MAX as MAX")
    ap.add_argument("--since", type=float, default=None, metavar="T",
                    help="keep only the records from time T on")
    args = ap.parse_args(argv)
    if args.since is not None and not np.isfinite(args.since):
        ap.error(f"--since: got {args.since}, allowed a finite time")
    if args.every < 1:
        ap.error(f"--every: got {args.every}, allowed an integer >= 1")
    digits, clip = {}, {}
    for item in args.digits:
        name, _, n = item.partition("=")
        if not name or not n.isdigit() or not 0 <= int(n) <= 7:
            ap.error(f"--digits: got {item!r}, allowed NAME=N with N an integer from 0 to 7")
        digits[name] = int(n)
    for item in args.clip:
        name, _, top = item.partition("=")
        try:
            clip[name] = float(top)
        except ValueError:
            ap.error(f"--clip: got {item!r}, allowed NAME=MAX with MAX a number")
        if not name or not np.isfinite(clip[name]):
            ap.error(f"--clip: got {item!r}, allowed NAME=MAX with MAX a finite number")
    files = compact_folder(args.src, args.dst, args.every, args.keep, digits, clip, args.since)
    size = sum(f.stat().st_size for f in files)
    print(f"{len(files)} replicas -> {args.dst} ({size / 1e6:.1f} MB)")


if __name__ == "__main__":
    main()
