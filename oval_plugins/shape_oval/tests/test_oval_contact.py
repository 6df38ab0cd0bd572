"""Oval–oval contact geometry against an independent reference (dense
sampling of both outlines), its symmetries, and its limits."""

from __future__ import annotations

import math

import numpy as np
import pytest
from oval_helpers import boundary, build, ovals, penetration, scene, support

from oval_core.run import Run
from oval_plugins.shape_oval import ratio_bounds
from oval_plugins.shape_oval.kernels import pair_contact

BETAS = [1.0, 10.0, 30.0, 45.0, 60.0, 80.0, 89.0, 90.0]


def _rotate(points, angle):
    c, s = math.cos(angle), math.sin(angle)
    return points @ np.array([[c, s], [-s, c]])


def _angle(a, b):
    return abs((a - b + math.pi) % (2 * math.pi) - math.pi)


def _random_pair(rng, beta):
    lower, upper = ratio_bounds(beta)
    lower, upper = max(lower * 1.02, 0.2), min(upper * 0.98, 5.0)
    ratios = rng.uniform(lower, upper, 2)
    if rng.random() < 0.1 and beta < 90.0:
        ratios[1] = 1.0
    return rng.uniform(0.5, 1.5, 2), ratios


def poses(seed, pairs, per_pair, deep=0.3):
    """Random poses: (data, outline i, outline j, b, scale) with j's image
    across a sheared periodic cell; relative angles random or nearly
    parallel/perpendicular; overlaps from a small gap to ``deep`` of the
    smaller half-size."""
    rng = np.random.default_rng(seed)
    cell = np.array([[12.0, 3.0], [0.0, 11.0]])
    for p in range(pairs):
        beta = BETAS[p % len(BETAS)]
        half, ratios = _random_pair(rng, beta)
        base_i, _ = boundary(half[0], ratios[0], beta, 0.0)
        base_j, _ = boundary(half[1], ratios[1], beta, 0.0)
        scale = min(half.min(), (half * ratios).min())
        for k in range(per_pair):
            theta = rng.uniform(-math.pi, math.pi, 2)
            if k % 4 == 0:
                theta[1] = theta[0] + rng.choice([0.0, 0.5 * math.pi, math.pi])
                theta[1] += rng.choice([0.0, rng.normal(0.0, 1e-3)])
            p_i = _rotate(base_i, theta[0])
            p_j = _rotate(base_j, theta[1])
            u = rng.uniform(0.0, 2.0 * math.pi)
            direction = np.array([math.cos(u), math.sin(u)])
            reach = np.max(p_i @ direction) + np.max(-(p_j @ direction))
            branch = (reach - rng.uniform(-0.05, deep) * scale) * direction
            # as the step kernel forms it: b = x_j − x_i + H·k for the image k
            x_i = rng.uniform(0.0, 12.0, 2)
            shift = rng.integers(-1, 2, 2)
            x_j = x_i + branch - cell @ shift
            b = x_j - x_i + cell @ shift
            data = build(half, ratios, theta, beta)
            yield data, p_i, p_j, b, scale


def check_against_reference(data, p_i, p_j, b, scale):
    depth, angle = penetration(p_i, p_j, b)
    result = pair_contact(data.params, data.orient, 0, 1, b[0], b[1], 0.0)
    touching, overlap, nx, ny, _nz, aix, aiy, _, ajx, ajy, _, rcurv = result
    if depth < -1e-9 * scale:
        assert not touching, f"a contact across a gap of {-depth:.3g}"
        return 0
    if depth < 1e-9 * scale:
        return 0  # grazing: either answer is right
    assert touching, f"missed an overlap of {depth:.3g}"
    assert abs(overlap - depth) <= 1e-6 * scale
    assert _angle(math.atan2(ny, nx), angle) <= 1e-4
    # arms: to the same point, half the overlap inside each outline along n
    n = np.array([nx, ny])
    assert aix - ajx == pytest.approx(b[0], abs=1e-12)
    assert aiy - ajy == pytest.approx(b[1], abs=1e-12)
    assert support(p_i, n) - (aix * nx + aiy * ny) == pytest.approx(0.5 * depth, abs=1e-6)
    assert support(-p_j, n) + (ajx * nx + ajy * ny) == pytest.approx(0.5 * depth, abs=1e-6)
    # and between the two outlines' contact points along the tangent, where
    # those are points (not a flat side, where any point of the overlap will do)
    t = np.array([-ny, nx])
    near_i = p_i[p_i @ n > np.max(p_i @ n) - 1e-7 * scale] @ t
    near_j = p_j[-(p_j @ n) > np.max(-(p_j @ n)) - 1e-7 * scale] @ t
    if np.ptp(near_i) < 1e-3 * scale and np.ptp(near_j) < 1e-3 * scale:
        mid = 0.5 * (near_i.mean() + near_j.mean() + b @ t)
        assert abs(np.array([aix, aiy]) @ t - mid) < 2e-3 * scale
    assert rcurv > 0
    return 1


def test_contact_against_dense_sampling_of_both_outlines():
    """1600 random poses (all eight β, ratios across eq. (2), ratio-1 ovals,
    nearly parallel flat sides, periodic images): the overlap within 1e-6
    of the size, the normal within 1e-4 rad, no false or missed contact."""
    contacts = sum(check_against_reference(*pose) for pose in poses(1, 64, 25))
    assert contacts > 500


@pytest.mark.slow
def test_contact_against_dense_sampling_deep_and_many():
    """20000 poses, overlaps up to 1.5 times the smaller half-size."""
    contacts = sum(check_against_reference(*pose) for pose in poses(2, 800, 25, deep=1.5))
    assert contacts > 8000


def test_swapping_the_particles_reverses_the_normal_and_swaps_the_arms():
    checked = 0
    for data, _p, _q, b, _scale in poses(3, 24, 20, deep=0.5):
        one = pair_contact(data.params, data.orient, 0, 1, b[0], b[1], 0.0)
        two = pair_contact(data.params, data.orient, 1, 0, -b[0], -b[1], 0.0)
        assert one[0] == two[0]
        if not one[0]:
            continue
        checked += 1
        assert two[1] == pytest.approx(one[1], abs=1e-12)
        assert (two[2], two[3]) == pytest.approx((-one[2], -one[3]), abs=1e-12)
        assert (two[5], two[6]) == pytest.approx((one[8], one[9]), abs=1e-12)
        assert (two[8], two[9]) == pytest.approx((one[5], one[6]), abs=1e-12)
        assert two[11] == pytest.approx(one[11], rel=1e-12)
    assert checked > 200


def test_rigid_motion_of_both_particles_changes_nothing_but_the_frame():
    rng = np.random.default_rng(4)
    checked = 0
    for data, _p, _q, b, _scale in poses(5, 24, 20, deep=0.5):
        turn = rng.uniform(-math.pi, math.pi)
        c, s = math.cos(turn), math.sin(turn)
        moved = data.orient.copy()
        moved[:, 0] += turn
        moved[:, 1] = np.cos(moved[:, 0])
        moved[:, 2] = np.sin(moved[:, 0])
        # a translation by a large offset: b is formed from the moved positions
        offset = rng.uniform(-1e3, 1e3, 2)
        x_i = offset
        x_j = offset + np.array([c * b[0] - s * b[1], s * b[0] + c * b[1]])
        bx, by = x_j - x_i
        one = pair_contact(data.params, data.orient, 0, 1, b[0], b[1], 0.0)
        two = pair_contact(data.params, moved, 0, 1, bx, by, 0.0)
        assert one[0] == two[0]
        if not one[0]:
            continue
        checked += 1
        assert two[1] == pytest.approx(one[1], abs=1e-10)
        assert (two[2], two[3]) == pytest.approx((c * one[2] - s * one[3], s * one[2] + c * one[3]),
                                                 abs=1e-10)  # fmt: skip
        assert (two[5], two[6]) == pytest.approx((c * one[5] - s * one[6], s * one[5] + c * one[6]),
                                                 abs=1e-10)  # fmt: skip
    assert checked > 200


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
        depth, _angle = penetration(base, _rotate(base, tilt), b)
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
