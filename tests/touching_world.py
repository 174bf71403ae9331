"""A small world whose gels press into each other and into two walls: the touching state of
the node move's tests (tests/test_move_kernel.py, tests/test_symmetric_step.py)."""

from experiments.scenes import load_scene
from experiments.scenes.world import build_world


def pressed_world(dt=0.125, extra=()):
    """Two 4^3-element gels that swell into each other between two side walls, with the
    adhesive well of the campaigns (depth 1e-4, width 1): after a few T0 about 50 node-gel
    pairs and 50 node-wall contacts in the contact's core."""
    overrides = ["box.size=[11.0,9.0,8.0]", "box.h=1.0", "gel.shape=[5,5,5]", "gel.stretch=1.0",
                 "gels=[{position=[3.0,4.5]},{position=[8.0,4.5]}]", f"run.dt={dt}",
                 "contact.adhesion_depth=1e-4", "contact.adhesion_range=1.0", *extra]
    _, scene, _ = load_scene("two-gels", overrides)
    return build_world(scene, 0)[0]
