"""body.gravity's kernel: the weight of every particle."""

import numpy as np

from oval_core.kernels.state import Particles
from oval_plugins.body_gravity.kernels import body_forces


def test_each_particle_gets_its_weight():
    n = 3
    mass = np.array([1.0, 2.0, 0.5])
    particles = Particles(
        pos=np.zeros((n, 3)), vel=np.zeros((n, 3)), omega=np.zeros((n, 3)),
        orient=np.zeros((n, 4)), force=np.zeros((n, 3)), torque=np.zeros((n, 3)), mass=mass,
        inertia=np.ones((n, 3)), coef=np.zeros((n, 6)), radius=np.ones(n), params=np.ones((n, 1)),
        body=np.full((n, 3), 7.0),
    )  # fmt: skip
    body_forces(particles, None, np.array([0.1, -2.0, 0.0]), 1e-3)
    assert np.array_equal(particles.body, mass[:, None] * np.array([0.1, -2.0, 0.0]))
