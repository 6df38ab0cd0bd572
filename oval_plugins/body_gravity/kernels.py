"""Kernel of body.gravity: a uniform gravity field, f = m g on each particle.

``fparams`` = (g1, g2, g3). The core adds the body force to the contact
forces and books its work at the mid-step velocities (the energy
balance's ``work_body`` and the runaway-energy guard's budget).
"""

from numba import njit


@njit(cache=True)
def body_forces(particles, cell, fparams, dt):
    """Weight m·g of every particle into ``particles.body``."""
    mass, body = particles.mass, particles.body
    gx, gy, gz = fparams[0], fparams[1], fparams[2]
    for i in range(mass.shape[0]):
        body[i, 0] = mass[i] * gx
        body[i, 1] = mass[i] * gy
        body[i, 2] = mass[i] * gz
    return 0.0
