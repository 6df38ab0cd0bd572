"""Ellipse–ellipse contact: the conformance kit (symmetries, invariances, and
agreement with an independent reference, dense sampling of both outlines,
over random poses), its limits and its diagnostics."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ellipse_helpers import SPEC, build, outline

from oval_core.testing import compare_with_reference, parametrize_with_checks, shape_poses
from oval_core.testing.outline import penetration
from oval_plugins.shape_ellipse import Ellipse
from oval_plugins.shape_ellipse import kernels as k
from oval_plugins.shape_ellipse.kernels import pair_contact


@parametrize_with_checks([SPEC])
def test_conformance(spec, check):
    """The kit's shape checks: swap symmetry, rigid motion, periodic images,
    arms, 300 poses against the sampled outlines, D-file round trip, mass."""
    check(spec)


def test_contact_against_dense_sampling_of_both_outlines():
    """1600 random poses, ratios down to 0.2, nearly parallel flat sides and
    periodic images: overlap within 1e-6 of the minor radius, normal within
    1e-4 rad, no false or missed contact, no solve outside the proven range."""
    contacts = 0
    for index, pose in enumerate(shape_poses(SPEC, seed=1, pairs=64, per_pair=25)):
        contacts += compare_with_reference(SPEC, pose, index)
        assert Ellipse.solver_counts(pose.params) == {"deep": 0, "capped": 0}
    assert contacts > 500


@pytest.mark.slow
def test_contact_against_dense_sampling_deep_and_many():
    """20000 poses, overlaps up to 1.5 minor radii (beyond the proven range)."""
    poses = shape_poses(SPEC, seed=2, pairs=800, per_pair=25, deep=1.5)
    contacts = sum(compare_with_reference(SPEC, pose, index) for index, pose in enumerate(poses))
    assert contacts > 8000


def test_ratio_one_is_a_circle():
    rng = np.random.default_rng(6)
    for _ in range(400):
        r = rng.uniform(0.3, 1.2, 2)
        data = build(r, [1.0, 1.0], rng.uniform(-4, 4, 2))
        u = rng.uniform(0, 2 * math.pi)
        distance = r.sum() * rng.uniform(0.9, 1.05)
        bx, by = distance * math.cos(u), distance * math.sin(u)
        result = pair_contact(data.params, data.orient, 0, 1, bx, by, 0.0)
        d = math.sqrt(bx * bx + by * by)
        overlap = r.sum() - d
        assert result[0] == (overlap > 0)
        if overlap <= 0:
            continue
        nx, ny = bx / d, by / d
        arm_i, arm_j = r[0] - 0.5 * overlap, r[1] - 0.5 * overlap
        expected = (overlap, nx, ny, 0.0, arm_i * nx, arm_i * ny, 0.0, -arm_j * nx, -arm_j * ny,
                    0.0, r[0] * r[1] / r.sum())  # fmt: skip
        assert result[1:] == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize(("theta", "rho"), [(0.0, 0.3**2 / 0.9), (90.0, 0.9**2 / 0.3)])
def test_radius_of_curvature_at_the_tips_and_sides(theta, rho):
    """Two equal ellipses (a = 0.9, b = 0.3) along the x axis: tip to tip the
    radius of curvature is b²/a, side to side a²/b; rcurv is half of it."""
    data = build([0.9, 0.9], [1 / 3, 1 / 3], np.radians([theta, theta]))
    reach = 1.8 if theta == 0.0 else 0.6
    result = pair_contact(data.params, data.orient, 0, 1, reach - 1e-3, 0.0, 0.0)
    assert result[0]
    assert result[1] == pytest.approx(1e-3, abs=1e-14)
    assert (result[2], result[3]) == pytest.approx((1.0, 0.0), abs=1e-14)
    assert result[11] == pytest.approx(0.5 * rho, rel=1e-12)


def test_deep_overlap_is_counted_and_still_a_common_normal():
    """Two thin ellipses crossed at their middles overlap far beyond c/2: the
    solve counts it in params[i, P_DEEP] and still returns a common normal
    with the reference's depth (here the global minimum too)."""
    data = build([1.0, 1.0], [0.2, 0.2], [0.0, 0.5 * math.pi])
    b = (0.05, 0.02)
    result = pair_contact(data.params, data.orient, 0, 1, b[0], b[1], 0.0)
    assert result[0]
    assert data.params[0, k.P_DEEP] == 1 and data.params[:, k.P_CAP].sum() == 0
    assert Ellipse.solver_counts(data) == {"deep": 1, "capped": 0}
    depth, _angle = penetration(outline(1.0, 0.2, 0.0), outline(1.0, 0.2, 0.5 * math.pi), b)
    assert result[1] == pytest.approx(depth, abs=1e-9)
