"""shape.sphere against the conformance kit (support function h(n) = r), and
its mass properties in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from oval_core.api import InputError
from oval_core.testing import ShapeSpec, assembly, parametrize_with_checks
from oval_plugins.shape_sphere import plugin


def sample(rng):
    """Two spheres of radii 0.3–1.5."""
    return assembly(plugin, rng.uniform(0.3, 1.5, (2, 1)))


def support(body, k, directions):
    return np.full(len(directions), float(body.shape_params[k, 0]))


SPEC = ShapeSpec(plugin, sample=sample, support=support, pairs=8, per_pair=25)


@parametrize_with_checks([SPEC])
def test_conformance(spec, check):
    check(spec)


def test_mass_properties_in_closed_form():
    data = plugin.build(assembly(plugin, [[0.5], [2.0]]))
    assert data.volume == pytest.approx([math.pi / 6.0, 32.0 * math.pi / 3.0], rel=1e-15)
    assert data.inertia_per_mass == pytest.approx(np.array([[0.1] * 3, [1.6] * 3]), rel=1e-15)
    assert np.array_equal(data.orient[:, 0], [1.0, 1.0])  # the unit quaternion


def test_non_positive_radius_is_refused():
    with pytest.raises(InputError, match="radius"):
        plugin.build(assembly(plugin, [[0.5], [-1.0]]))
