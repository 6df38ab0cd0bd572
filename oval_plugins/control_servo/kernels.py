"""Kernel of control.servo: Ḟ from the rates and a PI servo per held stress
component (manual §8.2.1–2).

``cparams`` = (gain, max_rate, integral_gain); ``target[c]`` is the stress
target of component c, ``target[6 + c]`` the servo's integral term.
"""

from numba import njit

# component (row, column) of the six icontr/defrat entries
ROW = (0, 1, 2, 0, 0, 1)
COL = (0, 1, 2, 1, 2, 2)

P_GAIN = 0
P_MAXRATE = 1
P_IGAIN = 2


@njit(cache=True)
def cell_rate(stress, stiff, F, Fdot, mask, rate, target, cparams, dt, dim):
    """Set Ḟ for the next deformation; return psi (§10.3.8)."""
    gain = cparams[P_GAIN]
    max_rate = cparams[P_MAXRATE]
    igain = cparams[P_IGAIN]
    # psi's scale: the mean stress, or, when the assembly carries none (it
    # lost its contacts), the held targets, so a servo that cannot hold its
    # stress never reports a perfect one
    pmean = 0.0
    for a in range(dim):
        pmean += stress[a, a]
    pmean = abs(pmean / dim)
    if pmean == 0.0:
        for c in range(6):
            if mask[c] != 0 and ROW[c] < dim and COL[c] < dim:
                pmean = max(pmean, abs(target[c] + rate[c] * dt))
    for a in range(3):
        for b in range(3):
            Fdot[a, b] = 0.0
    psi = 0.0
    for c in range(6):
        r = ROW[c]
        s = COL[c]
        if r >= dim or s >= dim:
            continue
        if mask[c] == 0:
            Fdot[r, s] = rate[c]
            continue
        target[c] += rate[c] * dt
        error = target[c] - stress[r, s]
        if pmean > 0.0:
            psi += abs(error) / pmean
        modulus = stiff[r, s]
        # proportional-integral servo on the affine stiffness: the integral
        # (target[6 + c]) removes the lag a steady strain rate would otherwise
        # leave (e.g. dilation in a biaxial test)
        if modulus > 0.0:
            relative = error / modulus
            target[6 + c] += igain * relative
            step = gain * relative + target[6 + c]
        else:
            step = max_rate if error > 0.0 else -max_rate
        if step > max_rate:
            step = max_rate
            target[6 + c] = min(target[6 + c], step)  # no wind-up at the cap
        elif step < -max_rate:
            step = -max_rate
            target[6 + c] = max(target[6 + c], step)
        # ΔL_rs = step  →  ΔF_rs = step · F_ss (F upper triangular)
        Fdot[r, s] = step * F[s, s] / dt
    return psi
