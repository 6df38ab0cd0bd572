"""Sphere–sphere contact geometry (manual §9.2.4)."""

import math

from numba import njit


@njit(cache=True)
def pair_contact(params, orient, i, j, bx, by, bz):
    """Two spheres of radii params[i, 0], params[j, 0] with centres ``b`` apart;
    contact point at the middle of the overlap, normal from i to j."""
    ri = params[i, 0]
    rj = params[j, 0]
    reach = ri + rj
    d2 = bx * bx + by * by + bz * bz
    if d2 >= reach * reach or d2 == 0.0:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    d = math.sqrt(d2)
    inv = 1.0 / d
    nx = bx * inv
    ny = by * inv
    nz = bz * inv
    overlap = reach - d
    arm_i = ri - 0.5 * overlap
    arm_j = rj - 0.5 * overlap
    return (
        True, overlap, nx, ny, nz,
        arm_i * nx, arm_i * ny, arm_i * nz,
        -arm_j * nx, -arm_j * ny, -arm_j * nz,
        ri * rj / reach,
    )  # fmt: skip


@njit(cache=True)
def pair_gap(params, orient, i, j, bx, by, bz):
    """As :func:`pair_contact` for any pair, for a contact model with a reach:
    apart, ``overlap`` is minus the gap r_i + r_j − d and the contact point
    the middle of the gap."""
    ri = params[i, 0]
    rj = params[j, 0]
    reach = ri + rj
    d2 = bx * bx + by * by + bz * bz
    if d2 == 0.0:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    d = math.sqrt(d2)
    inv = 1.0 / d
    nx = bx * inv
    ny = by * inv
    nz = bz * inv
    overlap = reach - d
    arm_i = ri - 0.5 * overlap
    arm_j = rj - 0.5 * overlap
    return (
        overlap > 0.0, overlap, nx, ny, nz,
        arm_i * nx, arm_i * ny, arm_i * nz,
        -arm_j * nx, -arm_j * ny, -arm_j * nz,
        ri * rj / reach,
    )  # fmt: skip


@njit(cache=True)
def wall_contact(params, orient, i, nx, ny, nz, distance):
    """Sphere i against a rigid wall (manual §7.3) whose unit normal ``n``
    points into the assembly, its centre ``distance`` from the wall: the
    penetration r − distance, the arm to the contact point on the wall
    (−distance·n) and the sphere's radius as the radius of curvature."""
    r = params[i, 0]
    if distance >= r:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0
    return True, r - distance, -distance * nx, -distance * ny, -distance * nz, r
