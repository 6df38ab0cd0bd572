"""Random sequential addition of non-overlapping bounding circles (spheres) in a
periodic box: the "gas" that ``oval pack`` compacts (manual §12, §15 B).

Only :mod:`oval_core.apps.pack` imports this module, and only when it places
particles, so ``import oval_core.apps.pack`` stays free of numba.
"""

import numpy as np
from numba import njit


@njit(cache=True)
def first_free(trial, radius, placed, placed_radius, head, nxt, nbin, side, width):
    """Index of the first row of ``trial`` (k, dim) where a bounding circle
    (sphere) of ``radius`` overlaps none of those placed so far, or -1.

    Periodic box of sides ``side`` (3,), minimum image per axis; the placed
    centres are binned in a grid of ``nbin`` (3,) bins of ``width`` (3,) per
    axis, no narrower than the largest bounding diameter, linked through
    ``head`` (one entry per bin) and ``nxt`` (one per placed particle), so
    every possible overlap lies in the 3 (3D: 9) bins around a trial centre.
    """
    dim = trial.shape[1]
    cell = np.zeros(3, dtype=np.int64)
    for t in range(trial.shape[0]):
        for d in range(dim):
            cell[d] = min(int(trial[t, d] / width[d]), nbin[d] - 1)
        free = True
        for dx in range(-1, 2):
            for dy in range(-1, 2):
                for dz in range(-1 if dim == 3 else 0, 2 if dim == 3 else 1):
                    if not free:
                        break
                    cx = (cell[0] + dx) % nbin[0]
                    cy = (cell[1] + dy) % nbin[1]
                    cz = (cell[2] + dz) % nbin[2] if dim == 3 else 0
                    j = head[(cx * nbin[1] + cy) * nbin[2] + cz]
                    while j >= 0:
                        gap2 = 0.0
                        for d in range(dim):
                            x = trial[t, d] - placed[j, d]
                            x -= side[d] * np.floor(x / side[d] + 0.5)  # minimum image
                            gap2 += x * x
                        reach = radius + placed_radius[j]
                        if gap2 < reach * reach:
                            free = False
                            break
                        j = nxt[j]
        if free:
            return t
    return -1
