"""boundary.periodic against the conformance kit, and its image shift."""

import numpy as np

from oval_core.testing import BoundarySpec, parametrize_with_checks
from oval_plugins.boundary_periodic import plugin
from oval_plugins.boundary_periodic.kernels import branch_vector


@parametrize_with_checks([BoundarySpec(plugin)])
def test_conformance(spec, check):
    check(spec)


def test_branch_adds_the_image_shift_of_the_sheared_cell():
    H = np.array([[10.0, 2.0, 1.0], [0.0, 8.0, 0.5], [0.0, 0.0, 9.0]])
    d = np.array([0.3, -0.2, 0.1])
    k = np.array([1, -1, 1])
    expected = d + H @ k
    got = branch_vector(*d, *k, tuple(H.ravel()), 3)
    assert np.allclose(got, expected, rtol=0, atol=1e-14)
    got2 = branch_vector(d[0], d[1], 0.0, 1, -1, 0, tuple(H.ravel()), 2)
    assert np.allclose(got2, [d[0] + H[0, 0] - H[0, 1], d[1] + H[1, 0] - H[1, 1], 0.0])
