"""boundary.rigid_flat against the conformance kit, its wall planes, and the
wall contact of every built-in shape against a brute-force support."""

import math

import numpy as np
import pytest

from oval_core.api import Assembly
from oval_core.testing import BoundarySpec, parametrize_with_checks
from oval_plugins.boundary_rigid_flat import plugin
from oval_plugins.boundary_rigid_flat.kernels import wall_planes


@parametrize_with_checks([BoundarySpec(plugin)])
def test_conformance(spec, check):
    check(spec)


def test_wall_planes_are_the_faces_of_the_sheared_cell():
    H = np.array([[10.0, 2.0, 1.0], [0.0, 8.0, 0.5], [0.0, 0.0, 9.0]])
    bparams = np.array([4.0, 1, 0, 1, 1, 2, 0, 2, 1])
    plane = np.zeros((4, 6))
    assert wall_planes(tuple(H.ravel()), bparams, plane) == 4
    inverse = np.linalg.inv(H)
    for k, (axis, side) in enumerate([(1, 0), (1, 1), (2, 0), (2, 1)]):
        normal = inverse[axis] / np.linalg.norm(inverse[axis])
        point = H[:, axis] * side
        assert np.allclose(plane[k, :3], point)
        assert np.allclose(plane[k, 3:], normal if side == 0 else -normal)
        # the other two edges lie in the wall
        for other in {0, 1, 2} - {axis}:
            assert abs(H[:, other] @ plane[k, 3:]) < 1e-12


def _outline(kind, a, ratio, theta, beta=45.0, samples=20000):
    """Boundary points (relative to the centre) of one particle, densely."""
    if kind == "ellipse":
        phi = np.linspace(0.0, 2.0 * math.pi, samples)
        x, y = a * np.cos(phi), a * ratio * np.sin(phi)
    else:
        from oval_plugins.shape_oval import kernels as k

        params = _build("oval", a, ratio, 0.0, beta)[0][0]
        points = []
        for arc in range(4):
            cx, cy, wx, wy, r, cos_half = k._arc(arc, 1.0, 0.0, params[k.P_X_END],
                                                  params[k.P_Y_SIDE], params[k.P_R_END],
                                                  params[k.P_R_SIDE], params[k.P_COS_END],
                                                  params[k.P_COS_SIDE])  # fmt: skip
            half = math.acos(min(1.0, cos_half))
            mid = math.atan2(wy, wx)
            phi = np.linspace(mid - half, mid + half, samples)
            points.append(np.column_stack([cx + r * np.cos(phi), cy + r * np.sin(phi)]))
        x, y = np.concatenate(points).T
    c, s = math.cos(theta), math.sin(theta)
    return np.column_stack([c * x - s * y, s * x + c * y])


def _build(kind, a, ratio, theta_deg, beta=45.0):
    from importlib import import_module

    shape = import_module(f"oval_plugins.shape_{kind}").plugin
    assembly = Assembly(kshape=shape.kshape, dim=2, xcell=np.eye(3) * 10.0,
                        shape_params=np.array([[a, ratio]]), positions=np.zeros((1, 3)),
                        orientations=np.array([[theta_deg]]),
                        beta=beta if kind == "oval" else None)  # fmt: skip
    data = shape.build(assembly)
    orient = data.orient.copy()
    orient[:, 1], orient[:, 2] = np.cos(orient[:, 0]), np.sin(orient[:, 0])
    return data.params, orient


@pytest.mark.parametrize("kind", ["ellipse", "oval"])
def test_wall_contact_is_the_support_point_towards_the_wall(kind):
    from importlib import import_module

    wall_contact = import_module(f"oval_plugins.shape_{kind}.kernels").wall_contact
    rng = np.random.default_rng(12)
    for _ in range(40):
        a, ratio, theta = 1.0, rng.uniform(0.45, 0.95), rng.uniform(-math.pi, math.pi)
        params, orient = _build(kind, a, ratio, math.degrees(theta))
        outline = _outline(kind, a, ratio, theta)
        psi = rng.uniform(-math.pi, math.pi)
        n = np.array([math.cos(psi), math.sin(psi)])
        support = np.max(outline @ -n)
        distance = support - rng.uniform(0.001, 0.05)
        touching, overlap, ax, ay, az, rcurv = wall_contact(params, orient, 0, n[0], n[1], 0.0,
                                                            distance)  # fmt: skip
        assert touching
        assert overlap == pytest.approx(support - distance, abs=1e-6)
        # the contact point lies on the wall, below the deepest point
        assert ax * n[0] + ay * n[1] == pytest.approx(-distance, abs=1e-12)
        deepest = np.array([ax, ay]) - overlap * n
        assert np.min(np.linalg.norm(outline - deepest, axis=1)) < 1e-3
        assert rcurv > 0.0
        apart = wall_contact(params, orient, 0, n[0], n[1], 0.0, support + 1e-3)
        assert not apart[0]


@pytest.mark.parametrize("kind", ["circle", "sphere"])
def test_round_shapes_touch_a_wall_at_their_radius(kind):
    from importlib import import_module

    wall_contact = import_module(f"oval_plugins.shape_{kind}.kernels").wall_contact
    params = np.array([[0.5]])
    n = np.array([0.6, 0.8, 0.0]) if kind == "circle" else np.array([0.48, 0.6, 0.64])
    touching, overlap, ax, ay, az, rcurv = wall_contact(params, np.zeros((1, 4)), 0, *n, 0.4)
    assert touching and overlap == pytest.approx(0.1) and rcurv == 0.5
    assert np.allclose([ax, ay, az], -0.4 * n)
    assert not wall_contact(params, np.zeros((1, 4)), 0, *n, 0.5)[0]
