"""Contact of two ovoids (manual §9.1.1, §9.2.5, Fig. 2; Kuhn 2003).

An ovoid is the four-arc oval of ``shape.oval`` revolved about its height
axis a (body z): the two arcs that cross a become spherical **caps**
(radius ``r_cap``, centre ``y_cap·a`` on the axis), the two that cross the
equator a **torus** (tube radius ``r_torus`` about a centre circle of
radius ``x_torus`` in the equatorial plane; ``x_torus`` < 0 for prolate
ovoids: the tube's centre lies across the axis). The caps hold the outward
normals n with |n·a| ≥ cos β, the torus the others.

Everything follows from the support function, which depends on c = n·a only:

    h(c) = y_cap |c| + r_cap                 |c| ≥ cos β   (cap)
    h(c) = x_torus √(1 − c²) + r_torus        |c| ≤ cos β   (torus)

and the surface point of normal n is the *core point* C(n) plus r(n)·n,
with C = sign(c)·y_cap·a on a cap and C = x_torus·(n − c a)/√(1 − c²) on
the torus. Two ovoids i and j (j's centre at b) overlap by

    g(n) = h_i(n·a_i) + h_j(−n·a_j) − n·b

along n, and the penetration depth is min over n of g (positive: touching;
any n with g ≤ 0 separates them). The critical points of g are the pairs of
pieces (cap or torus of i, cap or torus of j) whose core points C_i(n) and
b + C_j(−n) lie on one line along n, with n in both pieces' spans; there
g = r_i + r_j − |b + C_j − C_i|:

* **cap–cap**: both core points fixed: n = D/|D|, closed form;
* **cap–torus**: a point and a circle: the core point on the circle lies
  in the plane through the axis and the point, closed form (of the two
  candidates, the near and the far side, the near one: :func:`_cap_torus`);
* **torus–torus**: two circles: Newton's method on the sphere for g's
  torus–torus piece (analytic gradient and Hessian in the tangent plane,
  a step limited to 0.5 rad, halved until g does not grow), from the
  branch direction, at most ``SWEEP_CAP`` sweeps.

Which critical point: the one with the smallest g (2D: see shape.oval). The
Minkowski difference of the two bodies has no radius of curvature below
c = r_min,i + r_min,j, so a ball of that radius rolls inside it: a critical
point with 0 < g < c is the global minimum of g (the distance from b to the
difference's boundary). The fast path solves the pieces that b/|b| falls in,
follows the resulting normal to the pieces it falls in (``FAST_TRIES``
times), and stops at a qualifying critical point with g < c; otherwise all
nine piece pairs are solved (torus–torus from several starts) and the
smallest qualifying g is taken.

``pair_contact`` returns the contract's tuple; :func:`contact_with_sweeps`
adds the number of torus–torus sweeps and whether the cap was hit, which
:func:`sweep_statistics` gathers for the ``sweep`` column (§11).
"""

import math

import numpy as np
from numba import njit

# params columns (built by oval_plugins.shape_ovoid.Ovoid.build)
P_HALF_WIDTH = 0  # transverse (revolved) half-width w, D-file field 1
P_RATIO = 1  # axial half-height / w, D-file field 2
P_R_CAP = 2  # radius of the two spherical caps
P_Y_CAP = 3  # centre of the +a cap on the axis (signed; < 0 for oblate ovoids)
P_R_TORUS = 4  # tube radius of the torus
P_X_TORUS = 5  # radius of the torus's centre circle (signed; < 0 for prolate)
P_COS_BETA = 6  # the caps hold the normals with |n·a| >= cos β
P_BOUND = 7  # bounding radius max(w, h)
P_R_MIN = 8  # the smaller of r_cap and r_torus
P_HALF_HEIGHT = 9  # axial half-height h
P_INV_R_CAP = 10  # 1/r_cap and 1/r_torus: the curvatures of the meridian arcs
P_INV_R_TORUS = 11
N_PARAMS = 12
# per-contact geometry history: the pair's last unit normal (a warm start) and
# whether it was a contact's (1) or one that separated the pair (-1; 0: none),
# then what that solve spent (for OVAL's ``sweep`` column, §11): its torus–torus
# Newton sweeps, the contact's kind (0 apart, 1 cap–cap, 2 cap–torus,
# 3 torus–torus) and whether a torus–torus start hit SWEEP_CAP (1, else 0)
GEOMETRY_HISTORY = 7
H_SWEEPS = 4
H_KIND = 5
H_CAPPED = 6

# slack on the span tests: a normal on a splice belongs to both pieces (the
# surface is C¹ there, so both give the same g)
SPAN_SLACK = 1e-10
FAST_TRIES = 4
SWEEP_CAP = 40  # torus–torus Newton sweeps before giving up on a start
SWEEP_TOL = 1e-14  # a Newton step below this (radians) has converged
# after a full Newton step below this (radians) the normal is left ~ K·step²
# from the minimum (quadratic convergence) and g ~ its square: stop there. On
# the 2550 torus–torus contacts of DProlate_1800 after 1500 steps of the cost
# path, one sweep from a start 4·10⁻⁵ rad off leaves the normal within
# 8·10⁻¹⁰ rad of the converged one (median 8·10⁻¹¹; K ≈ 0.5), and a start
# 10⁻⁴ rad off takes 1.5 sweeps and ends within 6.5·10⁻⁹. A warm start is
# 10⁻⁶–10⁻⁴ rad from the new normal, so a touching pair mostly takes one sweep
# (with 1e-5 it took two: 1.94 sweeps per torus–torus contact on the cost path
# against 1.06, and chi1, the energy residual and the peak strength the same
# to 5 digits after 2000 steps)
SWEEP_DONE = 1e-4
MAX_STEP = 0.5  # radians: the longest Newton step on the sphere
# a Newton step below this (radians) is taken as the last without a line search
# (f there from its quadratic model, exact to ~1e-21)
LAST_STEP = 1e-7

# pieces
CAP_UP = 1
CAP_DOWN = -1
TORUS = 0


@njit(cache=True, inline="always", error_model="numpy")
def axis_of(orient, i):
    """The body's axis a = R(q) e_z from its unit quaternion (w, x, y, z)."""
    w, x, y, z = orient[i, 0], orient[i, 1], orient[i, 2], orient[i, 3]
    return 2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y)


@njit(cache=True, inline="always", error_model="numpy")
def _piece(c, cos_beta):
    if c >= cos_beta:
        return CAP_UP
    if c <= -cos_beta:
        return CAP_DOWN
    return TORUS


@njit(cache=True, inline="always", error_model="numpy")
def _support(c, y_cap, r_cap, x_torus, r_torus, cos_beta):
    """h(c), the support value of the ovoid along a normal with n·a = c
    (both pieces' values, then a select: cheaper than a branch that
    mispredicts, as it does for the many pairs this screens)."""
    ac = abs(c)
    cap = y_cap * ac + r_cap
    torus = x_torus * math.sqrt(max(0.0, 1.0 - c * c)) + r_torus
    return cap if ac >= cos_beta else torus


@njit(cache=True, inline="always", error_model="numpy")
def _overlap(nx, ny, nz, bx, by, bz, aix, aiy, aiz, ajx, ajy, ajz, si, sj):
    """g(n) = h_i(n·a_i) + h_j(−n·a_j) − n·b; ``si``/``sj`` are the shape tuples."""
    ci = nx * aix + ny * aiy + nz * aiz
    cj = -(nx * ajx + ny * ajy + nz * ajz)
    return (_support(ci, si[0], si[1], si[2], si[3], si[4])
            + _support(cj, sj[0], sj[1], sj[2], sj[3], sj[4])
            - (nx * bx + ny * by + nz * bz))  # fmt: skip


@njit(cache=True, inline="always", error_model="numpy")
def _in_piece(c, piece, cos_beta):
    """Whether a normal with n·a = c lies in ``piece`` (with the splice slack)."""
    if piece == CAP_UP:
        return c >= cos_beta - SPAN_SLACK
    if piece == CAP_DOWN:
        return c <= -cos_beta + SPAN_SLACK
    return abs(c) <= cos_beta + SPAN_SLACK


@njit(cache=True, inline="always", error_model="numpy")
def _core(nx, ny, nz, ax, ay, az, piece, y_cap, x_torus):
    """The core point C(n) of a body (relative to its centre) in ``piece``."""
    if piece != TORUS:
        s = y_cap * piece
        return s * ax, s * ay, s * az
    c = nx * ax + ny * ay + nz * az
    rx, ry, rz = nx - c * ax, ny - c * ay, nz - c * az
    length = math.sqrt(rx * rx + ry * ry + rz * rz)
    if length == 0.0:
        return 0.0, 0.0, 0.0
    k = x_torus / length
    return k * rx, k * ry, k * rz


@njit(cache=True, inline="always", error_model="numpy")
def _tangent_basis(nx, ny, nz):
    """Two unit vectors completing n to an orthonormal frame."""
    if abs(nx) < 0.9:
        ux, uy, uz = 0.0, nz, -ny
    else:
        ux, uy, uz = -nz, 0.0, nx
    inv = 1.0 / math.sqrt(ux * ux + uy * uy + uz * uz)
    ux, uy, uz = ux * inv, uy * inv, uz * inv
    return ux, uy, uz, ny * uz - nz * uy, nz * ux - nx * uz, nx * uy - ny * ux


@njit(cache=True, inline="always", error_model="numpy")
def _tt_state(nx, ny, nz, bx, by, bz, aix, aiy, aiz, ajx, ajy, ajz, xi, xj):
    """The torus–torus piece of g less the constant r_i + r_j, f(n), with the
    pieces a Newton sweep reuses: (f, c_i, c_j, s_i², s_j², s_i, s_j),
    c = n·a and s = √(1 − c²) of each body."""
    ci = nx * aix + ny * aiy + nz * aiz
    cj = nx * ajx + ny * ajy + nz * ajz
    si2 = 1.0 - ci * ci
    sj2 = 1.0 - cj * cj
    si = math.sqrt(max(0.0, si2))
    sj = math.sqrt(max(0.0, sj2))
    return xi * si + xj * sj - (nx * bx + ny * by + nz * bz), ci, cj, si2, sj2, si, sj


@njit(cache=True, error_model="numpy")
def torus_torus(nx, ny, nz, bx, by, bz, aix, aiy, aiz, ajx, ajy, ajz, xi, xj, floor, cbi, cbj):
    """Newton's method on the sphere for the torus–torus piece of g,
    f(n) = x_i √(1 − (n·a_i)²) + x_j √(1 − (n·a_j)²) − n·b, from n.

    It stops early at an iterate inside both tori's spans (|n·a| ≤ cos β,
    ``cbi``, ``cbj``) where f ≤ ``floor`` = −(r_torus,i + r_torus,j): there f
    is g less r_i + r_j, so g ≤ 0 and n separates the bodies — nothing more
    to find. A touching pair has g > 0 everywhere, so it never stops early.

    Gradient and Hessian in the tangent plane (e1, e2) at n: with the
    Euclidean G = −x_i c_i/s_i a_i − x_j c_j/s_j a_j − b and
    H = −x_i/s_i³ a_i a_iᵀ − x_j/s_j³ a_j a_jᵀ, the Riemannian gradient is
    (G·e_k) and Hessian e_kᵀ H e_l − (n·G) δ_kl. Where that Hessian is not
    positive definite the step is the gradient's, scaled by 1/|n·G|. The
    step is limited to ``MAX_STEP`` radians and halved (up to 30 times)
    until f does not grow. Returns (nx, ny, nz, f, sweeps, converged, c_i,
    c_j, s_i, s_j), the last four n·a and √(1 − (n·a)²) of each body at n."""
    value, ci, cj, si2, sj2, si, sj = _tt_state(nx, ny, nz, bx, by, bz, aix, aiy, aiz,
                                                ajx, ajy, ajz, xi, xj)  # fmt: skip
    # lengths are compared squared, each reciprocal is taken once and the
    # tangent basis comes from a_i: a sweep's time is its chain of square
    # roots and divisions
    for sweep in range(1, SWEEP_CAP + 1):
        if value <= floor and abs(ci) <= cbi and abs(cj) <= cbj:
            return nx, ny, nz, value, sweep - 1, True, ci, cj, si, sj  # a separating normal
        if si2 < 1e-16 or sj2 < 1e-16:
            return nx, ny, nz, value, sweep, False, ci, cj, si, sj  # on an axis: not a torus normal
        inv_sij = 1.0 / (si * sj)  # one division for both reciprocals
        inv_si = sj * inv_sij
        inv_sj = si * inv_sij
        ri = xi * inv_si  # x/s
        rj = xj * inv_sj
        ki = -ci * ri
        kj = -cj * rj
        gx = ki * aix + kj * ajx - bx
        gy = ki * aiy + kj * ajy - by
        gz = ki * aiz + kj * ajz - bz
        ngrad = nx * gx + ny * gy + nz * gz
        if si2 > 1e-4:
            # e1 = (a_i − c_i n)/s_i, unit for unit n, a_i; e2 = n × e1
            e1x = (aix - ci * nx) * inv_si
            e1y = (aiy - ci * ny) * inv_si
            e1z = (aiz - ci * nz) * inv_si
            e2x, e2y, e2z = ny * e1z - nz * e1y, nz * e1x - nx * e1z, nx * e1y - ny * e1x
        else:
            e1x, e1y, e1z, e2x, e2y, e2z = _tangent_basis(nx, ny, nz)
        g1 = gx * e1x + gy * e1y + gz * e1z
        g2 = gx * e2x + gy * e2y + gz * e2z
        hi = -ri * inv_si * inv_si  # −x/s³
        hj = -rj * inv_sj * inv_sj
        ai1 = aix * e1x + aiy * e1y + aiz * e1z
        ai2 = aix * e2x + aiy * e2y + aiz * e2z
        aj1 = ajx * e1x + ajy * e1y + ajz * e1z
        aj2 = ajx * e2x + ajy * e2y + ajz * e2z
        h11 = hi * ai1 * ai1 + hj * aj1 * aj1 - ngrad
        h12 = hi * ai1 * ai2 + hj * aj1 * aj2
        h22 = hi * ai2 * ai2 + hj * aj2 * aj2 - ngrad
        det = h11 * h22 - h12 * h12
        if h11 > 0.0 and det > 1e-300:
            inv = 1.0 / det
            v1 = -(h22 * g1 - h12 * g2) * inv
            v2 = -(h11 * g2 - h12 * g1) * inv
        else:
            scale = 1.0 / max(abs(ngrad), 1e-300)
            v1 = -g1 * scale
            v2 = -g2 * scale
        step2 = v1 * v1 + v2 * v2
        if step2 > MAX_STEP * MAX_STEP:
            shrink = MAX_STEP / math.sqrt(step2)
            v1 *= shrink
            v2 *= shrink
            step2 = MAX_STEP * MAX_STEP
        if step2 < SWEEP_TOL * SWEEP_TOL:
            return nx, ny, nz, value, sweep, True, ci, cj, si, sj
        if step2 < LAST_STEP * LAST_STEP and h11 > 0.0 and det > 1e-300:
            # a Newton step this short is the last (below SWEEP_DONE) and lands
            # within ~|v|² of the minimum, where f = f(n) + ½ g·v to O(|v|³):
            # taken without evaluating f there (n·a, s are left to the caller)
            inv = 1.0 - step2 * (0.5 - 0.375 * step2)
            tx = (nx + v1 * e1x + v2 * e2x) * inv
            ty = (ny + v1 * e1y + v2 * e2y) * inv
            tz = (nz + v1 * e1z + v2 * e2z) * inv
            return tx, ty, tz, value + 0.5 * (g1 * v1 + g2 * v2), sweep, True, 0.0, 0.0, 0.0, 0.0
        for _ in range(30):
            # n + v1 e1 + v2 e2 has length √(1 + |v|²): (n, e1, e2) is orthonormal;
            # below |v|² = 1e-6 the series of 1/√(1 + x) is exact to round-off
            if step2 < 1e-6:
                inv = 1.0 - step2 * (0.5 - 0.375 * step2)
            else:
                inv = 1.0 / math.sqrt(1.0 + step2)
            tx = (nx + v1 * e1x + v2 * e2x) * inv
            ty = (ny + v1 * e1y + v2 * e2y) * inv
            tz = (nz + v1 * e1z + v2 * e2z) * inv
            trial, tci, tcj, tsi2, tsj2, tsi, tsj = _tt_state(tx, ty, tz, bx, by, bz, aix, aiy, aiz,
                                                              ajx, ajy, ajz, xi, xj)  # fmt: skip
            # a step whose gain is below round-off is taken (it converges)
            if trial <= value + 1e-15 * (abs(value) + abs(bx) + abs(by) + abs(bz)):
                break
            v1 *= 0.5
            v2 *= 0.5
            step2 *= 0.25
        nx, ny, nz, value = tx, ty, tz, trial
        ci, cj, si2, sj2, si, sj = tci, tcj, tsi2, tsj2, tsi, tsj
        if step2 < SWEEP_DONE * SWEEP_DONE:
            # quadratic convergence: what is left of the error is ~ step²
            return nx, ny, nz, value, sweep, True, ci, cj, si, sj
    return nx, ny, nz, value, SWEEP_CAP, False, ci, cj, si, sj


@njit(cache=True, inline="always", error_model="numpy")
def _cap_torus(px, py, pz, ax, ay, az, x_torus, r_sum, sign):
    """Critical points of a cap (core point P, relative to the torus body's
    centre) against a torus (axis a, centre circle radius ``x_torus``).

    The circle's core point Q lies in the plane of a and P: Q = ±x_torus·u
    with u the radial direction of P. ``sign`` is +1 when n runs from the
    torus body to the cap body (the torus's outward normal is n), −1 when
    it runs from the cap body to the torus body. Returns the candidate with
    the smaller g that is consistent (its normal's radial part points along
    u for Q = x_torus·u), as (ok, nx, ny, nz, g, qx, qy, qz)."""
    along = px * ax + py * ay + pz * az
    rx, ry, rz = px - along * ax, py - along * ay, pz - along * az
    rho = math.sqrt(rx * rx + ry * ry + rz * rz)
    if rho > 0.0:
        inv = 1.0 / rho
        ux, uy, uz = rx * inv, ry * inv, rz * inv
    else:  # P on the axis: every point of the circle is critical; take one
        ux, uy, uz, _, _, _ = _tangent_basis(ax, ay, az)
    # Q = side·x_torus·u; the torus normal (P − Q)/|P − Q| has radial part
    # (rho − side·x_torus)·u, which must point along side·u: side·rho > x_torus.
    # The far side (−1) is consistent only when x_torus < −rho, and then
    # |P − Q|² is smaller by 4|x_torus| rho than the near side's, which is
    # consistent too: its g is never the smaller one. Only the near side counts.
    if rho - x_torus <= 0.0:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    qx, qy, qz = x_torus * ux, x_torus * uy, x_torus * uz
    dx, dy, dz = px - qx, py - qy, pz - qz
    dist = math.sqrt(dx * dx + dy * dy + dz * dz)
    if dist == 0.0:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    inv = sign / dist
    return True, dx * inv, dy * inv, dz * inv, r_sum - dist, qx, qy, qz


@njit(cache=True, inline="always", error_model="numpy")
def _solve(pi, pj, nx, ny, nz, bx, by, bz, aix, aiy, aiz, ajx, ajy, ajz, si, sj):
    """The critical point of g for the pieces ``pi`` of i and ``pj`` of j
    (j's piece is that of −n), starting from n for torus–torus. Returns
    (ok, nx, ny, nz, g, sweeps, qualifies, c_i, c_j, s_i, s_j): ``ok`` when
    the piece pair gave a point, ``qualifies`` when its normal lies in both
    pieces' spans; torus–torus gives n·a and √(1 − (n·a)²) of each body at
    the point (for :func:`_result`), the others 0."""
    yi, rci, xi, rti, cbi, _, _ = si
    yj, rcj, xj, rtj, cbj, _, _ = sj
    sweeps = 0
    ci = cj = sin_i = sin_j = 0.0
    if pi != TORUS and pj != TORUS:  # cap–cap: sphere against sphere
        dx = bx + pj * yj * ajx - pi * yi * aix
        dy = by + pj * yj * ajy - pi * yi * aiy
        dz = bz + pj * yj * ajz - pi * yi * aiz
        dist = math.sqrt(dx * dx + dy * dy + dz * dz)
        ok = dist > 0.0
        inv = 1.0 / dist if ok else 0.0
        mx, my, mz, g = dx * inv, dy * inv, dz * inv, rci + rcj - dist
    elif pi != TORUS:  # i's cap against j's torus; P relative to j's centre
        px = pi * yi * aix - bx
        py = pi * yi * aiy - by
        pz = pi * yi * aiz - bz
        ok, mx, my, mz, g, _, _, _ = _cap_torus(px, py, pz, ajx, ajy, ajz, xj, rci + rtj, -1.0)
    elif pj != TORUS:  # i's torus against j's cap; P relative to i's centre
        px = bx + pj * yj * ajx
        py = by + pj * yj * ajy
        pz = bz + pj * yj * ajz
        ok, mx, my, mz, g, _, _, _ = _cap_torus(px, py, pz, aix, aiy, aiz, xi, rti + rcj, 1.0)
    else:
        mx, my, mz, value, sweeps, ok, ci, cj, sin_i, sin_j = torus_torus(
            nx, ny, nz, bx, by, bz, aix, aiy, aiz, ajx, ajy, ajz, xi, xj, -(rti + rtj), cbi, cbj
        )
        g = rti + rtj + value
    qualifies = (ok and _in_piece(mx * aix + my * aiy + mz * aiz, pi, cbi)
                 and _in_piece(-(mx * ajx + my * ajy + mz * ajz), pj, cbj))  # fmt: skip
    return ok, mx, my, mz, g, sweeps, qualifies, ci, cj, sin_i, sin_j


@njit(cache=True, inline="always", error_model="numpy")
def _curvature(nx, ny, nz, ax, ay, az, piece, r_cap, r_torus, x_torus, e1x, e1y, e1z, e2x, e2y,
               e2z):  # fmt: skip
    """The curvature tensor of a body at normal ±n, in the tangent basis
    (e1, e2): 1/r_cap on a cap; on the torus 1/r_torus along the meridian
    and sin φ/ρ along the parallel (ρ the point's distance from the axis)."""
    if piece != TORUS:
        k = 1.0 / r_cap
        return k, 0.0, k
    tx, ty, tz = ay * nz - az * ny, az * nx - ax * nz, ax * ny - ay * nx  # a × n, |.| = sin φ
    s = math.sqrt(tx * tx + ty * ty + tz * tz)
    meridian = 1.0 / r_torus
    if s == 0.0:
        return meridian, 0.0, meridian
    parallel = s / (x_torus + r_torus * s)
    t1 = (tx * e1x + ty * e1y + tz * e1z) / s
    t2 = (tx * e2x + ty * e2y + tz * e2z) / s
    extra = parallel - meridian
    return meridian + extra * t1 * t1, extra * t1 * t2, meridian + extra * t2 * t2


@njit(cache=True, inline="always", error_model="numpy")
def _result(nx, ny, nz, g, pi, pj, bx, by, bz, aix, aiy, aiz, ajx, ajy, ajz, si, sj, ci, cj,
            sin_i, sin_j):  # fmt: skip
    """The contract's tuple for a contact along n with overlap g; c = n·a and
    sin φ = √(1 − c²) of each body when the solve knows them (sin φ > 0),
    else 0 and computed here.

    Each body's curvature tensor in the tangent plane is m I + α t tᵀ (m the
    meridian's 1/r; α the torus's excess curvature along the parallel,
    sin φ/ρ − 1/r_torus = −x_torus/(r_torus ρ) with ρ = x_torus + r_torus
    sin φ the point's distance from the axis, 0 on a cap; t = a × n / sin φ),
    so with M = m_i + m_j the summed tensor has det K = M² + M (α_i + α_j) +
    α_i α_j (1 − (t_i·t_j)²), and t_i·t_j = (a_i·a_j − c_i c_j)/(s_i s_j): no
    tangent basis is needed. The torus's core point x_torus (n − c a)/sin φ
    and α both come from 1/(sin φ r_torus ρ), and a torus–torus pair takes
    that of both bodies from one division."""
    yi, rci, xi, rti, _, ici, iti = si
    yj, rcj, xj, rtj, _, icj, itj = sj
    if not sin_i > 0.0:
        ci = nx * aix + ny * aiy + nz * aiz
    if not sin_j > 0.0:
        cj = nx * ajx + ny * ajy + nz * ajz
    # P = sin φ r_torus ρ of each torus body (1 for a cap: no division there)
    p_i = p_j = 1.0
    rho_i = rho_j = 0.0  # r_torus ρ
    if pi == TORUS:
        if not sin_i > 0.0:
            sin_i = math.sqrt(max(0.0, 1.0 - ci * ci))
        rho_i = rti * (xi + rti * sin_i)
        p_i = sin_i * rho_i
    if pj == TORUS:
        if not sin_j > 0.0:
            sin_j = math.sqrt(max(0.0, 1.0 - cj * cj))
        rho_j = rtj * (xj + rtj * sin_j)
        p_j = sin_j * rho_j
    both = p_i * p_j
    inv_both = 1.0 / both if both > 0.0 else 0.0
    d_i = p_j * inv_both  # 1/P_i
    d_j = p_i * inv_both  # 1/P_j
    alpha_i = alpha_j = 0.0
    if pi != TORUS:
        radius = rci
        mi = ici
        k = yi * pi
        cx, cy, cz = k * aix, k * aiy, k * aiz
    else:
        radius = rti
        mi = iti
        alpha_i = -xi * sin_i * d_i
        # the core point x_torus (n − c a)/|n − c a|, |n − c a| = sin φ
        k = xi * rho_i * d_i  # x_torus/sin φ (0 where sin φ = 0)
        cx, cy, cz = k * (nx - ci * aix), k * (ny - ci * aiy), k * (nz - ci * aiz)
    if pj != TORUS:
        mj = icj
    else:
        mj = itj
        alpha_j = -xj * sin_j * d_j
    arm = radius - 0.5 * g
    pxi, pyi, pzi = cx + arm * nx, cy + arm * ny, cz + arm * nz
    m = mi + mj
    det = m * m + m * (alpha_i + alpha_j)
    if alpha_i != 0.0 and alpha_j != 0.0:
        # t_i·t_j = tt/(s_i s_j), 1/(s_i s_j) = r_torus,i ρ_i r_torus,j ρ_j/(P_i P_j)
        tt = (aix * ajx + aiy * ajy + aiz * ajz - ci * cj) * rho_i * rho_j * inv_both
        det += alpha_i * alpha_j * max(0.0, 1.0 - tt * tt)
    # Hertz's equivalent radius of the relative curvature: 1/√(det K)
    rcurv = 1.0 / math.sqrt(det)
    return (
        True, g, nx, ny, nz,
        pxi, pyi, pzi,
        pxi - bx, pyi - by, pzi - bz,
        rcurv,
    )  # fmt: skip


_APART = (False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@njit(cache=True, inline="always", error_model="numpy")
def _apart_along(nx, ny, nz):
    """Apart, with the normal n that separates them (g(n) <= 0) where the
    contract's tuple has the contact normal: :func:`contact_from` hands it
    to the geometry history, the public functions give ``_APART``."""
    return (False, 0.0, nx, ny, nz, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@njit(cache=True, error_model="numpy")
def contact_with_sweeps(params, orient, i, j, bx, by, bz):
    """``pair_contact``'s tuple, then the torus–torus sweeps spent, the kind
    of the contact (0 apart, 1 cap–cap, 2 cap–torus, 3 torus–torus) and
    whether a torus–torus start hit ``SWEEP_CAP`` without converging."""
    result, sweeps, kind, capped = contact_from(params, orient, i, j, bx, by, bz, 0.0, 0.0, 0.0,
                                                0.0)  # fmt: skip
    return (result if result[0] else _APART), sweeps, kind, capped


@njit(cache=True, error_model="numpy")
def contact_from(params, orient, i, j, bx, by, bz, wx, wy, wz, touched):
    """As :func:`contact_with_sweeps`, with the fast path started from the
    unit normal ``w`` (the pair's normal at the last step: a warm start)
    instead of b/|b|; ``w`` = 0 starts cold. ``touched`` > 0 says ``w``
    was a contact's normal: the test whether it separates the pair is then
    skipped (it seldom does; the solve finds it apart if so). An apart pair's tuple holds
    the normal that separated it, where a contact's holds its normal (or 0
    when the bounding spheres are apart). Any start is safe: only a
    qualifying critical point with 0 < g < r_min,i + r_min,j is taken
    as the minimum, and the search of every piece pair (from b/|b| too)
    remains the fallback."""
    reach = params[i, P_BOUND] + params[j, P_BOUND]
    if bx * bx + by * by + bz * bz >= reach * reach:  # bounding spheres apart
        return _APART, 0, 0, False
    aix, aiy, aiz, ajx, ajy, ajz, si, sj, limit = _bodies(params, orient, i, j)
    return _contact(bx, by, bz, aix, aiy, aiz, ajx, ajy, ajz, si, sj, limit, wx, wy, wz, touched)


@njit(cache=True, inline="always", error_model="numpy")
def _bodies(params, orient, i, j):
    """The two axes, the shape tuples (y_cap, r_cap, x_torus, r_torus, cos β,
    1/r_cap, 1/r_torus)
    and r_min,i + r_min,j of the pair, as scalars."""
    aix, aiy, aiz = axis_of(orient, i)
    ajx, ajy, ajz = axis_of(orient, j)
    si = (params[i, P_Y_CAP], params[i, P_R_CAP], params[i, P_X_TORUS], params[i, P_R_TORUS],
          params[i, P_COS_BETA], params[i, P_INV_R_CAP], params[i, P_INV_R_TORUS])  # fmt: skip
    sj = (params[j, P_Y_CAP], params[j, P_R_CAP], params[j, P_X_TORUS], params[j, P_R_TORUS],
          params[j, P_COS_BETA], params[j, P_INV_R_CAP], params[j, P_INV_R_TORUS])  # fmt: skip
    return aix, aiy, aiz, ajx, ajy, ajz, si, sj, params[i, P_R_MIN] + params[j, P_R_MIN]


@njit(cache=True, error_model="numpy")
def _contact(bx, by, bz, aix, aiy, aiz, ajx, ajy, ajz, si, sj, limit, wx, wy, wz, touched):
    """:func:`contact_from` for bounding spheres that overlap, on scalars
    only: a call that passes no arrays costs no reference counting, which
    was a third of the contact stage's time for ovoids."""
    d2 = bx * bx + by * by + bz * bz
    if d2 == 0.0:
        return _APART, 0, 0, False
    if wx * wx + wy * wy + wz * wz > 0.5:
        nx, ny, nz = wx, wy, wz  # last step's normal: its g is near the minimum
    else:  # (|b| only here and in the fallback: a warm start needs none)
        d = math.sqrt(d2)
        nx, ny, nz = bx / d, by / d, bz / d
    if touched <= 0.0 and _overlap(nx, ny, nz, bx, by, bz, aix, aiy, aiz, ajx, ajy, ajz, si,
                                   sj) <= 0.0:  # fmt: skip
        return _apart_along(nx, ny, nz), 0, 0, False  # the start separates them
    sweeps = 0
    capped = False
    for _ in range(FAST_TRIES):
        pi = _piece(nx * aix + ny * aiy + nz * aiz, si[4])
        pj = _piece(-(nx * ajx + ny * ajy + nz * ajz), sj[4])
        ok, mx, my, mz, g, spent, qualifies, ci, cj, sin_i, sin_j = _solve(
            pi, pj, nx, ny, nz, bx, by, bz, aix, aiy, aiz, ajx, ajy, ajz, si, sj
        )
        sweeps += spent
        if pi == TORUS and pj == TORUS and not ok:
            capped = True
        if not ok:
            break
        if qualifies:
            if g <= 0.0:
                return _apart_along(mx, my, mz), sweeps, 0, capped
            if g < limit:  # the global minimum (see the module's docstring)
                kind = 1 if (pi != TORUS and pj != TORUS) else (3 if pi == pj else 2)
                return (_result(mx, my, mz, g, pi, pj, bx, by, bz, aix, aiy, aiz, ajx, ajy, ajz,
                                si, sj, ci, cj, sin_i, sin_j), sweeps, kind, capped)  # fmt: skip
            break  # deep: search every piece pair
        if _overlap(mx, my, mz, bx, by, bz, aix, aiy, aiz, ajx, ajy, ajz, si, sj) <= 0.0:
            return _apart_along(mx, my, mz), sweeps, 0, capped
        nx, ny, nz = mx, my, mz
    return _all_pieces(nx, ny, nz, bx, by, bz, aix, aiy, aiz, ajx, ajy, ajz, si, sj, d2, sweeps,
                       capped)  # fmt: skip


@njit(cache=True, error_model="numpy")
def _all_pieces(nx, ny, nz, bx, by, bz, aix, aiy, aiz, ajx, ajy, ajz, si, sj, d2, sweeps, capped):
    """Every piece pair (torus–torus from the branch direction b/|b|, |b|² =
    ``d2``, the last normal tried and the best of the others); the smallest
    qualifying g."""
    d = math.sqrt(d2)
    found = False
    best_g = 0.0
    bnx = bny = bnz = 0.0
    bpi = bpj = 0
    for pi in (CAP_UP, CAP_DOWN, TORUS):
        for pj in (CAP_UP, CAP_DOWN, TORUS):
            if pi == TORUS and pj == TORUS:
                continue
            ok, mx, my, mz, g, _, qualifies, _, _, _, _ = _solve(
                pi, pj, nx, ny, nz, bx, by, bz, aix, aiy, aiz, ajx, ajy, ajz, si, sj
            )
            if qualifies and (not found or g < best_g):
                found, best_g, bnx, bny, bnz, bpi, bpj = True, g, mx, my, mz, pi, pj
    starts = np.empty((3, 3))
    starts[0, 0], starts[0, 1], starts[0, 2] = bx / d, by / d, bz / d
    starts[1, 0], starts[1, 1], starts[1, 2] = nx, ny, nz
    starts[2, 0], starts[2, 1], starts[2, 2] = bnx, bny, bnz
    for k in range(3 if found else 2):
        ok, mx, my, mz, g, spent, qualifies, _, _, _, _ = _solve(
            TORUS,
            TORUS,
            starts[k, 0],
            starts[k, 1],
            starts[k, 2],
            bx,
            by,
            bz,
            aix,
            aiy,
            aiz,
            ajx,
            ajy,
            ajz,
            si,
            sj,
        )
        sweeps += spent
        if not ok:
            capped = True
        if qualifies and (not found or g < best_g):
            found, best_g, bnx, bny, bnz, bpi, bpj = True, g, mx, my, mz, TORUS, TORUS
    if not found:
        return _APART, sweeps, 0, capped
    if best_g <= 0.0:  # a qualifying critical point with g <= 0 separates them
        return _apart_along(bnx, bny, bnz), sweeps, 0, capped
    kind = 1 if (bpi != TORUS and bpj != TORUS) else (3 if bpi == bpj else 2)
    return (_result(bnx, bny, bnz, best_g, bpi, bpj, bx, by, bz, aix, aiy, aiz, ajx, ajy, ajz,
                    si, sj, 0.0, 0.0, 0.0, 0.0), sweeps, kind, capped)  # fmt: skip


@njit(cache=True, error_model="numpy")
def pair_contact(params, orient, i, j, bx, by, bz):
    """Ovoids i and j with centres ``b`` apart (j's periodic image): the
    contract's tuple (see the module's docstring), rcurv the equivalent
    radius 1/√(det K) of the two bodies' summed curvature tensors K."""
    # most candidates are apart by their bounding spheres: answered here, small
    # enough to be inlined into the step kernel, without the call to the solve
    reach = params[i, P_BOUND] + params[j, P_BOUND]
    if bx * bx + by * by + bz * bz >= reach * reach:
        return _APART
    aix, aiy, aiz, ajx, ajy, ajz, si, sj, limit = _bodies(params, orient, i, j)
    result, _sweeps, _kind, _capped = _contact(bx, by, bz, aix, aiy, aiz, ajx, ajy, ajz, si, sj,
                                               limit, 0.0, 0.0, 0.0, 0.0)  # fmt: skip
    return result if result[0] else _APART


@njit(cache=True, inline="always", error_model="numpy")
def _warm_torus_torus(bx, by, bz, aix, aiy, aiz, ajx, ajy, ajz, si, sj, limit, wx, wy, wz):
    """:func:`_contact`'s first try from a touching pair's last normal ``w``
    when both pieces of ``w`` are tori and the solve gives a qualifying
    critical point with 0 < g < ``limit``: (its contract tuple, the sweeps
    spent); otherwise (``_APART``, 0), and the caller runs :func:`_contact`."""
    yi, rci, xi, rti, cbi, _, _ = si
    yj, rcj, xj, rtj, cbj, _, _ = sj
    if (_piece(wx * aix + wy * aiy + wz * aiz, cbi) != TORUS
            or _piece(-(wx * ajx + wy * ajy + wz * ajz), cbj) != TORUS):  # fmt: skip
        return _APART, 0
    mx, my, mz, value, sweeps, ok, ci, cj, sin_i, sin_j = torus_torus(
        wx, wy, wz, bx, by, bz, aix, aiy, aiz, ajx, ajy, ajz, xi, xj, -(rti + rtj), cbi, cbj
    )
    g = rti + rtj + value
    if not (ok and _in_piece(mx * aix + my * aiy + mz * aiz, TORUS, cbi)
            and _in_piece(-(mx * ajx + my * ajy + mz * ajz), TORUS, cbj)
            and 0.0 < g < limit):  # fmt: skip
        return _APART, 0
    return (_result(mx, my, mz, g, TORUS, TORUS, bx, by, bz, aix, aiy, aiz, ajx, ajy, ajz, si,
                    sj, ci, cj, sin_i, sin_j), sweeps)  # fmt: skip


@njit(cache=True, inline="always", error_model="numpy")
def pair_contact_history(params, orient, i, j, bx, by, bz, hist, e, column):
    """:func:`pair_contact` with the pair's geometry history (the shape
    declares ``geometry_history = GEOMETRY_HISTORY``): ``hist[e, column:
    column + 3]`` holds the unit normal that decided this pair at its last
    solve — the contact normal while touching, a separating normal while
    apart — or 0 (a new pair), ``hist[e, column + 3]`` 1 or −1 for which.
    The solve starts from it: an apart pair is mostly answered by g at that
    normal alone, a touching one takes about one torus–torus Newton sweep
    instead of three (its normal turns little in a step). The normal found
    is written back, and beside it the sweeps that solve spent, the contact's
    kind and whether a start hit the sweep cap (``H_SWEEPS``, ``H_KIND``,
    ``H_CAPPED``), which the ``sweep`` column reads."""
    reach = params[i, P_BOUND] + params[j, P_BOUND]
    if bx * bx + by * by + bz * bz >= reach * reach:
        return _APART
    aix, aiy, aiz, ajx, ajy, ajz, si, sj, limit = _bodies(params, orient, i, j)
    wx, wy, wz = hist[e, column], hist[e, column + 1], hist[e, column + 2]
    touched = hist[e, column + 3]
    if touched < 0.0:
        # apart at the last solve: mostly still separated by that normal, which
        # is answered here, inlined, without the call to the solve
        if _overlap(wx, wy, wz, bx, by, bz, aix, aiy, aiz, ajx, ajy, ajz, si, sj) <= 0.0:
            return _APART
        touched = 1.0  # not separating: the solve need not test it again
    elif touched > 0.0:
        # touching at the last solve, most often torus to torus: that solve
        # from the last normal, inlined (the call to _contact and its return
        # were a seventh of a touching pair's time); anything else — other
        # pieces, a normal that left a span, a separation or a deep overlap —
        # is left to _contact from the same start (the same result; inlined,
        # _result takes the step kernel's contraction flags: round-off apart)
        result = _warm_torus_torus(bx, by, bz, aix, aiy, aiz, ajx, ajy, ajz, si, sj, limit,
                                   wx, wy, wz)  # fmt: skip
        if result[0][0]:
            hist[e, column], hist[e, column + 1], hist[e, column + 2] = result[0][2:5]
            hist[e, column + 3] = 1.0
            hist[e, column + H_SWEEPS] = result[1]
            hist[e, column + H_KIND] = 3
            hist[e, column + H_CAPPED] = 0.0
            return result[0]
    result, sweeps, kind, capped = _contact(
        bx, by, bz, aix, aiy, aiz, ajx, ajy, ajz, si, sj, limit, wx, wy, wz, touched
    )
    if result[2] != 0.0 or result[3] != 0.0 or result[4] != 0.0:
        hist[e, column], hist[e, column + 1], hist[e, column + 2] = result[2], result[3], result[4]
        hist[e, column + 3] = 1.0 if result[0] else -1.0
        hist[e, column + H_SWEEPS] = sweeps
        hist[e, column + H_KIND] = kind
        hist[e, column + H_CAPPED] = 1.0 if capped else 0.0
    if not result[0]:
        return _APART
    return result


def sweep_statistics(params, orient, first, second, branches, starts=None):
    """For the contacts (first[k], second[k]) with branch vectors
    ``branches[k]``: (touching, torus–torus contacts, their sweeps, contacts
    where a torus–torus start hit the sweep cap). ``starts[k]`` (k, 3) is
    each contact's warm start (its geometry history, GEOMETRY_HISTORY
    columns; rows of 0 start cold); without it every contact starts cold."""
    if starts is None:
        starts = np.zeros((first.shape[0], GEOMETRY_HISTORY))
    return _sweep_statistics(params, orient, first, second, branches,
                             np.ascontiguousarray(starts, dtype=np.float64))  # fmt: skip


@njit(cache=True, error_model="numpy")
def _sweep_statistics(params, orient, first, second, branches, starts):
    touching = 0
    torus = 0
    sweeps = 0
    capped = 0
    for k in range(first.shape[0]):
        result, spent, kind, hit = contact_from(
            params, orient, first[k], second[k], branches[k, 0], branches[k, 1], branches[k, 2],
            starts[k, 0], starts[k, 1], starts[k, 2], starts[k, 3],
        )  # fmt: skip
        if result[0]:
            touching += 1
        if kind == 3:
            torus += 1
            sweeps += spent
        if hit and result[0]:
            capped += 1
    return touching, torus, sweeps, capped


@njit(cache=True, error_model="numpy")
def wall_contact(params, orient, i, nx, ny, nz, distance):
    """Ovoid i against a rigid wall (manual §7.3) whose unit normal ``n``
    points into the assembly, its centre ``distance`` from the wall: the
    deepest point is the support point towards the wall, u = −n (core point
    C(u) + r(u)·u), the penetration h(u·a) − distance, the arm to that
    point's foot on the wall, and the radius of curvature 1/√(det K) of the
    surface there (a flat wall adds no curvature)."""
    if distance >= params[i, P_BOUND]:  # the bounding sphere clears the wall
        return False, 0.0, 0.0, 0.0, 0.0, 0.0
    ax, ay, az = axis_of(orient, i)
    ux, uy, uz = -nx, -ny, -nz
    y_cap, r_cap = params[i, P_Y_CAP], params[i, P_R_CAP]
    x_torus, r_torus = params[i, P_X_TORUS], params[i, P_R_TORUS]
    c = ux * ax + uy * ay + uz * az
    piece = _piece(c, params[i, P_COS_BETA])
    support = _support(c, y_cap, r_cap, x_torus, r_torus, params[i, P_COS_BETA])
    overlap = support - distance
    if overlap <= 0.0:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0
    cx, cy, cz = _core(ux, uy, uz, ax, ay, az, piece, y_cap, x_torus)
    radius = r_cap if piece != TORUS else r_torus
    reach = radius - overlap  # from the core point to the wall along u
    e1x, e1y, e1z, e2x, e2y, e2z = _tangent_basis(ux, uy, uz)
    k11, k12, k22 = _curvature(ux, uy, uz, ax, ay, az, piece, r_cap, r_torus, x_torus,
                               e1x, e1y, e1z, e2x, e2y, e2z)  # fmt: skip
    rcurv = 1.0 / math.sqrt(k11 * k22 - k12 * k12)
    return True, overlap, cx + reach * ux, cy + reach * uy, cz + reach * uz, rcurv
