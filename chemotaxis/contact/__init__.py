"""Short-range contact between gels and with the box walls (docs/model.md, "Contact").

* :mod:`chemotaxis.contact.model`: :class:`Contact`, the potential, its defaults and
  ranges, and its step limit;
* :mod:`chemotaxis.contact.neighbour_list`: the search kept between calls, candidate
  node-triangle pairs within a skin;
* :mod:`chemotaxis.contact.kernels`: the compiled full search and the forces;
* :mod:`chemotaxis.contact.geometry`: closest points, boxes, ray winding and the overlap
  stop.

The names of the module ``chemotaxis.contact`` before issue 41 import from here.
"""

from chemotaxis.contact.kernels import CELL_FACTOR, contact_forces, pair_force
from chemotaxis.contact.model import (ADHESION_DEPTH, ADHESION_RANGE, CUTOFF, DEFAULT_CUTOFF,
                                      DEFAULT_STIFFNESS, HALF_BOX, K_EFF_FACTOR,
                                      MAX_ADHESION_DEPTH, STIFFNESS, Contact)

__all__ = ["Contact", "contact_forces", "pair_force", "CELL_FACTOR", "DEFAULT_CUTOFF",
           "DEFAULT_STIFFNESS", "K_EFF_FACTOR", "MAX_ADHESION_DEPTH", "CUTOFF", "STIFFNESS",
           "ADHESION_DEPTH", "ADHESION_RANGE", "HALF_BOX"]
