"""Oval–oval contact geometry: the conformance kit (symmetries, invariances,
and agreement with an independent reference, dense sampling of both
outlines, over random poses), and its limits."""

from __future__ import annotations

import math

import numpy as np
import pytest
from oval_helpers import SPEC, boundary, build, ovals, scene

from oval_core.api import Run
from oval_core.testing import compare_with_reference, parametrize_with_checks, shape_poses
from oval_core.testing.outline import penetration, rotate
from oval_plugins.shape_oval.kernels import pair_contact


@parametrize_with_checks([SPEC])
def test_conformance(spec, check):
    """The kit's shape checks: swap symmetry, rigid motion, periodic images,
    arms, 300 poses against the sampled outlines, D-file round trip, mass."""
    check(spec)


def test_contact_against_dense_sampling_of_both_outlines():
    """1600 random poses (all eight β, ratios across eq. (2), ratio-1 ovals,
    nearly parallel flat sides, periodic images): the overlap within 1e-6
    of the size, the normal within 1e-4 rad, no false or missed contact."""
    poses = shape_poses(SPEC, seed=1, pairs=64, per_pair=25)
    contacts = sum(compare_with_reference(SPEC, pose, k) for k, pose in enumerate(poses))
    assert contacts > 500


@pytest.mark.slow
def test_contact_against_dense_sampling_deep_and_many():
    """20000 poses, overlaps up to 1.5 times the smaller half-size."""
    poses = shape_poses(SPEC, seed=2, pairs=800, per_pair=25, deep=1.5)
    contacts = sum(compare_with_reference(SPEC, pose, k) for k, pose in enumerate(poses))
    assert contacts > 8000


@pytest.mark.parametrize("beta", [5.0, 30.0, 60.0, 89.0])
def test_ratio_one_is_a_circle(beta):
    """Ovals of ratio 1 give the circle–circle result: overlap r_i + r_j − |b|,
    normal b/|b|, arms (r − overlap/2)·(±n), rcurv r_i r_j/(r_i + r_j)."""
    rng = np.random.default_rng(6)
    for _ in range(200):
        r = rng.uniform(0.3, 1.2, 2)
        data = build(r, [1.0, 1.0], rng.uniform(-4, 4, 2), beta)
        u = rng.uniform(0, 2 * math.pi)
        distance = (r.sum()) * rng.uniform(0.9, 1.05)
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


def test_ends_touching_along_the_width_axis():
    """Two equal ovals end to end: the normal is the width axis, the overlap
    2a − |b|, and rcurv that of two end arcs, r_end/2."""
    data = build([0.5, 0.5], [0.7, 0.7], [0.3, 0.3], 30.0)
    e = np.array([math.cos(0.3), math.sin(0.3)])
    b = (1.0 - 1e-3) * e
    result = pair_contact(data.params, data.orient, 0, 1, b[0], b[1], 0.0)
    assert result[0]
    assert result[1] == pytest.approx(1e-3, abs=1e-14)
    assert (result[2], result[3]) == pytest.approx(tuple(e), abs=1e-14)
    assert result[11] == pytest.approx(0.5 * data.params[0, 2], rel=1e-14)


def test_stadiums_with_parallel_flat_sides():
    """β = 90°: two stadiums side by side, flats exactly parallel (the overlap
    of the flats, normal along them) or tilted by ±1e-6 rad (the reference)."""
    half, ratio = 0.5, 2.0  # semicircles of radius 0.5, flats 1.0 long
    b = (2 * half - 1e-3, 0.3)
    data = build([half, half], [ratio, ratio], [0.0, 0.0], 90.0)
    result = pair_contact(data.params, data.orient, 0, 1, b[0], b[1], 0.0)
    assert result[0]
    assert result[1] == pytest.approx(1e-3, abs=1e-15)
    assert (result[2], result[3]) == (1.0, 0.0)
    assert result[11] == pytest.approx(0.5)
    base, _ = boundary(half, ratio, 90.0, 0.0)
    for tilt in (1e-6, -1e-6, 1e-3):
        data = build([half, half], [ratio, ratio], [0.0, tilt], 90.0)
        result = pair_contact(data.params, data.orient, 0, 1, b[0], b[1], 0.0)
        depth, _angle = penetration(base, rotate(base, tilt), b)
        assert result[0]
        assert result[1] == pytest.approx(depth, abs=1e-9)


def test_contact_across_the_periodic_boundary_in_a_run():
    """Ovals straddling the edges of a sheared cell touch through their images:
    end to end across x1 (image shift −H[:, 0]) and across x2 (−H[:, 1],
    which carries the shear offset 2)."""
    positions = [[0.3, 5.0], [9.305, 5.0], [3.0, 0.3], [5.0, 9.305]]
    assembly = ovals([0.5] * 4, [0.7] * 4, positions, [0.0, 0.0, 90.0, 90.0], cell=10.0)
    assembly.xcell[0, 1] = 2.0
    run = Run(scene(assembly))
    assert run.summary_start["contacts"] == 2
    assert run.mean_overlap == pytest.approx(5e-3, abs=1e-12)  # the mean overlap
    data = run.shape_data
    result = pair_contact(data.params, data.orient, 2, 3, 0.0, -0.995, 0.0)
    assert result[0] and result[1] == pytest.approx(5e-3, abs=1e-12)
