"""Spheres, kshape = 4 (manual §9.2.4). Orientation is tracked as a unit
quaternion even though a sphere's shape does not need it, so the Fb-file's
rotation angles exist."""

import numpy as np

from oval_core.api import ShapeData, ShapePlugin


class Sphere(ShapePlugin):
    name = "sphere"
    kshape = 4
    dim = 3
    kernel_module = "oval_plugins.shape_sphere.kernels"
    rotation = "isotropic"
    dfile_columns = 4
    orientation_columns = 0
    label = "Spherical, 3D particles"

    def validate(self, assembly) -> None:
        self.require_positive(assembly, 0, "radius")

    def build(self, assembly) -> ShapeData:
        self.validate(assembly)
        radius = np.ascontiguousarray(assembly.shape_params[:, 0], dtype=np.float64)
        n = radius.size
        orient = np.zeros((n, 4))
        orient[:, 0] = 1.0
        inertia = np.repeat((0.4 * radius**2)[:, None], 3, axis=1)  # I = 2 m r² / 5
        return ShapeData(
            params=radius.reshape(n, 1).copy(),
            orient=orient,
            bound_radius=radius.copy(),
            volume=4.0 / 3.0 * np.pi * radius**3,
            inertia_per_mass=inertia,
            mean_radius=radius.copy(),
        )

    def dfile_rows(self, data: ShapeData, positions: np.ndarray, orient: np.ndarray) -> np.ndarray:
        return np.column_stack([data.params[:, 0], positions])

    # ------------------------------------------------------- what oval pack asks
    #: pack draws no aspect ratio: the radius is the mean radius
    elongated = False

    def pack_columns(self, rng, mean_radius: np.ndarray, aspect=None):
        """D-file column (the radius) for the mean radii; no orientation columns."""
        n = mean_radius.size
        return mean_radius.reshape(n, 1).copy(), np.zeros((n, 0))


plugin = Sphere()
