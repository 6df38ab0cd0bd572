"""The time step, as one numba kernel per scene.

This file is a template. :mod:`oval_core.compose` copies it into a module of
oval's kernel cache with the import block below filled with the scene's
plugin kernels, so that numba inlines them and caches the result on disk
(numba cannot cache closures across processes; a generated module with the
chosen functions as globals is cached like any other). The block is empty
here: the template is read, never run as it is.

A step is a fixed sequence of stages (:func:`step`); the stages that the
manual documents variants of come from plugins (see
:mod:`oval_core.contracts` for their signatures):

==================  ==========================================  ===========
stage               function                                    from
==================  ==========================================  ===========
pair contacts       :func:`pair_contacts` → ``branch_vector``,  core, with
                    ``pair_contact``, ``contact_force``         boundary,
                                                                shape,
                                                                contact
boundary            ``boundary_interactions``                   boundary
walls               :func:`wall_contacts` → ``wall_planes``,    core, with
                    ``wall_contact``, ``contact_force``         boundary,
                                                                shape,
                                                                contact
body forces         ``body_forces``                             body (or
                                                                none)
control             ``cell_rate``                               control
integration         :func:`integrate`, ``rotate``               core, shape
accounting          :func:`finish_stress`, :func:`balance`,     core
                    :func:`account`
==================  ==========================================  ===========

One call of :func:`run_steps` advances the state by up to ``max_steps``
deformation steps and returns ``(status, steps_done)``; it returns early
when the neighbour list must be rebuilt, the segment's goal is reached, or
the numbers go bad. Everything per particle and per contact happens here.
"""

# the stage functions and DIM are defined by the composed import block
# ruff: noqa: F821

import math

import numpy as np
from numba import njit, prange

from oval_core.kernels.mat3 import det3, inverse3, matmul3
from oval_core.kernels.slots import (
    A_CHI1,
    A_CHI2,
    A_CHI3,
    A_CHI4,
    A_CYCLES,
    A_DRIFT,
    A_DSTEPS,
    A_KIN,
    A_LOOPS,
    A_NBOUNDARY,
    A_NCONTACT,
    A_NSLIDE,
    A_OVERLAP,
    A_PENDING,
    A_POT,
    A_PSI,
    A_SLIDE,
    A_TIMER,
    A_VISCB,
    A_VISCC,
    A_WORK,
    A_WORK_BODY,
    F_CHIMAX,
    F_DT,
    F_E0,
    F_FINALV,
    F_GOAL_START,
    F_MAXMOVE,
    F_MAXOVERLAP,
    F_REACH,
    F_RMEAN,
    F_RMIN,
    F_SKIN,
    I_ALGORI,
    I_BAD,
    I_GOAL_COMP,
    I_GOAL_STEPS,
    I_GOAL_STRESS,
    I_IUPDTM,
    I_KROTAT,
    I_LOOP,
    I_MAXLOOPS,
    I_NLOOP1,
    I_SINCE_BUILD,
    I_STIFF,
)

# --- composed imports: replaced per scene by oval_core.compose ---
# rotate, contact_force, reset_history, pair_contact, pair_gap, branch_vector,
# boundary_interactions, wall_planes, wall_contact, body_forces, cell_rate,
# pair_contact_history, pair_contact_point,
# DIM, HAS_BODY, HAS_WALLS, HAS_REACH, PERSISTENT_HISTORY, BOND_COLUMN,
# GEOMETRY_HISTORY, GEOMETRY_COLUMN, CONTACT_POINTS, THREADS, BOUNDARY_FORCES
# --- end of composed imports ---

# IEEE-safe fast-math: allow contraction and reassociation, keep NaN/Inf
# semantics so the guards below still see a NaN
FAST = {"nsz", "arcp", "contract", "afn", "reassoc"}

# status codes returned by run_steps
DONE = 0
REBUILD = 1
GOAL = 2
BAD_NUMBER = 3
OVERLAP = 4
TOO_FAST = 5
NO_CONTACTS = 6
ENERGY = 7

# component (row, column) of the six icontr/defrat entries
COMP_ROW = np.array([0, 1, 2, 0, 0, 1])
COMP_COL = np.array([0, 1, 2, 1, 2, 2])


@njit(cache=True, fastmath=FAST)
def mean_field_gradient(F, Fdot, deform):
    """L = Ḟ·F⁻¹ while the cell deforms, else 0."""
    if deform:
        return matmul3(Fdot, inverse3(F))
    return np.zeros((3, 3))


@njit(cache=True, fastmath=FAST)
def clear_forces(force, torque, stress, stiff, need_stiff):
    for i in range(force.shape[0]):
        for d in range(3):
            force[i, d] = 0.0
            torque[i, d] = 0.0
    for a in range(3):
        for b in range(3):
            stress[a, b] = 0.0
            if need_stiff:
                stiff[a, b] = 0.0


@njit(cache=True, fastmath=FAST, inline="always")
def relative_velocity(vel, omega, i, j, bx, by, bz, lg, aix, aiy, aiz, ajx, ajy, ajz):
    """Velocity of j's contact point relative to i's: the fluctuations, the
    mean field across the branch (L·b, also across periodic images; ``lg``
    is L row by row) and the rotations."""
    if DIM == 3:
        vx = vel[j, 0] - vel[i, 0] + lg[0] * bx + lg[1] * by + lg[2] * bz
        vy = vel[j, 1] - vel[i, 1] + lg[3] * bx + lg[4] * by + lg[5] * bz
        vz = vel[j, 2] - vel[i, 2] + lg[6] * bx + lg[7] * by + lg[8] * bz
        wi0, wi1, wi2 = omega[i, 0], omega[i, 1], omega[i, 2]
        wj0, wj1, wj2 = omega[j, 0], omega[j, 1], omega[j, 2]
        vx += (wj1 * ajz - wj2 * ajy) - (wi1 * aiz - wi2 * aiy)
        vy += (wj2 * ajx - wj0 * ajz) - (wi2 * aix - wi0 * aiz)
        vz += (wj0 * ajy - wj1 * ajx) - (wi0 * aiy - wi1 * aix)
        return vx, vy, vz
    wi2 = omega[i, 2]
    wj2 = omega[j, 2]
    vx = vel[j, 0] - vel[i, 0] + lg[0] * bx + lg[1] * by - wj2 * ajy + wi2 * aiy
    vy = vel[j, 1] - vel[i, 1] + lg[3] * bx + lg[4] * by + wj2 * ajx - wi2 * aix
    return vx, vy, 0.0


@njit(cache=True, fastmath=FAST)
def open_contact(contacts, e, dissipation):
    """A contact that opened loses its history and its recorded forces (not
    the shape's geometry history: that is the shape's, whatever the model's
    reset clears; outputs, which evaluate on a copy, keep it too)."""
    if GEOMETRY_HISTORY > 0:
        # a copy only when a contact opens; a model's reset may clear its whole row
        kept = contacts.hist[e, GEOMETRY_COLUMN : GEOMETRY_COLUMN + GEOMETRY_HISTORY].copy()
        reset_history(contacts.hist, e)
        contacts.hist[e, GEOMETRY_COLUMN : GEOMETRY_COLUMN + GEOMETRY_HISTORY] = kept
    else:
        reset_history(contacts.hist, e)
    clear_contact_record(contacts, e, dissipation)


@njit(cache=True, fastmath=FAST)
def clear_contact_record(contacts, e, dissipation):
    """What the core keeps of a contact: its flag, recorded forces and the
    energy it dissipated by sliding."""
    contacts.hist[e, dissipation] = 0.0
    contacts.cflag[e] = 0
    contacts.cfn[e] = 0.0
    contacts.cft[e, 0] = 0.0
    contacts.cft[e, 1] = 0.0
    contacts.cft[e, 2] = 0.0


@njit(cache=True, fastmath=FAST)
def release_contact(contacts, e, dissipation):
    """A contact model with a reach: a pair that stopped being a contact (apart,
    not bonded) but is still within the reach loses its flag and recorded
    forces; its history too, unless the model keeps it (PERSISTENT_HISTORY)."""
    if PERSISTENT_HISTORY:
        clear_contact_record(contacts, e, dissipation)
    else:
        open_contact(contacts, e, dissipation)


@njit(cache=True, fastmath=FAST)
def pair_contacts(p, c, cell, mparams, fpar, acc, L, need_stiff, need_balance, record, work):
    """Stage 1: every candidate pair — geometry, force, stress (manual
    §8.1.14–16; σ = −(1/V) Σ f ⊗ l, here not yet divided by V).

    Returns the index of the contact with the largest overlap beyond the
    guard (or −1) and its overlap over the smaller radius.

    With a contact model that declares a reach (HAS_REACH, a compile-time
    constant) every pair whose gap is within ``fpar[F_REACH]`` is handed to
    the model (``overlap`` = −gap) and its force applied; only a touching
    pair, or one the model marks bonded (history column BOND_COLUMN > 0),
    is a contact: flagged, counted (ntacts, chi1's mean force, the mean
    overlap) and listed. A pair beyond the reach loses its history.

    With a shape of CONTACT_POINTS = K > 1 the neighbour list holds each
    pair K times in a row (:func:`oval_core.kernels.neighbours.repeat_points`)
    and entry e is its point (e − start[i]) mod K: compose writes the shape's
    ``pair_contact_point`` call in place of ``pair_contact``'s (the line after
    POINT_CALL; a branch here, even one numba prunes, changes the one-point
    kernel's machine code and its last bits). Each point has its own flag,
    history, force, stress and energy, so ntacts counts contact points.
    """
    H = matmul3(cell.F, cell.H0)
    hcell = (H[0, 0], H[0, 1], H[0, 2], H[1, 0], H[1, 1], H[1, 2], H[2, 0], H[2, 1], H[2, 2])
    lg = (L[0, 0], L[0, 1], L[0, 2], L[1, 0], L[1, 1], L[1, 2], L[2, 0], L[2, 1], L[2, 2])
    (s00, s01, s02, s10, s11, s12, s20, s21, s22, pot, slide, viscc, fsum, viscsum, oversum,
     ncontact, nslide, max_overlap_ratio, worst) = pair_range(
        p, c, hcell, lg, mparams, fpar, need_stiff, need_balance, record,
        0, p.pos.shape[0], p.force, p.torque, cell.stiff,
    )  # fmt: skip
    stress = cell.stress
    stress[0, 0] += s00
    stress[0, 1] += s01
    stress[0, 2] += s02
    stress[1, 0] += s10
    stress[1, 1] += s11
    stress[1, 2] += s12
    stress[2, 0] += s20
    stress[2, 1] += s21
    stress[2, 2] += s22
    acc[A_SLIDE] += slide
    acc[A_VISCC] += viscc
    acc[A_POT] = pot
    acc[A_NCONTACT] = ncontact
    acc[A_NSLIDE] = nslide
    acc[A_OVERLAP] = oversum / ncontact if ncontact > 0 else 0.0
    return worst, max_overlap_ratio, fsum, viscsum


@njit(cache=True, fastmath=FAST, inline="always")
def pair_range(p, c, hcell, lg, mparams, fpar, need_stiff, need_balance, record, lo, hi,
               force, torque, stiff):  # fmt: skip
    """The pairs of particles ``lo`` ≤ i < ``hi`` (:func:`pair_contacts`):
    forces and torques added to ``force``/``torque`` (n, 3), the stiffness to
    ``stiff`` (3, 3); returns the nine stress sums, pot, slide, viscc, fsum,
    viscsum, oversum, ncontact, nslide, the largest overlap ratio beyond the
    guard and its contact (or −1)."""
    pos, vel, omega = p.pos, p.vel, p.omega
    mass, radius, params, orient = p.mass, p.radius, p.params, p.orient
    start, nb_j, nb_k, hist, cflag = c.start, c.nb_j, c.nb_k, c.hist, c.cflag
    dt = fpar[F_DT]
    # the core's own last history column: the energy this contact has
    # dissipated by sliding since it formed (for plots of dissipation)
    dissipation = hist.shape[1] - 1
    overlap_limit = fpar[F_MAXOVERLAP]
    s00 = s01 = s02 = s10 = s11 = s12 = s20 = s21 = s22 = 0.0
    pot = slide = viscc = fsum = viscsum = oversum = 0.0
    ncontact = 0
    nslide = 0
    max_overlap_ratio = 0.0
    worst = -1
    reach = fpar[F_REACH]
    for i in range(lo, hi):
        xi0, xi1, xi2 = pos[i, 0], pos[i, 1], pos[i, 2]
        for e in range(start[i], start[i + 1]):
            j = nb_j[e]
            bx, by, bz = branch_vector(
                pos[j, 0] - xi0, pos[j, 1] - xi1, pos[j, 2] - xi2,
                nb_k[e, 0], nb_k[e, 1], nb_k[e, 2], hcell, DIM,
            )  # fmt: skip
            if HAS_REACH:
                touching, overlap, nx, ny, nz, aix, aiy, aiz, ajx, ajy, ajz, rcurv = pair_gap(
                    params, orient, i, j, bx, by, bz
                )
                if not touching and not overlap >= -reach:
                    # beyond the reach: no interaction, no history kept
                    if cflag[e] != 0 or PERSISTENT_HISTORY:
                        open_contact(c, e, dissipation)
                    continue
            else:
                if GEOMETRY_HISTORY > 0:  # a shape that keeps per-contact geometry
                    touching, overlap, nx, ny, nz, aix, aiy, aiz, ajx, ajy, ajz, rcurv = (
                        pair_contact_history(params, orient, i, j, bx, by, bz, hist, e,
                                             GEOMETRY_COLUMN)
                    )  # fmt: skip
                else:
                    # compose puts a multi-point shape's pair_contact_point here (POINT_CALL)
                    touching, overlap, nx, ny, nz, aix, aiy, aiz, ajx, ajy, ajz, rcurv = (
                        pair_contact(params, orient, i, j, bx, by, bz)
                    )
                if not touching:
                    if cflag[e] != 0:
                        open_contact(c, e, dissipation)
                    continue
            vx, vy, vz = relative_velocity(
                vel, omega, i, j, bx, by, bz, lg, aix, aiy, aiz, ajx, ajy, ajz
            )
            vn = vx * nx + vy * ny + vz * nz
            fn, ftx, fty, ftz, sliding, energy, dslide, dvisc, kn, kt, fvisc = contact_force(
                overlap, rcurv, mass[i], mass[j], vn, vx - vn * nx, vy - vn * ny, vz - vn * nz,
                nx, ny, nz, hist, e, dt, mparams,
            )  # fmt: skip
            active = True
            if HAS_REACH:
                active = touching or (BOND_COLUMN >= 0 and hist[e, BOND_COLUMN] > 0.0)
            if active:
                cflag[e] = 2 if sliding else 1
            elif cflag[e] != 0:
                release_contact(c, e, dissipation)
            if record:
                c.cfn[e] = fn
                c.cft[e, 0], c.cft[e, 1], c.cft[e, 2] = ftx, fty, ftz
                c.cnorm[e, 0], c.cnorm[e, 1], c.cnorm[e, 2] = nx, ny, nz
                c.carm[e, 0], c.carm[e, 1], c.carm[e, 2] = aix, aiy, aiz
            # force on j (and −f on i)
            fx = fn * nx + ftx
            fy = fn * ny + fty
            fz = fn * nz + ftz
            force[j, 0] += fx
            force[j, 1] += fy
            force[i, 0] -= fx
            force[i, 1] -= fy
            torque[j, 2] += ajx * fy - ajy * fx
            torque[i, 2] -= aix * fy - aiy * fx
            s00 -= fx * bx
            s01 -= fx * by
            s10 -= fy * bx
            s11 -= fy * by
            if DIM == 3:
                force[j, 2] += fz
                force[i, 2] -= fz
                torque[j, 0] += ajy * fz - ajz * fy
                torque[j, 1] += ajz * fx - ajx * fz
                torque[i, 0] -= aiy * fz - aiz * fy
                torque[i, 1] -= aiz * fx - aix * fz
                s02 -= fx * bz
                s12 -= fy * bz
                s20 -= fz * bx
                s21 -= fz * by
                s22 -= fz * bz
            if need_stiff:
                add_stiffness(stiff, nx, ny, nz, bx, by, bz, kn, kt)
            pot += energy
            if dslide > 0.0:
                slide += dslide
                if active:
                    hist[e, dissipation] += dslide
            viscc += dvisc
            if not active:
                continue
            if need_balance:
                fsum += math.sqrt(fx * fx + fy * fy + fz * fz)
                viscsum += fvisc
            ncontact += 1
            nslide += sliding
            oversum += overlap
            # runaway overlap guard; a NaN in the forces is caught when the
            # positions are integrated
            smaller = min(radius[i], radius[j])
            if overlap > overlap_limit * smaller and overlap / smaller > max_overlap_ratio:
                max_overlap_ratio = overlap / smaller
                worst = e
    return (s00, s01, s02, s10, s11, s12, s20, s21, s22, pot, slide, viscc, fsum, viscsum,
            oversum, ncontact, nslide, max_overlap_ratio, worst)  # fmt: skip


@njit(cache=True, fastmath=FAST, inline="always")
def add_thread_forces(force, torque, work, lo, hi):
    """Add the force and torque buffers of threads 1, 2, … (in that order)
    into rows ``lo`` ≤ i < ``hi`` of ``force``/``torque`` and zero them for
    the next step; thread s wrote only rows ≥ bounds[s] (its i and their
    partners j > i)."""
    bounds, fbuf, tbuf = work[0], work[1], work[2]
    for i in range(max(lo, bounds[1]), hi):
        for s in range(1, THREADS):
            if i >= bounds[s]:
                for d in range(3):
                    force[i, d] += fbuf[s, i, d]
                    torque[i, d] += tbuf[s, i, d]
                    fbuf[s, i, d] = 0.0
                    tbuf[s, i, d] = 0.0


@njit(cache=True, fastmath=FAST, parallel=True)
def reduce_forces(force, torque, work):
    """:func:`add_thread_forces` over all particles, in parallel."""
    n = force.shape[0]
    for t in prange(THREADS):
        add_thread_forces(force, torque, work, t * n // THREADS, (t + 1) * n // THREADS)


#: columns of the per-thread sums of :func:`pair_contacts_threaded`
PAIR_SUMS = 19


@njit(cache=True, inline="always")
def store_row(row, part):
    """The 19 values :func:`pair_range` returns into one row of floats."""
    row[0], row[1], row[2], row[3], row[4] = part[0], part[1], part[2], part[3], part[4]
    row[5], row[6], row[7], row[8], row[9] = part[5], part[6], part[7], part[8], part[9]
    row[10], row[11], row[12], row[13] = part[10], part[11], part[12], part[13]
    row[14], row[15], row[16], row[17], row[18] = part[14], part[15], part[16], part[17], part[18]


@njit(cache=True, fastmath=FAST, parallel=True)
def pair_contacts_threaded(p, c, cell, mparams, fpar, acc, L, need_stiff, need_balance, record,
                           work):  # fmt: skip
    """:func:`pair_contacts` on THREADS threads, race-free and the same bits
    for a given THREADS however the threads are scheduled.

    Thread t takes the particles i of ``bounds[t]`` ≤ i < ``bounds[t+1]``
    (ranges of about equal pair counts, :func:`thread_work`) and adds its
    forces and torques (on i and on its partners j) into its own buffers
    ``fbuf[t]``/``tbuf[t]`` — thread 0 into ``p.force``/``p.torque``
    themselves, which no other thread writes here — its stiffness into
    ``sbuf[t]`` and its scalar sums into row t of ``sums``; each contact's
    history belongs to its i, so to one thread. The scalar sums are added
    here in thread order; the force buffers by :func:`add_thread_forces`,
    after this stage (:func:`reduce_forces`) or, when nothing reads the
    forces before the integration, inside it. The summation order differs
    from one thread's, so results differ from it by round-off only.
    """
    bounds, fbuf, tbuf, sbuf, sums, _ = work
    force, torque, stiff = p.force, p.torque, cell.stiff
    H = matmul3(cell.F, cell.H0)
    hcell = (H[0, 0], H[0, 1], H[0, 2], H[1, 0], H[1, 1], H[1, 2], H[2, 0], H[2, 1], H[2, 2])
    lg = (L[0, 0], L[0, 1], L[0, 2], L[1, 0], L[1, 1], L[1, 2], L[2, 0], L[2, 1], L[2, 2])
    for t in prange(THREADS):
        own_stiff = sbuf[t]
        if need_stiff:
            own_stiff[:, :] = 0.0
        # thread 0 adds into the forces themselves: no other thread writes them here
        own_force = force if t == 0 else fbuf[t]
        own_torque = torque if t == 0 else tbuf[t]
        part = pair_range(
            p, c, hcell, lg, mparams, fpar, need_stiff, need_balance, record,
            bounds[t], bounds[t + 1], own_force, own_torque, own_stiff,
        )  # fmt: skip
        store_row(sums[t], part)
    total = sums[THREADS]  # the last row: the totals
    total[:] = 0.0
    worst = -1
    max_overlap_ratio = 0.0
    for t in range(THREADS):
        for k in range(18):
            total[k] += sums[t, k]
        # the first largest, as one thread finds it
        if sums[t, 18] >= 0 and sums[t, 17] > max_overlap_ratio:
            max_overlap_ratio = sums[t, 17]
            worst = int(sums[t, 18])
        if need_stiff:
            for a in range(3):
                for b in range(3):
                    stiff[a, b] += sbuf[t, a, b]
    stress = cell.stress
    for a in range(3):
        for b in range(3):
            stress[a, b] += total[3 * a + b]
    ncontact = int(total[15])
    acc[A_SLIDE] += total[10]
    acc[A_VISCC] += total[11]
    acc[A_POT] = total[9]
    acc[A_NCONTACT] = ncontact
    acc[A_NSLIDE] = total[16]
    acc[A_OVERLAP] = total[14] / ncontact if ncontact > 0 else 0.0
    return worst, max_overlap_ratio, total[12], total[13]


@njit(cache=True, fastmath=FAST, inline="always")
def add_stiffness(stiff, nx, ny, nz, bx, by, bz, kn, kt):
    """Affine stiffness estimate for the servo: Σ k (n_a l_b)² + kt (1 − n_a²) l_b²."""
    n_c = (nx, ny, nz)
    b_c = (bx, by, bz)
    for a in range(3):
        na2 = n_c[a] * n_c[a]
        for b in range(3):
            stiff[a, b] += (kn * na2 + kt * (1.0 - na2)) * (b_c[b] * b_c[b])


@njit(cache=True, fastmath=FAST)
def wall_normal_stress(stress, work_stress, plane, wforce):
    """The stress the walls report and the servo holds (manual §7.3): keep
    the average stress from the moments of all contact forces in
    ``work_stress`` (its power is the boundary work), and in ``stress`` make
    each walled direction's normal component the mean of its two walls'
    normal forces over their area, −(f_lo·n_lo + f_hi·n_hi) / 2A (as sums
    before the division by V = A·width). Walls come in pairs, the face
    through the origin first."""
    for a in range(3):
        for b in range(3):
            work_stress[a, b] = stress[a, b]
    for k in range(0, plane.shape[0], 2):
        nx, ny, nz = plane[k, 3], plane[k, 4], plane[k, 5]
        # the direction: the largest component of the normal (exact for
        # F upper triangular: the normal of the x2 face is e2, of the x3 face e3)
        d = 0
        if abs(ny) > abs(nx) and abs(ny) >= abs(nz):
            d = 1
        elif abs(nz) > abs(nx) and abs(nz) > abs(ny):
            d = 2
        width = plane[k + 1, 0] * nx + plane[k + 1, 1] * ny + plane[k + 1, 2] * nz
        push = (
            wforce[k, 0] * nx
            + wforce[k, 1] * ny
            + wforce[k, 2] * nz
            - (wforce[k + 1, 0] * nx + wforce[k + 1, 1] * ny + wforce[k + 1, 2] * nz)
        )
        stress[d, d] = -0.5 * push * width


#: a wall has infinite mass: the contact model's reduced mass of the pair
#: (for contact damping) is the particle's, to 1e-15
WALL_MASS = 1e15


@njit(cache=True, fastmath=FAST)
def wall_contacts(p, walls, cell, bparams, fpar, acc, L, need_stiff, move):
    """Stage 2b, rigid walls (manual §7.3): every particle against every wall
    at its surface, through the shape's ``wall_contact`` and the scene's
    contact model with the wall friction ``frictw`` (§8.1.17).

    A wall is a body of infinite mass whose points move with the mean field
    (a wall point x moves at L·x, so the walls follow F); the velocity of
    the particle's contact point relative to the wall is u + ω × a − L·a (u
    the fluctuating velocity, a the arm from the centre to the contact
    point on the wall). The wall's force f adds f ⊗ a to the stress sum (the
    moment about the centre of a force from outside, as −f ⊗ l is a pair's),
    so V σ:L is the walls' work and the energy balance closes. With ``move``
    False (an evaluation for output) the walls' history is left as it was.
    Returns the number of wall contacts.
    """
    pos, vel, omega, force, torque = p.pos, p.vel, p.omega, p.force, p.torque
    mass, params, orient = p.mass, p.params, p.orient
    plane, hist, flag, wforce = walls.plane, walls.hist, walls.flag, walls.force
    nwall = plane.shape[0]
    dt = fpar[F_DT]
    H = matmul3(cell.F, cell.H0)
    hcell = (H[0, 0], H[0, 1], H[0, 2], H[1, 0], H[1, 1], H[1, 2], H[2, 0], H[2, 1], H[2, 2])
    wall_planes(hcell, bparams, plane)
    if not move:
        saved_hist = hist.copy()
        saved_flag = flag.copy()
    dissipation = hist.shape[1] - 1
    stress, stiff = cell.stress, cell.stiff
    pot = slide = viscc = 0.0
    count = 0
    for k in range(nwall):
        px, py, pz = plane[k, 0], plane[k, 1], plane[k, 2]
        nx, ny, nz = plane[k, 3], plane[k, 4], plane[k, 5]
        fwx = fwy = fwz = 0.0
        for i in range(pos.shape[0]):
            distance = (pos[i, 0] - px) * nx + (pos[i, 1] - py) * ny + (pos[i, 2] - pz) * nz
            touching, overlap, ax, ay, az, rcurv = wall_contact(
                params, orient, i, nx, ny, nz, distance
            )
            e = i * nwall + k
            if not touching:
                if flag[e] != 0:
                    reset_history(hist, e)
                    hist[e, dissipation] = 0.0
                    flag[e] = 0
                continue
            # the particle's contact point relative to the wall's: u + ω × a − L·a
            if DIM == 3:
                wx, wy, wz = omega[i, 0], omega[i, 1], omega[i, 2]
                vx = vel[i, 0] + wy * az - wz * ay - (L[0, 0] * ax + L[0, 1] * ay + L[0, 2] * az)
                vy = vel[i, 1] + wz * ax - wx * az - (L[1, 0] * ax + L[1, 1] * ay + L[1, 2] * az)
                vz = vel[i, 2] + wx * ay - wy * ax - (L[2, 0] * ax + L[2, 1] * ay + L[2, 2] * az)
            else:
                wz = omega[i, 2]
                vx = vel[i, 0] - wz * ay - (L[0, 0] * ax + L[0, 1] * ay)
                vy = vel[i, 1] + wz * ax - (L[1, 0] * ax + L[1, 1] * ay)
                vz = 0.0
            vn = vx * nx + vy * ny + vz * nz
            fn, ftx, fty, ftz, sliding, energy, dslide, dvisc, kn, kt, fvisc = contact_force(
                overlap, rcurv, WALL_MASS * mass[i], mass[i], vn, vx - vn * nx, vy - vn * ny,
                vz - vn * nz, nx, ny, nz, hist, e, dt, walls.wparams,
            )  # fmt: skip
            flag[e] = 2 if sliding else 1
            fx = fn * nx + ftx
            fy = fn * ny + fty
            fz = fn * nz + ftz if DIM == 3 else 0.0
            force[i, 0] += fx
            force[i, 1] += fy
            torque[i, 2] += ax * fy - ay * fx
            stress[0, 0] += fx * ax
            stress[0, 1] += fx * ay
            stress[1, 0] += fy * ax
            stress[1, 1] += fy * ay
            if DIM == 3:
                force[i, 2] += fz
                torque[i, 0] += ay * fz - az * fy
                torque[i, 1] += az * fx - ax * fz
                stress[0, 2] += fx * az
                stress[1, 2] += fy * az
                stress[2, 0] += fz * ax
                stress[2, 1] += fz * ay
                stress[2, 2] += fz * az
            if need_stiff:
                add_stiffness(stiff, nx, ny, nz, ax, ay, az, kn, kt)
            fwx += fx
            fwy += fy
            fwz += fz
            pot += energy
            if dslide > 0.0:
                slide += dslide
                hist[e, dissipation] += dslide
            viscc += dvisc
            count += 1
        wforce[k, 0], wforce[k, 1], wforce[k, 2] = fwx, fwy, fwz
    acc[A_POT] += pot
    acc[A_SLIDE] += slide
    acc[A_VISCC] += viscc
    wall_normal_stress(stress, walls.work_stress, plane, wforce)
    if not move:
        hist[:, :] = saved_hist
        flag[:] = saved_flag
    return count


@njit(cache=True, fastmath=FAST)
def add_body_forces(force, body):
    """Stage 3, body forces: the plugin's per-particle forces join the contacts'."""
    for i in range(force.shape[0]):
        for d in range(DIM):
            force[i, d] += body[i, d]


@njit(cache=True, fastmath=FAST)
def cell_volume(F, H0):
    """Present volume of the cell (area in 2D)."""
    H = matmul3(F, H0)
    if DIM == 3:
        return abs(det3(H))
    return abs(H[0, 0] * H[1, 1] - H[0, 1] * H[1, 0])


@njit(cache=True, fastmath=FAST)
def finish_stress(stress, stiff, F, H0, acc, need_stiff, integrate, work_stress):
    """Divide the summed stress (and stiffness) by the volume; complete the
    boundary work of the last deformation with the stress after it.

    ``work_stress`` is the stress whose power V σ:L is the boundary work:
    ``stress`` itself, or with rigid walls the average stress from the
    moments of every contact force (``stress`` then holds the walls' own
    normal stresses in the walled directions, see :func:`wall_contacts`)."""
    volume = cell_volume(F, H0)
    inv_volume = 1.0 / volume
    if HAS_WALLS:
        for a in range(3):
            for b in range(3):
                work_stress[a, b] *= inv_volume
    for a in range(3):
        for b in range(3):
            stress[a, b] *= inv_volume
            if need_stiff:
                stiff[a, b] *= inv_volume
    if integrate:
        # the second half of the last deformation's work (see deform_cell)
        pending = 0.0
        for a in range(3):
            for b in range(3):
                pending += work_stress[a, b] * acc[A_PENDING + 3 * a + b]
                acc[A_PENDING + 3 * a + b] = 0.0
        acc[A_WORK] += 0.5 * pending
    return volume


@njit(cache=True, fastmath=FAST)
def balance(force, torque, acc, rmean, fsum):
    """Force and moment imbalance chi1, chi2 (manual §10.3.5, 10.3.9);
    returns the mean contact force."""
    n = force.shape[0]
    ncontact = acc[A_NCONTACT]
    fmean = fsum / ncontact if ncontact > 0 else 0.0
    imbalance = 0.0
    moment_imbalance = 0.0
    for i in range(n):
        imbalance += math.sqrt(force[i, 0] ** 2 + force[i, 1] ** 2 + force[i, 2] ** 2)
        moment_imbalance += math.sqrt(torque[i, 0] ** 2 + torque[i, 1] ** 2 + torque[i, 2] ** 2)
    if fmean > 0.0:
        acc[A_CHI1] = imbalance / n / fmean
        acc[A_CHI2] = moment_imbalance / n / (fmean * rmean)
    else:
        acc[A_CHI1] = 0.0
        acc[A_CHI2] = 0.0
    return fmean


@njit(cache=True, fastmath=FAST)
def deform_cell(cell, ctl, acc, dt, volume, work_stress):
    """Stage 4, control: the control plugin sets Ḟ (manual §8.2.1–2); the
    work of the boundary stresses (eq. 13), V σ:L dt, by the trapezoid
    rule: half with the stress before this deformation, half with the
    stress after it (added by :func:`finish_stress` at the next step).
    Returns the affine map of the step, F_next·F⁻¹, and F_next."""
    acc[A_PSI] = cell_rate(
        cell.stress, cell.stiff, cell.F, cell.Fdot, ctl.mask, ctl.rate, ctl.target, ctl.cparams,
        dt, DIM,
    )  # fmt: skip
    L = matmul3(cell.Fdot, inverse3(cell.F))
    work = 0.0
    for a in range(3):
        for b in range(3):
            work += work_stress[a, b] * L[a, b]
            acc[A_PENDING + 3 * a + b] = volume * L[a, b] * dt
    acc[A_WORK] += 0.5 * volume * work * dt
    F_next = cell.F + cell.Fdot * dt
    return matmul3(F_next, inverse3(cell.F)), F_next, L


@njit(cache=True, fastmath=FAST)
def integrate(p, fpar, ipar, acc, affine, L, record, work, pending):
    """Stage 5, integration: leapfrog translation with body damping relative
    to the mean field (implicit at the mid-step velocity; coefficients per
    particle), positions by the cell's affine map plus the fluctuation, then
    the shape's rotation integrator.

    Returns (status, kinetic energy, body damping force sum, largest move²).
    One thread (``work`` and ``pending`` are unused; see :func:`integrate_threaded`).
    """
    dt = fpar[F_DT]
    krotat = ipar[I_KROTAT]
    fix_rot = krotat == 1 or krotat == 3
    fix_move = krotat == 2 or krotat == 3
    bad, kin, viscb, damp_force, max_move2, body_work = translate_range(
        p, dt, fix_move, affine, record, 0, p.pos.shape[0]
    )
    if bad >= 0:
        ipar[I_BAD] = bad
        return BAD_NUMBER, kin, damp_force, max_move2
    wx = 0.5 * (L[2, 1] - L[1, 2])
    wy = 0.5 * (L[0, 2] - L[2, 0])
    wz = 0.5 * (L[1, 0] - L[0, 1])
    dissipated, kinetic = rotate(
        p.orient, p.omega, p.torque, p.inertia, p.coef, dt, wx, wy, wz, fix_rot
    )
    acc[A_VISCB] += viscb + dissipated
    acc[A_WORK_BODY] += body_work
    return DONE, kin + kinetic, damp_force, max_move2


@njit(cache=True, fastmath=FAST, inline="always")
def translate_range(p, dt, fix_move, affine, record, lo, hi):
    """The translation of particles ``lo`` ≤ i < ``hi`` (:func:`integrate`).

    Returns (the first particle whose position went bad or −1, kinetic
    energy, body damping dissipation, body damping force sum, largest move²,
    body-force work); it stops at a bad particle."""
    pos, vel, force, coef, mass = p.pos, p.vel, p.force, p.coef, p.mass
    kin = viscb = damp_force = max_move2 = body_work = 0.0
    body = p.body
    for i in range(lo, hi):
        ux = uy = uz = 0.0
        if fix_move:
            vel[i, 0] = vel[i, 1] = vel[i, 2] = 0.0
        else:
            a1, a2, eta = coef[i, 0], coef[i, 1], coef[i, 2]
            ox, oy, oz = vel[i, 0], vel[i, 1], vel[i, 2]
            ux = ox * a1 + force[i, 0] * a2
            uy = oy * a1 + force[i, 1] * a2
            if DIM == 3:
                uz = oz * a1 + force[i, 2] * a2
            vel[i, 0], vel[i, 1], vel[i, 2] = ux, uy, uz
            mx, my, mz = 0.5 * (ox + ux), 0.5 * (oy + uy), 0.5 * (oz + uz)
            mid2 = mx * mx + my * my + mz * mz
            viscb += eta * mid2 * dt
            if record:
                damp_force += eta * math.sqrt(mid2)
            kin += 0.5 * mass[i] * mid2
            if HAS_BODY:
                # the body force's work at the mid-step velocity
                body_work += (body[i, 0] * mx + body[i, 1] * my + body[i, 2] * mz) * dt
        x0, x1, x2 = pos[i, 0], pos[i, 1], pos[i, 2]
        y0 = affine[0, 0] * x0 + affine[0, 1] * x1 + affine[0, 2] * x2 + ux * dt
        y1 = affine[1, 0] * x0 + affine[1, 1] * x1 + affine[1, 2] * x2 + uy * dt
        y2 = affine[2, 0] * x0 + affine[2, 1] * x1 + affine[2, 2] * x2 + uz * dt
        max_move2 = max(max_move2, (ux * ux + uy * uy + uz * uz) * dt * dt)
        pos[i, 0], pos[i, 1], pos[i, 2] = y0, y1, y2
        if not (y0 == y0 and y1 == y1 and y2 == y2):
            return i, kin, viscb, damp_force, max_move2, body_work
    return -1, kin, viscb, damp_force, max_move2, body_work


@njit(cache=True, fastmath=FAST, parallel=True)
def integrate_threaded(p, fpar, ipar, acc, affine, L, record, work, pending):
    """:func:`integrate` on THREADS threads: thread t moves the particles of
    its t-th of the range (translation, then the shape's rotation integrator
    on its slice of the arrays) and keeps its sums in row t of ``isums``;
    the sums are added in thread order (the same bits for a given THREADS).
    With ``pending`` the pair stage's thread buffers are first added into
    the forces of those particles (one parallel loop fewer per step)."""
    isums = work[5]
    dt = fpar[F_DT]
    krotat = ipar[I_KROTAT]
    fix_rot = krotat == 1 or krotat == 3
    fix_move = krotat == 2 or krotat == 3
    wx = 0.5 * (L[2, 1] - L[1, 2])
    wy = 0.5 * (L[0, 2] - L[2, 0])
    wz = 0.5 * (L[1, 0] - L[0, 1])
    n = p.pos.shape[0]
    for t in prange(THREADS):
        lo = t * n // THREADS
        hi = (t + 1) * n // THREADS
        if pending:
            add_thread_forces(p.force, p.torque, work, lo, hi)
        moved = translate_range(p, dt, fix_move, affine, record, lo, hi)
        row = isums[t]
        row[0], row[1], row[2] = moved[0], moved[1], moved[2]
        row[3], row[4], row[5] = moved[3], moved[4], moved[5]
        row[6] = row[7] = 0.0
        if moved[0] < 0:
            turned = rotate(
                p.orient[lo:hi], p.omega[lo:hi], p.torque[lo:hi], p.inertia[lo:hi],
                p.coef[lo:hi], dt, wx, wy, wz, fix_rot,
            )  # fmt: skip
            row[6], row[7] = turned[0], turned[1]
    kin = viscb = damp_force = max_move2 = body_work = dissipated = kinetic = 0.0
    for t in range(THREADS):
        if isums[t, 0] >= 0:
            ipar[I_BAD] = int(isums[t, 0])
            return BAD_NUMBER, kin, damp_force, max_move2
        kin += isums[t, 1]
        viscb += isums[t, 2]
        damp_force += isums[t, 3]
        max_move2 = max(max_move2, isums[t, 4])
        body_work += isums[t, 5]
        dissipated += isums[t, 6]
        kinetic += isums[t, 7]
    acc[A_VISCB] += viscb + dissipated
    acc[A_WORK_BODY] += body_work
    return DONE, kin + kinetic, damp_force, max_move2


@njit(cache=True)
def no_reduction(force, torque, work):
    """One thread: no buffers to add."""


#: the stages that differ with the thread count: one thread runs the plain
#: loops (no parallel code is compiled), more run the threaded ones
if THREADS > 1:
    pair_stage = pair_contacts_threaded
    integrate_stage = integrate_threaded
    reduce_stage = reduce_forces
else:
    pair_stage = pair_contacts
    integrate_stage = integrate
    reduce_stage = no_reduction


@njit(cache=True)
def thread_work(start):
    """The per-thread arrays of the threaded stages, for one neighbour list:
    ``bounds`` (THREADS + 1,) int64, thread t's particles i of bounds[t] ≤ i <
    bounds[t+1], cut so that each has about the same number of candidate
    pairs; ``fbuf``, ``tbuf`` (THREADS, n, 3) each thread's forces and
    torques (kept zero between steps; thread 0 adds into the forces
    themselves and leaves its own zero); ``sbuf`` (THREADS, 3, 3) stiffness;
    ``sums`` (THREADS + 1, PAIR_SUMS) and ``isums`` (THREADS, 8) scalar sums
    (the last row of ``sums``: their totals).
    With one thread all are empty."""
    n = start.shape[0] - 1
    threads = THREADS if THREADS > 1 else 0
    bounds = np.zeros(threads + 1, dtype=np.int64)
    if threads > 0:
        pairs = start[n]
        for t in range(1, threads):
            bounds[t] = min(np.searchsorted(start, (t * pairs) // threads), n)
            bounds[t] = max(bounds[t], bounds[t - 1])
        bounds[threads] = n
    fbuf = np.zeros((threads, n if threads else 0, 3))
    tbuf = np.zeros((threads, n if threads else 0, 3))
    sums = np.zeros((threads + 1 if threads else 0, PAIR_SUMS))
    return bounds, fbuf, tbuf, np.zeros((threads, 3, 3)), sums, np.zeros((threads, 8))


@njit(cache=True, fastmath=FAST)
def account(acc, fpar, ipar, n, kin, damp_force, max_move2, fmean, viscsum, record):
    """Stage 6, accounting after the move: energies, chi3/chi4, the drift of
    the neighbour list and the guards on runaway energy and speed."""
    acc[A_KIN] = kin
    # kinetic energy can never exceed what the run was given (the start's
    # stored and kinetic energy plus the boundary and body-force work): if it
    # does, the integration is unstable
    budget = fpar[F_E0] + acc[A_WORK] + acc[A_WORK_BODY]
    scale = abs(fpar[F_E0]) + abs(acc[A_WORK]) + abs(acc[A_WORK_BODY])
    if HAS_REACH:
        # a cohesive law's stored energy may be negative: the kinetic energy
        # may grow by what the stored energy fell below zero (E0 + W − pot).
        # That bound is then a small difference of large energies, so the
        # guard allows the negative energy once more: a stable bonded pair
        # near rest is no runaway, an instability still doubles past it
        budget -= 2.0 * min(acc[A_POT], 0.0)
        scale += abs(acc[A_POT])
    if kin > 2.0 * max(budget, 0.0) + 1e-12 * scale + 1e-300:
        ipar[I_BAD] = -1
        return ENERGY
    if record:
        ncontact = acc[A_NCONTACT]
        if fmean > 0.0:
            acc[A_CHI3] = (viscsum / ncontact) / fmean
            acc[A_CHI4] = damp_force / n / fmean
        else:
            acc[A_CHI3] = 0.0
            acc[A_CHI4] = 0.0
    acc[A_CYCLES] += 1.0
    acc[A_DRIFT] += math.sqrt(max_move2)
    if max_move2 > (fpar[F_MAXMOVE] * fpar[F_RMIN]) ** 2:
        ipar[I_BAD] = -1
        return TOO_FAST
    return DONE


@njit(cache=True, fastmath=FAST)
def step(state, deform, move, record, work):
    """One time step: the stages in their fixed order.

    With ``move`` False only the forces, the stress and the balance
    measures are computed (the state does not move). With ``record`` the
    per-contact arrays (forces, normals, arms) are written for output;
    otherwise only the history and the contact flag are kept. Returns a
    status code (DONE or an error code). Only this function and
    :func:`run_steps` take the whole state: each stage gets the arrays it
    uses (a tuple of arrays costs a reference count per array and call).
    ``work`` is :func:`thread_work` of the present neighbour list.
    """
    p, cell, fpar, ipar, acc = state.particles, state.cell, state.fpar, state.ipar, state.acc
    dt = fpar[F_DT]
    need_stiff = deform and ipar[I_STIFF] == 1
    need_balance = record or ipar[I_ALGORI] == 2
    L = mean_field_gradient(cell.F, cell.Fdot, deform)
    clear_forces(p.force, p.torque, cell.stress, cell.stiff, need_stiff)
    # 1 pair contacts, 2 boundary interactions (and walls), 3 body forces
    worst, ratio, fsum, viscsum = pair_stage(
        p, state.contacts, cell, state.mparams, fpar, acc, L, need_stiff, need_balance, record,
        work,
    )  # fmt: skip
    # with threads: the other threads' forces join now, or, when nothing reads
    # the forces before the integration, inside it
    pending = THREADS > 1 and move and not need_balance and not BOUNDARY_FORCES
    if THREADS > 1 and not pending:
        reduce_stage(p.force, p.torque, work)
    acc[A_NBOUNDARY] = boundary_interactions(p, cell, state.bparams, dt, record)
    if HAS_WALLS:
        acc[A_NBOUNDARY] += wall_contacts(
            p, state.walls, cell, state.bparams, fpar, acc, L, need_stiff, move
        )
    if HAS_BODY:
        body_forces(p, cell, state.fparams, dt)
        add_body_forces(p.force, p.body)
    work_stress = state.walls.work_stress if HAS_WALLS else cell.stress
    volume = finish_stress(
        cell.stress, cell.stiff, cell.F, cell.H0, acc, need_stiff, move, work_stress
    )
    if ratio > fpar[F_MAXOVERLAP]:
        if pending:
            reduce_stage(p.force, p.torque, work)
        ipar[I_BAD] = worst
        return OVERLAP
    fmean = balance(p.force, p.torque, acc, fpar[F_RMEAN], fsum) if need_balance else 0.0
    if not move:
        return DONE
    # 4 control, 5 integration, 6 accounting
    if deform:
        affine, F_next, L = deform_cell(cell, state.control, acc, dt, volume, work_stress)
    else:
        affine, F_next = np.eye(3), cell.F.copy()
    status, kin, damp_force, max_move2 = integrate_stage(
        p, fpar, ipar, acc, affine, L, record, work, pending
    )
    if status != DONE:
        return status
    for a in range(3):
        for b in range(3):
            cell.F[a, b] = F_next[a, b]
    n = p.pos.shape[0]
    return account(acc, fpar, ipar, n, kin, damp_force, max_move2, fmean, viscsum, record)


@njit(cache=True, fastmath=FAST)
def needs_rebuild(F, F_build, fpar, ipar, acc, rbound_max):
    """True when some pair could have closed its gap by more than the skin
    since the last build, or when iupdtm steps have passed.

    The bound: two particles each moved (beyond the mean field) at most
    ``acc[A_DRIFT]`` (the sum over steps of the largest move of any
    particle), and the cell's deformation since the build changed a
    candidate branch by at most ‖F·F_build⁻¹ − I‖ times its length.
    """
    if ipar[I_SINCE_BUILD] >= ipar[I_IUPDTM]:
        return True
    relative = matmul3(F, inverse3(F_build))
    strain = 0.0
    for a in range(3):
        for b in range(3):
            d = relative[a, b] - (1.0 if a == b else 0.0)
            strain += d * d
    reach = 2.0 * rbound_max + fpar[F_SKIN]
    # with a contact reach the skin holds it too: a pair must not come within
    # the reach unseen, so only the rest of the skin is the margin
    margin = fpar[F_SKIN] - fpar[F_REACH] if HAS_REACH else fpar[F_SKIN]
    return 2.0 * acc[A_DRIFT] + math.sqrt(strain) * reach >= margin


@njit(cache=True, fastmath=FAST)
def goal_reached(stress, F, fpar, ipar):
    """The segment's goal (manual §8.2.3): a fixed duration, or a component
    crossing finalv from either side."""
    comp = ipar[I_GOAL_COMP]
    if comp < 0:
        ipar[I_GOAL_STEPS] -= 1
        return ipar[I_GOAL_STEPS] <= 0
    r = COMP_ROW[comp]
    s = COMP_COL[comp]
    value = stress[r, s] if ipar[I_GOAL_STRESS] == 1 else F[r, s]
    first = fpar[F_GOAL_START] - fpar[F_FINALV]
    now = value - fpar[F_FINALV]
    return now == 0.0 or (first > 0.0) != (now > 0.0)


@njit(cache=True, fastmath=FAST)
def run_steps(state, max_steps, rbound_max):
    """Advance up to ``max_steps`` deformation steps; return (status, steps done).

    With algori=1 a deformation step is one time step. With algori=2 it is
    one time step that deforms the cell followed by relaxation cycles with
    the cell held, at least ``nloop1`` and at most ``maxloops`` cycles in
    all, until 0.5·(chi1 + chi2) falls below 1 % (manual §8.1.2, §10.3.15).
    """
    cell, fpar, ipar, acc = state.cell, state.fpar, state.ipar, state.acc
    algori = ipar[I_ALGORI]
    work = thread_work(state.contacts.start)
    done = 0
    while done < max_steps:
        loop = ipar[I_LOOP]
        # write the per-contact arrays on the step an output will follow
        record = done == max_steps - 1 or ipar[I_GOAL_COMP] >= 0 or ipar[I_GOAL_STEPS] == 1
        while True:
            if needs_rebuild(cell.F, cell.F_build, fpar, ipar, acc, rbound_max):
                return REBUILD, done
            status = step(state, loop == 0, True, record, work)
            ipar[I_SINCE_BUILD] += 1
            if status != DONE:
                return status, done
            loop += 1
            ipar[I_LOOP] = loop
            if algori != 2 or loop >= ipar[I_MAXLOOPS]:
                break
            if loop >= ipar[I_NLOOP1] and 0.5 * (acc[A_CHI1] + acc[A_CHI2]) < fpar[F_CHIMAX]:
                break
        acc[A_LOOPS] += loop
        acc[A_DSTEPS] += 1.0
        ipar[I_LOOP] = 0
        acc[A_TIMER] += fpar[F_DT]
        done += 1
        if goal_reached(cell.stress, cell.F, fpar, ipar):
            return GOAL, done
    return DONE, done


@njit(cache=True, fastmath=FAST)
def evaluate(state):
    """Contact forces, stress and balance of the present state, without moving it."""
    return step(state, False, False, True, thread_work(state.contacts.start))
