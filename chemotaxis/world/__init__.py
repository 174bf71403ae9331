"""The multi-gel world and the parts of its step.

* :mod:`chemotaxis.world.state`: :class:`World` (the gels, the grid, the contact, the
  light, the clock and the state) and its per-gel records (:class:`GelSlot`);
* :mod:`chemotaxis.world.limits`: the step limits and the rates of a node move;
* :mod:`chemotaxis.world.checks`: the stop checks;
* :mod:`chemotaxis.world.exchange`: the exchange with the grid and between gels, and the
  occupancy with the hand-over of u;
* :mod:`chemotaxis.world.labels`: which gel holds each solution cell.

The names of the module ``chemotaxis.world`` before issue 41 import from here.
"""

from chemotaxis.steppers import COUPLINGS
from chemotaxis.world.limits import NEAR_GUARD
from chemotaxis.world.state import GelSlot, World

__all__ = ["World", "GelSlot", "NEAR_GUARD", "COUPLINGS"]
