"""Declared keys: each key of a table is one dataclass field, declared once with its
unit, allowed values, default, meaning and check (the bottom layer, so a domain
dataclass such as :class:`gels.params.GelParams` and the scene reader share one
declaration; docs/development.md, "One declaration per key", says why dataclass fields
and not a validation library).

* :func:`key` makes the field; its metadata is a :class:`Key`.
* :func:`check_fields` checks an instance against its fields (a domain dataclass's
  ``__post_init__``).
* :func:`read_table` reads a mapping (a scene table) into an instance: it refuses a key
  that no field declares and a missing required one, and names every bad value by its
  dotted path (``where.key``) with the allowed values.
* :func:`rows` gives the reference page's rows.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

from gel_errors import ParameterError, require_finite

REQUIRED = dataclasses.MISSING
"""The default of a key a table must give."""


def real(value) -> float:
    """A finite real number (not a bool), as a float."""
    if isinstance(value, bool):
        raise ParameterError("", value, "a finite real number")
    return require_finite("", value)


def anything(value):
    """No check of its own here (a nested table with its own reader, or a value that a
    domain object checks as an invariant of several keys)."""
    return value


@dataclass(frozen=True)
class Key:
    """What a field declares.  ``kind`` converts the value or raises a
    :class:`ParameterError` (its ``allowed`` is used unless ``kind_allowed`` is given);
    ``test`` is the range on the converted value, refused with ``allowed``;
    ``default_text`` is how the page shows the default when that is not a plain value;
    ``none_ok``: None stands for "not given" (every key whose default is None)."""

    unit: str
    allowed: str
    meaning: str
    kind: Callable = anything
    test: Callable | None = None
    kind_allowed: str | None = None
    default_text: str | None = None
    none_ok: bool = False
    within: Any = None  # the gel_errors.ranges.Range the text and the check come from

    def check(self, name: str, value):
        """The converted ``value``, or a :class:`ParameterError` naming ``name``."""
        if value is None and self.none_ok:
            return None
        try:
            x = self.kind(value)
        except ParameterError as err:  # err.name: "" or an element's "[i]"
            raise ParameterError(name + err.name, err.value,
                                 self.kind_allowed or err.allowed) from None
        if self.test is not None and not self.test(x):
            raise ParameterError(name, value, self.allowed)
        return x


def key(default=REQUIRED, *, unit="", allowed="", meaning="", kind=anything, test=None,
        kind_allowed=None, default_text=None, none_ok=False, within=None):
    """A dataclass field declaring one key (a list or dict default is copied per use).

    ``within``: a :class:`gel_errors.ranges.Range`, the one declaration of the key's
    range that its domain object checks too; it gives ``allowed``, ``kind`` and ``test``
    (``allowed`` may add what follows, e.g. ``", or none"``)."""
    if within is not None:
        allowed = within.text + allowed
        kind, test = within.convert, within.test
        kind_allowed = kind_allowed or allowed
    meta = {"key": Key(unit, allowed, meaning, kind, test, kind_allowed, default_text,
                       none_ok or default is None, within)}
    if isinstance(default, (list, dict)):
        return dataclasses.field(default_factory=lambda: type(default)(default), metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def declared(cls) -> dict[str, Key]:
    """``{name: Key}`` of a table's declared fields, in declaration order."""
    return {f.name: f.metadata["key"] for f in dataclasses.fields(cls) if "key" in f.metadata}


def _dotted(where: str, name: str) -> str:
    return f"{where}.{name}" if where else name


def check_fields(obj, where: str = "") -> None:
    """Check (and convert in place) every declared field of the dataclass ``obj``."""
    for name, spec in declared(type(obj)).items():
        object.__setattr__(obj, name, spec.check(_dotted(where, name), getattr(obj, name)))


def refuse_unknown(table, allowed, where: str) -> None:
    """Refuse a ``table`` that is not a table or has a key outside ``allowed``; the error
    names the key by its dotted path (``where.key``)."""
    if not isinstance(table, Mapping):
        raise ParameterError(where, table, f"a table with keys among {sorted(allowed)}")
    for name in table:
        if name not in allowed:
            raise ParameterError(_dotted(where, name), table[name],
                                 f"a known key, one of {sorted(allowed)}")


def read_table(cls, table, where: str, *, extra=()):
    """An instance of the table ``cls`` from the mapping ``table`` at ``where``.

    A key no field declares (nor ``extra``, keys a caller reads itself) is refused, and
    so is a missing required one; each value is checked by its declaration and named by
    its dotted path.  A domain dataclass then checks its invariants of several keys in
    its ``__post_init__``."""
    fields = declared(cls)
    refuse_unknown(table, set(fields) | set(extra), where)
    values = {}
    for name, spec in fields.items():
        field = next(f for f in dataclasses.fields(cls) if f.name == name)
        if name in table:
            values[name] = spec.check(_dotted(where, name), table[name])
        elif field.default is REQUIRED and field.default_factory is REQUIRED:
            raise ParameterError(_dotted(where, name), None, f"{spec.allowed} (required)")
    return cls(**values)


@contextmanager
def dotted(where: str, cls):
    """Name a domain object's refusal of a key of the table ``cls`` by its dotted path
    (``where.key``): for the keys whose value the domain object checks itself."""
    try:
        yield
    except ParameterError as err:
        if err.name in declared(cls):
            raise ParameterError(_dotted(where, err.name), err.value, err.allowed) from None
        raise


def given(obj) -> dict:
    """The fields of a table instance as a dict (what the scene gave, with defaults)."""
    return {name: getattr(obj, name) for name in declared(type(obj))}


def default_of(field) -> str:
    """How the reference page shows a field's default."""
    spec = field.metadata["key"]
    if spec.default_text is not None:
        return spec.default_text
    if field.default is REQUIRED and field.default_factory is REQUIRED:
        return "required"
    value = field.default_factory() if field.default is REQUIRED else field.default
    if value is None:
        return "none"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, str):
        return repr(value)
    return f"{value!r}" if not isinstance(value, float) else f"{value:g}"


def rows(cls) -> list[tuple[str, str, str, str]]:
    """``(key, unit, allowed and default, meaning)`` per declared field of ``cls``."""
    out = []
    for field in dataclasses.fields(cls):
        spec = field.metadata.get("key")
        if spec is not None:
            default = default_of(field)
            shown = "required" if default == "required" else f"default {default}"
            out.append((field.name, spec.unit, f"{spec.allowed}; {shown}", spec.meaning))
    return out


def at_least(low: float) -> Callable[[float], bool]:
    return lambda x: x >= low


def above(low: float) -> Callable[[float], bool]:
    return lambda x: x > low


def between(low: float, high: float, *, open_low=False, open_high=False):
    """``low <= x <= high``, each end open if asked."""
    return lambda x: (x > low if open_low else x >= low) and (x < high if open_high else x <= high)


def one_of(*options) -> Callable[[Any], bool]:
    return lambda x: isinstance(x, str) and x in options
