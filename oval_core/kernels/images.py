"""The branch vector to a periodic image, shared by the boundary plugins.

A candidate pair carries the integer image shift k of j; the branch vector
from i to that image is d + H·k, d = x_j − x_i, with H = F·H0 the present
cell. A direction closed by walls or platens has no images: the neighbour
search gives k = 0 there, so the same function serves every boundary.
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
