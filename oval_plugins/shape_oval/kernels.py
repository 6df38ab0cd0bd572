"""Contact of two four-arc ovals (manual §9.1.4, §9.2.2, Fig. 4).

Each oval is four circular arcs, C¹ at the splices (see README.md):

====  =============  =================================  ==========  =====================
arc   crosses        centre (body frame)                radius      normals n with
====  =============  =================================  ==========  =====================
0     +x' (width)    (+x_end, 0)                        r_end       n·e ≥ sin β
1     +y' (height)   (0, +y_side)                       r_side      n·f ≥ cos β
2     −x'            (−x_end, 0)                        r_end       −n·e ≥ sin β
3     −y'            (0, −y_side)                       r_side      −n·f ≥ cos β
====  =============  =================================  ==========  =====================

with e = (cos θ, sin θ) the width axis and f = (−sin θ, cos θ) the height
axis. A pair of arcs (A of i, B of j) is a circle–circle test: the normal is
the unit vector D/|D| between the arc centres, the overlap r_A + r_B − |D|;
the test qualifies when D/|D| lies in A's span and −D/|D| in B's.

Which qualifying test: the overlap along a direction n is
g(n) = h_i(n) + h_j(−n) − n·b (h the support functions), and the
penetration depth of two convex bodies is min over n of g. Every qualifying
test is a critical point of g, and g's global minimum is one of them; so the
answer is the qualifying test with the *smallest* overlap, and the pair
touches when that is positive. (The largest would be wrong: the far sides of
two flat-sided ovals can qualify with an overlap of about a particle width.)

Fast path: with c = r_min,i + r_min,j (the smallest radius of curvature the
Minkowski sum can have), g is strictly convex on the set where g < c, and
that set is one arc of directions; so a qualifying test with overlap < c is
the global minimum. The kernel first tries the arcs that face the branch
direction, follows the test's normal to the arcs facing it (up to
``FAST_TRIES`` times), and only when that does not settle runs all 16 tests.

Flat sides (β = 90°, height > width: the end arcs have infinite radius; or
an arc so flat that a circle would lose precision) are tested as segments.

Performance: ``pair_contact`` reads the two particles' rows into scalars
and hands them to array-free functions (the common case inlined). Array
stores inside branchy code make numba keep reference counts on the arrays,
atomic calls on every pair that cost more than the geometry, so the kernel
stores nothing: it only reads. cos θ and sin θ come from ``orient[:, 1:3]``,
which the core's planar rotation integrator keeps current as it turns each
particle (``oval_core.kernels.rotation``); the params row holds only the
fixed geometry of the oval.
"""

import math

from numba import njit

# params columns (built by oval_plugins.shape_oval.Oval.build)
P_HALF_WIDTH = 0
P_RATIO = 1
P_R_END = 2  # radius of the arcs crossing the width axis (0 when flat)
P_R_SIDE = 3  # radius of the arcs crossing the height axis (0 when flat)
P_X_END = 4  # centre of arc 0 on the width axis (signed)
P_Y_SIDE = 5  # centre of arc 1 on the height axis (signed)
P_COS_END = 6  # arcs 0, 2 hold the normals with |n·e| >= sin β
P_COS_SIDE = 7  # arcs 1, 3 hold the normals with |n·f| >= cos β
P_FLAT = 8  # 0 none, 1 the end arcs are flat, 2 the side arcs are flat
P_HALF_HEIGHT = 9
P_FLAT_HALF = 10  # half-length of a flat side
P_R_MIN = 11  # the smaller arc radius
P_BOUND = 12  # the bounding radius, max(a, h)
N_PARAMS = 13

# slack on the span tests: a normal exactly on a splice belongs to both arcs
# (the oval is C¹ there, so both give the same overlap)
SPAN_SLACK = 1e-12
FAST_TRIES = 3


@njit(cache=True)
def pair_contact(params, orient, i, j, bx, by, bz):
    """Four-arc ovals i and j with centres ``b`` apart (j's periodic image).

    Returns the contact tuple of :mod:`oval_core.api`: the normal from i to
    j, the overlap along it, the arms from each centre to the middle of the
    overlap, and r_A r_B / (r_A + r_B) of the two arcs in contact.
    """
    reach = params[i, P_BOUND] + params[j, P_BOUND]
    d2 = bx * bx + by * by
    if d2 >= reach * reach or d2 == 0.0:  # bounding circles apart
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    # cos θ, sin θ: kept by the core's planar rotation integrator in orient[:, 1:3]
    return _contact(
        bx, by, d2,
        orient[i, 1], orient[i, 2], params[i, P_X_END], params[i, P_Y_SIDE],
        params[i, P_R_END], params[i, P_R_SIDE], params[i, P_COS_END], params[i, P_COS_SIDE],
        params[i, P_FLAT], params[i, P_HALF_WIDTH], params[i, P_HALF_HEIGHT],
        params[i, P_FLAT_HALF], params[i, P_R_MIN],
        orient[j, 1], orient[j, 2], params[j, P_X_END], params[j, P_Y_SIDE],
        params[j, P_R_END], params[j, P_R_SIDE], params[j, P_COS_END], params[j, P_COS_SIDE],
        params[j, P_FLAT], params[j, P_HALF_WIDTH], params[j, P_HALF_HEIGHT],
        params[j, P_FLAT_HALF], params[j, P_R_MIN],
    )  # fmt: skip


@njit(cache=True, inline="always")
def _contact(bx, by, d2,
             eix, eiy, xi_end, yi_side, ri_end, ri_side, ci_end, ci_side, flat_i, ai, hi,
             li_flat, ri_min,
             ejx, ejy, xj_end, yj_side, rj_end, rj_side, cj_end, cj_side, flat_j, aj, hj,
             lj_flat, rj_min):  # fmt: skip
    """The contact of two ovals from their scalars: (cos θ, sin θ), arc
    centres, radii and half-span cosines, flat kind, half-width, half-height,
    flat half-length, smaller radius (see the params columns).

    The fast path is written for a short chain of dependent operations (it
    is latency, not arithmetic, that a pair costs): the arcs are chosen
    with squared comparisons, without normalising b, and the normal is
    normalised once.
    """
    if flat_i == 0.0 and flat_j == 0.0:
        dx = bx  # the direction whose arcs are tried: b, then each test's normal
        dy = by
        length2 = d2
        for _ in range(FAST_TRIES):
            # the arc of i holding dx, dy: a side arc when |n·f| >= cos β
            u = dx * eix + dy * eiy
            v = dy * eix - dx * eiy
            side = v * v >= ci_side * ci_side * length2
            s = math.copysign(1.0, v if side else u)
            wax = -s * eiy if side else s * eix  # the arc's axis: ±e or ±f
            way = s * eix if side else s * eiy
            offset = yi_side if side else xi_end
            ra = ri_side if side else ri_end
            csa = ci_side if side else ci_end
            cax = offset * wax
            cay = offset * way
            # the arc of j holding −(dx, dy)
            u = -(dx * ejx + dy * ejy)
            v = dx * ejy - dy * ejx
            side = v * v >= cj_side * cj_side * length2
            s = math.copysign(1.0, v if side else u)
            wbx = -s * ejy if side else s * ejx
            wby = s * ejx if side else s * ejy
            offset = yj_side if side else xj_end
            rb = rj_side if side else rj_end
            csb = cj_side if side else cj_end
            cbx = offset * wbx
            cby = offset * wby
            # the circle–circle test of these two arcs
            dx = bx + cbx - cax
            dy = by + cby - cay
            length2 = dx * dx + dy * dy
            dist = math.sqrt(length2)
            if dist == 0.0:
                break
            if (dx * wax + dy * way >= (csa - SPAN_SLACK) * dist
                    and -(dx * wbx + dy * wby) >= (csb - SPAN_SLACK) * dist):  # fmt: skip
                overlap = ra + rb - dist
                if overlap <= 0.0:  # the global minimum of g: apart
                    return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
                if overlap >= ri_min + rj_min:
                    break  # deep: the unique-minimum argument does not hold
                inverse = 1.0 / dist
                nx = dx * inverse
                ny = dy * inverse
                arm = ra - 0.5 * overlap
                back = rb - 0.5 * overlap
                return (
                    True, overlap, nx, ny, 0.0,
                    cax + arm * nx, cay + arm * ny, 0.0,
                    cbx - back * nx, cby - back * ny, 0.0,
                    ra * rb / (ra + rb),
                )  # fmt: skip
    return _all_pairs(
        bx, by,
        eix, eiy, xi_end, yi_side, ri_end, ri_side, ci_end, ci_side, flat_i, ai, hi, li_flat,
        ejx, ejy, xj_end, yj_side, rj_end, rj_side, cj_end, cj_side, flat_j, aj, hj, lj_flat,
    )  # fmt: skip


@njit(cache=True)
def _arc(k, ex, ey, x_end, y_side, r_end, r_side, cos_end, cos_side):
    """Arc k of a particle in the world frame: centre (relative to the
    particle's centre), axis w (the normal at the arc's middle), radius and
    cosine of the half-span."""
    if k == 0 or k == 2:
        sign = 1.0 if k == 0 else -1.0
        return sign * x_end * ex, sign * x_end * ey, sign * ex, sign * ey, r_end, cos_end
    sign = 1.0 if k == 1 else -1.0
    return -sign * y_side * ey, sign * y_side * ex, -sign * ey, sign * ex, r_side, cos_side


@njit(cache=True)
def _all_pairs(bx, by,
               eix, eiy, xi_end, yi_side, ri_end, ri_side, ci_end, ci_side, flat_i, ai, hi, li_flat,
               ejx, ejy, xj_end, yj_side, rj_end, rj_side, cj_end, cj_side, flat_j, aj, hj,
               lj_flat):  # fmt: skip
    """All 16 arc pairs; the smallest qualifying overlap is the penetration depth."""
    found = False
    best = 0.0
    bnx = bny = 0.0
    pix = piy = 0.0  # contact point, relative to i's centre
    brc = 0.0
    for ka in range(4):
        cax, cay, wax, way, ra, csa = _arc(ka, eix, eiy, xi_end, yi_side, ri_end, ri_side,
                                           ci_end, ci_side)  # fmt: skip
        flat_a = (flat_i == 1.0 and (ka == 0 or ka == 2)) or (
            flat_i == 2.0 and (ka == 1 or ka == 3)
        )
        for kb in range(4):
            cbx, cby, wbx, wby, rb, csb = _arc(kb, ejx, ejy, xj_end, yj_side, rj_end, rj_side,
                                               cj_end, cj_side)  # fmt: skip
            flat_b = (flat_j == 1.0 and (kb == 0 or kb == 2)) or (
                flat_j == 2.0 and (kb == 1 or kb == 3)
            )
            if flat_a and flat_b:
                continue  # two flats touch along a splice, which the arcs next to them test
            if flat_a:
                # i's flat side against j's arc: the normal is the flat's
                tnx, tny = wax, way
                if -(tnx * wbx + tny * wby) < csb - SPAN_SLACK:
                    continue
                support = ai if (ka == 0 or ka == 2) else hi  # the flat's distance from i's centre
                qx = bx + cbx - rb * tnx  # j's deepest point
                qy = by + cby - rb * tny
                along = qx * tny - qy * tnx  # position along the flat
                if abs(along) > li_flat * (1.0 + SPAN_SLACK):
                    continue
                overlap = support - (qx * tnx + qy * tny)
                mx = qx + 0.5 * overlap * tnx
                my = qy + 0.5 * overlap * tny
                rc = rb
            elif flat_b:
                tnx, tny = -wbx, -wby
                if tnx * wax + tny * way < csa - SPAN_SLACK:
                    continue
                support = aj if (kb == 0 or kb == 2) else hj
                qx = cax + ra * tnx  # i's deepest point
                qy = cay + ra * tny
                along = (qx - bx) * tny - (qy - by) * tnx
                if abs(along) > lj_flat * (1.0 + SPAN_SLACK):
                    continue
                overlap = support + ((qx - bx) * tnx + (qy - by) * tny)
                mx = qx - 0.5 * overlap * tnx
                my = qy - 0.5 * overlap * tny
                rc = ra
            else:
                dx = bx + cbx - cax
                dy = by + cby - cay
                dist = math.sqrt(dx * dx + dy * dy)
                if dist == 0.0:
                    continue
                tnx = dx / dist
                tny = dy / dist
                if tnx * wax + tny * way < csa - SPAN_SLACK:
                    continue
                if -(tnx * wbx + tny * wby) < csb - SPAN_SLACK:
                    continue
                overlap = ra + rb - dist
                arm = ra - 0.5 * overlap
                mx = cax + arm * tnx
                my = cay + arm * tny
                rc = ra * rb / (ra + rb)
            if not found or overlap < best:
                found = True
                best = overlap
                bnx, bny = tnx, tny
                pix, piy = mx, my
                brc = rc
    if not found or best <= 0.0:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    return True, best, bnx, bny, 0.0, pix, piy, 0.0, pix - bx, piy - by, 0.0, brc


@njit(cache=True)
def wall_contact(params, orient, i, nx, ny, nz, distance):
    """Four-arc oval i against a rigid wall (manual §7.3) whose unit normal
    ``n`` points into the assembly, its centre ``distance`` from the wall.

    The deepest point is the support point towards the wall, u = −n, on the
    arc whose span holds u (by the oval's symmetry, worked in the quadrant
    of |u·e|, |u·f| and signed back): centre + r·u on a round arc, the
    splice corner on a flat side. The penetration is its distance along u
    less ``distance``, the contact point its foot on the wall, the radius of
    curvature the arc's.
    """
    if distance >= params[i, P_BOUND]:  # the bounding circle clears the wall
        return False, 0.0, 0.0, 0.0, 0.0, 0.0
    ex, ey = orient[i, 1], orient[i, 2]
    ue = -(nx * ex + ny * ey)  # u·e, u·f with u = −n
    uf = -(-nx * ey + ny * ex)
    se = 1.0 if ue >= 0.0 else -1.0
    sf = 1.0 if uf >= 0.0 else -1.0
    qe, qf = abs(ue), abs(uf)
    # the splice normal in this quadrant: n·e = sin β, n·f = cos β
    me, mf = params[i, P_COS_END], params[i, P_COS_SIDE]
    flat = params[i, P_FLAT]
    x_end, y_side = params[i, P_X_END], params[i, P_Y_SIDE]
    r_end, r_side = params[i, P_R_END], params[i, P_R_SIDE]
    if qe >= me:  # the end arc's span
        if flat == 1.0:  # a flat end: its corner, on the side arc
            pe, pf, rcurv = r_side * me, y_side + r_side * mf, r_side
        else:
            pe, pf, rcurv = x_end + r_end * qe, r_end * qf, r_end
    else:  # the side arc's span
        if flat == 2.0:  # a flat side: its corner, on the end arc
            pe, pf, rcurv = x_end + r_end * me, r_end * mf, r_end
        else:
            pe, pf, rcurv = r_side * qe, y_side + r_side * qf, r_side
    overlap = pe * qe + pf * qf - distance
    if overlap <= 0.0:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0
    pe *= se
    pf *= sf
    ax = pe * ex - pf * ey + overlap * nx
    ay = pe * ey + pf * ex + overlap * ny
    return True, overlap, ax, ay, 0.0, rcurv
