"""Empty stages, composed when a scene selects no plugin for them.

The composed kernel does not even call them (``HAS_BODY``, ``HAS_WALLS`` and
``HAS_REACH`` are False, ``GEOMETRY_HISTORY`` 0, ``CONTACT_POINTS`` 1), so a scene without body
forces or walls pays nothing for those stages; they exist so that the
composed module's names are always defined.
"""

from numba import njit


@njit(cache=True)
def body_forces(particles, cell, fparams, dt):
    """No body force."""
    return 0.0


@njit(cache=True)
def wall_planes(hcell, bparams, plane):
    """No walls."""
    return 0


@njit(cache=True)
def wall_contact(params, orient, i, nx, ny, nz, distance):
    """No walls: never touching."""
    return False, 0.0, 0.0, 0.0, 0.0, 0.0


@njit(cache=True)
def pair_gap(params, orient, i, j, bx, by, bz):
    """No reach: never called (the shape's ``pair_contact`` is)."""
    return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0


@njit(cache=True)
def pair_contact_history(params, orient, i, j, bx, by, bz, hist, e, column):
    """No geometry history: never called (the shape's ``pair_contact`` is)."""
    return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0


@njit(cache=True)
def pair_contact_point(params, orient, i, j, bx, by, bz, point):
    """One contact point per pair: never called (the shape's ``pair_contact`` is)."""
    return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
