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

    def wall_names(self, run) -> list[str]:
        """Each wall's name, in the order of ``run.walls`` (``x2lo``: the x2
        face through the origin, ``x2hi`` the opposite one)."""
        return [f"x{axis + 1}{'lo' if side == 0 else 'hi'}"
                for axis in self.axes(run) for side in (0, 1)]  # fmt: skip

    def wall_snapshot(self, run) -> dict:
        """The walls of the present state, for output (F-, G-files, archive,
        plots): ``attrs["names"]`` (the :meth:`wall_names`, comma-separated),
        ``plane`` (w, 6) each wall's point and unit normal into the assembly,
        ``force`` (w, 3) the force each exerts on the particles, and
        ``contacts``, every particle-wall contact: ``particle`` (m,) and ``wall`` (m,) 0-based,
        ``arm`` (m, 3) from the centre to the contact point on the wall,
        ``normal`` (m, 3) the wall's unit normal into the assembly, ``fn``
        (m,) the normal force (positive: the wall pushes), ``ft`` (m, 3) the
        tangential force on the particle, ``sliding`` (m,) bool.

        The kernel keeps per wall only the total force, so each wall's
        contacts are evaluated as the output snapshot evaluates the state
        (forces at the present positions, on copies: the run is unchanged),
        once with that wall alone and once with none; a particle's force
        from the wall is the difference (exact to the round-off of its
        other forces). The geometry is the shape's ``wall_contact``."""
        walls = run.walls
        nwall = walls.plane.shape[0]
        planes, forces = np.zeros((nwall, 6)), np.zeros((nwall, 3))
        table = {"particle": np.zeros(0, dtype=np.int64), "wall": np.zeros(0, dtype=np.int64),
                 "arm": np.zeros((0, 3)), "normal": np.zeros((0, 3)), "fn": np.zeros(0),
                 "ft": np.zeros((0, 3)), "sliding": np.zeros(0, dtype=bool)}  # fmt: skip
        snap = {"attrs": {"names": ",".join(self.wall_names(run)) if nwall else ""},
                "plane": planes, "force": forces, "contacts": table}  # fmt: skip
        if nwall == 0:
            return snap
        wall_contact = importlib.import_module(run.shape.kernel_module).wall_contact
        width = walls.hist.shape[1]
        alone = self._evaluated(run, np.array([0.0]), walls._replace(
            plane=np.zeros((0, 6)), hist=np.zeros((0, width)), flag=np.zeros(0, dtype=np.int8),
            force=np.zeros((0, 3))))  # fmt: skip
        bparams = np.asarray(run.bparams, dtype=np.float64)
        rows = {name: [] for name in table}
        for k in range(nwall):
            one = walls._replace(plane=np.zeros((1, 6)), hist=walls.hist[k::nwall].copy(),
                                 flag=walls.flag[k::nwall].copy(), force=np.zeros((1, 3)),
                                 work_stress=np.zeros((3, 3)))  # fmt: skip
            sub = np.array([1.0, bparams[1 + 2 * k], bparams[2 + 2 * k]])
            force = self._evaluated(run, sub, one) - alone
            planes[k], forces[k] = one.plane[0], one.force[0]
            point, normal = one.plane[0, :3], one.plane[0, 3:]
            distance = (run.pos - point) @ normal
            for i in np.flatnonzero(distance < run.bound_r):
                touching, _, ax, ay, az, _ = wall_contact(
                    run.params_block, run.orient, int(i), normal[0], normal[1], normal[2],
                    float(distance[i]),
                )  # fmt: skip
                if not touching:
                    continue
                fn = float(force[i] @ normal)
                rows["particle"].append(int(i))
                rows["wall"].append(k)
                rows["arm"].append((ax, ay, az))
                rows["normal"].append(normal.copy())
                rows["fn"].append(fn)
                rows["ft"].append(force[i] - fn * normal)
                rows["sliding"].append(bool(walls.flag[int(i) * nwall + k] == 2))
        if rows["particle"]:
            for name, values in rows.items():
                table[name] = np.array(values, dtype=table[name].dtype).reshape(
                    (len(values), *table[name].shape[1:])
                )
        return snap

    @staticmethod
    def _evaluated(run, bparams, walls) -> np.ndarray:
        """The forces on the particles at the present state with only ``walls``
        (``bparams`` saying which), on copies of everything the kernel writes."""
        state = run.kernel_state(hist=run.hist.copy(), acc=run.acc.copy())
        p, c, cell = state.particles, state.contacts, state.cell
        particles = p._replace(force=np.zeros_like(p.force), torque=np.zeros_like(p.torque),
                               body=p.body.copy())  # fmt: skip
        contacts = c._replace(cfn=c.cfn.copy(), cft=c.cft.copy(), cnorm=c.cnorm.copy(),
                              carm=c.carm.copy(), cflag=c.cflag.copy())  # fmt: skip
        cell = cell._replace(F=cell.F.copy(), stress=np.zeros((3, 3)), stiff=np.zeros((3, 3)))
        state = state._replace(particles=particles, contacts=contacts, cell=cell,
                               bparams=bparams, walls=walls, fpar=state.fpar.copy(),
                               ipar=state.ipar.copy())  # fmt: skip
        run.kernel.evaluate(state)
        return particles.force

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
