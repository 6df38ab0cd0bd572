"""Ellipses (2D), kshape = 3 (manual §9.2.3).

Major radius ``a`` along the body axis e = (cos θ, sin θ), minor radius
``b = ratio · a`` (0 < ratio <= 1) along f = (−sin θ, cos θ); θ in degrees in
the D-file, in radians in ``orient[:, 0]``. The contact kernel
(:mod:`oval_plugins.shape_ellipse.kernels`) finds the penetration depth
along the common normal; see README.md.
"""

from __future__ import annotations

import numpy as np

from oval_core.api import InputError, ShapeData, ShapePlugin
from oval_plugins.shape_ellipse import kernels as k


class Ellipse(ShapePlugin):
    name = "ellipse"
    kshape = 3
    dim = 2
    kernel_module = "oval_plugins.shape_ellipse.kernels"
    rotation = "planar"
    dfile_columns = 5
    orientation_columns = 1
    label = "Elliptical, 2D particles"

    def validate(self, assembly) -> None:
        """Positive major radii and 0 < ratio <= 1 (§9.2.3)."""
        params = np.asarray(assembly.shape_params, dtype=np.float64)
        lines = assembly.lines
        checks = [
            (~(params[:, 0] > 0), "major radius", "the major radius must be positive"),
            (~((params[:, 1] > 0) & (params[:, 1] <= 1)), "ratio",
             "the minor/major ratio must satisfy 0 < ratio <= 1"),
        ]  # fmt: skip
        for mask, field, message in checks:
            bad = np.flatnonzero(mask)
            if bad.size:
                p = int(bad[0])
                column = 0 if field == "major radius" else 1
                raise InputError(
                    f"particle {p + 1}: {message}, got {params[p, column]!r}",
                    file=assembly.source,
                    line=int(lines[p]) if lines is not None else None,
                    field=field,
                )

    def build(self, assembly) -> ShapeData:
        self.validate(assembly)
        shape = np.asarray(assembly.shape_params, dtype=np.float64)
        a = np.ascontiguousarray(shape[:, 0])
        ratio = np.ascontiguousarray(shape[:, 1])
        b = ratio * a
        n = a.size
        params = np.zeros((n, k.N_PARAMS))
        params[:, k.P_MAJOR] = a
        params[:, k.P_RATIO] = ratio
        params[:, k.P_MINOR] = b
        params[:, k.P_RHO_MIN] = b * b / a
        params[:, k.P_RHO_MAX] = a * a / b
        orient = np.zeros((n, 4))
        orient[:, 0] = np.radians(np.asarray(assembly.orientations, dtype=np.float64)[:, 0])
        orient[:, 1] = np.cos(orient[:, 0])  # the kernel reads cos θ, sin θ here; the
        orient[:, 2] = np.sin(orient[:, 0])  # core's planar integrator keeps them current
        inertia = np.zeros((n, 3))
        inertia[:, 2] = 0.25 * (a * a + b * b)  # I = m (a² + b²)/4
        return ShapeData(
            params=params,
            orient=orient,
            bound_radius=a.copy(),
            volume=np.pi * a * b,
            inertia_per_mass=inertia,
            mean_radius=0.5 * (a + b),  # (height + width)/4, manual §12
        )

    def dfile_rows(self, data: ShapeData, positions: np.ndarray, orient: np.ndarray) -> np.ndarray:
        """Major radius, ratio, x1, x2, θ (degrees) per particle (§9.2.3)."""
        return np.column_stack([data.params[:, k.P_MAJOR], data.params[:, k.P_RATIO],
                                positions[:, 0], positions[:, 1],
                                np.degrees(orient[:, 0])])  # fmt: skip

    def fb_columns(self, data: ShapeData) -> np.ndarray:
        """Half-width (the major radius) and aspect ratio as the Fb-file lists them (§10.6.2)."""
        return np.column_stack([data.params[:, k.P_MAJOR], data.params[:, k.P_RATIO]])

    @staticmethod
    def solver_counts(data_or_params) -> dict[str, int]:
        """How often the contact solve left its proven range (``deep``) or hit its
        iteration cap (``capped``), summed over particles, from the params block
        (``run.params_block`` or ``run.shape_data``)."""
        params = getattr(data_or_params, "params", data_or_params)
        return {"deep": int(params[:, k.P_DEEP].sum()), "capped": int(params[:, k.P_CAP].sum())}

    # ------------------------------------------------------- what the D-file reader asks
    #: checks of a D-file particle column beyond "positive": column → (what
    #: was expected, test of the column's values)
    dfile_column_checks = {
        1: ("a ratio 0 < ratio <= 1", lambda v: (v > 0) & (v <= 1)),
    }

    # ------------------------------------------------------- what oval pack asks
    #: pack draws an aspect ratio per particle
    elongated = True
    #: an ellipse turned by 180° is the same ellipse: pack keeps θ in [0°, 180°)
    orientation_period = 180.0

    def pack_columns(self, rng, mean_radius: np.ndarray, aspect: np.ndarray):
        """D-file columns (major radius, minor/major <= 1) and θ (degrees) for
        the mean radii (a + b)/2; θ uniform in [0°, 180°) (§9.2.3)."""
        n = mean_radius.size
        theta = 180.0 * rng.random(n)
        ratio = np.minimum(aspect, 1.0 / aspect)
        major = 2.0 * mean_radius / (1.0 + ratio)
        return np.column_stack([major, ratio]), theta.reshape(n, 1)

    # ------------------------------------------------------- what the plots ask
    def outline(self, columns, beta: float, scale: float) -> tuple:
        """``("ellipse", major, minor)`` in the body frame, lengths × ``scale``
        (a circle when the ratio is 1); ``columns`` are the Fb columns."""
        a = float(columns[0]) * scale
        ratio = float(columns[1])
        if ratio == 1.0:
            return ("circle", a)
        return ("ellipse", a, a * ratio)


plugin = Ellipse()
