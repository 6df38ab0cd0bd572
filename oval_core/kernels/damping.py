"""Contact damping for contact models (public kernel API, manual §8.1.22).

A fraction ``damping`` (pcrit(3)) of the critical 2·sqrt(m* k) of the pair,
normal and tangential; no tension results from it, and a sliding contact is
not damped (the models skip :func:`tangential_damping` then).
"""

import math

from numba import njit


@njit(cache=True, inline="always")
def normal_damping(damping, mass_i, mass_j, kn, fn_elastic, vn):
    """Normal force with damping: returns ``(fn, fvn, meff)``, the total
    normal force (never tensile), its viscous part and the pair's reduced
    mass (0 when ``damping`` is 0)."""
    if damping <= 0.0:
        return fn_elastic, 0.0, 0.0
    meff = mass_i * mass_j / (mass_i + mass_j)
    fvn = -damping * 2.0 * math.sqrt(meff * kn) * vn
    fn = fn_elastic + fvn
    if fn < 0.0:  # no tension
        return 0.0, -fn_elastic, meff
    return fn, fvn, meff


@njit(cache=True, inline="always")
def tangential_damping(damping, meff, kt, fvn, vn, vtx, vty, vtz, dt):
    """Tangential damping force and the step's viscous dissipation: returns
    ``(fvx, fvy, fvz, dvisc, fvisc)``, the force on j, the energy both
    dashpots took this step (eq. 14) and the magnitude of the whole viscous
    force (for chi3)."""
    eta_t = damping * 2.0 * math.sqrt(meff * kt)
    fvx = -eta_t * vtx
    fvy = -eta_t * vty
    fvz = -eta_t * vtz
    vt2 = vtx * vtx + vty * vty + vtz * vtz
    dvisc = (-fvn * vn + eta_t * vt2) * dt  # eq. (14)
    fvisc = math.sqrt(fvn * fvn + fvx * fvx + fvy * fvy + fvz * fvz)
    return fvx, fvy, fvz, dvisc, fvisc
