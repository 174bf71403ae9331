"""How loose is the move's rate bound? The joint rate of gels and contact against the sum.

From a checkpoint, every ``--every`` T0 over ``--span`` T0, prints: whether the gels'
boxes are near (:meth:`World._near_contact`), the node pairs in the contact's core, the
gels' own rate (power iteration with the contact forces held,
:func:`gels.checks.mechanical_rates`), the contact's bound ``M_max k_eff``
(:meth:`chemotaxis.contact.Contact.rate`), their sum (what the RKC2 move charges when the
contact acts), and the joint rate: power iteration on the whole system, the contact forces
recomputed in every product, so the contact springs' stiffness is in it.

    python -m studies.numerics.joint_rate CKPT [--span 100] [--every 2]
"""

from __future__ import annotations

import argparse
import os

import numba
import numpy as np


def joint_rate(world, vec, iterations=60, h=1e-6):
    """``lambda_max`` of the node motion with the contact forces in every product (forward
    differences from the current state); returns the rate and the last vector."""
    b = world._batch
    pos0 = b.node_positions.copy()
    world._mechanics_state("forces")
    v0 = b.node_velocity.copy()
    v = vec / np.linalg.norm(vec)
    rate = 0.0
    for _ in range(iterations):
        b.set_positions(pos0 + h * v)
        world._mechanics_state("forces")
        jv = (b.node_velocity - v0) / h
        rate = float(np.linalg.norm(jv))
        v = jv / rate
    b.set_positions(pos0)
    world._mechanics_state()
    return rate, v


def gel_rate(world):
    from gels.checks import mechanical_rates, start_vector
    b = world._batch

    def evaluate():
        b.forces_only(True)
        return b.node_velocity
    rates = mechanical_rates(b.node_positions, b.node_start,
                             [start_vector(g, 0) for g in world.gels], evaluate)
    world._mechanics_state()
    return max(rates)


def main(argv=None):
    from chemotaxis.output.checkpoint import load_checkpoint
    from gels.constitutive import mobility
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint")
    ap.add_argument("--span", type=float, default=100.0)
    ap.add_argument("--every", type=float, default=2.0)
    args = ap.parse_args(argv)
    numba.set_num_threads(1)
    world, _, _ = load_checkpoint(args.checkpoint)
    rng = np.random.default_rng(1)
    t_end = world.time + args.span
    print(f"load average {os.getloadavg()[0]:.2f}")
    while world.time < t_end - 1e-9:
        world.run(world.time + args.every)
        near = world._near_contact()
        world._mechanics_state()
        pairs = world.contact.last_gel_pairs
        joint, _ = joint_rate(world, rng.standard_normal(world._batch.node_positions.shape))
        own = gel_rate(world)
        mob = max(float(np.max(mobility(g.element_phi, g.params.lambda0, g.params.phi0)))
                  for g in world.gels)
        bound = world.contact.rate(mob)
        print(f"t {world.time:.0f} near {near} pairs {pairs} gel {own:.1f} bound {bound:.1f} "
              f"sum {own + bound:.1f} joint {joint:.1f} ratio {joint / (own + bound):.2f}",
              flush=True)


if __name__ == "__main__":
    main()
