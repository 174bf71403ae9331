"""The scene-key reference of the documentation (docs/guide/scene-keys.md), written from
the one declaration of every key (:mod:`experiments.scenes.keys`): a table per scene
table, a row per key with its unit, allowed values, default and meaning.

The readers read each table with that same declaration
(:func:`gel_errors.keys.read_table`), so the page lists exactly the keys they accept.

Units: T0 (time scale, 1 s in BZ scenes, 5 s in SP scenes), L0 (length scale, 40 um in
BZ scenes, 30 um in SP scenes), "1" for dimensionless numbers.
"""

from __future__ import annotations

from experiments.scenes.keys import TABLES
from gel_errors.keys import declared, rows

#: tables whose other keys are the arguments of a class, described by a link to it
BY_CLASS = {
    "light (world)": "`gels.light.UniformLight`, `gels.light.MaskLight` (or "
                     "`gels.light.MaskLight.from_shapes`) or `gels.light.MovingStripe`, chosen "
                     "by `kind` ('uniform', the default, 'mask', 'stripe')",
    "chemistry.light": "the same classes as `light (world)`",
}


def _classes(table: str) -> tuple:
    decl = TABLES[table]
    return decl if isinstance(decl, tuple) else (decl,)


def accepted_keys() -> dict[str, set[str]]:
    """``{table: keys}``: what the readers accept at each table, from the declaration."""
    return {table: {k for cls in _classes(table) for k in declared(cls)} for table in TABLES}


def markdown_tables() -> str:
    """The reference as MyST Markdown: one table per scene table, in :data:`TABLES` order."""
    lines = []
    for table in TABLES:
        lines += [f"## `{table}`", "", "| key | unit | allowed | meaning |",
                  "|---|---|---|---|"]
        for cls in _classes(table):
            for name, unit, allowed, meaning in rows(cls):
                lines.append(f"| `{name}` | {unit} | {allowed} | {meaning} |")
        lines.append("")
        if table in BY_CLASS:
            lines += [f"The other keys are the arguments of {BY_CLASS[table]}.", ""]
    return "\n".join(lines)
