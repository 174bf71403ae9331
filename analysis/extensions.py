"""A campaign read through its extensions (issue 29, item 3's rule applied to part of an
ensemble).

Item 3 extends only the replicas that are not settled.  An ensemble folder extends all of
its replicas at once (``chemotaxis ensemble DIR --t-end T``), so the unsettled seeds are run
on in a folder of their own instead: a branch of the same scene, the same seeds and
overrides, from the first folder's final states (``--branch-from``), whose records hold each
replica from t = 0, bit for bit what one long run of its seed would hold.

:func:`extend_replicas` puts the two together: each seed of the extension replaces the same
seed's replica of the base, after a check that it *is* that replica run further.  It must

* be a seed the base holds,
* end later than the base's replica,
* hold every one of the base replica's record times from its own first record on, and, at
  those times, the same values of every variable on that clock that both record (exactly:
  copies compacted the same way from the same bits are equal; the floor snapshots, on a
  clock of their own, are not compared).

An extension may begin later than t = 0 (a compact copy made with
``chemotaxis compact --since T``, to keep only what the base does not hold): its first
record must then fall within the base's records, at one of the base's record times, and
the base's records before it are put in front, so the replica read is the whole run.  The
records both hold (at least the first) are compared as above.

Anything else is refused with a :class:`gel_errors.ParameterError` naming the seed and what
differs.  :func:`same_scene` says whether two ensemble folders ran the same scene and
overrides (their manifests; either folder without one counts as the same), so that an
extension can be matched to its base among several folders.  Reads datasets only.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import xarray as xr

from gel_errors import ParameterError

#: the manifest entries that name a run's scene; an extension shares them with its base
SCENE_KEYS = ("scene", "overrides", "scene_toml")


def folder_manifest(folder) -> dict | None:
    """An ensemble folder's ``manifest.json``, or None when it has none."""
    path = Path(folder) / "manifest.json"
    return json.loads(path.read_text()) if path.is_file() else None


def same_scene(folder_a, folder_b) -> bool:
    """Whether two ensemble folders ran the same scene with the same overrides (the
    manifests' ``scene``, ``overrides`` and ``scene_toml``); True when either has no
    manifest, since then only the records can tell (:func:`extend_replicas` checks them)."""
    a, b = folder_manifest(folder_a), folder_manifest(folder_b)
    if a is None or b is None:
        return True
    return all(a.get(key) == b.get(key) for key in SCENE_KEYS)


def _on_clock(ds: xr.Dataset) -> list[str]:
    """The data variables on the record's clock (a ``time`` dimension)."""
    return [name for name in ds.data_vars if "time" in ds[name].dims]


def _check_extends(seed: int, base: xr.Dataset, longer: xr.Dataset) -> None:
    tl = longer["time"].values
    tb_all = base["time"].values
    if not float(tl[-1]) > float(tb_all[-1]):
        raise ParameterError("extended_by", f"seed {seed}",
                             f"a replica that ends after the base's {float(tb_all[-1]):g} T0 "
                             f"(it ends at {float(tl[-1]):g})")
    if float(tl[0]) > float(tb_all[-1]):
        raise ParameterError("extended_by", f"seed {seed}",
                             f"a replica whose records begin by the base's end, "
                             f"{float(tb_all[-1]):g} T0 (they begin at {float(tl[0]):g})")
    if not np.isin(tl[0], tb_all):
        raise ParameterError("extended_by", f"seed {seed}",
                             f"a replica whose first record, at {float(tl[0]):g} T0, is at "
                             "one of the base's record times (compact both the same way)")
    base = base.isel(time=tb_all >= tl[0])
    tb = base["time"].values
    index = np.searchsorted(tl, tb)
    if np.any(index >= tl.size) or not np.array_equal(tl[np.minimum(index, tl.size - 1)], tb):
        raise ParameterError("extended_by", f"seed {seed}",
                             "a replica that holds every record time of the base's "
                             "(compact both the same way)")
    for name in sorted(set(_on_clock(base)) & set(_on_clock(longer))):
        head = longer[name].isel(time=index).values
        if not np.array_equal(head, base[name].values, equal_nan=True):
            raise ParameterError("extended_by", f"seed {seed}",
                                 f"the base's replica run further: its {name!r} differs "
                                 "from the base's before the base's end")


def _whole_run(seed: int, base: xr.Dataset, longer: xr.Dataset) -> xr.Dataset:
    """``longer`` with the base's records before its first one put in front (itself when
    it begins where the base begins)."""
    head = base.isel(time=base["time"].values < longer["time"].values[0])
    if head.sizes["time"] == 0:
        return longer
    names = _on_clock(longer)
    missing = sorted(set(names) - set(head.data_vars))
    if missing:
        raise ParameterError("extended_by", f"seed {seed}",
                             f"a replica that begins later than the base records only what "
                             f"the base records (the base lacks {missing})")
    whole = xr.concat([head[names], longer[names]], dim="time")
    for name in longer.data_vars:
        if name not in names:
            whole[name] = longer[name]
    whole.attrs = dict(longer.attrs)
    return whole


def extend_replicas(base, extension) -> tuple[list[tuple[int, xr.Dataset]], list[int]]:
    """(replicas, seeds extended): ``base`` with each (seed, dataset) of ``extension`` in
    place of the same seed's replica, after the checks of the module docstring; an
    extension that begins later gets the base's earlier records in front."""
    merged = dict(base)
    for seed, longer in extension:
        if seed not in merged:
            raise ParameterError("extended_by", f"seed {seed}",
                                 f"a seed the base holds ({sorted(merged)})")
        _check_extends(seed, merged[seed], longer)
        merged[seed] = _whole_run(seed, merged[seed], longer)
    return sorted(merged.items()), sorted(seed for seed, _ in extension)


def load_extended(folder, extensions=()) -> tuple[list[tuple[int, xr.Dataset]], list[str]]:
    """(replicas, notes): the finished replicas of ``folder``
    (:func:`analysis.campaign.load_replicas`), each extended, in the order given, by the
    folders of ``extensions`` that ran the same scene (:func:`same_scene`); a note per
    extension used, naming its seeds and end."""
    from analysis.campaign import load_replicas
    replicas = load_replicas(folder)
    notes = []
    for ext in extensions:
        if not same_scene(folder, ext):
            continue
        replicas, seeds = extend_replicas(replicas, load_replicas(ext))
        end = max(float(ds["time"].values[-1]) for s, ds in replicas if s in seeds)
        notes.append(f"seeds {','.join(map(str, seeds))} extended to {end:.0f} T0 "
                     f"by {Path(ext).name}")
    return replicas, notes
