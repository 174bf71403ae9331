"""The allowed range of one number, declared once (the bottom layer, so that a domain
object and the scene keys share it).

A :class:`Range` is both the text and the test: the domain object that checks a value
(:class:`chemotaxis.contact.Contact` its ``adhesion_depth``, :class:`chemotaxis.world.World`
its ``dt``) calls :meth:`Range.check`, and the scene key declared with it
(``gel_errors.keys.key(within=...)``) refuses with :attr:`Range.text`, which is also what
the key reference page prints.  So a range and its words cannot drift apart:
``tests/test_ranges.py`` checks that each domain object refuses with its key's text.

A bound may be another quantity known only when the value is checked (``t_off > t_on``,
``cutoff <= half the smaller side of the box``): it is named by text, left out of
:meth:`Range.test` (what a key can check alone), and given to :meth:`Range.check`, whose
refusal then shows its value (``t_off > t_on = 3 (T0)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

from gel_errors import ParameterError


def _shown(bound) -> str:
    return bound if isinstance(bound, str) else f"{bound:g}"


@dataclass(frozen=True)
class Range:
    """``low <(=) symbol <(=) high``, each end optional (None) or open, a number or the
    name of a quantity given when checking; ``integer`` asks for a whole number;
    ``words`` are text values allowed besides (``'auto'``); ``unit`` and ``suffix`` end
    the text (``(T0)``; ``" (0: no adhesion)"``)."""

    symbol: str = ""
    low: float | str | None = None
    high: float | str | None = None
    low_open: bool = False
    high_open: bool = False
    integer: bool = False
    words: tuple = ()
    unit: str = ""
    suffix: str = ""

    def allowed(self, bounds: Mapping[str, float] | None = None) -> str:
        """The text of the range; a bound named by text and given in ``bounds`` is shown
        with its value."""
        bounds = bounds or {}

        def side(bound):
            if isinstance(bound, str) and bound in bounds:
                return f"{bound} = {bounds[bound]:g}"
            return _shown(bound)

        lo_op, hi_op = ("<" if self.low_open else "<="), ("<" if self.high_open else "<=")
        name = self.symbol
        if self.low is not None and self.high is not None:
            body = f"{side(self.low)} {lo_op} {name} {hi_op} {side(self.high)}"
        elif self.low is not None:
            body = f"{name} {'>' if self.low_open else '>='} {side(self.low)}".strip()
        elif self.high is not None:
            body = f"{name} {hi_op} {side(self.high)}".strip()
        else:
            body = f"{name} finite".strip()
        if self.integer:
            body = "an integer " + body
        body += "".join(f" or {word!r}" for word in self.words)
        if self.unit:
            body += f" ({self.unit})"
        return body + self.suffix

    @property
    def text(self) -> str:
        """The allowed values as the refusal and the reference page give them."""
        return self.allowed()

    def _number(self, value):
        """``value`` as a number of the range's kind, or None when it is not one."""
        if isinstance(value, (bool, str, bytes)):
            return None
        try:
            x = float(value)
        except (TypeError, ValueError):
            return None
        if not math.isfinite(x):
            return None
        if self.integer:
            return int(x) if x == int(x) else None
        return x

    def test(self, x, bounds: Mapping[str, float] | None = None) -> bool:
        """Whether the converted ``x`` is in the range (a bound named by text counts only
        when ``bounds`` gives it)."""
        if isinstance(x, str):
            return x in self.words
        bounds = bounds or {}
        low = bounds.get(self.low) if isinstance(self.low, str) else self.low
        high = bounds.get(self.high) if isinstance(self.high, str) else self.high
        if low is not None and not (x > low if self.low_open else x >= low):
            return False
        return high is None or (x < high if self.high_open else x <= high)

    def convert(self, value, name: str = "") -> Any:
        """``value`` as a number (an int when ``integer``), or one of the ``words``; a
        :class:`ParameterError` naming ``name`` otherwise (the range's numeric test is
        :meth:`test`)."""
        if isinstance(value, str) and value in self.words:
            return value
        x = self._number(value)
        if x is None:
            raise ParameterError(name, value, self.text)
        return x

    def check(self, value, name: str | None = None,
              bounds: Mapping[str, float] | None = None) -> Any:
        """The converted ``value`` when it is in the range, else a
        :class:`ParameterError` naming ``name`` (default: the symbol) with the range's
        text (and the bounds' values given)."""
        name = self.symbol if name is None else name
        x = self._number(value) if not (isinstance(value, str) and value in self.words) else value
        if x is None or not self.test(x, bounds):
            raise ParameterError(name, value, self.allowed(bounds))
        return x

    def outside(self) -> Any:
        """A number just outside the range (for tests of the refusal)."""
        if isinstance(self.low, (int, float)):
            return self.low if self.low_open else self.low - 1
        if isinstance(self.high, (int, float)):
            return self.high if self.high_open else self.high + 1
        return math.nan
