"""Empty stages, composed when a scene selects no plugin for them.

The composed kernel does not even call them (``HAS_BODY`` is False), so a
scene without body forces pays nothing for the stage; they exist so that
the composed module's names are always defined.
"""

from numba import njit


@njit(cache=True)
def body_forces(particles, cell, fparams, dt):
    """No body force."""
    return 0.0
