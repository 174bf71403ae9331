"""The stacked chemistry of a world's gels: the explicit transport and reaction step,
and the implicit reaction stage of the symmetric step.

Each gel's elements by the per-element functions a lone gel uses
(:func:`gels.transport.transport_one`, :func:`gels.bz_reaction.react_element`,
:func:`gels.bz_reaction.implicit_stage_1`); docs/model.md, "Transport", "BZ reaction"
and "Coupled step".
"""

from __future__ import annotations

from numba import njit, prange

from gels.bz_reaction import IMPLICIT_MAX_ITER, implicit_stage_1, react_element
from gels.transport import transport_one


@njit(cache=True, parallel=True, error_model="numpy")
def batch_chemistry(element_start, face_start, U, W, element_volume, element_phi,
                    element_centroid, face_area_vectors, face_neighbor, surface_index,
                    element_nodes, node_velocity, flux, direct, ut, light, transport, advect,
                    reaction, eps, q, f, scheme, dt, rate, inflow, reaction_change, fallback,
                    do_transport=True, do_reaction=True):
    """:meth:`gels.bz.BZChemistry.step` of every gel: transport of u (docs/model.md,
    "Transport") and the reaction (R 10-13, "BZ reaction").

    ``do_transport`` / ``do_reaction`` false leave that part out for every gel (the Heun
    coupling, :meth:`chemotaxis.steppers.heun.HeunStepper.explicit_heun`, runs the transport in two stages and the
    reaction once); a part left out leaves its outputs (``inflow``, ``reaction_change``,
    ``fallback``) as they were.

    The surface flux ``flux`` and the source ``direct`` were set by the exchange, ``ut``
    is the solvent concentration it computed from the same U, ``light`` the Phi of every
    element (zero where dark).  Stacked arrays in one numbering (``face_neighbor``,
    ``surface_index`` and ``element_nodes`` point into the stacks).  Per gel:
    ``U += dt (transport + direct)``, ``inflow[g] = dt * sum(flux_g)``, the reaction of
    :func:`gels.bz_reaction.react_element`, ``reaction_change[g]`` (sum of U after minus
    before) and ``fallback[g]`` (the elements that sub-stepped).
    """
    for g in prange(element_start.shape[0] - 1):
        e0 = element_start[g]
        e1 = element_start[g + 1]
        if do_transport:
            inflow[g] = 0.0
        if transport[g] and do_transport:
            adv = advect[g]
            for m in range(e0, e1):
                acc = transport_one(ut, element_phi, element_centroid, face_area_vectors,
                                    face_neighbor, surface_index, element_nodes,
                                    node_velocity, flux, adv, m) + direct[m]
                rate[m] = acc
                U[m] += dt * acc
            inflow[g] = dt * flux[face_start[g]:face_start[g + 1]].sum()
        if not do_reaction:
            continue
        fallback[g] = 0
        if reaction[g]:
            before = U[e0:e1].sum()
            n_fb = 0
            for i in range(e0, e1):
                n_fb += react_element(U, W, element_volume, element_phi, light[i], i, dt,
                                      eps[g], q[g], f[g], scheme[g])
            fallback[g] = n_fb
            reaction_change[g] = U[e0:e1].sum() - before


@njit(cache=True, parallel=True, error_model="numpy")
def batch_implicit_reaction(element_start, U, W, element_volume, element_phi, light, reaction,
                            eps, q, f, c, rho_U, rho_W, unconverged):
    """An implicit reaction stage of the coupled step for every element of every reacting
    gel, in place on the amounts: ``Y - c V R(Y / V) = B``, B the amounts on entry
    (:func:`gels.bz_reaction.implicit_stage_1` at fixed volume and phi).  ``rho_U``,
    ``rho_W`` receive the increments ``Y - B`` (the reaction's part of the stage, which
    the budget counts); ``unconverged[g]`` the elements whose Newton iteration did not
    converge.  Elements of gels without reaction keep their amounts (increments 0)."""
    for g in prange(element_start.shape[0] - 1):
        e0 = element_start[g]
        e1 = element_start[g + 1]
        bad = 0
        for i in range(e0, e1):
            if not reaction[g]:
                rho_U[i] = 0.0
                rho_W[i] = 0.0
                continue
            vol = element_volume[i]
            u, v, it = implicit_stage_1(U[i] / vol, W[i] / vol, 1.0 - element_phi[i],
                                        light[i], c, eps[g], q[g], f[g])
            if it > IMPLICIT_MAX_ITER:
                bad += 1
            rho_U[i] = u * vol - U[i]
            rho_W[i] = v * vol - W[i]
            U[i] += rho_U[i]
            W[i] += rho_W[i]
        unconverged[g] = bad
