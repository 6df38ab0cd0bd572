"""Linear spring + Coulomb slider with a cohesive contact bond that acts across a gap.

The contact-model kernel contract of :mod:`oval_core.api` (docs/plugin-guide.md §4,
"Reach, persistent history, tension and bonds"). ``mparams`` has the slots
below; :func:`oval_contact_bond.BondContact.parameters` fills them.

History row (``history_size = 4``; the core keeps one more column after them):
columns 0–2 the elastic tangential force on j, column 3 (``H_BOND``, the
plugin's ``bond_column``) the bond's state: 1 bonded, −1 broken, 0 never bonded.
"""

import math

from numba import njit
from oval_core.kernels.damping import tangential_damping
from oval_core.kernels.tangential import turn_into_plane

#: mparams slots
P_KN = 0  # normal stiffness against the overlap (OVAL's input kn / 2)
P_KT = 1  # tangential stiffness, kratio · P_KN
P_MU = 2  # friction coefficient of an unbonded contact (0: no tangential force)
P_DAMP = 3  # contact damping, a fraction of critical (the RunFile's pcrit(3))
P_STRENGTH = 4  # the bond's normal (tensile) strength: a force
P_SHEAR = 5  # the bond's shear strength: a force
P_BONDING = 6  # when bonds form: 1 where surfaces first meet; 0 never, 2 at the run's start
# (the plugin's oval_run_start hook bonds those pairs; the kernel forms none)
P_INV_KT = 7  # 1 / P_KT (0 when P_KT is 0)
P_REACH = 8  # the largest gap the model acts across
N_PARAMS = 9

#: history columns
H_TX = 0
H_TY = 1
H_TZ = 2
H_BOND = 3

BONDED = 1.0
BROKEN = -1.0


@njit(cache=True)
def reset_history(hist, e):
    """Forget contact row ``e``: no tangential spring, never bonded."""
    hist[e, H_TX] = 0.0
    hist[e, H_TY] = 0.0
    hist[e, H_TZ] = 0.0
    hist[e, H_BOND] = 0.0


@njit(cache=True, inline="always")
def contact_force(
    overlap, rcurv, mass_i, mass_j, vn, vtx, vty, vtz, nx, ny, nz, hist, e, dt, mparams
):
    """Force on j for this geometry and history; see :mod:`oval_core.api` for the
    arguments and the 11 returned values. ``overlap`` < 0 is a gap (the pair is
    apart but within the reach)."""
    kn = mparams[P_KN]
    kt = mparams[P_KT]
    state = hist[e, H_BOND]
    if state == 0.0 and overlap >= 0.0 and mparams[P_BONDING] == 1.0:
        state = BONDED  # the bond forms where the surfaces first meet
    if overlap <= 0.0 and state != BONDED:
        # apart and not bonded (never, or broken): no force. The history is
        # persistent, so forget the tangential spring here (the core does not)
        hist[e, H_TX] = 0.0
        hist[e, H_TY] = 0.0
        hist[e, H_TZ] = 0.0
        hist[e, H_BOND] = state
        return 0.0, 0.0, 0.0, 0.0, 0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    fn_elastic = kn * overlap  # < 0 across a gap: the bond pulls
    # tangential spring: the stored force turned into the present tangent
    # plane, plus this step's increment
    tx, ty, tz = turn_into_plane(hist[e, H_TX], hist[e, H_TY], hist[e, H_TZ], nx, ny, nz)
    tx -= kt * vtx * dt
    ty -= kt * vty * dt
    tz -= kt * vtz * dt
    trial2 = tx * tx + ty * ty + tz * tz
    broken_energy = 0.0
    if state == BONDED and (
        -fn_elastic > mparams[P_STRENGTH] or trial2 > mparams[P_SHEAR] * mparams[P_SHEAR]
    ):
        # beyond the normal or the shear strength: the bond breaks for good
        state = BROKEN
        if overlap <= 0.0:
            # apart: the spring energy the bond held at this state is lost
            # with it, booked as contact dissipation (dvisc)
            broken_energy = 0.5 * fn_elastic * overlap + 0.5 * trial2 * mparams[P_INV_KT]
            hist[e, H_TX] = 0.0
            hist[e, H_TY] = 0.0
            hist[e, H_TZ] = 0.0
            hist[e, H_BOND] = state
            return 0.0, 0.0, 0.0, 0.0, 0, 0.0, 0.0, broken_energy, 0.0, 0.0, 0.0
        # pressed together: an ordinary contact from now on; the slider below
        # takes what the shear spring held beyond mu fn (dslide)
    hist[e, H_BOND] = state
    sliding = 0
    dslide = 0.0
    if state != BONDED:
        limit = mparams[P_MU] * fn_elastic  # Coulomb, as contact.linear: mu times the spring
        if limit <= 0.0 or kt <= 0.0:
            tx = 0.0  # frict = 0: no tangential force
            ty = 0.0
            tz = 0.0
            trial2 = 0.0
        elif trial2 > limit * limit:
            scale = limit / math.sqrt(trial2)
            tx *= scale
            ty *= scale
            tz *= scale
            sliding = 1
            dslide = 0.5 * (trial2 - limit * limit) * mparams[P_INV_KT]  # the energy cut off
            trial2 = limit * limit
    hist[e, H_TX] = tx
    hist[e, H_TY] = ty
    hist[e, H_TZ] = tz
    energy = 0.5 * fn_elastic * overlap + 0.5 * trial2 * mparams[P_INV_KT]
    damping = mparams[P_DAMP]
    if damping <= 0.0:
        return fn_elastic, tx, ty, tz, sliding, energy, dslide, 0.0, kn, kt, 0.0
    # contact damping (pcrit(3)): a normal dashpot, which may pull only while
    # the pair is bonded, and a tangential one, off while sliding
    meff = mass_i * mass_j / (mass_i + mass_j)
    fvn = -damping * 2.0 * math.sqrt(meff * kn) * vn
    fn = fn_elastic + fvn
    if fn < 0.0 and state != BONDED:
        fvn = -fn_elastic
        fn = 0.0
    if sliding:
        dvisc = -fvn * vn * dt
        return fn, tx, ty, tz, sliding, energy, dslide, dvisc, kn, kt, abs(fvn)
    fvx, fvy, fvz, dvisc, fvisc = tangential_damping(damping, meff, kt, fvn, vn, vtx, vty, vtz, dt)
    return fn, tx + fvx, ty + fvy, tz + fvz, sliding, energy, dslide, dvisc, kn, kt, fvisc
