"""Kernels of boundary.rigid_flat: flat rigid walls on opposite faces of the
cell (manual §7.3), periodic images on the other sides.

The walls are the faces of the present cell H = F·H0 in the walled
directions: for direction d the face through the origin and the face
through the edge H[:, d], so they follow F exactly as the particles' mean
field does (a stress-controlled component moves them through the servo).
The core's wall stage touches every particle against them with the
shape's ``wall_contact``; this module only says where they are.
``bparams`` = (w, d_0, side_0, d_1, side_1, …): the number of walls, then
each wall's direction (0, 1, 2) and side (0 the face through the origin,
1 the opposite face).
"""

import math

from numba import njit

# the branch to j's image k is d + H·k, as on periodic sides (a walled
# direction has no images: the neighbour search gives k = 0 there)
from oval_core.kernels.images import branch_vector  # noqa: F401


@njit(cache=True)
def boundary_interactions(particles, cell, bparams, dt, record):
    """Nothing beyond the walls, which the core's wall stage touches."""
    return 0


@njit(cache=True)
def wall_planes(hcell, bparams, plane):
    """Each wall's point and unit normal into the cell, for the present cell
    ``hcell`` (H row by row): the normal of the face of direction d is the
    reciprocal vector, the cross product of the other two edges, signed so
    that it points along the edge H[:, d]."""
    nwall = int(bparams[0])
    for k in range(nwall):
        d = int(bparams[1 + 2 * k])
        side = int(bparams[2 + 2 * k])
        a = (d + 1) % 3
        b = (d + 2) % 3
        # edges (columns of H)
        ax, ay, az = hcell[a], hcell[3 + a], hcell[6 + a]
        bx, by, bz = hcell[b], hcell[3 + b], hcell[6 + b]
        ex, ey, ez = hcell[d], hcell[3 + d], hcell[6 + d]
        nx = ay * bz - az * by
        ny = az * bx - ax * bz
        nz = ax * by - ay * bx
        scale = 1.0 / math.sqrt(nx * nx + ny * ny + nz * nz)
        if nx * ex + ny * ey + nz * ez < 0.0:
            scale = -scale
        nx *= scale
        ny *= scale
        nz *= scale
        if side == 0:
            plane[k, 0] = plane[k, 1] = plane[k, 2] = 0.0
            plane[k, 3], plane[k, 4], plane[k, 5] = nx, ny, nz
        else:
            plane[k, 0], plane[k, 1], plane[k, 2] = ex, ey, ez
            plane[k, 3], plane[k, 4], plane[k, 5] = -nx, -ny, -nz
    return nwall
