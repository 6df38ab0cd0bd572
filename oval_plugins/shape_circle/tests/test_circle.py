"""shape.circle against the conformance kit, and its mass properties in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from oval_core.api import InputError
from oval_core.testing import ShapeSpec, assembly, parametrize_with_checks
from oval_core.testing.outline import outline_from_curve
from oval_plugins.shape_circle import plugin
from oval_plugins.shape_circle.kernels import pair_contact


def sample(rng):
    """Two disks of radii 0.3–1.5."""
    return assembly(plugin, rng.uniform(0.3, 1.5, (2, 1)))


def outline(body, k):
    r = float(body.shape_params[k, 0])
    return outline_from_curve(lambda t: np.column_stack([r * np.cos(t), r * np.sin(t)]))


SPEC = ShapeSpec(plugin, sample=sample, outline=outline)


@parametrize_with_checks([SPEC])
def test_conformance(spec, check):
    check(spec)


def test_mass_properties_in_closed_form():
    data = plugin.build(assembly(plugin, [[0.5], [2.0]]))
    assert data.volume == pytest.approx([math.pi * 0.25, math.pi * 4.0], rel=1e-15)
    assert data.inertia_per_mass[:, 2] == pytest.approx([0.125, 2.0], rel=1e-15)
    assert np.array_equal(data.bound_radius, [0.5, 2.0])


def test_centres_on_top_of_each_other_do_not_touch():
    """d = 0 has no normal: the kernel reports no contact rather than a NaN."""
    data = plugin.build(assembly(plugin, [[0.5], [0.5]]))
    assert not pair_contact(data.params, data.orient, 0, 1, 0.0, 0.0, 0.0)[0]


def test_non_positive_radius_is_refused():
    body = assembly(plugin, [[0.5], [0.0]])
    with pytest.raises(InputError, match="radius"):
        plugin.build(body)
