"""Helpers of the ovoid tests: assemblies and scenes built in memory, OVAL's
sample files, and the independent reference for the contact geometry: the
support function of a densely sampled meridian (the revolved surface's
support along d is the meridian's along (|d⊥|, d·a), so no azimuth needs
sampling), handed to the conformance kit (:mod:`oval_core.testing`), whose
pattern search over the sphere of directions gives the penetration depth.
None of the kernel's piece logic is used."""

from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np

from oval_core.api import Assembly, RunParameters, Scene, Segment
from oval_core.testing import ShapeSpec, assembly
from oval_plugins.shape_ovoid import meridian, plugin, ratio_bounds

REPO = Path(__file__).resolve().parents[3]
STARTFILES = REPO.parent / "shared" / "reference" / "startfiles"
BETAS = (10.0, 25.0, 45.0, 60.0, 80.0)


def meridian_points(half_width, ratio, beta, count=4000) -> np.ndarray:
    """(m, 2) points (ρ, z ≥ 0) of the upper meridian, pole to equator,
    at ``count`` evenly spaced normal angles."""
    geo = {key: float(value[0]) for key, value in meridian(half_width, ratio, beta).items()}
    phi = np.linspace(0.0, 0.5 * math.pi, count)
    b = math.radians(beta)
    cap = phi <= b
    rho = np.where(cap, geo["r_cap"] * np.sin(phi), geo["x_torus"] + geo["r_torus"] * np.sin(phi))
    z = np.where(cap, geo["y_cap"] + geo["r_cap"] * np.cos(phi), geo["r_torus"] * np.cos(phi))
    return np.column_stack([rho, z])


@functools.lru_cache(maxsize=256)
def _cached_meridian(half_width: float, ratio: float, beta: float) -> np.ndarray:
    # 1000 normal angles: the sampled support is short by at most r·(Δφ)²/8 ≈ 3e-7·r
    return np.ascontiguousarray(meridian_points(half_width, ratio, beta, count=1000).T.T)


def support(body, k, directions) -> np.ndarray:
    """Body-frame support values of particle k (axis along z) for unit
    directions (m, 3), from the sampled meridian."""
    points = _cached_meridian(float(body.shape_params[k, 0]), float(body.shape_params[k, 1]),
                              float(body.beta))  # fmt: skip
    d = np.asarray(directions, dtype=np.float64)
    across = np.hypot(d[:, 0], d[:, 1])
    along = np.abs(d[:, 2])
    values = np.column_stack([across, along]) @ points.T
    # the sampled polygon's support is piecewise linear in d, which leaves
    # creases a pattern search can zigzag along; a parabola through the best
    # sample and its neighbours smooths them (and is closer to the surface)
    k = np.clip(values.argmax(axis=1), 1, points.shape[0] - 2)
    rows = np.arange(values.shape[0])
    left, mid, right = values[rows, k - 1], values[rows, k], values[rows, k + 1]
    curvature = 2.0 * mid - left - right
    safe = np.where(curvature > 0.0, curvature, 1.0)
    peak = mid + np.where(curvature > 0.0, (right - left) ** 2 / (8.0 * safe), 0.0)
    return np.maximum(peak, values.max(axis=1))


def sample(rng) -> Assembly:
    """Two ovoids: half-widths 0.3–1.2, β among :data:`BETAS`, ratios across
    eq. (2) (inside 0.45–2.2), a third of them ratio 1."""
    beta = float(rng.choice(BETAS))
    lower, upper = ratio_bounds(beta)
    low, high = max(lower * 1.05, 0.45), min(upper * 0.95, 2.2)
    ratios = rng.uniform(low, high, 2)
    ratios[rng.random(2) < 0.15] = 1.0
    shape = np.column_stack([rng.uniform(0.3, 1.2, 2), ratios])
    return assembly(plugin, shape, np.zeros((2, 2)), beta=beta)


SPEC = ShapeSpec(plugin, sample=sample, support=support, pairs=8, per_pair=25)


def ovoids(half_widths, ratios, positions, gammas_degrees, beta=45.0, cell=100.0) -> Assembly:
    """A 3D assembly of ovoids in a cubic periodic cell of side ``cell``."""
    w = np.asarray(half_widths, dtype=float)
    n = w.size
    shape = np.column_stack([w, np.broadcast_to(np.asarray(ratios, dtype=float), (n,))])
    gamma = np.asarray(gammas_degrees, dtype=float).reshape(n, 2)
    return Assembly(kshape=5, dim=3, xcell=np.eye(3) * cell, shape_params=shape,
                    positions=np.asarray(positions, dtype=float).reshape(n, 3),
                    orientations=gamma.copy(), beta=beta, source="<test>")  # fmt: skip


def scene(assembly, segments=None, contact="linear", **params) -> Scene:
    """A scene with OVAL-like defaults; keywords set RunParameters fields."""
    defaults = dict(algori=1, kn=1.0, kratio=1.0, frict=0.5, sep=0.4, pcrit=(0.0, 0.0, 0.0),
                    rho=1.0, dt=0.0, iupdtm=200)  # fmt: skip
    defaults.update(params)
    if segments is None:
        segments = [Segment(igoal=70, finalv=10.0, ipts=5)]
    shape = {4: "sphere", 5: "ovoid"}[assembly.kshape]
    return Scene(name="test", params=RunParameters(**defaults), segments=list(segments),
                 assembly=assembly,
                 plugins={"shape": shape, "contact": contact, "boundary": "periodic",
                          "control": "servo", "writers": []})  # fmt: skip


def reference_startfile(name: str) -> Path:
    """OVAL's sample assembly ``name``; skip when ../shared is absent."""
    import pytest

    path = STARTFILES / name
    if not path.exists():
        pytest.skip(f"{path} is not available (../shared absent)")
    return path
