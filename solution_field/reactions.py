"""The reaction of the activator in the outer solution, chosen by name (docs/model.md, "Solution").

Holds the names, their kernel codes, the validation of the rate, and the linearised
stiffness each reaction adds to the explicit time-step limit.  Knows nothing about gels or
about the grid's arrays.

======================  ============  =========================================================
name                    R(u)          stiffness ``|dR/du|`` used in the explicit limit
======================  ============  =========================================================
``disproportionation``  ``-k u^2``    ``2 k max|u|`` (the default; ``rate = k``, default 1)
``none``                ``0``         ``0``
``linear_decay``        ``-k u``      ``k`` (``rate = k >= 0``, required)
======================  ============  =========================================================
"""

from __future__ import annotations

from dataclasses import dataclass

from gel_errors import ParameterError, require_finite

REACTION_CODES = {"none": 0, "disproportionation": 1, "linear_decay": 2}
"""Name -> integer code passed to the kernels."""

REACTIONS = tuple(REACTION_CODES)

#: the largest loss coefficient k of -k u^2 a scene may ask for
MAX_DISPROPORTIONATION_RATE = 100.0


@dataclass(frozen=True)
class Reaction:
    """A validated reaction: ``name`` in :data:`REACTIONS` and its ``rate``: ``k`` of
    ``-k u`` (linear decay, required) or of ``-k u^2`` (disproportionation, default 1: the
    solution's loss, a sensitivity parameter, docs/model.md "Solution"); 0 for none."""

    name: str = "disproportionation"
    rate: float | None = None

    def __post_init__(self):
        name = self.name
        if not isinstance(name, str) or name not in REACTION_CODES:
            raise ParameterError("reaction", name, f"one of {', '.join(REACTIONS)}")
        if name == "linear_decay":
            if self.rate is None:
                raise ParameterError("rate", None,
                                     "a finite number k >= 0 (required for 'linear_decay')")
            k = require_finite("rate", self.rate)
            if k < 0.0:
                raise ParameterError("rate", self.rate, "k >= 0 for 'linear_decay'")
        elif name == "disproportionation":
            if self.rate is None:
                k = 1.0
            else:
                k = require_finite("rate", self.rate)
                if not 0.0 < k <= MAX_DISPROPORTIONATION_RATE:
                    raise ParameterError("rate", self.rate,
                                         f"0 < k <= {MAX_DISPROPORTIONATION_RATE:g} for "
                                         "'disproportionation' (-k u^2; default 1)")
        else:
            if self.rate is not None:
                raise ParameterError("rate", self.rate,
                                     f"None for reaction {name!r} (a rate applies only to "
                                     "'linear_decay' and 'disproportionation')")
            k = 0.0
        object.__setattr__(self, "rate", k)

    @property
    def code(self) -> int:
        return REACTION_CODES[self.name]

    def stiffness(self, u_absmax: float) -> float:
        """Largest ``|dR/du|`` over states with ``|u| <= u_absmax``."""
        if self.name == "disproportionation":
            return 2.0 * float(self.rate) * float(u_absmax)
        if self.name == "linear_decay":
            return float(self.rate)
        return 0.0
