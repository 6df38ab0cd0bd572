"""Kernels of boundary.periodic: periodic images on every side (manual §7.1).

A candidate pair carries the integer image shift k of j; the branch vector
from i to that image is x_j − x_i + H·k with H = F·H0 the present cell.
Periodic sides exert no force of their own, so ``boundary_interactions``
is empty and compiles to nothing.
"""

from numba import njit


@njit(cache=True, inline="always")
def branch_vector(pos, i, j, kx, ky, kz, hcell, dim):
    """Branch from the centre of i to the centre of j's image k (``hcell``:
    H row by row; in 2D the third row and column are not read)."""
    bx = pos[j, 0] - pos[i, 0] + hcell[0] * kx + hcell[1] * ky
    by = pos[j, 1] - pos[i, 1] + hcell[3] * kx + hcell[4] * ky
    if dim == 3:
        bx += hcell[2] * kz
        by += hcell[5] * kz
        bz = pos[j, 2] - pos[i, 2] + hcell[6] * kx + hcell[7] * ky + hcell[8] * kz
        return bx, by, bz
    return bx, by, 0.0


@njit(cache=True, inline="always")
def boundary_interactions(particles, cell, bparams, dt, record):
    """Periodic sides: no boundary contacts."""
    return 0
