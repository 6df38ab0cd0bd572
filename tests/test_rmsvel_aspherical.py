"""Random start velocities (rmsvel) carry no angular momentum, also for
aspherical bodies whose spin's momentum is R I Rᵀ ω, not I ω."""

import numpy as np
from conftest import reference_startfile

from oval_core.formats.dfile import read_dfile
from oval_core.run import Run
from oval_core.scene import RunParameters, Scene, Segment


def world_inertia(run) -> np.ndarray:
    """R diag(I) Rᵀ from each body's quaternion (w, x, y, z; body → world)."""
    w, x, y, z = run.orient.T
    rot = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]).transpose(2, 0, 1)  # fmt: skip
    return np.einsum("njk,nk,nlk->njl", rot, run.inertia, rot)


def angular_momentum(run) -> np.ndarray:
    mass = run.mass
    r = run.pos - (mass[:, None] * run.pos).sum(axis=0) / mass.sum()
    orbital = np.sum(mass[:, None] * np.cross(r, run.vel), axis=0)
    return orbital + np.einsum("njk,nk->j", world_inertia(run), run.omega)


def test_random_velocities_of_prolate_ovoids_carry_no_angular_momentum():
    assembly = read_dfile(reference_startfile("DProlate_1800"))
    params = RunParameters(algori=1, kn=1.0, kratio=1.0, frict=0.5, sep=0.4, rho=1.0,
                           rmsvel=0.01, xseed=0.37)  # fmt: skip
    run = Run(Scene(name="spin", params=params, segments=[Segment(igoal=70, finalv=1.0, ipts=1)],
                    assembly=assembly,
                    plugins={"shape": "ovoid", "contact": "linear", "boundary": "periodic",
                             "control": "servo", "writers": []}))  # fmt: skip
    scale = np.sum(run.mass * np.linalg.norm(run.pos, axis=1) * np.linalg.norm(run.vel, axis=1))
    assert np.abs(run.omega).max() > 0  # the bodies do spin
    assert np.abs(angular_momentum(run)).max() < 1e-12 * scale
    # the world inertia is not the diagonal of the principal moments: the test can tell
    assert np.abs(world_inertia(run)[:, 0, 1]).max() > 1e-3 * run.inertia.max()
    tolerance = 1e-14 * run.inertia.max()
    np.testing.assert_allclose(run.world_inertia(), world_inertia(run), atol=tolerance)
