"""The reaction of the activator in the outer solution, chosen by name (docs/model.md, "Solution").

Holds the names, their kernel codes, the validation of the rate, and the linearised
stiffness each reaction adds to the explicit time-step limit.  Knows nothing about gels or
about the grid's arrays.

======================  ===========  ==================================================
name                    R(u)         stiffness ``|dR/du|`` used in the explicit limit
======================  ===========  ==================================================
``disproportionation``  ``-u^2``     ``2 max|u|`` (the default)
``none``                ``0``        ``0``
``linear_decay``        ``-k u``     ``k`` (``rate = k >= 0``, required)
======================  ===========  ==================================================
"""

from __future__ import annotations

from dataclasses import dataclass

from gel_errors import ParameterError, require_finite

REACTION_CODES = {"none": 0, "disproportionation": 1, "linear_decay": 2}
"""Name -> integer code passed to the kernels."""

REACTIONS = tuple(REACTION_CODES)


@dataclass(frozen=True)
class Reaction:
    """A validated reaction: ``name`` in :data:`REACTIONS` and its ``rate`` (0 unless linear decay)."""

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
        else:
            if self.rate is not None:
                raise ParameterError("rate", self.rate,
                                     f"None for reaction {name!r} (a rate applies only to "
                                     "'linear_decay')")
            k = 0.0
        object.__setattr__(self, "rate", k)

    @property
    def code(self) -> int:
        return REACTION_CODES[self.name]

    def stiffness(self, u_absmax: float) -> float:
        """Largest ``|dR/du|`` over states with ``|u| <= u_absmax``."""
        if self.name == "disproportionation":
            return 2.0 * float(u_absmax)
        if self.name == "linear_decay":
            return float(self.rate)
        return 0.0
