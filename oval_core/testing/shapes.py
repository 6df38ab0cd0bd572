"""Conformance checks of shape plugins (the kernel contract of
:mod:`oval_core.contracts`: ``pair_contact`` and the Python methods).

The kit makes bodies with the spec's ``sample`` (a small Assembly), builds
them with the plugin, gives them orientations of its own choosing (the
contract's orientation block: θ, cos θ, sin θ in 2D, a unit quaternion in
3D) and places them near contact using the spec's ``outline`` (2D) or
``support`` (3D): the reference the kernel is compared with.
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from oval_core.api import Assembly
from oval_core.testing import outline as ref
from oval_core.testing.base import Spec, check, check_plugin

__all__ = [
    "ShapeSpec",
    "Pose",
    "assembly",
    "shape_poses",
    "compare_with_reference",
    "check_shape_plugin",
]

#: a sheared periodic cell, for forming branch vectors across images
CELL_2D = np.array([[12.0, 3.0], [0.0, 11.0]])
CELL_3D = np.array([[12.0, 3.0, 1.0], [0.0, 11.0, 2.0], [0.0, 0.0, 13.0]])


@dataclass
class ShapeSpec(Spec):
    """A shape plugin and how to make and see its bodies.

    ``sample(rng)`` returns an :class:`~oval_core.scene.Assembly` of at least
    two bodies (random sizes; see :func:`assembly`). ``outline(assembly, k)``
    returns points on particle k's boundary, body frame, about its centre
    (2D: counter-clockwise, dense: about 20000). ``support(assembly, k,
    dirs)`` returns particle k's support values for body-frame unit
    directions (m, 3) (3D; from the outline when not given). ``pairs`` ×
    ``per_pair`` random poses are drawn, overlaps from a small gap to
    ``deep`` of the thinner body's inradius; the kernel must match the
    reference overlap within ``tolerance`` of that size and the normal
    within ``angle_tolerance`` radians.
    """

    sample: Callable | None = None
    outline: Callable | None = None
    support: Callable | None = None
    pairs: int = 12
    per_pair: int = 25
    deep: float = 0.3
    tolerance: float | None = None
    angle_tolerance: float | None = None
    seed: int = 0
    _poses: list | None = field(default=None, repr=False, compare=False)

    @property
    def dim(self) -> int:
        return int(self.plugin.dim)

    def overlap_tolerance(self) -> float:
        return self.tolerance if self.tolerance is not None else (1e-6 if self.dim == 2 else 1e-4)

    def normal_tolerance(self) -> float:
        if self.angle_tolerance is not None:
            return self.angle_tolerance
        return 1e-4 if self.dim == 2 else 1e-2

    def poses(self) -> list:
        """The spec's random poses (drawn once)."""
        if self._poses is None:
            self._poses = list(shape_poses(self, self.seed, self.pairs, self.per_pair, self.deep))
        return self._poses


def assembly(plugin, shape_params, orientations=None, beta=None, positions=None) -> Assembly:
    """An Assembly of ``plugin``'s bodies: one row of D-file shape columns per
    particle, orientation columns as the D-file writes them (none by default)."""
    shape = np.atleast_2d(np.asarray(shape_params, dtype=np.float64))
    n = shape.shape[0]
    pos = np.zeros((n, 3))
    if positions is not None:
        given = np.asarray(positions, dtype=np.float64).reshape(n, -1)
        pos[:, : given.shape[1]] = given
    orient = (
        np.zeros((n, 0)) if orientations is None else np.asarray(orientations, float).reshape(n, -1)
    )
    return Assembly(
        kshape=int(plugin.kshape or 0),
        shape=str(plugin.name),
        dim=int(plugin.dim),
        xcell=np.eye(3) * 100.0,
        shape_params=shape,
        positions=pos,
        orientations=orient.copy(),
        beta=beta,
        source="<oval_core.testing>",
    )


def _kernel(plugin):
    return importlib.import_module(plugin.kernel_module).pair_contact


def _random_orient(rng, dim: int, near=None) -> np.ndarray:
    """A random orientation row of the contract's block; ``near``: close to a
    multiple of 90° from that row (2D), the cases where flat sides line up."""
    row = np.zeros(4)
    if dim == 2:
        theta = rng.uniform(-math.pi, math.pi)
        if near is not None:
            theta = near[0] + rng.choice([0.0, 0.5 * math.pi, math.pi])
            theta += rng.choice([0.0, rng.normal(0.0, 1e-3)])
        row[:3] = theta, math.cos(theta), math.sin(theta)
    else:
        q = rng.normal(size=4)
        row[:] = q / np.linalg.norm(q)
    return row


def _random_rotation(rng, dim: int, pose):
    """A random rotation of the pair: its matrix (3, 3) and the pose's two
    orientation rows turned by it (an angle in 2D, a unit quaternion in 3D)."""
    if dim == 2:
        turn = rng.uniform(-math.pi, math.pi)
        rot = np.eye(3)
        rot[:2, :2] = [[math.cos(turn), -math.sin(turn)], [math.sin(turn), math.cos(turn)]]
    else:
        turn = rng.normal(size=4)
        turn /= np.linalg.norm(turn)
        rot = ref.quaternion_matrix(turn)
    orient = pose.orient.copy()
    for k in (0, 1):
        orient[k] = _turn(pose.orient[k], dim, turn)
    return rot, orient


def _turn(row: np.ndarray, dim: int, turn) -> np.ndarray:
    """An orientation row turned by ``turn`` (an angle in 2D, a quaternion in 3D)."""
    out = row.copy()
    if dim == 2:
        out[0] = row[0] + turn
        out[1], out[2] = math.cos(out[0]), math.sin(out[0])
        return out
    w1, x1, y1, z1 = turn
    w2, x2, y2, z2 = row
    out[:] = (
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    )
    return out


def _matrix(row: np.ndarray, dim: int) -> np.ndarray:
    if dim == 2:
        c, s = row[1], row[2]
        return np.array([[c, -s], [s, c]])
    return ref.quaternion_matrix(row)


@dataclass
class Pose:
    """Two bodies (rows 0 and 1 of ``params``/``orient``) with j's image at ``b``.

    ``world_i``/``world_j``: 2D outlines in the world frame about each centre;
    ``support_i``/``support_j``: 3D world support functions. ``scale`` is the
    thinner body's inradius.
    """

    data: object
    params: np.ndarray
    orient: np.ndarray
    b: np.ndarray
    scale: float
    world_i: np.ndarray | None = None
    world_j: np.ndarray | None = None
    support_i: Callable | None = None
    support_j: Callable | None = None

    def contact(self, plugin, i=0, j=1, b=None, orient=None, params=None):
        b = self.b if b is None else b
        return _kernel(plugin)(
            self.params if params is None else params,
            self.orient if orient is None else orient,
            i,
            j,
            float(b[0]),
            float(b[1]),
            float(b[2]),
        )


def _body_support(spec: ShapeSpec, body, k: int) -> Callable:
    """Body-frame support function of particle k of ``body`` (3D)."""
    if spec.support is not None:
        return lambda dirs: np.asarray(spec.support(body, k, dirs), dtype=np.float64)
    points = np.asarray(spec.outline(body, k), dtype=np.float64)
    return lambda dirs: (points @ dirs.T).max(axis=0)


def shape_poses(spec: ShapeSpec, seed: int, pairs: int, per_pair: int, deep: float = 0.3):
    """Random poses of pairs of the spec's bodies near contact: relative
    orientations random or (a quarter) nearly aligned, overlaps from a gap of
    0.05 to ``deep`` times the thinner body's inradius, j's image across a
    sheared periodic cell (the branch vector formed as the step kernel
    forms it, b = x_j − x_i + H·k)."""
    plugin, dim = spec.plugin, spec.dim
    rng = np.random.default_rng(seed)
    cell = CELL_2D if dim == 2 else CELL_3D
    for _ in range(pairs):
        body = spec.sample(rng)
        data = plugin.build(body)
        if dim == 2:
            base = [np.asarray(spec.outline(body, k), dtype=np.float64) for k in (0, 1)]
            scale = min(ref.inradius(p) for p in base)
        else:
            body_support = [_body_support(spec, body, k) for k in (0, 1)]
            dirs = ref.fibonacci_directions(2000)
            scale = min(float(h(dirs).min()) for h in body_support)
        for q in range(per_pair):
            orient = np.array(data.orient, dtype=np.float64, copy=True)
            orient[0] = _random_orient(rng, dim)
            orient[1] = _random_orient(rng, dim, near=orient[0] if q % 4 == 0 else None)
            rot = [_matrix(orient[k], dim) for k in (0, 1)]
            direction = rng.normal(size=dim)
            direction /= np.linalg.norm(direction)
            pose = Pose(
                data=data,
                params=np.array(data.params, dtype=np.float64),
                orient=orient,
                b=np.zeros(3),
                scale=scale,
            )
            if dim == 2:
                pose.world_i = np.ascontiguousarray(base[0] @ rot[0].T)
                pose.world_j = np.ascontiguousarray(base[1] @ rot[1].T)
                reach = np.max(pose.world_i @ direction) + np.max(-(pose.world_j @ direction))
            else:
                hi, hj = body_support
                pose.support_i = lambda d, h=hi, r=rot[0]: h(d @ r)
                pose.support_j = lambda d, h=hj, r=rot[1]: h(d @ r)
                reach = float(
                    pose.support_i(direction[None])[0] + pose.support_j(-direction[None])[0]
                )
            branch = (reach - rng.uniform(-0.05, deep) * scale) * direction
            x_i = rng.uniform(0.0, 12.0, dim)
            shift = rng.integers(-1, 2, dim)
            x_j = x_i + branch - cell @ shift
            pose.b[:dim] = x_j - x_i + cell @ shift
            yield pose


def compare_with_reference(spec: ShapeSpec, pose: Pose, index: int = 0) -> int:
    """Compare the kernel with the sampled outlines for one pose; return 1 for
    a contact checked, 0 for a gap or a graze; raise CheckFailure otherwise."""
    prop = "brute-force outline agreement"
    dim, scale, b = spec.dim, pose.scale, pose.b
    if dim == 2:
        depth, angle = ref.penetration(pose.world_i, pose.world_j, b[:2])
        normal = np.array([math.cos(angle), math.sin(angle), 0.0])
    else:
        depth, normal = ref.penetration_3d(pose.support_i, pose.support_j, b)
    result = pose.contact(spec.plugin)
    touching, overlap = bool(result[0]), float(result[1])
    n = np.array(result[2:5])
    where = f"pose {index}"
    tol = spec.overlap_tolerance() * scale
    grazing = 1e-9 * scale if dim == 2 else tol
    if depth < -grazing:
        if touching:
            raise spec.fail(
                prop, f"{where}: a contact (overlap {overlap:.3g}) across a gap of {-depth:.3g}"
            )
        return 0
    if depth < grazing:
        return 0  # grazing: either answer is right
    if not touching:
        raise spec.fail(prop, f"{where}: missed an overlap of {depth:.3g}")
    if abs(overlap - depth) > tol:
        raise spec.fail(prop, f"{where}: overlap {overlap:.9g}, the outlines give {depth:.9g}")
    cos = float(np.clip(n @ normal, -1.0, 1.0))
    if math.acos(cos) > spec.normal_tolerance():
        raise spec.fail(
            prop,
            f"{where}: normal {np.array2string(n[:dim], precision=6)}, the "
            f"outlines give {np.array2string(normal[:dim], precision=6)}",
        )
    _check_arms(spec, pose, result, where)
    return 1


def _check_arms(spec: ShapeSpec, pose: Pose, result, where: str) -> None:
    """a_i − a_j = b (one contact point); along n, each surface lies overlap/2
    beyond it (the two bodies' deepest points are ``overlap`` apart)."""
    prop = "arms consistent with the normal and the overlap"
    dim, b = spec.dim, pose.b
    overlap = float(result[1])
    n = np.array(result[2:5])
    a_i, a_j = np.array(result[5:8]), np.array(result[8:11])
    if np.max(np.abs(a_i - a_j - b)) > 1e-10 * max(1.0, float(np.abs(b).max())):
        raise spec.fail(
            prop,
            f"{where}: a_i − a_j = {np.array2string(a_i - a_j, precision=9)} "
            f"is not the branch vector {np.array2string(b, precision=9)}",
        )
    tol = (1e-6 if dim == 2 else 1e-3) * pose.scale
    if dim == 2:
        beyond_i = ref.support(pose.world_i, n[:2]) - a_i[:2] @ n[:2]
        beyond_j = ref.support(-pose.world_j, n[:2]) + a_j[:2] @ n[:2]
    else:
        beyond_i = float(pose.support_i(n[None])[0]) - a_i @ n
        beyond_j = float(pose.support_j(-n[None])[0]) + a_j @ n
    for who, beyond in (("i", beyond_i), ("j", beyond_j)):
        if abs(beyond - 0.5 * overlap) > tol:
            raise spec.fail(
                prop,
                f"{where}: {who}'s surface lies {beyond:.9g} beyond the "
                f"contact point along n, not overlap/2 = {0.5 * overlap:.9g}",
            )


def _same(one, two, tol: float) -> bool:
    return bool(np.max(np.abs(np.asarray(one, float) - np.asarray(two, float))) <= tol)


def _touching(spec: ShapeSpec):
    for index, pose in enumerate(spec.poses()):
        result = pose.contact(spec.plugin)
        yield index, pose, result


def _require_some(spec: ShapeSpec, prop: str, count: int) -> None:
    if count < 10:
        raise spec.fail(
            prop,
            f"only {count} of {len(spec.poses())} poses touch; the kit needs "
            "more contacts to judge (check the spec's outline and sample)",
        )


def _both_touch(spec: ShapeSpec, prop: str, index: int, pose: Pose, one, two, what) -> bool:
    """Whether both results touch; raise when one does and the other does not
    (unless the overlap is a graze, where either answer is right)."""
    if bool(one[0]) == bool(two[0]):
        return bool(one[0])
    if min(abs(one[1]), abs(two[1])) < 1e-7 * pose.scale:
        return False
    raise spec.fail(
        prop, f"pose {index}: touching is {bool(one[0])} {what[0]} and {bool(two[0])} {what[1]}"
    )


@check("shape")
def check_swap_symmetry(spec: ShapeSpec) -> None:
    """Swapping i and j (and reversing b) gives the same overlap and rcurv, the
    opposite normal and the arms swapped."""
    prop = "swap symmetry"
    checked = 0
    for index, pose, one in _touching(spec):
        two = pose.contact(spec.plugin, 1, 0, -pose.b)
        if not _both_touch(spec, prop, index, pose, one, two, ("as (i, j)", "as (j, i)")):
            continue
        checked += 1
        tol = 1e-9 * max(1.0, pose.scale)
        if not (
            _same(one[1], two[1], tol)
            and _same(one[2:5], -np.array(two[2:5]), 1e-8)
            and _same(one[5:8], two[8:11], tol * 10)
            and _same(one[8:11], two[5:8], tol * 10)
            and abs(one[11] - two[11]) <= 1e-8 * abs(one[11])
        ):
            raise spec.fail(
                prop, f"pose {index}: (i, j) gives {_fmt(one)}, (j, i) gives {_fmt(two)}"
            )
    _require_some(spec, prop, checked)


def _fmt(result) -> str:
    return "(" + ", ".join(f"{float(v):.9g}" for v in result) + ")"


@check("shape")
def check_rigid_motion_invariance(spec: ShapeSpec) -> None:
    """Turning and translating both bodies together turns the normal and the
    arms with them and keeps the overlap and rcurv."""
    prop = "rigid-motion invariance"
    rng = np.random.default_rng(spec.seed + 1)
    dim = spec.dim
    checked = 0
    for index, pose, one in _touching(spec):
        rot, orient = _random_rotation(rng, dim, pose)
        # a translation by a large offset: b formed from the moved positions
        offset = np.zeros(3)
        offset[:dim] = rng.uniform(-1e3, 1e3, dim)
        b = (offset + rot @ pose.b) - offset
        two = pose.contact(spec.plugin, b=b, orient=orient, params=pose.params.copy())
        if not _both_touch(spec, prop, index, pose, one, two, ("before", "after a motion")):
            continue
        checked += 1
        tol = 1e-8 * max(1.0, pose.scale)
        if not (
            _same(one[1], two[1], tol)
            and _same(rot @ np.array(one[2:5]), two[2:5], 1e-7)
            and _same(rot @ np.array(one[5:8]), two[5:8], 1e-7)
            and _same(rot @ np.array(one[8:11]), two[8:11], 1e-7)
            and abs(one[11] - two[11]) <= 1e-6 * abs(one[11])
        ):
            raise spec.fail(
                prop,
                f"pose {index}: before {_fmt(one)}, after the motion "
                f"{_fmt(two)} (normal and arms should turn with the bodies)",
            )
    _require_some(spec, prop, checked)


@check("shape")
def check_periodic_image_invariance(spec: ShapeSpec) -> None:
    """The same pair as another periodic image (the branch vector formed from
    shifted positions, as the step kernel does) or at other rows of the block
    gives the same geometry: the kernel sees only the branch vector and the
    two rows, and keeps no state between calls."""
    prop = "periodic-image invariance"
    rng = np.random.default_rng(spec.seed + 2)
    dim = spec.dim
    cell = CELL_2D if dim == 2 else CELL_3D
    checked = 0
    for index, pose, one in _touching(spec):
        shift = rng.integers(-3, 4, dim)
        x_i = rng.uniform(-50.0, 50.0, dim)
        x_j = x_i + pose.b[:dim] - cell @ shift
        b = np.zeros(3)
        b[:dim] = x_j - x_i + cell @ shift
        # the pair at rows 2 and 3 of a bigger block, beside two other bodies
        params = np.concatenate([pose.params[::-1], pose.params[:2]])
        orient = np.concatenate([pose.orient[::-1], pose.orient[:2]])
        two = pose.contact(spec.plugin, 2, 3, b=b, orient=orient, params=params)
        three = pose.contact(spec.plugin)  # the first call again: no state kept
        if not _same(one[1:], three[1:], 0.0) or bool(one[0]) != bool(three[0]):
            raise spec.fail(
                prop, f"pose {index}: the same call gave {_fmt(one)} and then {_fmt(three)}"
            )
        if not _both_touch(spec, prop, index, pose, one, two, ("for one image", "another")):
            continue
        checked += 1
        if not _same(one[1:], two[1:], 1e-9 * max(1.0, float(np.abs(b).max()))):
            raise spec.fail(
                prop,
                f"pose {index}: image k = 0 gives {_fmt(one)}, image k = "
                f"{shift.tolist()} at other rows gives {_fmt(two)}",
            )
    _require_some(spec, prop, checked)


@check("shape")
def check_arms_and_normal(spec: ShapeSpec) -> None:
    """A touching result has a positive overlap and rcurv, a unit normal (z = 0
    in 2D), and arms to one contact point (a_i − a_j = b) from which each
    surface lies overlap/2 along n; a non-touching one has overlap <= 0 or 0."""
    prop = "arms consistent with the normal and the overlap"
    checked = 0
    for index, pose, result in _touching(spec):
        if not result[0]:
            continue
        checked += 1
        n = np.array(result[2:5])
        where = f"pose {index}"
        if not float(result[1]) > 0.0:
            raise spec.fail(prop, f"{where}: touching with overlap {float(result[1])!r}")
        if abs(np.linalg.norm(n) - 1.0) > 1e-9:
            raise spec.fail(prop, f"{where}: |n| = {np.linalg.norm(n):.12g}, not 1")
        if spec.dim == 2 and (result[4] != 0.0 or result[7] != 0.0 or result[10] != 0.0):
            raise spec.fail(prop, f"{where}: a 2D contact with z components {_fmt(result)}")
        if not float(result[11]) > 0.0:
            raise spec.fail(prop, f"{where}: rcurv {float(result[11])!r} is not positive")
        _check_arms(spec, pose, result, where)
    _require_some(spec, prop, checked)


def _points_kernel(plugin):
    return getattr(importlib.import_module(plugin.kernel_module), "pair_contact_point", None)


def _side_by_side_poses(spec: ShapeSpec, count: int = 24):
    """2D poses of two bodies turned alike (or by a half turn) and pressed
    together along i's body-frame y axis, offset a little along its x axis:
    where the long sides of elongated flat-sided bodies (their length along
    body x, as the built-in shapes have it) lie against each other."""
    rng = np.random.default_rng(spec.seed + 6)
    for q in range(count):
        body = spec.sample(rng)
        data = spec.plugin.build(body)
        base = [np.asarray(spec.outline(body, k), dtype=np.float64) for k in (0, 1)]
        orient = np.array(data.orient, dtype=np.float64, copy=True)
        orient[0] = _random_orient(rng, 2)
        orient[1] = _turn(orient[0], 2, math.pi * (q % 2) + rng.choice([0.0, 1e-4]))
        rot = [_matrix(orient[k], 2) for k in (0, 1)]
        pose = Pose(data=data, params=np.array(data.params, dtype=np.float64), orient=orient,
                    b=np.zeros(3), scale=min(ref.inradius(p) for p in base))  # fmt: skip
        pose.world_i = np.ascontiguousarray(base[0] @ rot[0].T)
        pose.world_j = np.ascontiguousarray(base[1] @ rot[1].T)
        side = rot[0][:, 1] * (1.0 if q % 4 < 2 else -1.0)
        along = rot[0][:, 0]
        reach = np.max(pose.world_i @ side) + np.max(-(pose.world_j @ side))
        offset = rng.uniform(-0.2, 0.2) * float(np.ptp(pose.world_i @ along))
        pose.b[:2] = (reach - rng.uniform(0.01, 0.2) * pose.scale) * side + offset * along
        yield pose


@check("shape")
def check_contact_points(spec: ShapeSpec) -> None:
    """A shape with ``contact_points`` K > 1 (flat sides): over every pose,
    ``pair_contact_point`` gives K results of the contract's form; some point
    touches exactly when ``pair_contact`` does, none deeper than its overlap
    and the deepest as deep; each touching point has a positive overlap and
    rcurv, a unit normal and arms to one contact point (a_i − a_j = b); a
    rigid motion of both bodies turns every point with them and keeps which
    point is which (a point's tangential history follows its index). Some
    poses must touch at two points or more. Nothing to check for K = 1."""
    prop = "contact points"
    points = int(getattr(spec.plugin, "contact_points", 1) or 1)
    if points == 1:
        return
    kernel = _points_kernel(spec.plugin)
    if not callable(kernel):
        raise spec.fail(prop, f"contact_points = {points}, but the kernel module "
                              f"{spec.plugin.kernel_module} has no pair_contact_point")  # fmt: skip
    rng = np.random.default_rng(spec.seed + 5)
    dim = spec.dim
    several = 0
    poses = list(spec.poses())
    if dim == 2 and spec.outline is not None:
        poses += list(_side_by_side_poses(spec))
    for index, pose in enumerate(poses):
        one = pose.contact(spec.plugin)
        where = f"pose {index}" if index < len(spec.poses()) else "side-by-side pose"

        def at(k, pose=pose, b=None, orient=None):
            b = pose.b if b is None else b
            orient = pose.orient if orient is None else orient
            return kernel(pose.params, orient, 0, 1, float(b[0]), float(b[1]), float(b[2]), k)

        results = [at(k) for k in range(points)]
        touching = [r for r in results if r[0]]
        if bool(touching) != bool(one[0]):
            raise spec.fail(prop, f"{where}: pair_contact touching is {bool(one[0])}, but "
                                  f"{len(touching)} of its {points} points touch")  # fmt: skip
        if not touching:
            continue
        several += len(touching) > 1
        tol = spec.overlap_tolerance() * pose.scale
        deepest = max(float(r[1]) for r in touching)
        if deepest > float(one[1]) + tol or deepest < float(one[1]) - tol:
            raise spec.fail(prop, f"{where}: the deepest point's overlap {deepest:.9g}, "
                                  f"pair_contact's {float(one[1]):.9g}")  # fmt: skip
        for k, r in enumerate(results):
            if not r[0]:
                continue
            n = np.array(r[2:5])
            a_i, a_j = np.array(r[5:8]), np.array(r[8:11])
            bad = None
            if not (float(r[1]) > 0.0 and float(r[11]) > 0.0):
                bad = f"overlap {float(r[1])!r}, rcurv {float(r[11])!r}"
            elif abs(np.linalg.norm(n) - 1.0) > 1e-9:
                bad = f"|n| = {np.linalg.norm(n):.12g}"
            elif np.max(np.abs(a_i - a_j - pose.b)) > 1e-10 * max(1.0, float(np.abs(pose.b).max())):
                bad = f"a_i − a_j = {np.array2string(a_i - a_j, precision=9)} is not b"
            elif dim == 2 and (r[4] != 0.0 or r[7] != 0.0 or r[10] != 0.0):
                bad = "z components in 2D"
            if bad:
                raise spec.fail(prop, f"{where}, point {k}: {bad}")
        # a rigid motion: every point turns with the bodies, at its own index
        rot, orient = _random_rotation(rng, dim, pose)
        b = rot @ pose.b
        for k, r in enumerate(results):
            moved = at(k, b=b, orient=orient)
            if not r[0] and not moved[0]:
                continue
            if bool(r[0]) != bool(moved[0]) and max(float(r[1]), float(moved[1])) > 1e-6 * tol:
                raise spec.fail(prop, f"{where}, point {k}: touching {bool(r[0])} before a "
                                      f"rigid motion, {bool(moved[0])} after")  # fmt: skip
            turned = (
                _same(r[1], moved[1], 1e-8 * max(1.0, pose.scale))
                and _same(rot @ np.array(r[5:8]), moved[5:8], 1e-7)
                and _same(rot @ np.array(r[2:5]), moved[2:5], 1e-7)
            )
            if r[0] and moved[0] and not turned:
                raise spec.fail(prop, f"{where}, point {k}: before {_fmt(r)}, after a rigid "
                                      f"motion {_fmt(moved)} (the point should turn with "
                                      "the bodies and keep its index)")  # fmt: skip
    if several < 3:
        raise spec.fail(prop, f"only {several} of {len(poses)} poses touch at two points or "
                              "more; the kit needs some to judge (the side-by-side poses "
                              "press bodies together along body y)")  # fmt: skip


@check("shape")
def check_outline_agreement(spec: ShapeSpec) -> None:
    """Touching, overlap and normal agree with the penetration depth of the
    densely sampled outlines (separating axes) over every pose, gaps included."""
    contacts = sum(compare_with_reference(spec, pose, k) for k, pose in enumerate(spec.poses()))
    _require_some(spec, "brute-force outline agreement", contacts)


@check("shape")
def check_dfile_round_trip(spec: ShapeSpec) -> None:
    """``dfile_rows`` of ``build`` reproduces the D-file columns (shape columns,
    position, orientation columns), and building from those rows again gives
    the same kernel parameters."""
    prop = "D-file round trip"
    plugin, dim = spec.plugin, spec.dim
    rng = np.random.default_rng(spec.seed + 3)
    for _attempt in range(3):
        body = spec.sample(rng)
        n = body.n
        body.positions = np.zeros((n, 3))
        body.positions[:, :dim] = rng.uniform(0.0, 10.0, (n, dim))
        data = plugin.build(body)
        rows = np.asarray(plugin.dfile_rows(data, body.positions, data.orient), dtype=np.float64)
        expected = np.column_stack([body.shape_params, body.positions[:, :dim], body.orientations])
        if rows.shape != (n, plugin.dfile_columns) or rows.shape != expected.shape:
            raise spec.fail(
                prop,
                f"dfile_rows gave shape {rows.shape}; dfile_columns = "
                f"{plugin.dfile_columns}, the D-file has {expected.shape[1]} "
                "columns (shape, position, orientation)",
            )
        if expected.shape[1] - body.shape_params.shape[1] - dim != plugin.orientation_columns:
            raise spec.fail(
                prop,
                f"orientation_columns = {plugin.orientation_columns}, the "
                f"sample has {body.orientations.shape[1]}",
            )
        if not np.allclose(rows, expected, rtol=1e-12, atol=1e-12):
            bad = np.argwhere(~np.isclose(rows, expected, rtol=1e-12, atol=1e-12))[0]
            raise spec.fail(
                prop,
                f"row {bad[0]}, column {bad[1] + 1}: dfile_rows wrote "
                f"{rows[tuple(bad)]!r}, the D-file had {expected[tuple(bad)]!r}",
            )
        width = body.shape_params.shape[1]
        again = assembly(
            plugin, rows[:, :width], rows[:, width + dim :], body.beta, rows[:, width : width + dim]
        )
        if not np.allclose(plugin.build(again).params, data.params, rtol=1e-12, atol=1e-12):
            raise spec.fail(prop, "building from dfile_rows gives other kernel parameters")


@check("shape")
def check_mass_properties(spec: ShapeSpec) -> None:
    """Positive volume, inertia and sizes; the volume (area in 2D) and the
    inertia per mass those of the outline; the bounding radius encloses it."""
    prop = "mass/inertia sanity"
    plugin, dim = spec.plugin, spec.dim
    rng = np.random.default_rng(spec.seed + 4)
    for _attempt in range(3 if dim == 2 else 1):
        body = spec.sample(rng)
        data = plugin.build(body)
        n = body.n
        for name in ("volume", "bound_radius", "mean_radius"):
            value = np.asarray(getattr(data, name), dtype=np.float64)
            if value.shape != (n,) or not np.all(value > 0) or not np.all(np.isfinite(value)):
                raise spec.fail(prop, f"ShapeData.{name} = {value!r}: expected ({n},) positive")
        inertia = np.asarray(data.inertia_per_mass, dtype=np.float64)
        used = [2] if dim == 2 else [0, 1, 2]
        if inertia.shape != (n, 3) or not np.all(inertia[:, used] > 0):
            raise spec.fail(
                prop,
                f"inertia_per_mass = {inertia!r}: expected (n, 3), positive "
                f"in component{'s' if dim == 3 else ''} {used}",
            )
        for k in range(n):
            if dim == 2:
                points = np.asarray(spec.outline(body, k), dtype=np.float64)
                area, polar = ref.polygon_area_and_polar(points)
                farthest = float(np.sqrt((points**2).sum(axis=1)).max())
                volume, moment, rel = area, np.array([polar / area]), 1e-5
                got_moment = inertia[k, 2:]
            else:
                h = _body_support(spec, body, k)
                bound = float(data.bound_radius[k])
                volume, moment = ref.convex_volume_and_inertia(h, 1.01 * bound, 20000, seed=k)
                farthest = float(h(ref.fibonacci_directions(4000)).max())
                rel = 0.04
                got_moment = inertia[k]
            if abs(data.volume[k] - volume) > rel * volume:
                raise spec.fail(
                    prop,
                    f"particle {k + 1}: volume {data.volume[k]:.9g}, the "
                    f"outline encloses {volume:.9g}",
                )
            if np.any(np.abs(got_moment - moment) > 2 * rel * moment):
                raise spec.fail(
                    prop,
                    f"particle {k + 1}: inertia per mass {got_moment}, the "
                    f"outline's (uniform density) {moment}",
                )
            if farthest > data.bound_radius[k] * (1 + 1e-9):
                raise spec.fail(
                    prop,
                    f"particle {k + 1}: the outline reaches {farthest:.9g} "
                    f"from the centre, beyond bound_radius "
                    f"{data.bound_radius[k]:.9g}",
                )


def check_shape_plugin(plugin, **spec) -> None:
    """Run every shape check on ``plugin`` (keywords: those of :class:`ShapeSpec`,
    ``sample`` and ``outline``/``support`` at least). Raises AssertionError
    naming the plugin and each property it lacks."""
    check_plugin(plugin, ShapeSpec, spec)
