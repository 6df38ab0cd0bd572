"""Kernel of control.strain: Ḟ is defrat, component by component (§8.2.1)."""

from numba import njit

# component (row, column) of the six icontr/defrat entries
ROW = (0, 1, 2, 0, 0, 1)
COL = (0, 1, 2, 1, 2, 2)


@njit(cache=True)
def cell_rate(stress, stiff, F, Fdot, mask, rate, target, cparams, dt, dim):
    """Ḟ = defrat; no stress is held, so psi is 0."""
    for a in range(3):
        for b in range(3):
            Fdot[a, b] = 0.0
    for c in range(6):
        if ROW[c] < dim and COL[c] < dim:
            Fdot[ROW[c], COL[c]] = rate[c]
    return 0.0
