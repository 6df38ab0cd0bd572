"""Kernels of boundary.periodic: periodic images on every side (manual §7.1).

A candidate pair carries the integer image shift k of j; the branch vector
from i to that image is d + H·k, d = x_j − x_i, with H = F·H0 the present cell.
Periodic sides exert no force of their own, so ``boundary_interactions``
is empty and compiles to nothing.
"""

from numba import njit


@njit(cache=True, inline="always")
def branch_vector(dx, dy, dz, kx, ky, kz, hcell, dim):
    """Branch from the centre of i to the centre of j's image k: d + H·k,
    d = x_j − x_i (``hcell``: H row by row; in 2D the third row and column
    are not read)."""
    bx = dx + hcell[0] * kx + hcell[1] * ky
    by = dy + hcell[3] * kx + hcell[4] * ky
    if dim == 3:
        bx += hcell[2] * kz
        by += hcell[5] * kz
        return bx, by, dz + hcell[6] * kx + hcell[7] * ky + hcell[8] * kz
    return bx, by, 0.0


@njit(cache=True)
def boundary_interactions(particles, cell, bparams, dt, record):
    """Periodic sides: no boundary contacts."""
    return 0
