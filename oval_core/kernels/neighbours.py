"""Neighbour search: cell lists in the sheared frame of the periodic cell.

Positions are never wrapped (manual §22.1); a candidate pair is stored as
``(i, j, k)`` with ``k`` the integer image shift, so the branch vector from i
to j's image is ``x_j − x_i + H·k`` for the current cell matrix ``H``. A
given ``k`` names the same physical pair of images whatever the particles
do later, which is what lets contact history survive rebuilds. Two images of
one pair are two entries (OVAL allowed one contact per pair, §14.7).

A pair is a candidate when the gap between its bounding circles/spheres is
below ``skin`` (``sep`` × the smallest radius, RunFile line 19).

A direction closed by walls (``periodic[d] == 0``, manual §7.3) has no
images: pairs are sought only inside the cell, whose walls keep the
particles between fractional coordinates 0 and 1 in that direction.
"""

import math

import numpy as np
from numba import njit

from oval_core.kernels.mat3 import inverse3


@njit(cache=True)
def _consider(pos, H, bound_r, skin, i, j, kx, ky, kz, count, nb_j, nb_k):
    bx = pos[j, 0] - pos[i, 0] + H[0, 0] * kx + H[0, 1] * ky + H[0, 2] * kz
    by = pos[j, 1] - pos[i, 1] + H[1, 0] * kx + H[1, 1] * ky + H[1, 2] * kz
    bz = pos[j, 2] - pos[i, 2] + H[2, 0] * kx + H[2, 1] * ky + H[2, 2] * kz
    reach = bound_r[i] + bound_r[j] + skin
    if bx * bx + by * by + bz * bz < reach * reach:
        if count < nb_j.shape[0]:
            nb_j[count] = j
            nb_k[count, 0] = kx
            nb_k[count, 1] = ky
            nb_k[count, 2] = kz
        return count + 1
    return count


@njit(cache=True)
def find_pairs(pos, H, bound_r, skin, dim, start, nb_j, nb_k, periodic):
    """Fill the CSR candidate list; return the number of entries.

    ``start`` (n+1,) gets the first entry of each particle i; entries hold
    ``j > i`` and the image shift. ``periodic`` (3,) int64 is 1 for each
    direction with periodic images, 0 for one closed by walls. When the return value exceeds
    ``nb_j.shape[0]`` nothing beyond the capacity was written and the caller
    must grow the arrays and call again.
    """
    n = pos.shape[0]
    Hinv = inverse3(H)
    rmax = 0.0
    for i in range(n):
        if bound_r[i] > rmax:
            rmax = bound_r[i]
    cutoff = 2.0 * rmax + skin
    # number of bins per fractional direction: the perpendicular width of the
    # cell in that direction is 1 / |row d of H^-1|
    nbin = np.ones(3, dtype=np.int64)
    for d in range(dim):
        width = 1.0 / math.sqrt(Hinv[d, 0] ** 2 + Hinv[d, 1] ** 2 + Hinv[d, 2] ** 2)
        nbin[d] = max(1, int(width / cutoff))
    # image range needed in each direction when the cell is small
    reach = np.zeros(3, dtype=np.int64)
    for d in range(dim):
        width = 1.0 / math.sqrt(Hinv[d, 0] ** 2 + Hinv[d, 1] ** 2 + Hinv[d, 2] ** 2)
        reach[d] = int(math.ceil(cutoff / width)) if periodic[d] else 0
    small = False
    for d in range(dim):
        if nbin[d] < 3:
            small = True

    count = 0
    if small:
        # few particles or a thin cell: every pair, every image in reach
        for i in range(n):
            start[i] = count
            for j in range(i, n):
                for kx in range(-reach[0], reach[0] + 1):
                    for ky in range(-reach[1], reach[1] + 1):
                        for kz in range(-reach[2], reach[2] + 1):
                            if j == i:
                                # a particle against its own image: keep one of ±k
                                if kx < 0 or (kx == 0 and (ky < 0 or (ky == 0 and kz <= 0))):
                                    continue
                            count = _consider(
                                pos, H, bound_r, skin, i, j, kx, ky, kz, count, nb_j, nb_k
                            )
        start[n] = count
        return count

    # fractional coordinates, wrapped into [0, 1) with the integer wrap kept
    nb_total = nbin[0] * nbin[1] * nbin[2]
    head = -np.ones(nb_total, dtype=np.int64)
    nxt = -np.ones(n, dtype=np.int64)
    wrap = np.zeros((n, 3), dtype=np.int64)
    cell_of = np.zeros((n, 3), dtype=np.int64)
    for i in range(n):
        for d in range(3):
            if d < dim:
                s = Hinv[d, 0] * pos[i, 0] + Hinv[d, 1] * pos[i, 1] + Hinv[d, 2] * pos[i, 2]
                w = math.floor(s) if periodic[d] else 0
                wrap[i, d] = w
                c = int(math.floor((s - w) * nbin[d]))
                if c >= nbin[d]:
                    c = nbin[d] - 1
                if c < 0:  # a particle pressed slightly through a wall
                    c = 0
                cell_of[i, d] = c
        flat = (cell_of[i, 0] * nbin[1] + cell_of[i, 1]) * nbin[2] + cell_of[i, 2]
        nxt[i] = head[flat]
        head[flat] = i
    rz = 1 if dim == 3 else 0
    capacity = nb_j.shape[0]
    h00, h01, h02 = H[0, 0], H[0, 1], H[0, 2]
    h10, h11, h12 = H[1, 0], H[1, 1], H[1, 2]
    h20, h21, h22 = H[2, 0], H[2, 1], H[2, 2]
    for i in range(n):
        start[i] = count
        xi0, xi1, xi2 = pos[i, 0], pos[i, 1], pos[i, 2]
        ri = bound_r[i] + skin
        for dx in range(-1, 2):
            cx = cell_of[i, 0] + dx
            mx = 0
            if cx < 0:
                cx += nbin[0]
                mx = -1
            elif cx >= nbin[0]:
                cx -= nbin[0]
                mx = 1
            if mx != 0 and periodic[0] == 0:
                continue
            for dy in range(-1, 2):
                cy = cell_of[i, 1] + dy
                my = 0
                if cy < 0:
                    cy += nbin[1]
                    my = -1
                elif cy >= nbin[1]:
                    cy -= nbin[1]
                    my = 1
                if my != 0 and periodic[1] == 0:
                    continue
                for dz in range(-rz, rz + 1):
                    cz = cell_of[i, 2] + dz
                    mz = 0
                    if cz < 0:
                        cz += nbin[2]
                        mz = -1
                    elif cz >= nbin[2]:
                        cz -= nbin[2]
                        mz = 1
                    if mz != 0 and periodic[2] == 0:
                        continue
                    j = head[(cx * nbin[1] + cy) * nbin[2] + cz]
                    while j >= 0:
                        if j > i:
                            # image shift in unwrapped coordinates (see module docstring)
                            kx = mx + wrap[i, 0] - wrap[j, 0]
                            ky = my + wrap[i, 1] - wrap[j, 1]
                            kz = mz + wrap[i, 2] - wrap[j, 2]
                            bx = pos[j, 0] - xi0 + h00 * kx + h01 * ky + h02 * kz
                            by = pos[j, 1] - xi1 + h10 * kx + h11 * ky + h12 * kz
                            bz = pos[j, 2] - xi2 + h20 * kx + h21 * ky + h22 * kz
                            reach = ri + bound_r[j]
                            if bx * bx + by * by + bz * bz < reach * reach:
                                if count < capacity:
                                    nb_j[count] = j
                                    nb_k[count, 0] = kx
                                    nb_k[count, 1] = ky
                                    nb_k[count, 2] = kz
                                count += 1
                        j = nxt[j]
    start[n] = count
    return count


@njit(cache=True)
def repeat_points(start, nb_j, nb_k, count, points):
    """The candidate list with each pair repeated ``points`` times in a row,
    for a shape with up to that many contact points per pair: entry
    ``start[i] + points·q + k`` is point k of the q-th pair of i. Returns
    (start, nb_j, nb_k, count) of the new list (the arrays sized to it)."""
    n = start.shape[0] - 1
    new_start = np.empty(n + 1, dtype=np.int64)
    new_j = np.empty(count * points, dtype=np.int64)
    new_k = np.empty((count * points, 3), dtype=np.int64)
    for i in range(n + 1):
        new_start[i] = start[i] * points
    for e in range(count):
        for k in range(points):
            f = e * points + k
            new_j[f] = nb_j[e]
            new_k[f, 0], new_k[f, 1], new_k[f, 2] = nb_k[e, 0], nb_k[e, 1], nb_k[e, 2]
    return new_start, new_j, new_k, count * points


@njit(cache=True)
def transfer_history(old_start, old_j, old_k, old_hist, old_flag, start, nb_j, nb_k, hist, flag,
                     points=1):  # fmt: skip
    """Carry each contact's history from the old list to the new one by its
    key (i, j, k) — and, for a list of ``points`` entries per pair
    (:func:`repeat_points`), its point; entries that are new start with zero
    history."""
    n = start.shape[0] - 1
    width = hist.shape[1]
    for i in range(n):
        for e in range(start[i], start[i + 1]):
            if points > 1 and (e - start[i]) % points != 0:
                continue  # the pair's other points follow its first (below)
            j = nb_j[e]
            found = -1
            for o in range(old_start[i], old_start[i + 1]):
                if (
                    old_j[o] == j
                    and old_k[o, 0] == nb_k[e, 0]
                    and old_k[o, 1] == nb_k[e, 1]
                    and old_k[o, 2] == nb_k[e, 2]
                ):
                    found = o
                    break
            # a pair's points are consecutive in both lists: the first match is point 0
            for k in range(points):
                if found >= 0:
                    for h in range(width):
                        hist[e + k, h] = old_hist[found + k, h]
                    flag[e + k] = old_flag[found + k]
                else:
                    for h in range(width):
                        hist[e + k, h] = 0.0
                    flag[e + k] = 0
