"""Kernel of boundary.tight_fitting: the two strings of boundary particles
of a tight-fitting boundary (manual §7.2), or the one ring of four sides,
once the periodic cell is broken.

Before the break ``bparams[B_ACTIVE]`` is 0 and the stage does nothing (the
sides are periodic). After it, each string particle i gets a total force
``F`` in place of its contact force ``Fc`` (the core's integrator then takes
the velocity relative to the mean field to u' = a1·u + a2·F, coef[i, 0:2]):

* mode 1, stress: F = Fc + ½(t_prev + t_next), the membrane's traction
  t = σ·n ℓ on the branch vectors to the previous and the next string
  particle (n ℓ their outward normal times length); σ holds the applied
  stress (the components normal to the sides the servo's targets, the
  others their values at the break, see the plugin);
* modes 2, 3, displacement: F = −a1·u/a2, the force that brings u' to 0 —
  the centre follows the cell's affine map F exactly; the reaction F − Fc;
* modes 4, 5: so in the direction normal to the strings; along them the
  boundary's force F − Fc is what would stop the particle while its
  magnitude stays within ``frictw`` times the normal reaction, else it is
  that limit (the particle slides);
* modes 3, 5: the particle turns with the cell's spin ½(L21 − L12) (2D).

The work of the boundary's force F − Fc on the motion relative to the mean
field (the part V σ:L does not count) is booked at the next call that finds
the particle moved: (F − Fc)·½(u + u')·dt, with the u and F of the call that
gave it and u' the velocity now; a contact evaluation that does not move the
particles (an output snapshot) books nothing twice.

Each string particle carries its own mode (its side's digit), the
direction normal to its side and the sign of its branches' outward normal,
so one pair of strings and a ring of four sides with mixed digits run the
same loop. ``bparams``: the header slots below, then per string particle a
block of ``P_SIZE`` values (the low string's particles, then the high
string's; a ring is one "low" string whose shifts are all 0).
"""

import math

from numba import njit

from oval_core.kernels.images import branch_vector  # noqa: F401  (periodic along the strings)
from oval_core.kernels.mat3 import inverse3, matmul3

B_ACTIVE = 0  # 1 once the cell is broken
B_MODE = 1  # iflexc digit 1-5 of the x1 faces (0: periodic there)
B_AXIS = 2  # the broken direction: 0 (x1 faces), 1 (x2 faces), 2 (both: one ring)
B_NLOW = 3  # particles of the low string (of the ring)
B_NHIGH = 4  # particles of the high string (0 for a ring)
B_FRICTW = 5
B_SIGMA = 6  # 3 values: σ11, σ22, σ12 applied by the membrane (mode 1)
B_RATE = 9  # 2 values: the rates of σ11 and σ22 (the servo's, mode 1)
B_LASTF = 11  # 3 values: F11, F12, F22 at the last call (mode 1: a deformation step passed)
B_WORK = 14  # the boundary's work on the motion relative to the mean field
B_FORCE = 15  # 4 values: the boundary's net force on the low string, then the high one
B_NSLIDE = 19  # string particles sliding along the boundary (modes 4, 5)
B_MODE2 = 20  # iflexc digit 1-5 of the x2 faces (0: periodic there)
B_HEADER = 22
P_PARTICLE = 0
P_SHIFT = 1  # image shift along the strings to the next particle
P_FORCE = 2  # 2 values: the boundary's force of the last call
P_VEL = 4  # 2 values: the velocity at the last call
P_POS = 6  # 2 values: the position at the last call
P_DT = 8
P_MODE = 9  # the mode of this particle's side (1-5)
P_NORMAL = 10  # the direction normal to its side: 0 (an x1 face) or 1 (an x2 face)
P_SIGN = 11  # its branches' outward normal times length: P_SIGN·(−ℓ2, ℓ1)
P_SIZE = 12


@njit(cache=True, inline="always")
def _segment(pos, bparams, block, nxt, px, py, s11, s22, s12):
    """The traction σ·n ℓ on the branch from one string particle to the next."""
    i = int(bparams[block + P_PARTICLE])
    j = int(bparams[nxt + P_PARTICLE])
    m = bparams[block + P_SHIFT]
    sign = bparams[block + P_SIGN]
    lx = pos[j, 0] - pos[i, 0] + m * px
    ly = pos[j, 1] - pos[i, 1] + m * py
    # outward normal times length: the branch turned by ∓90°
    nx = -sign * ly
    ny = sign * lx
    return s11 * nx + s12 * ny, s12 * nx + s22 * ny


@njit(cache=True)
def boundary_interactions(particles, cell, bparams, dt, record):
    """Apply the strings' constraints or membrane (see the module); returns
    the number of string particles that touch another particle."""
    if bparams[B_ACTIVE] == 0.0:
        return 0
    pos, vel, omega = particles.pos, particles.vel, particles.omega
    force, torque, coef = particles.force, particles.torque, particles.coef
    axis = int(bparams[B_AXIS])
    H = matmul3(cell.F, cell.H0)
    # the period along the strings (a ring has none: its shifts are 0)
    px, py = (H[0, 1 - axis], H[1, 1 - axis]) if axis < 2 else (0.0, 0.0)
    L = matmul3(cell.Fdot, inverse3(cell.F))
    spin = 0.5 * (L[1, 0] - L[0, 1])
    frictw = bparams[B_FRICTW]
    membrane = bparams[B_MODE] == 1.0 or bparams[B_MODE2] == 1.0
    if membrane:
        moved = (cell.F[0, 0] != bparams[B_LASTF] or cell.F[0, 1] != bparams[B_LASTF + 1]
                 or cell.F[1, 1] != bparams[B_LASTF + 2])  # fmt: skip
        if moved:  # one deformation step: the servo's targets moved by their rates
            bparams[B_SIGMA] += bparams[B_RATE] * dt
            bparams[B_SIGMA + 1] += bparams[B_RATE + 1] * dt
        bparams[B_LASTF] = cell.F[0, 0]
        bparams[B_LASTF + 1] = cell.F[0, 1]
        bparams[B_LASTF + 2] = cell.F[1, 1]
    s11, s22, s12 = bparams[B_SIGMA], bparams[B_SIGMA + 1], bparams[B_SIGMA + 2]
    nlow = int(bparams[B_NLOW])
    nhigh = int(bparams[B_NHIGH])
    loaded = 0
    sliding = 0
    for side in range(2):
        first = 0 if side == 0 else nlow
        count = nlow if side == 0 else nhigh
        fx_sum = fy_sum = 0.0
        tx_prev = ty_prev = 0.0
        if count > 0 and membrane:
            last = B_HEADER + (first + count - 1) * P_SIZE
            tx_prev, ty_prev = _segment(pos, bparams, last, B_HEADER + first * P_SIZE,
                                        px, py, s11, s22, s12)  # fmt: skip
        for s in range(count):
            block = B_HEADER + (first + s) * P_SIZE
            i = int(bparams[block + P_PARTICLE])
            mode = int(bparams[block + P_MODE])
            normal_axis = int(bparams[block + P_NORMAL])
            if force[i, 0] != 0.0 or force[i, 1] != 0.0:
                loaded += 1
            # the work of the last call's boundary force, once the particle has moved
            if pos[i, 0] != bparams[block + P_POS] or pos[i, 1] != bparams[block + P_POS + 1]:
                half = 0.5 * bparams[block + P_DT]
                bparams[B_WORK] += half * (
                    bparams[block + P_FORCE] * (bparams[block + P_VEL] + vel[i, 0])
                    + bparams[block + P_FORCE + 1] * (bparams[block + P_VEL + 1] + vel[i, 1])
                )
            a1, a2 = coef[i, 0], coef[i, 1]
            fcx, fcy = force[i, 0], force[i, 1]
            tx = ty = 0.0
            if membrane:
                nxt = B_HEADER + (first + (s + 1) % count) * P_SIZE
                tx, ty = _segment(pos, bparams, block, nxt, px, py, s11, s22, s12)
            if mode == 1:
                # half the traction of each adjacent branch (trapezoid rule, exact for σ uniform)
                fx = fcx + 0.5 * (tx_prev + tx)
                fy = fcy + 0.5 * (ty_prev + ty)
            else:
                stop_x = -a1 * vel[i, 0] / a2
                stop_y = -a1 * vel[i, 1] / a2
                fx, fy = stop_x, stop_y
                if mode >= 4:
                    # along its side: stopped within frictw × the normal reaction
                    normal = fcx if normal_axis == 0 else fcy
                    fct = fcy if normal_axis == 0 else fcx
                    stop = stop_y if normal_axis == 0 else stop_x
                    limit = frictw * abs(normal)
                    need = stop - fct
                    total = stop
                    if abs(need) > limit:
                        total = fct + math.copysign(limit, need)
                        sliding += 1
                    if normal_axis == 0:
                        fy = total
                    else:
                        fx = total
                if mode == 3 or mode == 5:
                    omega[i, 2] = spin
                    torque[i, 2] = 0.0
            tx_prev, ty_prev = tx, ty
            force[i, 0] = fx
            force[i, 1] = fy
            bx, by = fx - fcx, fy - fcy
            fx_sum += bx
            fy_sum += by
            bparams[block + P_FORCE] = bx
            bparams[block + P_FORCE + 1] = by
            bparams[block + P_VEL] = vel[i, 0]
            bparams[block + P_VEL + 1] = vel[i, 1]
            bparams[block + P_POS] = pos[i, 0]
            bparams[block + P_POS + 1] = pos[i, 1]
            bparams[block + P_DT] = dt
        bparams[B_FORCE + 2 * side] = fx_sum
        bparams[B_FORCE + 2 * side + 1] = fy_sum
    bparams[B_NSLIDE] = sliding
    return loaded
