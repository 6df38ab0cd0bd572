"""Hertz–Mindlin contact with Mindlin–Deresiewicz micro-slip (imodel = 5).

Normal: Hertz, ``fn = (4/3) E* √R* δ^{3/2}`` (Johnson 1985, ch. 4), with
``E* = G / (1 − ν)`` for two particles of one material and ``R* = rcurv``.

Tangential: Mindlin–Deresiewicz (1953) micro-slip with Masing's rules for
unloading and reloading, carried out as the parallel Iwan model that obeys
those rules exactly (Iwan 1966): ``NELEM`` elastic springs with Coulomb
sliders side by side. Element ``i`` has the stiffness ``STIFF[i] · 8 G* a``
and the strength ``STRENGTH[i] · μ fn`` (``a = √(R* δ)``, ``G* = G / (2(2 − ν))``),
so the contact's stiffness at small tangential displacement is exactly
``8 G* a`` (ΣSTIFF = 1), gross sliding starts exactly at ``μ fn``
(ΣSTRENGTH = 1), and the virgin loading curve is the tangent envelope of
Mindlin's ``T = μN [1 − (1 − s/s_max)^{3/2}]`` (within 0.3 % of μN).
Each element force is a vector in the tangent plane, so 3D slip paths that
turn need no special rule; each element's dissipation is never negative.

``mparams`` = (E*, G*, μ, pcrit3, G, ν).

History row (``history_size`` = 3 + 3·NELEM columns):

* 0 — ``T*`` (Thornton & Randall 1988): the magnitude of the tangential
  force when the contact last turned from loading to unloading; 0 until the
  first reversal. This is the ``Tstar`` of the F-files (manual §10.6.3, 10.7.3).
* 1 — +1 while the tangential force is being loaded, −1 while unloaded,
  0 before any tangential motion.
* 2 — the contact radius ``a`` of the previous step (to scale the element
  forces when the contact shrinks).
* 3 + 3i .. 5 + 3i — the force (on j) carried by element i.
"""

import math

import numpy as np
from numba import njit

from oval_core.kernels.damping import normal_damping, tangential_damping
from oval_core.kernels.tangential import turn_into_plane

#: number of parallel spring–slider elements of the Iwan model
NELEM = 8
#: first history column of the element forces
FIRST = 3


def _elements(count: int, exponent: float = 1.4) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness and strength fractions of the Iwan elements.

    In units of μN and s_max = 3μN / (2 k0), Mindlin's loading curve is
    ``t(x) = 1 − (1 − x)^{3/2}`` with slope ``1.5 √(1 − x)``. Its tangents at
    ``p_j = 1 − (1 − j/count)^exponent`` (j = 0 … count; the last is the
    plateau t = 1) bound it from above; where tangent j hands over to j + 1,
    element j slips. The exponent crowds the tangents towards full sliding,
    where the curve bends most (1.4 gives the smallest largest error).
    """
    j = np.arange(count + 1)
    p = 1.0 - (1.0 - j / count) ** exponent
    slope = 1.5 * np.sqrt(1.0 - p)
    value = 1.0 - (1.0 - p) ** 1.5
    handover = (value[1:] - value[:-1] + slope[:-1] * p[:-1] - slope[1:] * p[1:]) / (
        slope[:-1] - slope[1:]
    )
    kappa = slope[:-1] - slope[1:]
    strength = kappa * handover
    return kappa / 1.5, strength / strength.sum()


STIFF, STRENGTH = _elements(NELEM)


@njit(cache=True)
def reset_history(hist, e):
    for c in range(hist.shape[1]):
        hist[e, c] = 0.0


@njit(cache=True, inline="always")
def contact_force(
    overlap, rcurv, mass_i, mass_j, vn, vtx, vty, vtz, nx, ny, nz, hist, e, dt, mparams
):
    estar = mparams[0]
    gstar = mparams[1]
    mu = mparams[2]
    damping = mparams[3]
    radius = math.sqrt(rcurv * overlap)  # contact radius a
    fn_elastic = (4.0 / 3.0) * estar * radius * overlap  # Hertz (Johnson 1985, ch. 4)
    kn = 2.0 * estar * radius  # dfn/dδ
    energy = 0.4 * fn_elastic * overlap  # (8/15) E* √R* δ^{5/2}
    # contact damping, a fraction of the critical 2·sqrt(m* kn(δ)) (§8.1.22)
    fn, fvn, meff = normal_damping(damping, mass_i, mass_j, kn, fn_elastic, vn)
    if mu <= 0.0:
        # frict = 0 turns friction off: no tangential force at all (§8.1.16)
        reset_history(hist, e)
        hist[e, 2] = radius
        return fn, 0.0, 0.0, 0.0, 0, energy, 0.0, -fvn * vn * dt, kn, 0.0, abs(fvn)
    k0 = 8.0 * gstar * radius  # Mindlin's tangential stiffness (Johnson 1985, ch. 7)
    limit = mu * fn_elastic
    previous = hist[e, 2]
    # the contact shrank: soften the stored element forces with the stiffness,
    # so that unloading in the normal direction never creates tangential energy
    shrink = radius / previous if 0.0 < radius < previous else 1.0
    k_before = 8.0 * gstar * previous if previous > 0.0 else k0
    # displacement of j relative to i in the tangent plane this step
    sx = -vtx * dt
    sy = -vty * dt
    sz = -vtz * dt
    tx0 = 0.0  # total tangential force before the step
    ty0 = 0.0
    tz0 = 0.0
    tx = 0.0  # and after
    ty = 0.0
    tz = 0.0
    dslide = 0.0
    energy_t = 0.0
    kt = 0.0
    slipping = 0
    for i in range(NELEM):
        c = FIRST + 3 * i
        ex = hist[e, c]
        ey = hist[e, c + 1]
        ez = hist[e, c + 2]
        # turn the element force into the current tangent plane, keeping its size
        ex, ey, ez = turn_into_plane(ex, ey, ez, nx, ny, nz)
        old2 = ex * ex + ey * ey + ez * ez  # the turn keeps the size
        tx0 += ex
        ty0 += ey
        tz0 += ez
        k = STIFF[i] * k0
        strength = STRENGTH[i] * limit
        # energy lost with the change of stiffness: the contact grew (stiffer
        # at the same force) or shrank (force scaled with the stiffness)
        dslide += 0.5 * old2 / (STIFF[i] * k_before) - 0.5 * shrink * shrink * old2 / k
        ex *= shrink
        ey *= shrink
        ez *= shrink
        # elastic trial, then the element's Coulomb slider
        px = ex + k * sx
        py = ey + k * sy
        pz = ez + k * sz
        trial2 = px * px + py * py + pz * pz
        fx, fy, fz = px, py, pz
        if trial2 > strength * strength:
            slipping += 1
            scale = strength / math.sqrt(trial2) if trial2 > 0.0 else 0.0
            fx = px * scale
            fy = py * scale
            fz = pz * scale
            # W − ΔU of the step (trapezoid work): (trial − final)·(start + final) / 2k ≥ 0
            dslide += ((px - fx) * (ex + fx) + (py - fy) * (ey + fy) + (pz - fz) * (ez + fz)) / (
                2.0 * k
            )
        else:
            kt += k
        hist[e, c] = fx
        hist[e, c + 1] = fy
        hist[e, c + 2] = fz
        tx += fx
        ty += fy
        tz += fz
        energy_t += 0.5 * (fx * fx + fy * fy + fz * fz) / k
    hist[e, 2] = radius
    # loading or unloading: does this step's displacement push along the force?
    push = tx0 * sx + ty0 * sy + tz0 * sz
    if push > 0.0:
        hist[e, 1] = 1.0
    elif push < 0.0:
        if hist[e, 1] > 0.0:  # a reversal: remember T* (Thornton & Randall 1988)
            hist[e, 0] = math.sqrt(tx0 * tx0 + ty0 * ty0 + tz0 * tz0)
        hist[e, 1] = -1.0
    energy += energy_t
    if slipping == NELEM:
        # gross sliding: |T| = μ fn, contact damping is off (§8.1.22)
        return fn_elastic, tx, ty, tz, 1, energy, dslide, 0.0, kn, kt, 0.0
    if damping > 0.0:
        fvx, fvy, fvz, dvisc, fvisc = tangential_damping(
            damping, meff, kt, fvn, vn, vtx, vty, vtz, dt
        )
        return fn, tx + fvx, ty + fvy, tz + fvz, 0, energy, dslide, dvisc, kn, kt, fvisc
    return fn, tx, ty, tz, 0, energy, dslide, 0.0, kn, kt, 0.0
