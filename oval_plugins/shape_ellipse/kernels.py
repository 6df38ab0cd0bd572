"""Contact of two ellipses (manual §9.2.3): the penetration depth along the
common normal, by a safeguarded Newton iteration on the normal's angle.

For a unit direction n = (cos ψ, sin ψ) the overlap of the two bodies'
shadows on n is

    g(ψ) = h_i(n) + h_j(−n) − n·b,   h(n) = sqrt(a² (n·e)² + b² (n·f)²)

(h the support function of an ellipse with semi-axes a along e and b along
f). Its critical points are the pairs of boundary points with a common
normal, its value there their distance along n, and its minimum the
penetration depth (negative: the gap). Derivatives in closed form:
g' = Σ (b² − a²)(n·e)(n·f)/h + (t·b), t = dn/dψ, and g'' = ρ_i + ρ_j − g with
ρ = a² b²/h³ the radii of curvature at the two support points.

Why the minimum found is the global one: with c = b_i²/a_i + b_j²/a_j (the
least ρ_i + ρ_j can be), the set where g < c is a single arc of directions on
which g is strictly convex (the Minkowski sum of the two ellipses is a convex
body plus a disk of radius c). And with C = a_i²/b_i + a_j²/b_j, g rises
from its minimum no faster than C Δψ²/2, so when the penetration is below
c/2 some direction within sqrt(c/C) of the minimum has g < c. Ellipses are
centrally symmetric, so the minimum has n·b ≥ 0. The kernel therefore
tries n = b/|b|, then directions spaced 1.9 sqrt(c/C) apart over that half
turn, and descends from the first with g < c; any direction with g ≤ 0
proves the pair apart. Only an overlap beyond c/2 (for ratio 0.2 about 20 %
of the minor radius) can miss the arc: the kernel then descends from the
best sample and counts the event (``params[i, P_DEEP]``).

The descent: Newton steps −g'/g'' inside a bracket that shrinks around the
minimum, bisection when a step leaves it or g'' ≤ 0, accepting a step only
if it lowers g, until the step is below ``STEP_TOL`` rad; ``MAX_ITER`` caps
it, and a capped solve adds 1 to ``params[i, P_CAP]``.
"""

import math

from numba import njit

# params columns (built by oval_plugins.shape_ellipse.Ellipse.build)
P_MAJOR = 0  # a, the major radius (along the body axis e = (cos θ, sin θ))
P_RATIO = 1  # b/a
P_MINOR = 2  # b
P_RHO_MIN = 3  # b²/a, the radius of curvature at the ends of the major axis
P_RHO_MAX = 4  # a²/b, at the ends of the minor axis
P_DEEP = 5  # contacts of this particle (as i) solved outside the proven range
P_CAP = 6  # contact solves of this particle (as i) that hit MAX_ITER (the last column)
N_PARAMS = 7

STEP_TOL = 1e-7  # a Newton step this small is taken and ends the solve (error ~1e-14 rad)
MAX_ITER = 60
SPACING = 1.9  # sample spacing, in units of sqrt(c/C) (2 is the proven bound)


@njit(cache=True, inline="always")
def _overlap(ai, bi, eix, eiy, aj, bj, ejx, ejy, bx, by, nx, ny):
    """g, g', g'' along n, the two support points (relative to i's centre)
    and the radii of curvature there."""
    ui = nx * eix + ny * eiy
    vi = ny * eix - nx * eiy
    uj = nx * ejx + ny * ejy
    vj = ny * ejx - nx * ejy
    a2i = ai * ai
    b2i = bi * bi
    a2j = aj * aj
    b2j = bj * bj
    hi = math.sqrt(a2i * ui * ui + b2i * vi * vi)
    hj = math.sqrt(a2j * uj * uj + b2j * vj * vj)
    g = hi + hj - (bx * nx + by * ny)
    g1 = (b2i - a2i) * ui * vi / hi + (b2j - a2j) * uj * vj / hj + (bx * ny - by * nx)
    rho_i = a2i * b2i / (hi * hi * hi)
    rho_j = a2j * b2j / (hj * hj * hj)
    g2 = rho_i + rho_j - g
    # support points: i's in direction n, j's in direction −n (+ b)
    pix = (a2i * ui * eix - b2i * vi * eiy) / hi
    piy = (a2i * ui * eiy + b2i * vi * eix) / hi
    pjx = bx - (a2j * uj * ejx - b2j * vj * ejy) / hj
    pjy = by - (a2j * uj * ejy + b2j * vj * ejx) / hj
    return g, g1, g2, pix, piy, pjx, pjy, rho_i, rho_j


@njit(cache=True, inline="always")
def _direction(ux, uy, angle):
    """The unit vector u turned by ``angle``."""
    if angle == 0.0:
        return ux, uy
    c = math.cos(angle)
    s = math.sin(angle)
    return ux * c - uy * s, ux * s + uy * c


@njit(cache=True)
def pair_contact(params, orient, i, j, bx, by, bz):
    """Ellipses i and j with centres ``b`` apart (j's periodic image).

    Returns the contact tuple of :mod:`oval_core.api`: the common normal
    from i to j, the penetration depth along it, the arms from each centre
    to the middle of the two contact points, and ρ_i ρ_j/(ρ_i + ρ_j).
    """
    reach = params[i, P_MAJOR] + params[j, P_MAJOR]
    d2 = bx * bx + by * by
    if d2 >= reach * reach or d2 == 0.0:  # bounding circles apart
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    # cos θ, sin θ: kept by the core's planar rotation integrator in orient[:, 1:3]
    result = _solve(
        bx, by, d2,
        params[i, P_MAJOR], params[i, P_MINOR], orient[i, 1], orient[i, 2],
        params[i, P_RHO_MIN], params[i, P_RHO_MAX],
        params[j, P_MAJOR], params[j, P_MINOR], orient[j, 1], orient[j, 2],
        params[j, P_RHO_MIN], params[j, P_RHO_MAX],
    )  # fmt: skip
    if result[12]:  # solved outside the proven range
        params[i, P_DEEP] += 1.0
    if result[13]:  # hit the iteration cap
        params[i, P_CAP] += 1.0
    return result[:12]


@njit(cache=True, inline="always")
def _solve(bx, by, d2, ai, bi, eix, eiy, rho_min_i, rho_max_i,
           aj, bj, ejx, ejy, rho_min_j, rho_max_j):  # fmt: skip
    """The contact tuple of two ellipses from their scalars, followed by two
    flags: solved outside the proven range (deep), and capped."""
    d = math.sqrt(d2)
    ux = bx / d
    uy = by / d
    convex_below = rho_min_i + rho_min_j  # c
    steepest = rho_max_i + rho_max_j  # C
    deep = False

    g, g1, g2, pix, piy, pjx, pjy, rho_i, rho_j = _overlap(
        ai, bi, eix, eiy, aj, bj, ejx, ejy, bx, by, ux, uy
    )
    if g <= 0.0:  # the line of centres separates them
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, deep, False
    angle = 0.0  # of n, from the branch direction
    half_width = 0.5 * math.pi
    low = -math.pi
    high = math.pi
    if g >= convex_below:
        # look for the convex arc g < c over the half turn n·b >= 0
        spacing = SPACING * math.sqrt(convex_below / steepest)
        best = g
        best_angle = 0.0
        found = False
        k = 1
        while not found:
            offset = k * spacing
            last = offset >= half_width
            if last:
                offset = half_width
            for side in range(2):
                trial = offset if side == 0 else -offset
                nx, ny = _direction(ux, uy, trial)
                tg, tg1, tg2, tpix, tpiy, tpjx, tpjy, trho_i, trho_j = _overlap(
                    ai, bi, eix, eiy, aj, bj, ejx, ejy, bx, by, nx, ny
                )
                if tg <= 0.0:  # a separating direction
                    return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, deep, False
                if tg < best:
                    best = tg
                    best_angle = trial
                    g, g1, g2 = tg, tg1, tg2
                    pix, piy, pjx, pjy, rho_i, rho_j = tpix, tpiy, tpjx, tpjy, trho_i, trho_j
                if tg < convex_below:
                    found = True
                    break
            if last:
                break
            k += 1
        angle = best_angle
        if found:
            low = angle - math.pi
            high = angle + math.pi
        else:
            # deeper than c/2: descend from the best sample (a local minimum, not proven global)
            deep = True
            low = angle - spacing
            high = angle + spacing

    # safeguarded Newton descent on the angle within (low, high)
    converged = False
    for _ in range(MAX_ITER):
        if g1 == 0.0:  # a critical point (also where g'' = 0)
            converged = True
            break
        newton = g2 > 0.0
        if newton:
            step = -g1 / g2
        else:
            step = 0.5 * (high - angle) if g1 < 0.0 else 0.5 * (low - angle)
        target = angle + step
        if target <= low or target >= high:
            newton = False
            target = 0.5 * (angle + high) if step > 0.0 else 0.5 * (angle + low)
            step = target - angle
        if abs(step) <= STEP_TOL and (newton or abs(step) <= 1e-15):
            if step != 0.0:
                angle = target
                nx, ny = _direction(ux, uy, angle)
                g, g1, g2, pix, piy, pjx, pjy, rho_i, rho_j = _overlap(
                    ai, bi, eix, eiy, aj, bj, ejx, ejy, bx, by, nx, ny
                )
            converged = True
            break
        nx, ny = _direction(ux, uy, target)
        tg, tg1, tg2, tpix, tpiy, tpjx, tpjy, trho_i, trho_j = _overlap(
            ai, bi, eix, eiy, aj, bj, ejx, ejy, bx, by, nx, ny
        )
        if tg < g:
            if target > angle:
                low = angle
            else:
                high = angle
            angle = target
            g, g1, g2 = tg, tg1, tg2
            pix, piy, pjx, pjy, rho_i, rho_j = tpix, tpiy, tpjx, tpjy, trho_i, trho_j
        elif target > angle:
            high = target
        else:
            low = target
        if g <= 0.0:
            return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, deep, False
    if g <= 0.0:
        return (False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, deep,
                not converged)  # fmt: skip
    nx, ny = _direction(ux, uy, angle)
    mx = 0.5 * (pix + pjx)
    my = 0.5 * (piy + pjy)
    return (
        True, g, nx, ny, 0.0,
        mx, my, 0.0,
        mx - bx, my - by, 0.0,
        rho_i * rho_j / (rho_i + rho_j), deep, not converged,
    )  # fmt: skip


@njit(cache=True)
def wall_contact(params, orient, i, nx, ny, nz, distance):
    """Ellipse i against a rigid wall (manual §7.3) whose unit normal ``n``
    points into the assembly, its centre ``distance`` from the wall.

    The deepest point is the support point towards the wall, u = −n:
    s = (a² (u·e) e + b² (u·f) f) / h(u), h(u) = sqrt(a² (u·e)² + b² (u·f)²);
    the penetration is h − distance, the contact point the foot of s on the
    wall (arm s + penetration·n), the radius of curvature there a² b² / h³.
    """
    a = params[i, P_MAJOR]
    if distance >= a:  # the bounding circle clears the wall
        return False, 0.0, 0.0, 0.0, 0.0, 0.0
    b = params[i, P_MINOR]
    ex, ey = orient[i, 1], orient[i, 2]
    ue = -(nx * ex + ny * ey)  # u·e, u·f with u = −n
    uf = -(-nx * ey + ny * ex)
    h = math.sqrt(a * a * ue * ue + b * b * uf * uf)
    overlap = h - distance
    if overlap <= 0.0:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0
    se = a * a * ue / h
    sf = b * b * uf / h
    ax = se * ex - sf * ey + overlap * nx
    ay = se * ey + sf * ex + overlap * ny
    return True, overlap, ax, ay, 0.0, a * a * b * b / (h * h * h)
