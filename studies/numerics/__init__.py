"""Accuracy and stability studies: error against run time per integrator and scheme
(``chemotaxis accuracy`` runs :mod:`studies.numerics.accuracy`), the order of the steps,
work-precision figures, a checkpoint's errors, the joint rate of the move, the mechanics'
ceiling, and the stiff and extreme cases of ``chemotaxis stability``."""
