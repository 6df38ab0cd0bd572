"""Rigid-flat boundaries (manual §7.3, §8.2.8): pairs of flat rigid walls on
opposite faces of the cell, periodic boundaries on the other sides.

Which faces: ``iflexc`` of the first segment, read as the manual's
examples of §8.2.8 read it — the units digit 9 closes the two x1 faces
(``iflexc = 9``), the tens digit the two x2 faces (``90``), and ``99``
every face (four in 2D, six in 3D); or a TOML scene's
``[plugin_params."boundary.rigid_flat"] faces = ["x2"]``. The walls are
made when the run starts and kept to its end (a later segment has the same
``iflexc`` or 0, which keeps them: periodic sides are not recovered, as in
OVAL). Particles touch the walls at their surfaces (the shape's
``wall_contact``), with the scene's contact model and ``frictw`` as the
friction (§8.1.17). The walls follow F: a deformation-rate component moves
them at that rate, a stress-controlled one through the servo on the stress,
which then holds the wall force over the wall area.
"""

from __future__ import annotations

import importlib

import numpy as np

from oval_core.api import BoundaryPlugin, InputError, PluginError

AXES = {"x1": 0, "x2": 1, "x3": 2}


class RigidFlat(BoundaryPlugin):
    name = "rigid_flat"
    kernel_module = "oval_plugins.boundary_rigid_flat.kernels"
    walls = True

    # ------------------------------------------------------------ which faces
    def _where(self, scene):
        return scene.runfile or scene.startfile or None

    def axes(self, run) -> list[int]:
        """The walled directions (0 x1, 1 x2, 2 x3), in order."""
        scene = run.scene
        dim = run.shape.dim if getattr(run, "shape", None) is not None else scene.assembly.dim
        options = scene.plugin_params.get("boundary.rigid_flat", {})
        if "faces" in options:
            return self._faces_option(options["faces"], dim, scene)
        first = next((s for s in scene.segments if s.iflexc), None)
        if first is None:
            raise InputError(
                "boundary.rigid_flat needs walls: set iflexc = 9 (x1 faces), 90 (x2 faces) or 99 "
                "(every face) on the first segment, or faces = [\"x2\"] in "
                "[plugin_params.\"boundary.rigid_flat\"]",
                file=self._where(scene), line=scene.segments[0].line if scene.segments else None,
                field="iflexc",
            )  # fmt: skip
        tens, units = divmod(first.iflexc, 10)
        if first.iflexc == 99:
            return list(range(dim))
        return [axis for axis, digit in ((0, units), (1, tens)) if digit == 9]

    def _faces_option(self, faces, dim: int, scene) -> list[int]:
        names = [f"x{d + 1}" for d in range(dim)]
        if not isinstance(faces, list) or not faces or any(f not in names for f in faces):
            raise InputError(
                f"faces must be a list of the walled directions out of {names}, got {faces!r}",
                file=self._where(scene), field="faces",
            )  # fmt: skip
        return sorted({AXES[f] for f in faces})

    def check(self, run) -> None:
        scene = run.scene
        where = self._where(scene)
        if scene.params.nplatn:
            raise InputError(
                f"nplatn = {scene.params.nplatn} asks for external-particle boundaries, which "
                "rigid-flat walls do not combine with; set nplatn = 0",
                file=where, field="nplatn",
            )  # fmt: skip
        walled = None
        for segment in scene.segments:
            if not segment.iflexc:
                continue
            tens, units = divmod(segment.iflexc, 10)
            if {tens, units} - {0, 9}:
                raise InputError(
                    f"iflexc = {segment.iflexc} mixes rigid-flat walls (9) with tight-fitting "
                    "boundaries (1-5), which boundary.rigid_flat does not make; use 9, 90 or 99",
                    file=where, line=segment.line, field="iflexc",
                )  # fmt: skip
            if walled is None:
                walled = segment.iflexc
            elif segment.iflexc != walled:
                raise InputError(
                    f"iflexc = {segment.iflexc} asks for other walls than iflexc = {walled} of an "
                    "earlier segment; rigid-flat walls are made once, at the start of the run "
                    "(a later segment repeats the value or gives 0)",
                    file=where, line=segment.line, field="iflexc",
                )  # fmt: skip
        module = importlib.import_module(run.shape.kernel_module)
        if not hasattr(module, "wall_contact"):
            raise PluginError(
                f"shape.{run.shape.name} gives no wall_contact in {run.shape.kernel_module}, "
                "so its particles cannot touch rigid walls; a shape plugin adds "
                "wall_contact(params, orient, i, nx, ny, nz, distance) (docs/boundaries.md)"
            )
        if scene.segments and walled is not None and not scene.segments[0].iflexc:
            raise InputError(
                f"iflexc = {walled} on a later segment: rigid-flat walls are given on the first "
                "segment of the path (manual §7.3), where the run makes them",
                file=where, line=scene.segments[0].line, field="iflexc",
            )  # fmt: skip
        self.axes(run)

    # ------------------------------------------------------------ the walls
    def periodic_axes(self, run) -> np.ndarray:
        periodic = np.ones(3, dtype=np.int64)
        periodic[self.axes(run)] = 0
        return periodic

    def wall_count(self, run) -> int:
        return 2 * len(self.axes(run))

    def parameters(self, run) -> np.ndarray:
        walls = [(axis, side) for axis in self.axes(run) for side in (0, 1)]
        return np.array([len(walls), *[x for wall in walls for x in wall]], dtype=np.float64)

    def output_columns(self, run) -> dict:
        """Per wall (``wall_x2lo``: the x2 face through the origin, ``wall_x2hi``
        the opposite one): ``_pos``, its distance from the origin along the
        direction's face normal, and ``_stress``, the normal force it exerts
        on the particles over its area (compression negative, as OVAL's
        stresses)."""
        H = run.F @ run.H0
        inverse = np.linalg.inv(H)
        dim = run.dim
        volume = abs(np.linalg.det(H)) if dim == 3 else abs(H[0, 0] * H[1, 1] - H[0, 1] * H[1, 0])
        walls = run.walls
        columns = {}
        for k, (axis, side) in enumerate((a, s) for a in self.axes(run) for s in (0, 1)):
            normal = inverse[axis] / np.linalg.norm(inverse[axis])
            width = 1.0 / np.linalg.norm(inverse[axis])
            area = volume / width
            inward = normal if side == 0 else -normal
            name = f"wall_x{axis + 1}{'lo' if side == 0 else 'hi'}"
            columns[f"{name}_pos"] = float(width * side)
            columns[f"{name}_stress"] = float(-(walls.force[k] @ inward) / area)
        return columns

    def place_walls(self, run) -> None:
        """Put every particle inside the cell in the walled directions (a
        periodic image: legal while the sides were periodic) and widen the
        reference cell where particles stick out of a face, so that the walls
        start at the cell's faces or, where a particle pokes through, at its
        surface — never inside a particle."""
        H = run.F @ run.H0
        inverse = np.linalg.inv(H)
        for axis in self.axes(run):
            width = 1.0 / np.linalg.norm(inverse[axis])
            s = run.pos @ inverse[axis]
            shift = np.floor(s)
            run.pos -= np.outer(shift, H[:, axis])
            s -= shift
            reach = run.bound_r / width
            low = min(0.0, float(np.min(s - reach)))
            high = max(1.0, float(np.max(s + reach)))
            run.pos -= low * H[:, axis]
            run.H0[:, axis] *= high - low
            H = run.F @ run.H0
            inverse = np.linalg.inv(H)


plugin = RigidFlat()
