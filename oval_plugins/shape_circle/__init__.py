"""Circles (2D disks), kshape = 1 (manual §9.2.1)."""

import numpy as np

from oval_core.api import ShapeData, ShapePlugin


class Circle(ShapePlugin):
    name = "circle"
    kshape = 1
    dim = 2
    kernel_module = "oval_plugins.shape_circle.kernels"
    rotation = "planar"
    dfile_columns = 3
    orientation_columns = 0
    label = "Circular, 2D particles"

    def validate(self, assembly) -> None:
        self.require_positive(assembly, 0, "radius")

    def build(self, assembly) -> ShapeData:
        self.validate(assembly)
        radius = np.ascontiguousarray(assembly.shape_params[:, 0], dtype=np.float64)
        n = radius.size
        params = radius.reshape(n, 1).copy()
        orient = np.zeros((n, 4))
        inertia = np.zeros((n, 3))
        inertia[:, 2] = 0.5 * radius**2  # disk: I = m r² / 2
        return ShapeData(
            params=params,
            orient=orient,
            bound_radius=radius.copy(),
            volume=np.pi * radius**2,
            inertia_per_mass=inertia,
            mean_radius=radius.copy(),
        )

    def dfile_rows(self, data: ShapeData, positions: np.ndarray, orient: np.ndarray) -> np.ndarray:
        return np.column_stack([data.params[:, 0], positions[:, 0], positions[:, 1]])

    def fb_columns(self, data: ShapeData) -> np.ndarray:
        """Half-width and aspect ratio as the Fb-file lists them (§10.6.2)."""
        return np.column_stack([data.params[:, 0], np.ones(len(data.params))])

    # ------------------------------------------------------- what oval pack asks
    #: pack draws no aspect ratio: the radius is the mean radius
    elongated = False

    def pack_columns(self, rng, mean_radius: np.ndarray, aspect=None):
        """D-file column (the radius) for the mean radii; no orientation columns."""
        n = mean_radius.size
        return mean_radius.reshape(n, 1).copy(), np.zeros((n, 0))

    # ------------------------------------------------------- what the plots ask
    def outline(self, columns, beta: float, scale: float) -> tuple:
        """``("circle", radius)``, the radius × ``scale``; ``columns`` are the Fb columns."""
        return ("circle", float(columns[0]) * scale)


plugin = Circle()
