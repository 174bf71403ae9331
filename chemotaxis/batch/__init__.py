"""The batched kernels: all the gels of a world in one compiled call per step and part.

* :mod:`chemotaxis.batch.gel_batch`: :class:`GelBatch`, the stacked arrays of all gels and
  one call per part;
* :mod:`chemotaxis.batch.mechanics`: the mechanics pass (full, force-only, pressure-only);
* :mod:`chemotaxis.batch.chemistry`: the transport and reaction step and the implicit
  reaction stage;
* :mod:`chemotaxis.batch.exchange`: the exchange of every surface face with the grid and
  between touching gels;
* :mod:`chemotaxis.batch.handover`: the hand-over of u when the occupancy changes;
* :mod:`chemotaxis.batch.checks` and :mod:`chemotaxis.batch.state_checks`: the compiled
  yes/no forms of the stop checks and the gels' amounts;
* :mod:`chemotaxis.batch.move`: the symmetric step's RKC2 node move in one call;
* :mod:`chemotaxis.batch.threads`: one thread or all for these kernels, chosen by timing.

The names of the module ``chemotaxis.batch`` before issue 41 import from here.
"""

from chemotaxis.batch.checks import batch_state_ok, gel_amounts
from chemotaxis.batch.chemistry import batch_chemistry, batch_implicit_reaction
from chemotaxis.batch.exchange import batch_exchange
from chemotaxis.batch.gel_batch import (FLOOR_ANCHORED, FLOOR_FREE, FLOOR_Z, GelBatch,
                                        require_batchable)
from chemotaxis.batch.handover import batch_handover

__all__ = ["GelBatch", "require_batchable", "batch_chemistry", "batch_implicit_reaction",
           "batch_state_ok", "gel_amounts", "batch_exchange", "batch_handover", "FLOOR_FREE",
           "FLOOR_Z", "FLOOR_ANCHORED"]
