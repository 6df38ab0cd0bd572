"""shape.capsule: 2D capsules (stadiums, spherocylinders) for oval — a worked
example of a third-party shape with flat sides.

A capsule is a rectangle 2h × 2r with a semicircle of radius r on each short
side: the points within r of its core segment, centre ± h·e, e = (cos θ,
sin θ). Its D-file particle line is (oval's extension, kshape 0: line 1 of
the file reads ``shape.capsule``)::

    radius  half_length  x1  x2  theta

with ``radius`` r > 0, ``half_length`` h >= 0 (0: a disk), θ in degrees.
Two flat sides lying against each other carry two contact points
(``contact_points = 2``; :mod:`oval_shape_capsule.kernels`), so a pack of
capsules settles as one of ovals does. See README.md.
"""

from __future__ import annotations

import math

import numpy as np
from oval_core.api import InputError, ShapeData, ShapePlugin

from oval_shape_capsule import kernels as k

__version__ = "0.1.0"

#: points per semicircle of the outline the plots draw (and the tests sample)
OUTLINE_ARC_POINTS = 24


def outline_points(radius: float, half_length: float, arc_points: int = OUTLINE_ARC_POINTS):
    """(m, 2) corners of a capsule's outline about its centre, body frame
    (core along x), counter-clockwise: the two semicircles sampled with
    ``arc_points`` points each, joined by the flat sides."""
    t = np.linspace(-0.5 * math.pi, 0.5 * math.pi, arc_points)
    right = np.column_stack([half_length + radius * np.cos(t), radius * np.sin(t)])
    left = np.column_stack([-half_length - radius * np.cos(t), -radius * np.sin(t)])
    return np.vstack([right, left])


def mass_properties(radius, half_length):
    """Area and polar moment of inertia per unit mass of capsules (arrays).

    The rectangle 2h × 2r: area 4hr, I/m = (h² + r²)/3. Each semicircle: area
    πr²/2, centroid d = 4r/(3π) beyond the end of the core; about that
    centroid I/m = r²/2 − d², so about the capsule's centre r²/2 − d² + (h + d)²."""
    r = np.asarray(radius, dtype=np.float64)
    h = np.asarray(half_length, dtype=np.float64)
    rect = 4.0 * h * r
    half = 0.5 * math.pi * r * r
    d = 4.0 * r / (3.0 * math.pi)
    area = rect + 2.0 * half
    moment = rect * (h * h + r * r) / 3.0 + 2.0 * half * (0.5 * r * r - d * d + (h + d) ** 2)
    return area, moment / area


class Capsule(ShapePlugin):
    name = "capsule"
    #: 0: files name this shape (``shape.capsule`` on a D-file's line 1)
    kshape = 0
    dim = 2
    kernel_module = "oval_shape_capsule.kernels"
    rotation = "planar"
    #: flat sides: up to two contact points per pair, each a contact of its own
    #: (the kernel module's ``pair_contact_point``)
    contact_points = 2
    #: the D-file layout, by name: radius, half_length, x1, x2, theta
    dfile_columns = 5
    orientation_columns = 1
    dfile_fields = ("radius", "half_length", "x1", "x2", "theta")
    label = "Capsules (stadiums), 2D particles"

    #: the D-file reader's check of the half-length column (the radius must be positive)
    dfile_column_checks = {1: ("a half-length >= 0", lambda v: v >= 0)}

    def validate(self, assembly) -> None:
        """A positive radius and a half-length >= 0 for every particle."""
        self.require_positive(assembly, 0, "radius")
        half = np.asarray(assembly.shape_params[:, 1], dtype=np.float64)
        bad = np.flatnonzero(~(half >= 0))
        if bad.size:
            p = int(bad[0])
            line = int(assembly.lines[p]) if assembly.lines is not None else None
            raise InputError(f"particle {p + 1}: half_length must be >= 0, got {half[p]!r}",
                             file=assembly.source, line=line, field="half_length")  # fmt: skip

    def build(self, assembly) -> ShapeData:
        """The kernel's parameters (r, h), the orientation block (θ, cos θ,
        sin θ) and the mass properties, from the D-file's columns."""
        self.validate(assembly)
        shape = np.asarray(assembly.shape_params, dtype=np.float64)
        radius = np.ascontiguousarray(shape[:, 0])
        half = np.ascontiguousarray(shape[:, 1])
        n = radius.size
        params = np.zeros((n, k.N_PARAMS))
        params[:, k.P_RADIUS] = radius
        params[:, k.P_HALF] = half
        orient = np.zeros((n, 4))
        orient[:, 0] = np.radians(np.asarray(assembly.orientations, dtype=np.float64)[:, 0])
        orient[:, 1] = np.cos(orient[:, 0])  # the kernel reads cos θ, sin θ; the core's
        orient[:, 2] = np.sin(orient[:, 0])  # planar integrator keeps them current
        area, polar = mass_properties(radius, half)
        inertia = np.zeros((n, 3))
        inertia[:, 2] = polar
        return ShapeData(
            params=params,
            orient=orient,
            bound_radius=radius + half,
            volume=area,
            inertia_per_mass=inertia,
            mean_radius=0.5 * (half + 2.0 * radius),  # (length + width)/4, as ovals (§12)
        )

    def dfile_rows(self, data: ShapeData, positions: np.ndarray, orient: np.ndarray) -> np.ndarray:
        """radius, half_length, x1, x2, θ (degrees) per particle."""
        return np.column_stack([data.params[:, k.P_RADIUS], data.params[:, k.P_HALF],
                                positions[:, 0], positions[:, 1],
                                np.degrees(orient[:, 0])])  # fmt: skip

    def fb_columns(self, data: ShapeData) -> np.ndarray:
        """Half-length of the whole capsule (h + r) and its width/length ratio
        r/(h + r), as Fb-files list a particle's half-width and ratio (§10.6.2)."""
        radius, half = data.params[:, k.P_RADIUS], data.params[:, k.P_HALF]
        return np.column_stack([radius + half, radius / (radius + half)])

    # ------------------------------------------------------- what oval pack asks
    #: pack draws an aspect ratio (length/width) per particle
    elongated = True
    #: a capsule turned by 180° is the same capsule: pack keeps θ in [0°, 180°)
    orientation_period = 180.0

    def pack_columns(self, rng, mean_radius: np.ndarray, aspect: np.ndarray):
        """D-file columns (radius, half_length) and θ (degrees) for mean radii
        (h + 2r)/2 and aspect ratios (h + r)/r (a ratio below 1 is read as
        its inverse); θ uniform in [0°, 180°)."""
        n = mean_radius.size
        ratio = np.maximum(aspect, 1.0 / aspect)
        radius = 2.0 * mean_radius / (ratio + 1.0)
        half = radius * (ratio - 1.0)
        theta = 180.0 * rng.random(n)
        return np.column_stack([radius, half]), theta.reshape(n, 1)

    # ------------------------------------------------------- what the plots ask
    def outline(self, columns, beta: float, scale: float) -> tuple:
        """``("polygon", corners)``: the true outline (semicircles sampled),
        body frame, lengths × ``scale``; ``columns`` are the Fb columns."""
        length = float(columns[0]) * scale
        radius = length * float(columns[1])
        if radius >= length:  # no flat side: a disk
            return ("circle", radius)
        return ("polygon", outline_points(radius, length - radius))


plugin = Capsule()
