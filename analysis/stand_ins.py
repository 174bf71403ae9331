"""Seeds that a campaign lacks, read from another folder that ran them on (issue 38: the
colony's replicas stopped by a folding corner, run on with the corner guard in a folder of
their own).

A replica that a failed check stopped is left out of its folder's tables
(:func:`analysis.campaign.failures_note` names it). When the same seeds ran on elsewhere
(``chemotaxis ensemble ... --branch-from FOLDER`` with a changed parameter, such as the
corner guard), the campaign can be read with those replicas standing in.
:func:`fill_replicas` adds each finished replica of a fill folder whose seed the base does
not hold. A seed that both hold keeps the base's replica.

The fill folder must have run the same scene (the manifests' ``scene``). Its overrides may
differ, and the note says how: the overrides it has that the base has not, and the
reverse, with the record of where each stand-in branched (its ``branched_from``, with the
time from which a changed parameter holds). The table then says plainly which seeds ran
under which model from when. Reads manifests and datasets only.
"""

from __future__ import annotations

from pathlib import Path

from analysis.extensions import folder_manifest
from gel_errors import ParameterError


def _manifest(folder) -> dict:
    manifest = folder_manifest(folder)
    if manifest is None:
        raise ParameterError("fill_from", str(folder), "an ensemble folder with a manifest.json")
    return manifest


def _overrides(manifest) -> list[str]:
    return [str(o) for o in manifest.get("overrides") or []]


def _branch_point(ds) -> str:
    """``t = 5000, corner guard on from t = 5000`` from a replica's ``branched_from``."""
    where = str(ds.attrs.get("branched_from", ""))
    return where.rsplit(" at ", 1)[-1] if " at " in where else where


def fill_replicas(replicas, folder, fills) -> tuple[list, list[str]]:
    """(replicas, notes): ``replicas`` ((seed, dataset) of ``folder``) with every finished
    replica of the folders ``fills`` whose seed they lack added, in seed order; a note per
    fill folder used (module docstring)."""
    from analysis.campaign import load_replicas
    base = _manifest(folder)
    held = {seed for seed, _ in replicas}
    out = list(replicas)
    notes = []
    for fill in fills:
        other = _manifest(fill)
        if other.get("scene") != base.get("scene"):
            raise ParameterError("fill_from", str(fill),
                                 f"a folder of the scene {base.get('scene')!r} of {folder} "
                                 f"(it ran {other.get('scene')!r})")
        added = [(s, ds) for s, ds in load_replicas(fill) if s not in held]
        if not added:
            continue
        held.update(s for s, _ in added)
        out += added
        more = [o for o in _overrides(other) if o not in _overrides(base)]
        fewer = [o for o in _overrides(base) if o not in _overrides(other)]
        change = "; ".join(
            (["adds " + ", ".join(more)] if more else [])
            + (["lacks " + ", ".join(fewer)] if fewer else [])) or "the same overrides"
        points = "; ".join(f"seed {s} from {_branch_point(ds)}" if _branch_point(ds)
                           else f"seed {s}" for s, ds in added)
        notes.append(f"seeds {','.join(str(s) for s, _ in added)} stand in from "
                     f"{Path(fill).name} ({change}): {points}")
    return sorted(out, key=lambda item: item[0]), notes
