"""Independent reference geometry for shape plugins: sampled outlines.

Nothing here knows a plugin's kernel. A body is described by its outline
(points on its boundary, body frame, about its centre; counter-clockwise in
2D) or by its support function ``h(n) = max over the body of x·n``. The
penetration depth of two convex bodies i (at the origin) and j (at ``b``)
is the minimum over unit directions n of

    g(n) = h_i(n) + h_j(−n) − n·b

(the separating-axis theorem; negative: the gap), and the minimising n is
the contact normal, outward from i. Both plugins' own tests and
:mod:`oval_core.testing.shapes` use these functions.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

__all__ = [
    "support",
    "penetration",
    "penetration_3d",
    "rotate",
    "quaternion_matrix",
    "polygon_area_and_polar",
    "outline_from_curve",
    "angle_between",
    "fibonacci_directions",
    "inradius",
    "convex_volume_and_inertia",
]

GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0
_RING_COS = np.cos(np.linspace(0.0, 2.0 * math.pi, 8, endpoint=False))
_RING_SIN = np.sin(np.linspace(0.0, 2.0 * math.pi, 8, endpoint=False))


def rotate(points: np.ndarray, angle: float) -> np.ndarray:
    """2D points (m, 2) turned counter-clockwise by ``angle`` (radians)."""
    c, s = math.cos(angle), math.sin(angle)
    return points @ np.array([[c, s], [-s, c]])


def quaternion_matrix(q) -> np.ndarray:
    """The rotation matrix of the unit quaternion (w, x, y, z) (body → world)."""
    w, x, y, z = (float(v) for v in q[:4])
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def angle_between(a: float, b: float) -> float:
    """The absolute difference of two angles (radians), in [0, π]."""
    return abs((a - b + math.pi) % (2 * math.pi) - math.pi)


def outline_from_curve(curve: Callable[[np.ndarray], np.ndarray], count: int = 20000):
    """``count`` outline points of a closed curve given as ``curve(t)`` → (m, 2) for
    t uniform in [0, 2π) (counter-clockwise when the curve runs so)."""
    t = np.linspace(0.0, 2.0 * math.pi, count, endpoint=False)
    return np.ascontiguousarray(curve(t), dtype=np.float64)


def polygon_area_and_polar(points: np.ndarray) -> tuple[float, float]:
    """Area and polar moment of area about the origin of the polygon through
    ``points`` (counter-clockwise): the shoelace formula and its second moment."""
    x, y = points[:, 0], points[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = 0.5 * cross.sum()
    polar = (cross * (x * x + x * xn + xn * xn + y * y + y * yn + yn * yn)).sum() / 12.0
    return float(area), float(polar)


def inradius(points: np.ndarray, count: int = 180) -> float:
    """The smallest support value over ``count`` directions: the size below
    which a body of this outline is no thinner (its inradius, when centred);
    from at most 2000 of the points (a size to scale tolerances by)."""
    points = points[:: max(1, len(points) // 2000)]
    dim = points.shape[1]
    if dim == 2:
        angles = np.linspace(0.0, 2.0 * math.pi, count, endpoint=False)
        dirs = np.column_stack([np.cos(angles), np.sin(angles)])
    else:
        dirs = fibonacci_directions(count * 4)
    return float((points @ dirs.T).max(axis=0).min())


def support(points: np.ndarray, n: np.ndarray) -> float:
    """max over ``points`` (an outline, in order) of p·n, refined by the
    parabola through the best sample and its two neighbours along the
    outline (sub-sample accuracy: the raw maximum is low by up to r Δ²/8,
    the refined one by O(Δ³))."""
    values = points @ n
    k = int(np.argmax(values))
    size = values.size
    left, mid, right = values[k - 1], values[k], values[(k + 1) % size]
    bend = 2.0 * mid - left - right
    if bend <= 0.0:
        return float(mid)
    return float(mid + (right - left) ** 2 / (8.0 * bend))


def _window(points: np.ndarray, first: int, last: int, margin: int = 2) -> np.ndarray:
    """The points from index ``first`` to ``last`` counter-clockwise (cyclic),
    with ``margin`` more at each end."""
    size = len(points)
    count = (last - first) % size + 1 + 2 * margin
    if count >= size:
        return points
    return np.take(points, np.arange(first - margin, first - margin + count), axis=0, mode="wrap")


def penetration(p: np.ndarray, q: np.ndarray, b, coarse: int = 180, sub: int = 80):
    """Penetration depth of 2D outline ``p`` (about the origin) and outline ``q``
    (about ``b``), both counter-clockwise and world-frame: the minimum over
    directions n of max p·n + max (−q)·n − b·n (negative = the gap), and
    the angle of the minimising n.

    A coarse search over ``coarse`` directions on every ``sub``-th point,
    then golden-section refinement (on the points near the support, with the
    sub-sample support of :func:`support`) around the two best coarse minima.
    """
    b = np.asarray(b, dtype=float)[:2]
    angles = np.linspace(0.0, 2.0 * math.pi, coarse, endpoint=False)
    dirs = np.column_stack([np.cos(angles), np.sin(angles)])
    ps, qs = p[::sub], q[::sub]
    support_p = (np.outer(ps[:, 0], dirs[:, 0]) + np.outer(ps[:, 1], dirs[:, 1])).max(axis=0)
    support_q = (np.outer(-qs[:, 0], dirs[:, 0]) - np.outer(qs[:, 1], dirs[:, 1])).max(axis=0)
    values = support_p + support_q - dirs @ b
    left = np.roll(values, 1)
    right = np.roll(values, -1)
    minima = np.flatnonzero((values <= left) & (values <= right))
    minima = minima[np.argsort(values[minima])][:3]
    best = (math.inf, 0.0)
    width = 2.0 * math.pi / coarse
    negative_q = -q
    for k in minima[:2]:
        lo, hi = angles[k] - 1.5 * width, angles[k] + 1.5 * width
        # the support points of the bracket's directions lie between those of
        # its ends (counter-clockwise): keep those, two more on each side
        n_lo = np.array([math.cos(lo), math.sin(lo)])
        n_hi = np.array([math.cos(hi), math.sin(hi)])
        pw = _window(p, int(np.argmax(p @ n_lo)), int(np.argmax(p @ n_hi)))
        qw = _window(
            negative_q, int(np.argmax(negative_q @ n_lo)), int(np.argmax(negative_q @ n_hi))
        )

        def g(angle, pw=pw, qw=qw):
            n = np.array([math.cos(angle), math.sin(angle)])
            return support(pw, n) + support(qw, n) - float(b @ n)

        x, value = _golden(g, lo, hi, 1e-10)
        if value < best[0]:
            best = (value, x)
    return best


def _golden(g, lo: float, hi: float, tol: float) -> tuple[float, float]:
    """The minimiser of a unimodal ``g`` on [lo, hi] and its value."""
    x1 = hi - GOLDEN * (hi - lo)
    x2 = lo + GOLDEN * (hi - lo)
    f1, f2 = g(x1), g(x2)
    while hi - lo > tol:
        if f1 < f2:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - GOLDEN * (hi - lo)
            f1 = g(x1)
        else:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + GOLDEN * (hi - lo)
            f2 = g(x2)
    x = 0.5 * (lo + hi)
    return x, g(x)


def fibonacci_directions(count: int) -> np.ndarray:
    """``count`` unit vectors spread evenly over the sphere (a Fibonacci lattice)."""
    k = np.arange(count) + 0.5
    z = 1.0 - 2.0 * k / count
    r = np.sqrt(1.0 - z * z)
    phi = math.pi * (3.0 - math.sqrt(5.0)) * k
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def penetration_3d(support_i, support_j, b, coarse: int = 2000, tol: float = 1e-6):
    """Penetration depth of two convex 3D bodies from their support functions.

    ``support_i(dirs)`` and ``support_j(dirs)`` give (m,) support values of
    each body about its own centre for world directions (m, 3); j's centre
    is at ``b``. Returns (depth, n): a coarse search over ``coarse``
    directions, then a shrinking pattern search on the sphere, down to steps
    of ``tol`` radians (the depth is then good to about r·tol²).
    """
    b = np.asarray(b, dtype=float)

    def g(dirs):
        return support_i(dirs) + support_j(-dirs) - dirs @ b

    dirs = fibonacci_directions(coarse)
    values = g(dirs)
    order = np.argsort(values)[:2]
    best_value, best_n = math.inf, dirs[order[0]]
    for start in order:
        n = dirs[start].copy()
        value = float(values[start])
        step = 2.0 * math.sqrt(4.0 * math.pi / coarse)
        while step > tol:
            # an orthonormal frame at n, and eight trial directions around it
            x, y, z = n
            u = np.array([0.0, z, -y]) if abs(x) < 0.9 else np.array([-z, 0.0, x])
            u /= math.sqrt(u @ u)
            v = np.array([y * u[2] - z * u[1], z * u[0] - x * u[2], x * u[1] - y * u[0]])
            trial = n + step * (_RING_COS[:, None] * u + _RING_SIN[:, None] * v)
            trial /= np.linalg.norm(trial, axis=1)[:, None]
            trial_values = g(trial)
            k = int(np.argmin(trial_values))
            if trial_values[k] < value:
                n, value = trial[k], float(trial_values[k])
            else:
                step *= 0.5
        if value < best_value:
            best_value, best_n = value, n
    return best_value, best_n


def convex_volume_and_inertia(
    support_body, bound: float, samples: int = 40000, seed: int = 0, directions: int = 600
):
    """Monte Carlo volume and moments of inertia per unit mass (3,) of a
    convex 3D body about its centre, from its support function
    ``support_body(dirs)``: a point x is inside when x·n <= h(n) for every
    one of ``directions`` directions. ``bound`` is a radius enclosing the body."""
    rng = np.random.default_rng(seed)
    points = rng.uniform(-bound, bound, (samples, 3))
    dirs = fibonacci_directions(directions)
    h = support_body(dirs)
    inside = np.all(points @ dirs.T <= h[None, :], axis=1)
    volume = (2.0 * bound) ** 3 * inside.mean()
    x = points[inside]
    second = (x * x).mean(axis=0)
    inertia = np.array([second[1] + second[2], second[0] + second[2], second[0] + second[1]])
    return float(volume), inertia
