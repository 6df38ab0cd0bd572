"""Linear spring–dashpot contact with a Coulomb slider (manual §8.1.14–16, §8.1.22).

``mparams`` = (kn, kt, mu, pcrit3, 1/kt): stiffnesses against the overlap
and the tangential displacement (OVAL's input ``kn`` multiplies the
indentation, half the overlap, so kn here is input kn / 2), the friction
coefficient, the contact-damping fraction of critical damping, and 1/kt
(so the hot loop multiplies instead of dividing).
History row: the elastic tangential force on j (3 components).
"""

import math

from numba import njit

from oval_core.kernels.damping import normal_damping, tangential_damping
from oval_core.kernels.tangential import turn_into_plane


@njit(cache=True)
def reset_history(hist, e):
    hist[e, 0] = 0.0
    hist[e, 1] = 0.0
    hist[e, 2] = 0.0


@njit(cache=True, inline="always")
def contact_force(
    overlap, rcurv, mass_i, mass_j, vn, vtx, vty, vtz, nx, ny, nz, hist, e, dt, mparams
):
    kn = mparams[0]
    kt = mparams[1]
    mu = mparams[2]
    damping = mparams[3]
    fn_elastic = kn * overlap
    fn, fvn, meff = normal_damping(damping, mass_i, mass_j, kn, fn_elastic, vn)
    if mu <= 0.0:
        # frict = 0 turns friction off: no tangential force at all (§8.1.16)
        hist[e, 0] = 0.0
        hist[e, 1] = 0.0
        hist[e, 2] = 0.0
        energy = 0.5 * fn_elastic * overlap
        dvisc = -fvn * vn * dt
        return fn, 0.0, 0.0, 0.0, 0, energy, 0.0, dvisc, kn, 0.0, abs(fvn)
    # tangential spring: turn the stored force into the current tangent plane,
    # keeping its magnitude, then add the increment of this step
    tx = hist[e, 0]
    ty = hist[e, 1]
    tz = hist[e, 2]
    tx, ty, tz = turn_into_plane(tx, ty, tz, nx, ny, nz)
    tx -= kt * vtx * dt
    ty -= kt * vty * dt
    tz -= kt * vtz * dt
    magnitude2 = tx * tx + ty * ty + tz * tz
    limit = mu * fn_elastic
    if magnitude2 > limit * limit:
        # sliding: the slider caps the spring, contact damping is off (§8.1.22)
        magnitude = math.sqrt(magnitude2)
        scale = limit / magnitude
        tx *= scale
        ty *= scale
        tz *= scale
        hist[e, 0] = tx
        hist[e, 1] = ty
        hist[e, 2] = tz
        energy = 0.5 * fn_elastic * overlap + 0.5 * limit * limit * mparams[4]
        # eq. (12)'s μ fn |v_t| dt counted as a return-mapping slider does: the
        # cap times the plastic slip (|f_trial| − μ fn)/kt. In steady sliding it
        # is μ fn |v_t| dt; it also counts the slip of a spring whose cap fell
        # with fn while the surfaces did not move, which the velocity misses
        # (docs/accuracy.md: LoadComp's energy residual)
        dslide = limit * (magnitude - limit) * mparams[4]
        return fn_elastic, tx, ty, tz, 1, energy, dslide, 0.0, kn, kt, 0.0
    hist[e, 0] = tx
    hist[e, 1] = ty
    hist[e, 2] = tz
    energy = 0.5 * fn_elastic * overlap + 0.5 * magnitude2 * mparams[4]
    if damping > 0.0:
        fvx, fvy, fvz, dvisc, fvisc = tangential_damping(
            damping, meff, kt, fvn, vn, vtx, vty, vtz, dt
        )
        return fn, tx + fvx, ty + fvy, tz + fvz, 0, energy, 0.0, dvisc, kn, kt, fvisc
    return fn, tx, ty, tz, 0, energy, 0.0, 0.0, kn, kt, 0.0
