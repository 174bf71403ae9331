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
* hold every one of the base replica's record times, and, at those times, the same values
  of every variable on that clock that both record (exactly: copies compacted the same way
  from the same bits are equal; the floor snapshots, on a clock of their own, are not
  compared).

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


def _manifest(folder) -> dict | None:
    path = Path(folder) / "manifest.json"
    return json.loads(path.read_text()) if path.is_file() else None


def same_scene(folder_a, folder_b) -> bool:
    """Whether two ensemble folders ran the same scene with the same overrides (the
    manifests' ``scene``, ``overrides`` and ``scene_toml``); True when either has no
    manifest, since then only the records can tell (:func:`extend_replicas` checks them)."""
    a, b = _manifest(folder_a), _manifest(folder_b)
    if a is None or b is None:
        return True
    return all(a.get(key) == b.get(key) for key in SCENE_KEYS)


def _check_extends(seed: int, base: xr.Dataset, longer: xr.Dataset) -> None:
    tb = base["time"].values
    tl = longer["time"].values
    if not float(tl[-1]) > float(tb[-1]):
        raise ParameterError("extended_by", f"seed {seed}",
                             f"a replica that ends after the base's {float(tb[-1]):g} T0 "
                             f"(it ends at {float(tl[-1]):g})")
    index = np.searchsorted(tl, tb)
    if np.any(index >= tl.size) or not np.array_equal(tl[np.minimum(index, tl.size - 1)], tb):
        raise ParameterError("extended_by", f"seed {seed}",
                             "a replica that holds every record time of the base's "
                             "(compact both the same way)")
    for name in sorted(set(base.data_vars) & set(longer.data_vars)):
        if "time" not in base[name].dims or "time" not in longer[name].dims:
            continue  # snapshots and the like: not on the record's clock
        head = longer[name].isel(time=index).values
        if not np.array_equal(head, base[name].values, equal_nan=True):
            raise ParameterError("extended_by", f"seed {seed}",
                                 f"the base's replica run further: its {name!r} differs "
                                 "from the base's before the base's end")


def extend_replicas(base, extension) -> tuple[list[tuple[int, xr.Dataset]], list[int]]:
    """(replicas, seeds extended): ``base`` with each (seed, dataset) of ``extension`` in
    place of the same seed's replica, after the checks of the module docstring."""
    merged = dict(base)
    for seed, longer in extension:
        if seed not in merged:
            raise ParameterError("extended_by", f"seed {seed}",
                                 f"a seed the base holds ({sorted(merged)})")
        _check_extends(seed, merged[seed], longer)
        merged[seed] = longer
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
