"""shape.capsule on its own: oval's conformance kit, the mass properties,
the D-file layout declared by name, and the two contact points of flat
sides lying against each other (kernels called directly, no run)."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

if importlib.util.find_spec("oval_shape_capsule") is None:
    # collected from a plain checkout beside other folders
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from oval_core.testing import ShapeSpec, assembly, parametrize_with_checks  # noqa: E402
from oval_core.testing.outline import polygon_area_and_polar  # noqa: E402

from oval_shape_capsule import mass_properties, outline_points, plugin  # noqa: E402
from oval_shape_capsule.kernels import pair_contact, pair_contact_point  # noqa: E402


def sample(rng):
    """Two capsules of random radius and half-length (one of them sometimes a disk)."""
    radius = rng.uniform(0.3, 1.0, 2)
    half = rng.uniform(0.0, 1.5, 2) * (rng.random(2) > 0.1)
    return assembly(plugin, np.column_stack([radius, half]), np.zeros((2, 1)))


def outline(body, k, count=20000):
    """The true outline of capsule k, sampled at about ``count`` evenly spaced
    points, flat sides included (the kit's reference refines each support by
    a parabola through equally spaced neighbours)."""
    r, h = (float(v) for v in body.shape_params[k])
    step = (2.0 * math.pi * r + 4.0 * h) / count
    arc = max(3, int(math.pi * r / step))
    side = int(2.0 * h / step)
    t = np.linspace(-0.5 * math.pi, 0.5 * math.pi, arc, endpoint=False)
    s = np.linspace(h, -h, side, endpoint=False) if side else np.zeros(0)
    right = np.column_stack([h + r * np.cos(t), r * np.sin(t)])
    top = np.column_stack([s, np.full(s.size, r)])
    return np.vstack([right, top, -right, -top])


@parametrize_with_checks([ShapeSpec(plugin, sample=sample, outline=outline)])
def test_conformance(spec, check):
    """Every property oval asks of a shape's pair_contact and Python methods."""
    check(spec)


def test_mass_properties_are_those_of_the_outline():
    area, polar = mass_properties([0.5, 0.3], [1.0, 0.0])
    for k, (r, h) in enumerate([(0.5, 1.0), (0.3, 0.0)]):
        a, j = polygon_area_and_polar(outline_points(r, h, arc_points=20000))
        assert area[k] == pytest.approx(a, rel=1e-6)
        assert polar[k] == pytest.approx(j / a, rel=1e-6)
    assert polar[1] == pytest.approx(0.5 * 0.3**2)  # a disk


def test_dfile_layout_is_declared_by_name():
    layout = plugin.dfile_layout()
    assert layout.shape == "capsule" and not layout.legacy and layout.kshape == 0
    assert layout.fields == ("radius", "half_length", "x1", "x2", "theta")
    assert (layout.shape_columns, layout.orientation_columns) == (2, 1)


# ------------------------------------------------------------- contact points


def pose(theta_i, theta_j, r=0.5, h=1.0):
    """Params and orientation blocks of two equal capsules at angles θ (radians)."""
    params = np.array([[r, h], [r, h]])
    orient = np.zeros((2, 4))
    for k, t in enumerate((theta_i, theta_j)):
        orient[k, :3] = t, math.cos(t), math.sin(t)
    return params, orient


def points(params, orient, b):
    return [pair_contact_point(params, orient, 0, 1, b[0], b[1], 0.0, k) for k in (0, 1)]


def torque_on_i(result):
    """z-torque on i of a unit normal force at the point (−n applied at a_i)."""
    _, _, nx, ny, _, ax, ay = result[:7]
    return -(ax * ny - ay * nx)


def test_parallel_sides_touch_at_two_points_one_at_each_end():
    params, orient = pose(0.0, 0.0)
    b = (0.3, 1.0 - 1e-3)  # side by side along x, overlap 1e-3, j shifted by 0.3
    first, second = points(params, orient, b)
    assert first[0] and second[0]
    for point in (first, second):
        assert point[1] == pytest.approx(1e-3)
        assert point[2:4] == pytest.approx((0.0, 1.0))
        # each arm pair closes on the branch vector
        assert point[5] - point[8] == pytest.approx(b[0])
        assert point[6] - point[9] == pytest.approx(b[1])
    # point 0 at the end of the facing stretch towards -e_i (j's left end at
    # x = -0.7), point 1 at +e_i (i's right end at x = 1)
    assert first[5] == pytest.approx(-0.7) and second[5] == pytest.approx(1.0)
    # the single deepest point of pair_contact is one of them
    one = pair_contact(params, orient, 0, 1, b[0], b[1], 0.0)
    assert one[1] == pytest.approx(1e-3)


def test_rocking_pair_keeps_its_points_and_torque_sign():
    """Tilting j a hair either way changes which end is deeper; one contact
    point would jump to that end and flip the torque, two keep their places
    and their torques change smoothly."""
    torques = []
    for tilt in (-1e-4, 0.0, 1e-4):
        params, orient = pose(0.0, tilt)
        first, second = points(params, orient, (0.0, 1.0 - 1e-3))
        assert first[0] and second[0]
        assert first[5] < 0.0 < second[5]  # point 0 at the −x end, point 1 at +x
        torques.append(first[1] * torque_on_i(first) + second[1] * torque_on_i(second))
    # the net torque of the two (linear springs) is small and changes sign
    # smoothly through the parallel pose, with no jump
    assert torques[0] * torques[2] < 0 and abs(torques[1]) < 1e-12
    one = [pair_contact(*pose(0.0, t), 0, 1, 0.0, 1.0 - 1e-3, 0.0) for t in (-1e-4, 1e-4)]
    assert one[0][5] * one[1][5] < 0  # the single point jumps end to end


def test_crossing_and_end_on_contacts_are_one_point():
    # a T: j's end on the middle of i's side
    params, orient = pose(0.0, 0.5 * math.pi)
    first, second = points(params, orient, (0.2, 1.5 - 1e-3))
    assert sum(bool(p[0]) for p in (first, second)) == 1
    # end on end, along the axis
    params, orient = pose(0.0, 0.0)
    first, second = points(params, orient, (3.0 - 1e-3, 0.0))
    assert first[0] and not second[0]
    assert first[1] == pytest.approx(1e-3) and first[2:4] == pytest.approx((1.0, 0.0))
    # apart
    assert not any(p[0] for p in points(params, orient, (0.0, 1.01)))


def test_wall_contact_of_a_flat_side_is_one_point_of_the_right_depth():
    from oval_shape_capsule.kernels import wall_contact

    params, orient = pose(0.3, 0.0)
    touching, overlap, ax, ay, _, rcurv = wall_contact(params, orient, 0, 0.0, 1.0, 0.0, 0.7)
    expected = 1.0 * abs(math.sin(0.3)) + 0.5 - 0.7
    assert touching and overlap == pytest.approx(expected) and rcurv == 0.5
    assert ay == pytest.approx(-0.7)  # the contact point lies on the wall
