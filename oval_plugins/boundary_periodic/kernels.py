"""Kernels of boundary.periodic: periodic images on every side (manual §7.1).

A candidate pair carries the integer image shift k of j; the branch vector
from i to that image is d + H·k, d = x_j − x_i, with H = F·H0 the present cell.
Periodic sides exert no force of their own, so ``boundary_interactions``
is empty and compiles to nothing.
"""

from numba import njit

from oval_core.kernels.images import branch_vector  # noqa: F401  (the stage's branch)


@njit(cache=True)
def boundary_interactions(particles, cell, bparams, dt, record):
    """Periodic sides: no boundary contacts."""
    return 0
