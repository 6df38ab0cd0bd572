"""The rotation integrator of aspherical axisymmetric bodies (ovoids).

Composed into the step kernel in place of the core's ``rotate_isotropic``
(the shape's ``rotation`` attribute names it), with the same signature and
return (:mod:`oval_core.contracts`, stage 5): ``(orient, omega, torque,
inertia, coef, dt, wx, wy, wz, fixed) -> (dissipated, kinetic)``.

The method is the symplectic splitting of Dullweber, Leimkuhler &
McLachlan (1997, "Symplectic splitting methods for rigid body molecular
dynamics", J. Chem. Phys. 107, 5840), the scheme that NO_SQUISH (Miller,
Eleftheriou, Pattnaik, Ndirango, Newns & Martyna 2002, J. Chem. Phys. 116,
8649) writes in quaternion variables: a *kick* of the angular momentum by
the torque at fixed orientation, then the *free rotor* for the whole step.
NO_SQUISH splits the free rotor again into rotations about the three
principal axes; for a symmetric top (I1 = I2 = I_t, I3 = I_a) that is not
needed, because its Hamiltonian is the sum of two commuting parts,

    H = |L|²/(2 I_t) + L3² (1/I_a − 1/I_t)/2,

whose flows are exact rotations: the body turns about the fixed world
vector L by |L| dt / I_t, and about its own axis by L3 (1/I_a − 1/I_t) dt
(regular precession). The drift is therefore the exact torque-free motion:
with no torque, energy and angular momentum are conserved to round-off;
with torques the scheme is the leapfrog (Strang) splitting, second order,
time reversible and symplectic. This is what the manual's ``ixact``
(change log §22.8, "exactly integrating the kinetics of ovoid particles")
asks for; oval integrates ovoids so whatever ``ixact`` says.

State: ``omega`` (n, 3) is the world angular velocity whose momentum
I_world(q)·ω is the half-step momentum L(t + dt/2), with q the orientation
at the end of the step; ``inertia`` (n, 3) the principal moments (body
frame, axis along z). Body damping (§8.1.20–21) acts on each principal
component of ω − w (w the mean-field spin) at the mid-step velocity,
implicitly as in the core's integrators, with ``coef[i, 5]`` = η. ``fixed``
(krotat 1 or 3) turns the bodies with the mean field only.
"""

import math

from numba import njit


@njit(cache=True, inline="always", error_model="numpy")
def _matrix(w, x, y, z):
    """The rotation matrix (body → world) of a unit quaternion, row by row."""
    return (
        1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y),
        2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x),
        2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y),
    )  # fmt: skip


@njit(cache=True, inline="always", error_model="numpy")
def _half_turn(angle2):
    """cos(θ/2) and sin(θ/2)/θ for θ² = ``angle2`` (series below θ = 1e-3)."""
    if angle2 < 1e-6:
        return (1.0 - angle2 * (1.0 / 8.0) + angle2 * angle2 * (1.0 / 384.0),
                0.5 - angle2 * (1.0 / 48.0) + angle2 * angle2 * (1.0 / 3840.0))  # fmt: skip
    angle = math.sqrt(angle2)
    return math.cos(0.5 * angle), math.sin(0.5 * angle) / angle


@njit(cache=True, inline="always", error_model="numpy")
def _multiply(w1, x1, y1, z1, w2, x2, y2, z2):
    return (w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2)  # fmt: skip


@njit(cache=True, inline="always", error_model="numpy")
def free_symmetric_top(w, x, y, z, lx, ly, lz, i_t, i_a, dt):
    """The exact torque-free motion of a symmetric top over ``dt``.

    (w, x, y, z): the orientation; (lx, ly, lz): the angular momentum in the
    *body* frame. Returns the new orientation (normalised) and body
    momentum: q ← exp(L_world dt/(2 I_t)) ⊗ q ⊗ exp(e_z ψ/2) with
    ψ = L3 (1/I_a − 1/I_t) dt, and L_body ← R_z(−ψ) L_body."""
    return _free_top(w, x, y, z, lx, ly, lz, 1.0 / i_t, 1.0 / i_a, dt)


@njit(cache=True, inline="always", error_model="numpy")
def _free_top(w, x, y, z, lx, ly, lz, inv_t, inv_a, dt):
    """:func:`free_symmetric_top` with the reciprocal moments 1/I_t, 1/I_a."""
    m = _matrix(w, x, y, z)
    # the precession about the world momentum: turn vector L_world dt / I_t
    k = dt * inv_t
    rx = (m[0] * lx + m[1] * ly + m[2] * lz) * k
    ry = (m[3] * lx + m[4] * ly + m[5] * lz) * k
    rz = (m[6] * lx + m[7] * ly + m[8] * lz) * k
    cw, s = _half_turn(rx * rx + ry * ry + rz * rz)
    w, x, y, z = _multiply(cw, rx * s, ry * s, rz * s, w, x, y, z)
    # the spin about the body's own axis
    psi = lz * (inv_a - inv_t) * dt
    cw, s = _half_turn(psi * psi)
    w, x, y, z = _multiply(w, x, y, z, cw, 0.0, 0.0, psi * s)
    norm = 1.0 / math.sqrt(w * w + x * x + y * y + z * z)
    cos_psi = 2.0 * cw * cw - 1.0  # cos ψ, sin ψ from the half angle
    sin_psi = 2.0 * cw * psi * s
    return (w * norm, x * norm, y * norm, z * norm,
            cos_psi * lx + sin_psi * ly, -sin_psi * lx + cos_psi * ly, lz)  # fmt: skip


@njit(cache=True, error_model="numpy")
def rotate_ovoid(orient, omega, torque, inertia, coef, dt, wx, wy, wz, fixed):
    """One step of every body: damped torque kick of the body-frame angular
    momentum, then the exact free symmetric top (module docstring). Returns
    (energy taken by rotational damping this step, rotational kinetic energy
    at the mid-step angular velocity ½(ω_old + ω_kicked), body frame)."""
    dissipated = 0.0
    kinetic = 0.0
    for i in range(orient.shape[0]):
        w, x, y, z = orient[i, 0], orient[i, 1], orient[i, 2], orient[i, 3]
        m = _matrix(w, x, y, z)
        i1, i3 = inertia[i, 0], inertia[i, 2]  # a symmetric top: I2 = I1
        inv1, inv3 = 1.0 / i1, 1.0 / i3
        ox, oy, oz = omega[i, 0], omega[i, 1], omega[i, 2]
        # body components (Rᵀ v) of ω and of the mean-field spin
        bx = m[0] * ox + m[3] * oy + m[6] * oz
        by = m[1] * ox + m[4] * oy + m[7] * oz
        bz = m[2] * ox + m[5] * oy + m[8] * oz
        fx = m[0] * wx + m[3] * wy + m[6] * wz
        fy = m[1] * wx + m[4] * wy + m[7] * wz
        fz = m[2] * wx + m[5] * wy + m[8] * wz
        if fixed:  # turn with the mean field: the exact rotation of w·dt
            cw, s = _half_turn((wx * wx + wy * wy + wz * wz) * dt * dt)
            w, x, y, z = _multiply(cw, wx * dt * s, wy * dt * s, wz * dt * s, w, x, y, z)
            norm = 1.0 / math.sqrt(w * w + x * x + y * y + z * z)
            orient[i, 0], orient[i, 1] = w * norm, x * norm
            orient[i, 2], orient[i, 3] = y * norm, z * norm
            omega[i, 0], omega[i, 1], omega[i, 2] = wx, wy, wz
            kinetic += 0.5 * (i1 * (fx * fx + fy * fy) + i3 * fz * fz)
            continue
        else:
            tx, ty, tz = torque[i, 0], torque[i, 1], torque[i, 2]
            qx = m[0] * tx + m[3] * ty + m[6] * tz
            qy = m[1] * tx + m[4] * ty + m[7] * tz
            qz = m[2] * tx + m[5] * ty + m[8] * tz
            eta = coef[i, 5]
            # I_k ω'_k = I_k ω_k + T_k dt − η dt (ω_mid,k − w_k): implicit per
            # axis, ω'_k = w_k + (ω_k − w_k)(1 − c)/(1 + c) + T_k dt/(I_k (1 + c)),
            # c = η dt/(2 I_k); both transverse axes share I_t
            c = 0.5 * eta * dt * inv1
            d = 1.0 / (1.0 + c)
            a1 = (1.0 - c) * d
            a2 = dt * inv1 * d
            nx = fx + (bx - fx) * a1 + qx * a2
            ny = fy + (by - fy) * a1 + qy * a2
            c = 0.5 * eta * dt * inv3
            nz = fz + ((bz - fz) * (1.0 - c) + qz * dt * inv3) / (1.0 + c)
            mx = 0.5 * (bx + nx) - fx
            my = 0.5 * (by + ny) - fy
            mz = 0.5 * (bz + nz) - fz
            dissipated += eta * (mx * mx + my * my + mz * mz) * dt
        ax, ay, az = 0.5 * (bx + nx), 0.5 * (by + ny), 0.5 * (bz + nz)
        kinetic += 0.5 * (i1 * (ax * ax + ay * ay) + i3 * az * az)
        w, x, y, z, lx, ly, lz = _free_top(w, x, y, z, i1 * nx, i1 * ny, i3 * nz, inv1, inv3,
                                           dt)  # fmt: skip
        orient[i, 0], orient[i, 1], orient[i, 2], orient[i, 3] = w, x, y, z
        m = _matrix(w, x, y, z)
        bx, by, bz = lx * inv1, ly * inv1, lz * inv3
        omega[i, 0] = m[0] * bx + m[1] * by + m[2] * bz
        omega[i, 1] = m[3] * bx + m[4] * by + m[5] * bz
        omega[i, 2] = m[6] * bx + m[7] * by + m[8] * bz
    return dissipated, kinetic
