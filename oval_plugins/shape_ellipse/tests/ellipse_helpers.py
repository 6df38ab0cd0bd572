"""Helpers of the ellipse tests: scenes built in memory, and the
independent reference for the contact geometry: dense sampling of the
outline (none of the kernel's solver is used), handed to the conformance
kit (:mod:`oval_core.testing`), whose separating-axis penetration depth of
two sampled outlines is the reference."""

from __future__ import annotations

import math

import numpy as np

from oval_core.api import Assembly, RunParameters, Scene, Segment
from oval_core.testing import ShapeSpec, assembly
from oval_core.testing.outline import outline_from_curve
from oval_plugins.shape_ellipse import Ellipse, plugin


def ellipses(major, ratios, positions, thetas_degrees, cell=100.0) -> Assembly:
    """A 2D assembly of ellipses in a square periodic cell of side ``cell``."""
    a = np.asarray(major, dtype=float)
    n = a.size
    pos = np.zeros((n, 3))
    pos[:, :2] = np.asarray(positions, dtype=float).reshape(n, 2)
    shape = np.column_stack([a, np.broadcast_to(np.asarray(ratios, dtype=float), (n,))])
    theta = np.broadcast_to(np.asarray(thetas_degrees, dtype=float), (n,)).reshape(n, 1)
    return Assembly(kshape=3, dim=2, xcell=np.eye(3) * cell, shape_params=shape, positions=pos,
                    orientations=theta.copy(), source="<test>")  # fmt: skip


def build(major, ratios, thetas_radians):
    """The ShapeData of a few ellipses (positions irrelevant)."""
    n = len(major)
    theta = np.degrees(np.asarray(thetas_radians, dtype=float))
    return Ellipse().build(ellipses(major, ratios, np.zeros((n, 2)), theta))


def scene(assembly, segments=None, **params) -> Scene:
    """A scene of ellipses with OVAL-like defaults; keywords set RunParameters fields."""
    defaults = dict(algori=1, kn=1.0, kratio=1.0, frict=0.5, sep=0.4, pcrit=(0.0, 0.0, 0.0),
                    rho=1.0, dt=0.0, iupdtm=200)  # fmt: skip
    defaults.update(params)
    if segments is None:
        segments = [Segment(igoal=70, finalv=10.0, ipts=5)]
    return Scene(name="test", params=RunParameters(**defaults), segments=list(segments),
                 assembly=assembly,
                 plugins={"shape": "ellipse", "contact": "linear", "boundary": "periodic",
                          "control": "servo", "writers": []})  # fmt: skip


def outline(a: float, b: float, theta: float, count: int = 20000) -> np.ndarray:
    """``count`` points of the ellipse's outline, uniform in the parameter t of
    (a cos t, b sin t), turned by ``theta``: counter-clockwise, about the centre."""
    c, s = math.cos(theta), math.sin(theta)
    turn = np.array([[c, s], [-s, c]])
    return np.ascontiguousarray(
        outline_from_curve(lambda t: np.column_stack([a * np.cos(t), b * np.sin(t)]), count) @ turn
    )


def sample(rng) -> Assembly:
    """Two ellipses for the kit: major radii 0.5–1.5, ratios 0.2–1 (a quarter
    of the pairs both at 0.2)."""
    major = rng.uniform(0.5, 1.5, 2)
    ratios = np.full(2, 0.2) if rng.random() < 0.25 else rng.uniform(0.2, 1.0, 2)
    return assembly(plugin, np.column_stack([major, ratios]), np.zeros((2, 1)))


def body_outline(body: Assembly, k: int) -> np.ndarray:
    """Particle k's outline in its body frame (θ = 0), for the kit."""
    a, ratio = (float(v) for v in body.shape_params[k])
    return outline(a, ratio * a, 0.0)


SPEC = ShapeSpec(plugin, sample=sample, outline=body_outline)
