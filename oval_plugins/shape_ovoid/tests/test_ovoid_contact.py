"""Ovoid–ovoid contact geometry: the conformance kit (swap symmetry, rigid
motion, periodic images, arms, mass properties, D-file round trip), thousands
of random poses and the coaxial, side-by-side and crossed ones against the
densely sampled meridians, the ratio-1 limit, and the sweep statistic."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ovoid_helpers import SPEC, support

from oval_core.testing import (
    Pose,
    assembly,
    compare_with_reference,
    parametrize_with_checks,
    shape_poses,
)
from oval_plugins.shape_ovoid import axis_quaternion, meridian, plugin
from oval_plugins.shape_ovoid.kernels import contact_with_sweeps, pair_contact, sweep_statistics


@parametrize_with_checks([SPEC])
def test_conformance(spec, check):
    check(spec)


def test_contact_against_dense_sampling():
    """500 random poses (five β, ratios across eq. (2), ratio-1 bodies,
    nearly aligned pairs) beside the kit's 200: overlap within 1e-4 of the
    size, normal within 1e-2 rad, arms consistent, no false or missed
    contact (the slow test below takes 10000)."""
    poses = shape_poses(SPEC, seed=1, pairs=20, per_pair=25)
    contacts = sum(compare_with_reference(SPEC, pose, k) for k, pose in enumerate(poses))
    assert contacts > 200


@pytest.mark.slow
def test_contact_against_dense_sampling_deep_and_many():
    """10000 poses, overlaps up to 0.8 of the thinner body's inradius."""
    poses = shape_poses(SPEC, seed=2, pairs=400, per_pair=25, deep=0.8)
    contacts = sum(compare_with_reference(SPEC, pose, k) for k, pose in enumerate(poses))
    assert contacts > 5000


def _pose(shape, beta, axis_i, axis_j, direction, depth):
    """Two ovoids with the given world axes, j along ``direction``, overlapping
    by ``depth`` (negative: a gap) as the sampled meridians measure it."""
    body = assembly(plugin, shape, np.zeros((2, 2)), beta)
    data = plugin.build(body)
    orient = np.zeros((2, 4))
    for k, axis in enumerate((axis_i, axis_j)):
        a = np.asarray(axis, float) / np.linalg.norm(axis)
        orient[k] = axis_quaternion(np.array([math.acos(np.clip(a[2], -1, 1))]),
                                    np.array([math.atan2(a[1], a[0])]))[0]  # fmt: skip
    u = np.asarray(direction, float) / np.linalg.norm(direction)
    rot = [_matrix(q) for q in orient]
    support_i = lambda d, r=rot[0]: support(body, 0, d @ r)  # noqa: E731
    support_j = lambda d, r=rot[1]: support(body, 1, d @ r)  # noqa: E731
    reach = float(support_i(u[None])[0] + support_j(-u[None])[0])
    return Pose(data=data, params=np.array(data.params), orient=orient, b=(reach - depth) * u,
                scale=0.3, support_i=support_i, support_j=support_j)  # fmt: skip


def _matrix(q):
    from oval_core.testing.outline import quaternion_matrix

    return quaternion_matrix(q)


CASES = {
    # name: (axis_i, axis_j, direction)
    "coaxial": ((0, 0, 1), (0, 0, 1), (0, 0, 1)),
    "nearly coaxial": ((0, 0, 1), (1e-7, 0, 1), (0, 1e-8, 1)),
    "side by side": ((0, 0, 1), (0, 0, 1), (1, 0, 0)),
    "side by side, nearly parallel": ((0, 0, 1), (1e-9, 0, 1), (1, 1e-9, 0)),
    "crossed": ((0, 0, 1), (1, 0, 0), (0, 1, 0)),
    "end on side": ((1, 0, 0), (0, 0, 1), (1, 0, 0)),
    "tilted": ((0, 0.6, 0.8), (0.8, 0, 0.6), (0.3, 0.4, 0.866)),
}


@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize(("shape", "beta"), [([[0.5, 0.65], [0.6, 0.7]], 45.0),
                                             ([[0.5, 1.6], [0.45, 1.4]], 45.0),
                                             ([[0.5, 0.65], [0.5, 1.6]], 45.0),
                                             ([[0.5, 2.0], [0.4, 0.6]], 60.0)])  # fmt: skip
def test_special_poses_against_dense_sampling(case, shape, beta):
    """Coaxial, side-by-side, crossed and end-on poses, exact and within 1e-7
    of the degenerate alignment, at gaps and overlaps: the kernel agrees with
    the sampled meridians and its torus–torus iteration converges."""
    axis_i, axis_j, direction = CASES[case]
    for depth in (-0.01, 1e-6, 1e-3, 0.02, 0.08):
        pose = _pose(shape, beta, axis_i, axis_j, direction, depth)
        compare_with_reference(SPEC, pose)
        b = pose.b
        _result, _sweeps, _kind, capped = contact_with_sweeps(pose.params, pose.orient, 0, 1,
                                                              b[0], b[1], b[2])  # fmt: skip
        assert not capped


def test_ratio_one_is_a_sphere():
    """Ratio-1 ovoids give the sphere–sphere result exactly: overlap
    r_i + r_j − |b|, normal b/|b|, rcurv r_i r_j/(r_i + r_j)."""
    rng = np.random.default_rng(3)
    for _ in range(300):
        r = rng.uniform(0.3, 1.2, 2)
        beta = float(rng.choice([10.0, 45.0, 80.0]))
        body = assembly(plugin, np.column_stack([r, [1.0, 1.0]]), rng.uniform(0, 180, (2, 2)),
                        beta)  # fmt: skip
        data = plugin.build(body)
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        b = r.sum() * rng.uniform(0.9, 1.05) * u
        result = pair_contact(data.params, data.orient, 0, 1, *b)
        d = float(np.linalg.norm(b))
        overlap = r.sum() - d
        assert result[0] == (overlap > 0)
        if overlap > 0:
            assert result[1] == pytest.approx(overlap, abs=1e-14)
            assert result[2:5] == pytest.approx(tuple(u), abs=1e-14)
            assert result[11] == pytest.approx(r[0] * r[1] / r.sum(), rel=1e-12)


def test_rcurv_of_two_tori_side_by_side():
    """Two equal oblate ovoids side by side (parallel axes, equator to
    equator): the tori touch with principal radii r_torus (meridian) and w
    (the equator's circle), so R* = 1/√(det K) = 1/√((2/r_t)(2/w))."""
    from oval_plugins.shape_ovoid import meridian

    pose = _pose([[0.5, 0.7], [0.5, 0.7]], 45.0, (0, 0, 1), (0, 0, 1), (1, 0, 0), 1e-3)
    result = pose.contact(plugin)
    r_t = float(meridian(0.5, 0.7, 45.0)["r_torus"][0])
    assert result[0]
    assert result[1] == pytest.approx(1e-3, abs=1e-8)
    assert result[11] == pytest.approx(1.0 / math.sqrt((2 / r_t) * (2 / 0.5)), rel=1e-9)


def test_sweep_statistics_count_torus_contacts_and_their_sweeps():
    """Crossed tori take a few Newton sweeps, never the cap; cap–cap
    contacts take none."""
    poses = [_pose([[0.5, 0.65], [0.5, 0.65]], 45.0, (0, 0, 1), (1, 0, 0), (0, 1, 0), 1e-3),
             _pose([[0.5, 0.65], [0.5, 0.65]], 45.0, (0, 0, 1), (0, 0, 1), (0, 0, 1), 1e-3),
             _pose([[0.5, 1.6], [0.5, 1.6]], 45.0, (0, 0.6, 0.8), (0.8, 0, 0.6),
                   (0.3, 0.4, 0.866), 0.03)]  # fmt: skip
    kinds = []
    for pose in poses:
        b = pose.b
        result, sweeps, kind, capped = contact_with_sweeps(pose.params, pose.orient, 0, 1, *b)
        assert result[0] and not capped
        kinds.append((kind, sweeps))
        touching, torus, total, hit = sweep_statistics(pose.params, pose.orient,
                                                       np.array([0]), np.array([1]),
                                                       b.reshape(1, 3))  # fmt: skip
        assert (touching, torus, hit) == (1, int(kind == 3), 0)
        assert total == (sweeps if kind == 3 else 0)
    assert kinds[0][0] == 3 and 1 <= kinds[0][1] <= 8
    assert kinds[1] == (1, 0)


def test_the_docs_figure_draws_the_kernels_contact(tmp_path):
    """docs/img/ovoid_contact.svg: the pose the kernel puts at an overlap of
    0.02, a cap–torus contact, drawn with both bodies' arcs."""
    from oval_plugins.shape_ovoid.figure import contact_section_svg

    info = contact_section_svg(str(tmp_path / "figure.svg"))
    assert info["overlap"] == pytest.approx(0.02, abs=1e-9)
    assert info["kind"] == "cap–torus"
    assert (tmp_path / "figure.svg").read_text().count("<polyline") == 8


def test_wall_contact_is_the_support_towards_the_wall():
    """Against a rigid wall (inward normal n, centre at distance d): the
    penetration is the sampled support along −n less d, the arm ends on the
    wall (a·n = −d) at the deepest point's foot; ratio 1 gives the sphere's."""
    from oval_core.testing.outline import quaternion_matrix
    from oval_plugins.shape_ovoid.kernels import wall_contact

    rng = np.random.default_rng(5)
    body = assembly(plugin, [[0.5, 0.65], [0.5, 1.6], [0.4, 1.0]], rng.uniform(0, 170, (3, 2)),
                    45.0)  # fmt: skip
    data = plugin.build(body)
    for _ in range(200):
        k = int(rng.integers(0, 3))
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        r = quaternion_matrix(data.orient[k])
        reach = float(support(body, k, (-n @ r)[None])[0])
        distance = reach - rng.uniform(-0.02, 0.05)
        touching, overlap, ax, ay, az, rcurv = wall_contact(data.params, data.orient, k, *n,
                                                            distance)  # fmt: skip
        assert touching == (reach > distance)
        if touching:
            assert overlap == pytest.approx(reach - distance, abs=1e-6)
            assert np.dot([ax, ay, az], n) == pytest.approx(-distance, abs=1e-12)
            if k == 2:
                assert rcurv == pytest.approx(0.4, rel=1e-12)


def test_torus_torus_stops_early_only_at_a_separating_normal():
    """The early exit of ``torus_torus`` (an iterate inside both spans with
    g ≤ 0) leaves the converged answer's verdict as it was: over random
    pairs of tori near contact, a stop there means the full iteration (which
    never lets g grow) also ends at g ≤ 0, and a pair whose full iteration
    ends touching inside both spans never stops early: the same normal."""
    from oval_plugins.shape_ovoid import kernels as k

    rng = np.random.default_rng(11)
    early = touching = 0
    for _ in range(3000):
        ratio = rng.uniform(0.65, 1.6, 2)
        w = rng.uniform(0.4, 0.8, 2)
        geo = meridian(w, ratio, 45.0)
        a = rng.normal(size=(2, 3))
        a /= np.linalg.norm(a, axis=1)[:, None]
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        b = u * rng.uniform(0.8, 1.05) * (w.sum() + geo["half_height"].sum()) / 2.0
        floor = -(geo["r_torus"][0] + geo["r_torus"][1])
        cos_beta = math.cos(math.radians(45.0))
        args = (*u, *b, *a[0], *a[1], geo["x_torus"][0], geo["x_torus"][1])
        fast = k.torus_torus(*args, floor, cos_beta, cos_beta)
        full = k.torus_torus(*args, -math.inf, cos_beta, cos_beta)
        g_full = full[3] - floor
        in_spans = (abs(np.dot(full[:3], a[0])) <= cos_beta
                    and abs(np.dot(full[:3], a[1])) <= cos_beta)  # fmt: skip
        if fast[3] <= floor and fast[:3] != full[:3]:
            early += 1
            assert g_full <= 1e-12
        elif full[5] and in_spans and g_full > 0.0:
            touching += 1
            assert fast[:3] == full[:3]
    assert early > 100 and touching > 100


def test_a_warm_start_finds_the_cold_contact():
    """contact_from started from a nearby normal (a contact's last one), from
    a far one or from a stale separating one gives the cold start's contact:
    the same touching verdict, overlap and normal (the rolling-ball test and
    the all-pieces fallback hold whatever the start); near the solution the
    torus–torus iteration takes one sweep. The plugin declares the history."""
    from oval_plugins.shape_ovoid import kernels as k

    assert plugin.geometry_history == k.GEOMETRY_HISTORY == 7
    rng = np.random.default_rng(4)
    poses = shape_poses(SPEC, seed=3, pairs=20, per_pair=25)
    touching = warm_torus = 0
    for pose in poses:
        b = pose.b
        cold, _sweeps, kind, _capped = contact_with_sweeps(pose.params, pose.orient, 0, 1, *b)
        near = np.array(cold[2:5]) if cold[0] else b / np.linalg.norm(b)
        near = near + 1e-6 * rng.normal(size=3)
        far = rng.normal(size=3)
        for start, touched in ((near, 1.0), (far, 1.0), (far, -1.0)):
            is_near = start is near
            start = start / np.linalg.norm(start)
            warm, sweeps, warm_kind, _ = k.contact_from(pose.params, pose.orient, 0, 1, *b,
                                                        *start, touched)  # fmt: skip
            assert warm[0] == cold[0]
            if not cold[0]:
                continue
            assert warm[1] == pytest.approx(cold[1], rel=1e-9, abs=1e-12)
            assert np.allclose(warm[2:5], cold[2:5], atol=1e-6)
            if is_near and kind == 3 and warm_kind == 3:
                warm_torus += 1
                assert sweeps <= 2
        touching += bool(cold[0])
    assert touching > 100 and warm_torus > 10


def test_one_sweep_from_a_step_old_normal_is_converged():
    """The torus–torus iteration stops after a full Newton step below
    SWEEP_DONE: started 4e-5 rad off the converged normal (a time step's
    turn on the cost path) it takes one sweep, and that sweep leaves the
    normal within 1e-8 rad of the fully converged one (quadratic
    convergence: measured ≤ 8e-10 on DProlate_1800's contacts), the overlap
    to 1e-12 of the radius; started 3e-3 rad off it ends as close. A stop
    loose enough to end before converging (the second start), or one that
    spends a second sweep on the first, fails here."""
    from oval_plugins.shape_ovoid import kernels as k

    rng = np.random.default_rng(11)
    poses = shape_poses(SPEC, seed=5, pairs=20, per_pair=25)
    checked = 0
    for pose in poses:
        b = pose.b
        cold, _, kind, _ = contact_with_sweeps(pose.params, pose.orient, 0, 1, *b)
        if not cold[0] or kind != 3:
            continue
        exact = np.array(cold[2:5])
        for _ in range(3):  # warm solves from the answer polish it to round-off
            again, _, _, _ = k.contact_from(pose.params, pose.orient, 0, 1, *b, *exact, 1.0)
            exact = np.array(again[2:5])
        tangent = rng.normal(size=3)
        tangent -= tangent.dot(exact) * exact
        tangent /= np.linalg.norm(tangent)
        for off, most in ((4e-5, 1), (3e-3, 3)):
            start = exact * math.cos(off) + tangent * math.sin(off)
            warm, sweeps, warm_kind, _ = k.contact_from(pose.params, pose.orient, 0, 1, *b,
                                                        *start, 1.0)  # fmt: skip
            if warm_kind != 3:
                continue
            checked += 1
            assert sweeps <= most, off
            assert np.linalg.norm(np.array(warm[2:5]) - exact) < 1e-8, off
            assert warm[1] == pytest.approx(again[1], abs=1e-12 * pose.params[0, k.P_BOUND])
    assert checked > 100
