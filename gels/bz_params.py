"""Parameters of the BZ (Oregonator) chemistry inside a gel.

Holds :class:`BZParams`, the validated, immutable set ``eps``, ``q``, ``f`` and
``chi_star`` of docs/model.md ("BZ reaction", "Parameters"; defaults of Yashin and
Balazs, J. Chem. Phys. 126, 124707, 2007).  The light intensity Phi is not a parameter
here: it is a field per element that the light module evaluates.

This module knows nothing about kernels, meshes or scenes.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from gel_errors.keys import above, at_least, check_fields, declared, key, read_table, real

@dataclass(frozen=True)
class BZParams:
    """Oregonator parameters of a BZ gel (docs/model.md, "BZ reaction").

    eps
        ratio of time scales of activator and catalyst, ``dv/dt = eps G``.
    q
        the Oregonator's small constant; sets the stiff layer ``u ~ q (1-phi)^2``.
    f
        stoichiometric factor; the gel oscillates for f above about 0.65-0.68
        (depending on phi) in 0-D, see tests/test_bz_reaction_0d.py.
    chi_star
        coupling of the oxidised catalyst to the osmotic pressure,
        ``pi_int = chi_star v phi`` (review eq. R 14).
    """

    eps: float = key(0.354, unit="1", kind=real, test=above(0.0), allowed="eps > 0 (finite)",
                     kind_allowed="eps > 0 (finite)",
                     meaning="time-scale ratio of activator and catalyst")
    q: float = key(9.52e-5, unit="1", kind=real, test=above(0.0), allowed="q > 0 (finite)",
                   kind_allowed="q > 0 (finite)", meaning="the Oregonator's small constant")
    f: float = key(0.7, unit="1", kind=real, test=above(0.0), allowed="f > 0 (finite)",
                   kind_allowed="f > 0 (finite)", meaning="stoichiometric factor")
    chi_star: float = key(0.105, unit="1", kind=real, test=at_least(0.0),
                          allowed="chi_star >= 0 (finite)", kind_allowed="chi_star >= 0 (finite)",
                          meaning="pi_int = chi_star v phi (R 14)")

    def __post_init__(self) -> None:
        check_fields(self)

    @classmethod
    def allowed_keys(cls) -> tuple[str, ...]:
        return tuple(declared(cls))

    @classmethod
    def from_mapping(cls, d: Mapping[str, Any], where: str = "") -> "BZParams":
        """Build from a mapping (for example a scene's ``[chemistry.params]`` at
        ``where``).

        Missing keys take their defaults; an unknown key raises :class:`ParameterError`
        naming the key by its dotted path and listing the allowed ones.
        """
        return read_table(cls, d, where)

    def as_dict(self) -> dict[str, float]:
        return dataclasses.asdict(self)
