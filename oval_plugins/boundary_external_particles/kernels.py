"""Kernels of boundary.external_particles: sets of boundary particles (the
platens of manual §7.4) that joined the assembly as its last particles.

The pair stage touches them like any particle (periodic images only in the
directions no platen bounds). This stage then applies their constraints
before the cell's control and the integration: in a constrained direction
of translation (``ixfix`` = 1) the velocity relative to the mean field and
the force are set to zero, so the core's integrator moves the particle by
the cell's affine map alone — it follows F exactly (§7.4.2); a constrained
rotation (``ithfix`` = 1) turns with the mean-field spin ½(L_ba − L_ab) and
its torque is set to zero. Before that, each set's net contact force is
kept in its block of ``bparams`` (for the platen stresses of the output).

``bparams`` = (nset, then per set SET_SIZE values): the set's first and
one-past-last particle index, ixfix(1–3), ithfix(1–3), idirec (0-based),
and three slots the stage writes, the set's net contact force.
"""

from numba import njit

# the branch to j's image k is d + H·k, as on periodic sides (a direction a
# platen bounds has no images: the search gives k = 0 there)
from oval_core.kernels.images import branch_vector  # noqa: F401
from oval_core.kernels.mat3 import inverse3, matmul3

B_NSET = 0
B_HEADER = 1
S_START = 0
S_STOP = 1
S_IXFIX = 2  # 3 values
S_ITHFIX = 5  # 3 values
S_IDIREC = 8
S_FORCE = 9  # 3 values, written by the stage
SET_SIZE = 12


@njit(cache=True)
def boundary_interactions(particles, cell, bparams, dt, record):
    """Constrain the platen particles (see the module); returns how many of
    them carry a contact force."""
    vel, omega, force, torque = particles.vel, particles.omega, particles.force, particles.torque
    nset = int(bparams[B_NSET])
    # the mean-field spin of the cell's present rate (L = Ḟ·F⁻¹)
    L = matmul3(cell.Fdot, inverse3(cell.F))
    spin = (0.5 * (L[2, 1] - L[1, 2]), 0.5 * (L[0, 2] - L[2, 0]), 0.5 * (L[1, 0] - L[0, 1]))
    loaded = 0
    for k in range(nset):
        base = B_HEADER + k * SET_SIZE
        fx = fy = fz = 0.0
        for i in range(int(bparams[base + S_START]), int(bparams[base + S_STOP])):
            fx += force[i, 0]
            fy += force[i, 1]
            fz += force[i, 2]
            if force[i, 0] != 0.0 or force[i, 1] != 0.0 or force[i, 2] != 0.0:
                loaded += 1
            for d in range(3):
                if bparams[base + S_IXFIX + d] != 0.0:
                    vel[i, d] = 0.0
                    force[i, d] = 0.0
                if bparams[base + S_ITHFIX + d] != 0.0:
                    omega[i, d] = spin[d]
                    torque[i, d] = 0.0
        bparams[base + S_FORCE] = fx
        bparams[base + S_FORCE + 1] = fy
        bparams[base + S_FORCE + 2] = fz
    return loaded
