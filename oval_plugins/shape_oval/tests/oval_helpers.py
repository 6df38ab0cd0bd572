"""Helpers of the oval tests: OVAL's sample files, scenes built in memory,
and the independent reference for the contact geometry: dense sampling of
the outline (none of the kernel's arc logic is used), handed to the
conformance kit (:mod:`oval_core.testing`), whose separating-axis
penetration depth of two sampled outlines is the reference."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np

from oval_core.api import Assembly, RunParameters, Scene, Segment
from oval_core.testing import ShapeSpec, assembly
from oval_plugins.shape_oval import Oval, arc_geometry, plugin, ratio_bounds

REPO = Path(__file__).resolve().parents[3]


def ovals(half_widths, ratios, positions, thetas_degrees, beta=30.0, cell=100.0) -> Assembly:
    """A 2D assembly of ovals in a square periodic cell of side ``cell``."""
    a = np.asarray(half_widths, dtype=float)
    n = a.size
    pos = np.zeros((n, 3))
    pos[:, :2] = np.asarray(positions, dtype=float).reshape(n, 2)
    xcell = np.eye(3) * cell
    shape = np.column_stack([a, np.broadcast_to(np.asarray(ratios, dtype=float), (n,))])
    theta = np.broadcast_to(np.asarray(thetas_degrees, dtype=float), (n,)).reshape(n, 1)
    return Assembly(kshape=2, dim=2, xcell=xcell, shape_params=shape, positions=pos,
                    orientations=theta.copy(), beta=beta, source="<test>")  # fmt: skip


def build(half_widths, ratios, thetas_radians, beta=30.0):
    """The ShapeData of a few ovals (positions irrelevant)."""
    n = len(half_widths)
    theta = np.degrees(np.asarray(thetas_radians, dtype=float))
    return Oval().build(ovals(half_widths, ratios, np.zeros((n, 2)), theta, beta))


def scene(assembly, segments=None, **params) -> Scene:
    """A scene of ovals with OVAL-like defaults; keywords set RunParameters fields."""
    defaults = dict(algori=1, kn=1.0, kratio=1.0, frict=0.5, sep=0.4, pcrit=(0.0, 0.0, 0.0),
                    rho=1.0, dt=0.0, iupdtm=200)  # fmt: skip
    defaults.update(params)
    if segments is None:
        segments = [Segment(igoal=70, finalv=10.0, ipts=5)]
    shape = {2: "oval", 3: "ellipse"}[assembly.kshape]
    return Scene(name="test", params=RunParameters(**defaults), segments=list(segments),
                 assembly=assembly,
                 plugins={"shape": shape, "contact": "linear", "boundary": "periodic",
                          "control": "servo", "writers": []})  # fmt: skip


def reference_startfile(name: str) -> Path:
    """OVAL's sample assembly ``name`` via tests/conftest.reference_startfile (skips
    when ../shared is absent)."""
    import pytest

    conftest = REPO / "tests" / "conftest.py"
    if not conftest.exists():
        pytest.skip("the repository's tests/ folder is not available")
    spec = importlib.util.spec_from_file_location("oval_core_tests_conftest", conftest)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.reference_startfile(name)


def boundary(a: float, ratio: float, beta: float, theta: float, count: int = 20000):
    """About ``count`` points on the oval's outline (relative to its centre, world
    frame, counter-clockwise), and the largest support-function error of the
    sampling, max over arcs of r (1 − cos(Δ/2)) for the angular step Δ.

    Each arc gets the larger of its share of ``count`` by turning angle and by
    length, so neither the sharp nor the flat arcs are sampled coarsely.
    """
    geo = {key: float(value[0]) for key, value in arc_geometry([a], [ratio], beta).items()}
    phi = math.radians(90.0 - beta)
    h = geo["half_height"]
    # (centre, first angle, last angle, radius) of the four arcs, counter-clockwise
    arcs = [
        ((geo["x_end"], 0.0), -phi, phi, geo["r_end"]),
        ((0.0, geo["y_side"]), phi, math.pi - phi, geo["r_side"]),
        ((-geo["x_end"], 0.0), math.pi - phi, math.pi + phi, geo["r_end"]),
        ((0.0, -geo["y_side"]), math.pi + phi, 2.0 * math.pi - phi, geo["r_side"]),
    ]
    lengths = [
        2.0 * geo["flat_half"] if not math.isfinite(r) else r * (t1 - t0) for _, t0, t1, r in arcs
    ]
    perimeter = sum(lengths)
    pieces = []
    error = 0.0
    for k, ((cx, cy), t0, t1, r) in enumerate(arcs):
        by_length = count * lengths[k] / perimeter
        if not math.isfinite(r):  # a flat side: a segment between its splice points
            length = geo["flat_half"]
            s = np.linspace(-length, length, max(3, int(by_length)))
            sign = 1.0 if k < 2 else -1.0
            if k in (0, 2):
                pieces.append(np.column_stack([np.full_like(s, sign * a), sign * s]))
            else:
                pieces.append(np.column_stack([-sign * s, np.full_like(s, sign * h)]))
            continue
        m = max(2, int(math.ceil(max(count * (t1 - t0) / (2.0 * math.pi), by_length))))
        t = np.linspace(t0, t1, m + 1)[:-1]
        pieces.append(np.column_stack([cx + r * np.cos(t), cy + r * np.sin(t)]))
        error = max(error, r * (1.0 - math.cos(0.5 * (t1 - t0) / m)))
    points = np.vstack(pieces)
    c, s = math.cos(theta), math.sin(theta)
    world = points @ np.array([[c, s], [-s, c]])
    return np.ascontiguousarray(world), error


BETAS = [1.0, 10.0, 30.0, 45.0, 60.0, 80.0, 89.0, 90.0]


def sample(rng) -> Assembly:
    """Two ovals for the kit: β from BETAS, half-widths 0.5–1.5, ratios across
    eq. (2) (within 2 % of its bounds, 0.2–5), one in ten pairs with a ratio-1 oval."""
    beta = float(rng.choice(BETAS))
    lower, upper = ratio_bounds(beta)
    lower, upper = max(lower * 1.02, 0.2), min(upper * 0.98, 5.0)
    ratios = rng.uniform(lower, upper, 2)
    if rng.random() < 0.1 and beta < 90.0:
        ratios[1] = 1.0
    half = rng.uniform(0.5, 1.5, 2)
    return assembly(plugin, np.column_stack([half, ratios]), np.zeros((2, 1)), beta)


def outline(body: Assembly, k: int) -> np.ndarray:
    """Particle k's outline in its body frame (θ = 0), for the kit."""
    a, ratio = body.shape_params[k]
    return boundary(float(a), float(ratio), float(body.beta), 0.0)[0]


SPEC = ShapeSpec(plugin, sample=sample, outline=outline)
