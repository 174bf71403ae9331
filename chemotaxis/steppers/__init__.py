"""The time steppers of a world: one object per scheme, composing the world's parts.

A :class:`chemotaxis.world.World` holds the state and offers the parts of a step: the
mechanics state (``World._mechanics_state``), the node move of the batch, the exchange
(``World.exchange``), the chemistry rates and the implicit reaction of the batch, the
solution stages (``World._solution_step`` and the grid's stage calls), the occupancy
update and the accounting (``World._account``).  A stepper composes them into one step
of the world, as the timesteppers of Dedalus and the time steppers of Oceananigans do:

- ``"symmetric"`` (the default, :class:`chemotaxis.steppers.symmetric.SymmetricStepper`):
  ``M(dt/2) C(dt) M(dt/2)``, the move by RKC2 and the chemistry by ARS(2,2,2);
- ``"heun"`` (:class:`chemotaxis.steppers.heun.HeunStepper`): the explicit part by Heun's
  method, then the reaction and a sub-stepped forward-Euler move (the committed results
  of issue 15);
- ``"euler"`` (:class:`chemotaxis.steppers.euler.EulerStepper`): one forward-Euler stage
  (a world pickled before the coupling option existed; the order test).

``World.coupling`` (the scene key ``run.coupling``) names the stepper; a stepper holds
only work arrays, so it is left out of checkpoints and made again on first use
(docs/model.md, "Coupled step").
"""

from chemotaxis.steppers.euler import EulerStepper
from chemotaxis.steppers.heun import HeunStepper
from chemotaxis.steppers.symmetric import SymmetricStepper

#: the steppers by their ``World.coupling`` name
STEPPERS = {s.name: s for s in (EulerStepper, HeunStepper, SymmetricStepper)}
COUPLINGS = tuple(sorted(STEPPERS))


def stepper_for(coupling):
    """A new stepper of the scheme named ``coupling`` (one of :data:`COUPLINGS`)."""
    return STEPPERS[coupling]()
