"""The numba kernels of shape.capsule (compiled into oval's step kernel).

A capsule (stadium, 2D spherocylinder) is the set of points within ``r`` of
its core segment, centre ± h·e with e = (cos θ, sin θ). Two capsules touch
where their cores come within r_i + r_j, so every contact question is one of
segment distances:

* the penetration depth of two capsules whose cores do not cross is
  r_i + r_j − (distance of the cores), along the line of the cores' closest
  points; in 2D that distance is the least of the four distances from an
  end of one core to the other core (:func:`pair_contact`);
* two flat sides lying against each other touch along a stretch, which one
  contact point would represent at whichever end is a hair deeper: as the
  pair rocks that point jumps end to end and the torque flips, so a pack
  never settles. :func:`pair_contact_point` gives up to two points instead,
  one at each end of the stretch where the cores face each other (the
  shape's ``contact_points = 2``), each with its own depth there.

A kernel module imports only numpy, numba, math and oval_core.kernels.*.
"""

import math

from numba import njit

# params columns (built by oval_shape_capsule.Capsule.build)
P_RADIUS = 0  # r, the radius of the rounded ends and the half-thickness
P_HALF = 1  # h, the half-length of the core segment (0: a disk)
N_PARAMS = 2

#: the facing stretch of the two cores must be this many times the smaller
#: radius for two points: a shorter one (cores crossing, end on end, a corner
#: on a corner) is one contact, the two ends' points would be one place. The
#: switch is a jump in force where both ends touch, so it is kept rare: with
#: 0.5, packs of aspect ratio 1.05-1.4 (flat sides 0.1-0.8 r) kept switching
#: and stalled at chi1 ~ 0.04; with 0.05 they settle to chi1 ~ 1e-5
MIN_SPAN = 0.05

NONE = (False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@njit(cache=True, inline="always")
def _foot(px, py, cx, cy, ex, ey, h):
    """The point of the segment c ± h·e nearest to p: its parameter s and coordinates."""
    s = (px - cx) * ex + (py - cy) * ey
    if s > h:
        s = h
    elif s < -h:
        s = -h
    return s, cx + s * ex, cy + s * ey


@njit(cache=True, inline="always")
def _closest(eix, eiy, hi, bx, by, ejx, ejy, hj):
    """The closest points of the cores S_i = ± h_i e_i and S_j = b ± h_j e_j
    (i's centre at the origin), when they do not cross: the least of the four
    end-to-core distances. Returns (distance², p_i x, y, p_j x, y)."""
    best = -1.0
    pix = piy = pjx = pjy = 0.0
    for end in (-1.0, 1.0):
        # an end of j's core against i's core
        vx = bx + end * hj * ejx
        vy = by + end * hj * ejy
        _, fx, fy = _foot(vx, vy, 0.0, 0.0, eix, eiy, hi)
        d2 = (vx - fx) ** 2 + (vy - fy) ** 2
        if best < 0.0 or d2 < best:
            best, pix, piy, pjx, pjy = d2, fx, fy, vx, vy
        # an end of i's core against j's core
        vx = end * hi * eix
        vy = end * hi * eiy
        _, fx, fy = _foot(vx, vy, bx, by, ejx, ejy, hj)
        d2 = (vx - fx) ** 2 + (vy - fy) ** 2
        if d2 < best:
            best, pix, piy, pjx, pjy = d2, vx, vy, fx, fy
    return best, pix, piy, pjx, pjy


@njit(cache=True, inline="always")
def _cross(ax, ay, bx, by):
    return ax * by - ay * bx


@njit(cache=True, inline="always")
def _cores_cross(eix, eiy, hi, bx, by, ejx, ejy, hj):
    """Whether the two cores intersect (then no end-to-core distance is the depth)."""
    if hi == 0.0 or hj == 0.0:
        return False
    # sides of j's ends against i's line, and of i's ends against j's line
    sj1 = _cross(eix, eiy, bx - hj * ejx, by - hj * ejy)
    sj2 = _cross(eix, eiy, bx + hj * ejx, by + hj * ejy)
    si1 = _cross(ejx, ejy, -hi * eix - bx, -hi * eiy - by)
    si2 = _cross(ejx, ejy, hi * eix - bx, hi * eiy - by)
    return sj1 * sj2 < 0.0 and si1 * si2 < 0.0


@njit(cache=True, inline="always")
def _result(ri, rj, pix, piy, pjx, pjy, d, bx, by):
    """The contract's 12-tuple for the core points p_i, p_j a distance d apart
    (d > 0): normal from p_i to p_j, contact point overlap/2 inside i's surface."""
    overlap = ri + rj - d
    if overlap <= 0.0:
        return NONE
    nx = (pjx - pix) / d
    ny = (pjy - piy) / d
    arm = ri - 0.5 * overlap
    aix = pix + arm * nx
    aiy = piy + arm * ny
    return (True, overlap, nx, ny, 0.0, aix, aiy, 0.0, aix - bx, aiy - by, 0.0,
            ri * rj / (ri + rj))  # fmt: skip


@njit(cache=True, inline="always")
def _crossing(ri, hi, eix, eiy, rj, hj, ejx, ejy, bx, by):
    """Cores that cross (an overlap beyond r_i + r_j, far past any settled
    contact): the least shadow overlap over the cores' four side normals,
    h_i|e_i·n| + r_i + h_j|e_j·n| + r_j − n·b — the exact depth, since the
    cores' Minkowski difference is a parallelogram with those normals."""
    best = -1.0
    bnx = bny = 0.0
    for k in range(4):
        if k < 2:
            nx, ny = -eiy, eix
        else:
            nx, ny = -ejy, ejx
        if k % 2 == 1:
            nx, ny = -nx, -ny
        g = (hi * abs(eix * nx + eiy * ny) + ri + hj * abs(ejx * nx + ejy * ny) + rj
             - (nx * bx + ny * by))  # fmt: skip
        if best < 0.0 or g < best:
            best, bnx, bny = g, nx, ny
    # the contact point: the crossing of the cores, moved along n to overlap/2
    # inside i's surface (whose support along n is h_i|e_i·n| + r_i)
    t = _cross(bx, by, ejx, ejy) / _cross(eix, eiy, ejx, ejy)
    shift = hi * abs(eix * bnx + eiy * bny) + ri - t * (eix * bnx + eiy * bny) - 0.5 * best
    aix = t * eix + shift * bnx
    aiy = t * eiy + shift * bny
    return (True, best, bnx, bny, 0.0, aix, aiy, 0.0, aix - bx, aiy - by, 0.0,
            ri * rj / (ri + rj))  # fmt: skip


@njit(cache=True)
def pair_contact(params, orient, i, j, bx, by, bz):
    """Capsules i and j (j's image at ``b`` from i's centre): the deepest
    contact, as one point (the contract's 12-tuple, docs/plugin-guide.md).

    The normal runs from i's core point nearest j's core to j's; the contact
    point lies overlap/2 inside i's surface along it; rcurv = r_i r_j/(r_i + r_j).
    """
    ri, hi = params[i, P_RADIUS], params[i, P_HALF]
    rj, hj = params[j, P_RADIUS], params[j, P_HALF]
    reach = ri + hi + rj + hj
    if bx * bx + by * by >= reach * reach:  # the bounding circles clear
        return NONE
    eix, eiy = orient[i, 1], orient[i, 2]
    ejx, ejy = orient[j, 1], orient[j, 2]
    if _cores_cross(eix, eiy, hi, bx, by, ejx, ejy, hj):
        return _crossing(ri, hi, eix, eiy, rj, hj, ejx, ejy, bx, by)
    d2, pix, piy, pjx, pjy = _closest(eix, eiy, hi, bx, by, ejx, ejy, hj)
    if d2 >= (ri + rj) ** 2 or d2 == 0.0:
        return NONE
    return _result(ri, rj, pix, piy, pjx, pjy, math.sqrt(d2), bx, by)


@njit(cache=True, inline="always")
def _facing_end(ri, hi, eix, eiy, rj, hj, ejx, ejy, bx, by, u, vx, vy, low):
    """The contact point at one end of the stretch where the cores face each
    other (along e_i): an end of j's core over i's core (its projection ``u``
    on e_i within ± h_i; ``v`` that end) or else i's own end there, against
    j's core. Returns the 12-tuple (not touching when that end is apart)."""
    inside = u >= -hi if low else u <= hi
    if inside:
        pix, piy = u * eix, u * eiy
        pjx, pjy = vx, vy
    else:
        end = -hi if low else hi
        pix, piy = end * eix, end * eiy
        _, pjx, pjy = _foot(pix, piy, bx, by, ejx, ejy, hj)
    d = math.sqrt((pjx - pix) ** 2 + (pjy - piy) ** 2)
    if d == 0.0:
        return NONE
    return _result(ri, rj, pix, piy, pjx, pjy, d, bx, by)


@njit(cache=True)
def pair_contact_point(params, orient, i, j, bx, by, bz, point):
    """Contact point ``point`` (0 or 1) of capsules i and j (the contract's
    ``pair_contact_point``; the shape's ``contact_points = 2``).

    Where the cores face each other along a stretch (the part of i's axis
    that j's core projects onto, at least MIN_SPAN times the smaller radius)
    point 0 is the contact at the end of that stretch towards −e_i and point 1
    the one at the end towards +e_i, each in contact while its own depth is
    positive: a point keeps its place (and its tangential history) while the
    pair rocks, and the depth of each end changes smoothly. Along a stretch
    the distance of the cores is linear, so its least value is at an end.
    Cores that do not face each other (end on end, a T, crossing) touch at
    one place: point 0 is :func:`pair_contact`'s contact, point 1 is open.
    """
    ri, hi = params[i, P_RADIUS], params[i, P_HALF]
    rj, hj = params[j, P_RADIUS], params[j, P_HALF]
    reach = ri + hi + rj + hj
    if bx * bx + by * by >= reach * reach:
        return NONE
    eix, eiy = orient[i, 1], orient[i, 2]
    ejx, ejy = orient[j, 1], orient[j, 2]
    # j's core ends and their projections on i's axis, the lower first
    ax, ay = bx - hj * ejx, by - hj * ejy
    cx, cy = bx + hj * ejx, by + hj * ejy
    ua = ax * eix + ay * eiy
    uc = cx * eix + cy * eiy
    if uc < ua:
        ua, uc = uc, ua
        ax, ay, cx, cy = cx, cy, ax, ay
    span = min(hi, uc) - max(-hi, ua)
    if span >= MIN_SPAN * min(ri, rj) and not _cores_cross(eix, eiy, hi, bx, by, ejx, ejy, hj):
        if point == 0:
            return _facing_end(ri, hi, eix, eiy, rj, hj, ejx, ejy, bx, by, ua, ax, ay, True)
        return _facing_end(ri, hi, eix, eiy, rj, hj, ejx, ejy, bx, by, uc, cx, cy, False)
    if point != 0:
        return NONE
    return pair_contact(params, orient, i, j, bx, by, bz)


@njit(cache=True)
def wall_contact(params, orient, i, nx, ny, nz, distance):
    """Capsule i against a rigid wall (manual §7.3) whose unit normal ``n``
    points into the assembly, its centre ``distance`` from the wall.

    The deepest point is the end of the core nearer the wall plus r towards
    it; the penetration is h|e·n| + r − distance, the contact point its foot
    on the wall, rcurv = r. (A wall contact is one point, whatever the shape's
    contact_points: a side flat on a wall is held at its deeper end.)
    """
    r, h = params[i, P_RADIUS], params[i, P_HALF]
    if distance >= r + h:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0
    ex, ey = orient[i, 1], orient[i, 2]
    along = ex * nx + ey * ny
    overlap = h * abs(along) + r - distance
    if overlap <= 0.0:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0
    end = -h if along > 0.0 else h  # the end of the core towards the wall (−n)
    ax = end * ex - r * nx + overlap * nx
    ay = end * ey - r * ny + overlap * ny
    return True, overlap, ax, ay, 0.0, r
