"""BZ reaction (Oregonator inside a gel) per element, one idea per module:

* :mod:`gels.bz_reaction.rates`: the rates (docs/model.md "BZ reaction", review eqs.
  R 10-13) of one element :func:`bz_rates_one` and of an array :func:`bz_rates_kernel`,
  the analytic Jacobian :func:`bz_jacobian` (numpy; the numpy references of the steps
  are in :mod:`gels.reference`) and the explicit step's limit :func:`reaction_dt_limit`;
* :mod:`gels.bz_reaction.steps`: the steps, explicit Euler (the papers' scheme) and ROS2
  (a 2-stage L-stable linearly implicit W-method, one 2x2 solve per stage, with a
  positivity fallback), on one element's amounts :func:`react_element` (every gel's
  reaction goes through it: :func:`reaction_on_amounts` for a lone gel,
  :func:`chemotaxis.batch.batch_chemistry` for a world) and in place on concentrations
  (:func:`explicit_euler_reaction`, :func:`rosenbrock_reaction`), and the schemes by name;
* :mod:`gels.bz_reaction.implicit`: Newton's solve of an implicit stage
  :func:`implicit_stage_1` (the world's coupled step);
* :mod:`gels.bz_reaction.checks`: the stability check :func:`first_bad_element` /
  :func:`check_reaction_state` / :func:`amounts_state_ok` (u <= -q a^2, non-finite u or v);
* :mod:`gels.bz_reaction.zero_d`: the 0-D driver :func:`integrate_reaction` and the Radau
  reference :func:`radau_reference_0d`.

Every name is also importable from this package, as before the split.

Light: every kernel takes ``light`` as a float64 array, either one value per
element or of length 0 for a gel in the dark; the kernels branch once, outside
the element loop, so a dark gel pays nothing for the light term.

Numba flags: ``cache=True`` and ``error_model="numpy"`` (a division by zero
gives inf/NaN, which the check reports, instead of raising from deep inside a
kernel; it also lets LLVM vectorise the Euler loop).  No ``fastmath``: it would
remove the NaN checks.  Measured cost (2-core box, serial): explicit Euler
about 1-3 ns per element-step, ROS2 about 18-20 ns (two rate evaluations,
three divisions, not vectorised).

Array conventions: ``u``, ``v``, ``phi`` (and ``light`` when lit) are 1-D
C-contiguous float64 arrays of shape (n_elements,).  ``u`` and ``v`` are the
concentrations per unit total volume.

This package knows nothing about the mesh, transport, mechanics or scenes: the
caller hands it the per-element state and does the operator splitting.
"""

from gels.bz_reaction.checks import amounts_state_ok, check_reaction_state, first_bad_element
from gels.bz_reaction.implicit import IMPLICIT_MAX_ITER, IMPLICIT_TOL, implicit_stage_1
from gels.bz_reaction.rates import (bz_jacobian, bz_rates_kernel, bz_rates_one, check_light,
                                    light_array, reaction_dt_limit)
from gels.bz_reaction.steps import (FALLBACK_MAX_LEVEL, REACTION_SCHEMES, ROS2_GAMMA,
                                    SCHEME_IDS, explicit_euler_reaction, reaction_on_amounts,
                                    reaction_scheme, react_element, rosenbrock_reaction,
                                    scheme_id)
from gels.bz_reaction.zero_d import integrate_reaction, radau_reference_0d

__all__ = [
    "FALLBACK_MAX_LEVEL", "IMPLICIT_MAX_ITER", "IMPLICIT_TOL", "REACTION_SCHEMES", "ROS2_GAMMA",
    "SCHEME_IDS", "amounts_state_ok", "bz_jacobian", "bz_rates_kernel", "bz_rates_one",
    "check_light", "check_reaction_state", "explicit_euler_reaction", "first_bad_element",
    "implicit_stage_1", "integrate_reaction", "light_array", "radau_reference_0d",
    "reaction_dt_limit", "reaction_on_amounts", "reaction_scheme", "react_element",
    "rosenbrock_reaction", "scheme_id",
]
