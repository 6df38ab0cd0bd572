"""External-particle boundaries (manual §7.4, §8.1.12): sets of boundary
particles — platens of circles (2D) or spheres (3D) — read from ``nplatn``
files, that join the assembly as its last particles and confine it (in an
ellipse scene as ellipses of ratio 1; oval and ovoid scenes are refused).

Which files: OVAL asks "Name of a platen file:" once per set; oval does the
same when it runs at a terminal, and otherwise takes the names from
``oval run --platen FILE`` (repeatable) or a TOML scene's
``[plugin_params."boundary.external_particles"] files = [...]`` (relative
to the scene's folder). The format is in :mod:`.platens`.

What they do: each set bounds the assembly in its direction ``idirec``,
which loses its periodic images (top and bottom platens do not meet through
the image). A constrained translation (``ixfix`` = 1) follows F exactly, a
free one is integrated like any particle's; a constrained rotation
(``ithfix`` = 1) turns with the cell's mean-field spin, the rotation rate
§7.2 gives constrained boundary particles. The cell's height in a direction
bounded by two or more sets is made the distance between the outermost
sets' mean centre planes, so the stress of the assembly — the one OVAL's
stress control and the B-file use, −(1/V)Σ f⊗l over every contact,
platens' included — is the stress between the platens: in equilibrium it
equals the platens' force over their area. The servo holds it through the
platens (``icontr`` of that component 1); the boundary work V σ:L is then
exactly the constrained particles' work, and the energy balance closes as
with periodic sides. Each set's own stress, its net contact force over the
cell's face area, is an output column (``platen<k>_stress``).

Restarts: a C-file holds the platen particles (the assembly's last) and,
through ``restart_arrays``, the sets (``bparams``); a restarted or resumed
run rebuilds the sets from them and reads no platen file. Random start
velocities (``rmsvel``) leave the held components at rest
(``held_components``).
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np

from oval_core.api import BoundaryPlugin, InputError

from .kernels import B_HEADER, S_FORCE, S_IDIREC, S_ITHFIX, S_IXFIX, S_START, S_STOP, SET_SIZE
from .platens import PlatenSet, read_platen_file

#: the shapes whose scenes take platen particles (OVAL's are circles and spheres,
#: §7.4) and the extra shape columns that make one of their particles a circle:
#: an ellipse of ratio 1 is a circle (ovals keep their ratio below 1, eq. 2)
ROUND_SHAPES = {"circle": (), "sphere": (), "ellipse": (1.0,)}
KEY = "boundary.external_particles"


def _refuse_platens_held_already(assembly, sets, dim: int) -> None:
    """Refuse a start file whose last particles are these platens again: an
    end D-file of a platen run holds the platen particles as ordinary ones,
    so appending the platen files again would give every platen twice. They
    are recognised by their radii (the files', in order) and their centres,
    an affine image of the files' (the constrained platens follow F) with a
    map near the identity; fewer particles than that map has unknowns are
    not judged (any few points fit one)."""
    total = sum(s.radius.size for s in sets)
    if assembly.n <= total or total <= dim + 1:
        return
    radius = np.concatenate([s.radius for s in sets])
    if not np.allclose(assembly.shape_params[-total:, 0], radius, rtol=1e-9, atol=0.0):
        return
    start = np.vstack([s.positions for s in sets])[:, :dim]
    held = np.array(assembly.positions[-total:, :dim], dtype=np.float64)
    xcell = np.asarray(assembly.xcell, dtype=np.float64)
    bounded = {s.idirec for s in sets}
    for d in range(dim):
        if d not in bounded:  # a periodic direction: the file may hold another image
            shift = held[:, d] - start[:, d]
            held[:, d] -= xcell[d, d] * np.round((shift - np.median(shift)) / xcell[d, d])
    design = np.column_stack([start, np.ones(total)])
    fit, *_ = np.linalg.lstsq(design, held, rcond=None)
    misfit = float(np.max(np.abs(design @ fit - held)))
    scale = float(np.max(np.abs(np.diag(xcell)[:dim])))
    if misfit <= 1e-6 * scale and np.linalg.norm(fit[:dim].T - np.eye(dim)) < 0.5:
        names = ", ".join(s.source for s in sets)
        raise InputError(
            f"its last {total} particles are the platen particles of {names} (an end D-file "
            "of a platen run holds them as ordinary particles), so the platens would be there "
            "twice; start from the D-file the platen run started from, or continue it from "
            "its C-file (iend = 3, then istart = 3)",
            file=assembly.source or None, field="nplatn",
        )  # fmt: skip


class ExternalParticles(BoundaryPlugin):
    name = "external_particles"
    kernel_module = "oval_plugins.boundary_external_particles.kernels"

    # ------------------------------------------------------------ the files
    @staticmethod
    def _where(scene):
        return scene.runfile or scene.startfile or None

    def file_names(self, scene) -> list[str]:
        """The platen files, from the scene (``files``, which ``--platen``
        fills) or, at a terminal, asked for as OVAL does."""
        options = scene.plugin_params.get(KEY, {})
        unknown = sorted(set(options) - {"files"})
        if unknown:
            raise InputError(f"{KEY} has no parameter {unknown[0]!r}; it takes files",
                             file=self._where(scene),
                             field=f'plugin_params."{KEY}".{unknown[0]}')  # fmt: skip
        nplatn = int(scene.params.nplatn)
        files = options.get("files")
        if files is not None:
            if isinstance(files, str):
                files = [files]
            if (
                not isinstance(files, list)
                or not files
                or not all(isinstance(f, str) and f for f in files)
            ):
                raise InputError(f"expected a list of platen file names, got {files!r}",
                                 file=self._where(scene),
                                 field=f'plugin_params."{KEY}".files')  # fmt: skip
            if nplatn and len(files) != nplatn:
                raise InputError(
                    f"nplatn = {nplatn} asks for {nplatn} platen files, but {len(files)} "
                    f"{'is' if len(files) == 1 else 'are'} given ({', '.join(files)})",
                    file=self._where(scene), field="nplatn",
                )  # fmt: skip
            folder = Path(scene.runfile).resolve().parent if str(scene.runfile).endswith(
                ".toml") else Path.cwd()  # fmt: skip
            return [str(folder / f) for f in files]
        if nplatn < 1:
            raise InputError(
                f"{KEY} needs platen files: set nplatn > 0 and give their names",
                file=self._where(scene), field="nplatn",
            )  # fmt: skip
        if sys.stdin is not None and sys.stdin.isatty():
            # OVAL's own question (manual §14, item 10)
            return [input("Name of a platen file: ").strip() for _ in range(nplatn)]
        raise InputError(
            f"nplatn = {nplatn} asks for {nplatn} platen file(s) (manual §7.4) and no names "
            "were given: run at a terminal to be asked for them, pass them with oval run "
            "--platen FILE (once per file), or list them in a TOML scene's "
            f'[plugin_params."{KEY}"] files = [...]',
            file=self._where(scene), field="nplatn",
        )  # fmt: skip

    # ------------------------------------------------------------ the scene
    def extend_scene(self, run):
        """The scene with the platen particles appended to its assembly, the
        cell fitted between the platens (see the module); called by the run
        before it builds its state. Reads and checks the files."""
        scene = run.scene
        dim = run.shape.dim
        if run.shape.name not in ROUND_SHAPES:
            raise InputError(
                f"external-particle boundaries are made of circles (2D) or spheres (3D) "
                f"(manual §7.4), and this scene's particles are shape.{run.shape.name}, which "
                "cannot hold them beside its own; use a circle, ellipse or sphere assembly",
                file=scene.startfile or None, field="kshape",
            )  # fmt: skip
        if scene.restart is not None:
            return self._restarted_scene(run)
        sets = [read_platen_file(name, dim) for name in self.file_names(scene)]
        a = scene.assembly
        _refuse_platens_held_already(a, sets, dim)
        # kept on the run, not the plugin (one plugin object serves every run)
        run.platen_sets, run.platen_start = sets, a.n
        positions = np.vstack([a.positions] + [s.positions for s in sets])
        if dim == 2:
            positions[:, 2] = 0.0
        xcell = np.array(a.xcell, dtype=np.float64)
        for d in sorted({s.idirec for s in sets}):
            centres = [float(np.mean(s.positions[:, d])) for s in sets if s.idirec == d]
            low, high = min(centres), max(centres)
            if len(centres) < 2 or not high > low:
                continue  # one platen (a floor): the D-file's cell height stays
            inside = a.positions[:, d]
            outside = np.flatnonzero(~((inside > low) & (inside < high)))
            if outside.size:
                i = int(outside[0])
                raise InputError(
                    f"particle {i + 1} has x{d + 1} = {inside[i]:.6g}, outside the platens "
                    f"of direction {d + 1} (their centres lie at {low:.6g} and {high:.6g}); "
                    "the platen files must bound the assembly",
                    file=a.source or None,
                    line=int(a.lines[i]) if a.lines is not None else None, field=f"x{d + 1}",
                )  # fmt: skip
            positions[:, d] -= low
            xcell[d, d] = high - low
        radius = np.concatenate([s.radius for s in sets])
        extra = ROUND_SHAPES[run.shape.name]
        rows = (
            np.column_stack([radius, np.tile(extra, (radius.size, 1))])
            if extra
            else radius[:, None]
        )
        shape_params = np.vstack([a.shape_params, rows])
        orientations = np.vstack([a.orientations,
                                  np.zeros((radius.size, a.orientations.shape[1]))])  # fmt: skip
        # (0: no line known, an E-file's particles)
        own = a.lines if a.lines is not None else np.zeros(a.n, dtype=np.int64)
        lines = np.concatenate([own] + [s.lines for s in sets])
        # messages about a platen particle name its platen file and line
        parts, first = list(a.parts), a.n
        for s in sets:
            parts.append((first, s.source))
            first += s.radius.size
        assembly = dataclasses.replace(a, positions=positions, shape_params=shape_params,
                                       orientations=orientations, xcell=xcell,
                                       lines=lines, parts=tuple(parts))  # fmt: skip
        return dataclasses.replace(scene, assembly=assembly)

    def _restarted_scene(self, run):
        """A restart (istart = 3, ``oval run --resume``): the C-file's
        assembly holds the platen particles already and its cell is the
        fitted one; the sets come back from the C-file's ``bparams`` (their
        ranges, constraints and directions), so the platen files are not
        read (nor asked for) again."""
        scene, restart = run.scene, run.scene.restart
        saved = restart.get("boundary_arrays", {}).get("bparams")
        nplatn = int(scene.params.nplatn)
        if saved is None:
            raise InputError(
                f"nplatn = {nplatn} asks for platens, but the C-file holds none (it was written "
                "by a run without platens, or by an oval that did not keep them): start the "
                "platen run from a D- or E-file, or give nplatn = 0",
                file=restart["path"], field="nplatn",
            )  # fmt: skip
        nset = int(saved[0])
        if nplatn and nplatn != nset:
            raise InputError(
                f"nplatn = {nplatn}, but the C-file's run had {nset} platen set(s), which a "
                f"restart keeps: give nplatn = {nset}",
                file=self._where(scene), field="nplatn",
            )  # fmt: skip
        a = scene.assembly
        sets = []
        for k in range(nset):
            block = saved[B_HEADER + k * SET_SIZE : B_HEADER + (k + 1) * SET_SIZE]
            start, stop = int(block[S_START]), int(block[S_STOP])
            sets.append(PlatenSet(
                ixfix=block[S_IXFIX : S_IXFIX + 3].astype(np.int64),
                ithfix=block[S_ITHFIX : S_ITHFIX + 3].astype(np.int64),
                idirec=int(block[S_IDIREC]), radius=a.shape_params[start:stop, 0].copy(),
                positions=a.positions[start:stop].copy(), source=restart["path"],
                lines=np.zeros(stop - start, dtype=np.int64),
            ))  # fmt: skip
        run.platen_sets, run.platen_start = sets, int(saved[B_HEADER + S_START])
        if run.platen_start + sum(s.radius.size for s in sets) != a.n:
            raise InputError(f"the C-file's platen sets do not end at its last particle ({a.n})",
                             file=restart["path"])  # fmt: skip
        return scene

    def restart_arrays(self, run) -> dict:
        """``bparams``: the sets (ranges, ixfix, ithfix, idirec) and each
        set's net contact force of the last step."""
        return {"bparams": run.bparams}

    def restore_arrays(self, run, arrays: dict) -> None:
        run.bparams[...] = arrays["bparams"]

    def held_components(self, run) -> tuple[np.ndarray, np.ndarray]:
        """(n, 3) bool each: the velocity and the spin components the kernel
        constrains (ixfix, ithfix = 1), which random start velocities
        (rmsvel) leave at zero."""
        held = np.zeros((run.n, 3), dtype=bool), np.zeros((run.n, 3), dtype=bool)
        for s, (start, stop) in zip(run.platen_sets, self.platen_ranges(run), strict=True):
            held[0][start:stop] = s.ixfix.astype(bool)
            held[1][start:stop] = s.ithfix.astype(bool)
        return held

    def check(self, run) -> None:
        scene = run.scene
        for segment in scene.segments:
            if segment.iflexc:
                raise InputError(
                    f"iflexc = {segment.iflexc} asks for tight-fitting or rigid-flat boundaries, "
                    "which external-particle boundaries (nplatn > 0) do not combine with; "
                    "give iflexc = 0",
                    file=self._where(scene), line=segment.line, field="iflexc",
                )  # fmt: skip

    # ------------------------------------------------------------ the kernel
    @staticmethod
    def platen_ranges(run) -> list[tuple[int, int]]:
        """Each set's particle indices (0-based, start and one past the end)."""
        ranges, start = [], run.platen_start
        for s in run.platen_sets:
            ranges.append((start, start + s.radius.size))
            start += s.radius.size
        return ranges

    def boundary_particles(self, run) -> np.ndarray:
        """(n,) bool: True for the platen particles."""
        flags = np.zeros(run.n, dtype=bool)
        flags[run.platen_start :] = True
        return flags

    def boundary_sets(self, run) -> np.ndarray:
        """(n,) int: 0 for the assembly's particles, k for the particles of
        the k-th platen file (the F-files' ``bset``)."""
        sets = np.zeros(run.n, dtype=np.int64)
        for k, (start, stop) in enumerate(self.platen_ranges(run), start=1):
            sets[start:stop] = k
        return sets

    def boundary_snapshot(self, run) -> dict:
        """The G-file's and archive's ``boundary/set``: :meth:`boundary_sets`."""
        return {"set": self.boundary_sets(run)}

    def periodic_axes(self, run) -> np.ndarray:
        periodic = np.ones(3, dtype=np.int64)
        for s in run.platen_sets:
            periodic[s.idirec] = 0
        return periodic

    def parameters(self, run) -> np.ndarray:
        bparams = np.zeros(B_HEADER + SET_SIZE * len(run.platen_sets))
        bparams[0] = len(run.platen_sets)
        ranges = self.platen_ranges(run)
        for k, (s, (start, stop)) in enumerate(zip(run.platen_sets, ranges, strict=True)):
            block = [start, stop, *s.ixfix, *s.ithfix, s.idirec, 0.0, 0.0, 0.0]
            bparams[B_HEADER + k * SET_SIZE : B_HEADER + (k + 1) * SET_SIZE] = block
        return bparams

    def output_columns(self, run) -> dict:
        """Per platen set k (1-based, in the order of the files):
        ``platen<k>_pos``, its mean centre coordinate along its direction
        idirec; ``platen<k>_force``, the net force of its contacts along
        idirec; ``platen<k>_stress``, that force over the area of the cell's
        face, signed as OVAL's stresses (compression negative) whichever side
        of the assembly the set is on."""
        H = run.F @ run.H0
        inverse = np.linalg.inv(H)
        volume = run.cell_volume()
        columns, ranges = {}, self.platen_ranges(run)
        for k, (s, (start, stop)) in enumerate(zip(run.platen_sets, ranges, strict=True)):
            d = s.idirec
            width = 1.0 / np.linalg.norm(inverse[d])
            area = volume / width
            force = float(run.bparams[B_HEADER + k * SET_SIZE + S_FORCE + d])
            centre = float(np.mean(run.pos[start:stop, d]))
            low = float(np.mean(run.pos[start:stop] @ inverse[d])) < 0.5
            columns[f"platen{k + 1}_pos"] = centre
            columns[f"platen{k + 1}_force"] = force
            columns[f"platen{k + 1}_stress"] = (force if low else -force) / area
        return columns


plugin = ExternalParticles()
