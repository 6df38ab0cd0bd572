"""A run: the state of an assembly and the loop over the segments of its path.

The :class:`Run` loads the scene's plugins (and only those), builds the
structure-of-arrays state, settles the time step and the masses (manual
§8.1.25), composes the scene's kernel and drives it segment by segment,
calling the hooks of :mod:`oval_core.hookspecs` between compiled batches.
"""

from __future__ import annotations

import importlib.util
import math
import os
import signal
import threading
import time
from pathlib import Path

import numpy as np

from oval_core import hookspecs  # noqa: F401  (documents where the hooks live)
from oval_core.compose import KernelPlan, compose
from oval_core.contracts import contact_reach, declared_value_fits
from oval_core.errors import InputError, PluginError, SimulationError
from oval_core.kernels import neighbours
from oval_core.kernels.rotation import damping_coefficients
from oval_core.kernels.slots import (  # the one table of kernel slots
    A_CHI1,
    A_CHI2,
    A_CHI3,
    A_CHI4,
    A_CYCLES,
    A_DRIFT,
    A_DSTEPS,
    A_KIN,
    A_LOOPS,
    A_NBOUNDARY,
    A_NCONTACT,
    A_NSLIDE,
    A_OVERLAP,
    A_PENDING,
    A_POT,
    A_PSI,
    A_SIZE,
    A_SLIDE,
    A_TIMER,
    A_VISCB,
    A_VISCC,
    A_WORK,
    A_WORK_BODY,
    F_CHIMAX,
    F_DT,
    F_E0,
    F_FINALV,
    F_GOAL_START,
    F_MAXMOVE,
    F_MAXOVERLAP,
    F_REACH,
    F_RMEAN,
    F_RMIN,
    F_SIZE,
    F_SKIN,
    F_V0,
    I_ALGORI,
    I_BAD,
    I_DIM,
    I_GOAL_COMP,
    I_GOAL_STEPS,
    I_GOAL_STRESS,
    I_IUPDTM,
    I_KROTAT,
    I_MAXLOOPS,
    I_NLOOP1,
    I_SINCE_BUILD,
    I_SIZE,
    I_STIFF,
    I_THREADS,
)
from oval_core.kernels.state import Cell, Contacts, Control, KernelState, Particles, Walls
from oval_core.registry import Registry
from oval_core.scene import COMPONENTS, Scene, implied_boundary

COMPONENT_NAMES = ("11", "22", "33", "12", "13", "23")


class Run:
    """One simulation of one scene.

    Public attributes used by plugins: ``scene``, ``dim``, ``n``, ``dt``,
    ``out_dir`` (Path), ``registry``, the state arrays (``pos``, ``vel``,
    ``omega``, ``orient``, ``mass``, ``inertia``, ``params``), the cell
    (``H0``, ``F``, ``Fdot``), the contact arrays of the candidate list
    (``start``, ``nb_j``, ``nb_k``, ``cfn``, ``cft``, ``cnorm``, ``carm``,
    ``cflag``, ``hist``), ``summary_start`` and :meth:`macro`.
    """

    def __init__(self, scene: Scene, out_dir: str | Path = ".", extra_plugins=(),
                 threads: int | str | None = None) -> None:  # fmt: skip
        self.scene = scene
        self.requested_threads = threads
        self.out_dir = Path(out_dir)
        self.registry = Registry()
        self.params = scene.params
        plugins = dict(scene.plugins)
        self.shape = self._load("shape", plugins.get("shape"))
        self.contact = self._load("contact", plugins.get("contact", "linear"))
        boundary = plugins.get("boundary", "periodic")
        if boundary == "periodic":
            # OVAL's own inputs (iflexc, nplatn) choose the boundary, where its plugin is found
            implied = implied_boundary(scene)
            if f"boundary.{implied}" in self.registry.found:
                boundary = implied
        self.boundary = self._load("boundary", boundary)
        self.control = self._load("control", plugins.get("control", "servo"))
        self.body = self._load("body", plugins["body"]) if plugins.get("body") else None
        writers = list(plugins.get("writers", ["afile", "bfile", "screen"]))
        # as in OVAL, imicro asks for F-files and iplot for G-files (§8.2.9, §8.2.13)
        if any(segment.imicro for segment in scene.segments) and "ffiles" not in writers:
            writers.append("ffiles")
        if any(segment.iplot for segment in scene.segments) and "gfile" not in writers:
            writers.append("gfile")
        self.writers = [self._load("writer", name) for name in writers]
        for key in extra_plugins:
            kind, _, name = key.partition(".")
            self._load(kind, name)
        assembly = scene.assembly
        from oval_core.formats.dfile import check_shape_matches

        # a file of OVAL's kshape runs with a plugin of that kshape, a file
        # that names its shape only with that very plugin
        check_shape_matches(assembly, self.shape)
        self.dim = self.shape.dim
        if scene.restart is not None:
            from oval_core.formats.restart import check_boundary

            check_boundary(self, scene.restart)
        # a boundary made of extra particles (the platens of §7.4) adds them to the assembly
        extend = getattr(self.boundary, "extend_scene", None)
        if extend is not None:
            self.scene = scene = extend(self)
            assembly = scene.assembly
        self.boundary.check(self)
        self.control.check(self)
        if self.body is not None:
            self.body.check(self)
        self.n = assembly.n
        self._build_state()
        self._check_assembly()
        self._settle_time_step()
        self._check_segments()
        self._check_plugin_params()
        self._compose()
        self.nupd = 0
        self.iout = 0
        self.istep = 0
        self.step_count = 0
        self.progress_total = None
        self.restarted_after_segment = 0
        self.damping_overlap = 0.0
        # where the run stands on its path (saved in restart files, for --resume)
        self.since_output = 0  # deformation steps since the last output record
        self.segment_complete = True  # segment istep has ended (or none began)
        self.resume_point = None  # (segment, complete) when resuming a stopped run
        self.resume_records = None  # output records the resumed run had written
        #: periodic checkpoints: an int of deformation steps or a float of seconds
        self.checkpoint_every = None
        self._rebuild(first=True)
        self._check_coincident()
        if scene.restart is not None:
            from oval_core.formats.restart import restore

            restore(self, scene.restart)
            self.ipar[I_THREADS] = self.threads
            self._damping_coefficients(self.damping_overlap)
            self.warnings.append(
                "Restarting from the C-file " + scene.restart["path"] + "\n"
                "velocities, contact forces and their history are carried over"
            )
        else:
            self._evaluate()
            self.damping_overlap = float(self.acc[A_OVERLAP])
            self._damping_coefficients(self.damping_overlap)
        self._warn_inactive()
        self._summarise_start()
        if self.params.rmsvel > 0.0 and scene.restart is None:
            self._assign_random_velocities()
        self._good = None

    # ------------------------------------------------------------ input guards
    # The whole scene is checked before the first step (issue 18): an error in
    # the last segment shows at once, and nothing the kernels cannot take (an
    # overflowing bin index, a search reaching millions of images, a count
    # beyond int64) ever reaches them.

    #: the most deformation steps a segment or an output interval may count
    MAX_STEPS = 2**53

    def _particle_error(self, i: int, message: str, field: str) -> InputError:
        source, line = self.scene.assembly.where(i)
        return InputError(f"particle {i + 1} {message}", file=source, line=line, field=field)

    def _check_assembly(self) -> None:
        """Refuse sizes and places the time step and the neighbour search
        cannot work with: a radius 10^6 times below the largest (its mass
        would set the time step for all), a centre far outside the cell (the
        bin index overflows), a search distance sep reaching past the cell."""
        radius, rmax = self.radius, float(self.radius.max())
        small = np.flatnonzero(~(radius >= 1e-6 * rmax))
        if small.size:
            i = int(small[0])
            raise self._particle_error(
                i, f"has radius {radius[i]:.3g}, below 10^-6 of the largest ({rmax:.3g}): the "
                "smallest particle sets the time step and the masses of all", "radius",
            )  # fmt: skip
        dim = self.dim
        with np.errstate(all="ignore"):
            widths = self.cell_widths()
            fractional = self.pos @ np.linalg.inv(self.H0).T
        sizes = np.diag(self.H0)[:dim]
        if not (np.all(np.isfinite(widths)) and widths.min() >= 1e-6 * sizes.max()
                and np.all(sizes > 1e-150)):  # fmt: skip
            raise InputError(
                f"the cell spacings ({', '.join(f'{v:.4g}' for v in sizes)}) give a cell of widths "
                f"{', '.join(f'{w:.4g}' for w in widths)}: expected spacings of ordinary size "
                "and offsets that leave the cell a width", file=self.scene.assembly.source or None,
                line=2, field="xcell",
            )  # fmt: skip
        far = np.flatnonzero(~(np.abs(fractional[:, :dim]).max(axis=1) <= 1e3))
        if far.size:
            i = int(far[0])
            away = float(np.abs(fractional[i, :dim]).max())
            raise self._particle_error(
                i, f"lies {away:.3g} cell widths from the cell; a StartFile's centres lie in the "
                "cell or next to it", "x",
            )  # fmt: skip
        if self.skin >= 0.5 * float(widths.min()):
            raise InputError(
                f"sep = {self.params.sep:g} makes the neighbour search reach {self.skin:.3g}, "
                f"more than half the cell width ({float(widths.min()):.4g}); the manual's sep is "
                "about 0.2 to 0.5 (§8.1.19)",
                file=self.scene.runfile or None, field="sep",
            )  # fmt: skip

    def _check_segments(self) -> None:
        """Every segment's fields against the assembly and the time step, before
        the first step: the component igoal watches, a duration of at least one
        and at most MAX_STEPS steps, output intervals, finite rates, a cell that
        does not collapse, a goal that the path can reach."""
        file = self.scene.runfile or None
        dim, dt = self.dim, self.dt
        diagonal = [1.0, 1.0, 1.0]  # F's diagonal along the fixed-duration segments
        for segment in self.scene.segments:

            def error(message, field, segment=segment):
                return InputError(message, file=file, line=segment.line, field=field)

            if not 1 <= segment.ipts <= self.MAX_STEPS:
                raise error(f"expected an output interval of 1 to 2^53 steps, got {segment.ipts}",
                            "ipts")  # fmt: skip
            for c, rate in enumerate(segment.defrat):
                if not math.isfinite(rate):
                    raise error(f"expected a finite rate, got {rate}", f"rate_{COMPONENT_NAMES[c]}")
            first, second = divmod(segment.igoal, 10)
            if first == 7:
                steps = segment.finalv / dt
                if not steps <= self.MAX_STEPS:
                    raise error(f"finalv {segment.finalv:g} is {steps:.3g} time steps of "
                                f"{dt:.5E}, more than a run can take (2^53)", "finalv")  # fmt: skip
                if diagonal is not None:
                    for c in range(dim):
                        if segment.icontr[c] == "0":
                            diagonal[c] += segment.defrat[c] * segment.finalv
                            if diagonal[c] <= 0.0:
                                raise error(
                                    f"rate_{COMPONENT_NAMES[c]} = {segment.defrat[c]:g} for "
                                    f"{segment.finalv:g} would shrink the cell to nothing "
                                    f"(F{COMPONENT_NAMES[c]} reaches {diagonal[c]:.3g})",
                                    f"rate_{COMPONENT_NAMES[c]}",
                                )  # fmt: skip
                continue
            diagonal = None  # a goal segment's duration is not known before it runs
            comp = first - 1
            r, s = COMPONENTS[comp]
            if r >= dim or s >= dim:
                raise error(f"igoal {segment.igoal} monitors component {COMPONENT_NAMES[comp]}, "
                            f"which a {dim}D assembly does not have", "igoal")  # fmt: skip
            held = segment.icontr[comp] == "1"
            if held == (second == 1) and segment.defrat[comp] == 0.0:
                what = "sigma" if held else "F"
                raise error(
                    f"igoal {segment.igoal} waits for {what}_{COMPONENT_NAMES[comp]} to reach "
                    f"finalv = {segment.finalv:g}, but rate_{COMPONENT_NAMES[comp]} = 0 holds it "
                    "where it starts: the segment would never end", "igoal",
                )  # fmt: skip

    def _check_scales(self, dt: float) -> None:
        """Masses and the advised time step must be ordinary positive numbers:
        an extreme kn, rho or dt underflows them to 0 or overflows them."""
        p = self.params
        mass, dt_max = float(self.mass.min()), float(self.dt_max)
        if mass > 0.0 and math.isfinite(float(self.mass.max())) and 0.0 < dt_max < math.inf:
            return
        field = "dt" if p.rho <= 0.0 and p.dt > 0.0 else ("rho" if p.rho > 0.0 else "kn")
        raise InputError(
            f"kn = {p.kn:g}, rho = {p.rho:g} and dt = {dt:g} give a particle mass of {mass:.3g} "
            f"and an advised time step of {dt_max:.3g}: the numbers under- or overflow; give "
            "values whose ratios floating point can hold (OVAL's samples use kn = 1, dt = 0)",
            file=self.scene.runfile or None, field=field,
        )  # fmt: skip

    def _check_plugin_params(self) -> None:
        """``plugin_params`` name plugins the scene selects, and the keys and
        values a plugin declares (``declared_parameters``: name → (check,
        allowed)); a typo is named with the closest known spelling."""
        import difflib

        file = self.scene.runfile or None
        selected = sorted(self.registry.loaded)
        for key, table in self.scene.plugin_params.items():
            if key not in self.registry.loaded:
                if key in self.registry.found:  # a plugin another choice would use
                    self.warnings.append(f'plugin_params."{key}" is ignored: this run does not '
                                         f"select {key}")  # fmt: skip
                    continue
                close = difflib.get_close_matches(key, selected + sorted(self.registry.found), 1)
                hint = f"; did you mean {close[0]}?" if close else ""
                raise InputError(f"names no plugin oval knows (this scene selects "
                                 f"{', '.join(selected)}){hint}", file=file,
                                 field=f'plugin_params."{key}"')  # fmt: skip
            declared = getattr(self.registry.loaded[key], "declared_parameters", None)
            if not declared:
                continue
            for name, value in table.items():
                field = f'plugin_params."{key}".{name}'
                if name not in declared:
                    close = difflib.get_close_matches(name, list(declared), n=1)
                    hint = f"did you mean {close[0]}? " if close else ""
                    raise InputError(f"{key} has no parameter {name!r}; {hint}it takes "
                                     f"{', '.join(declared)}", file=file, field=field)  # fmt: skip
                if not declared_value_fits(declared[name], value):
                    raise InputError(f"expected {declared[name][1]}, got {value!r}", file=file,
                                     field=field)  # fmt: skip

    def _warn_inactive(self) -> None:
        """Say so when the scene sets what oval reads but does not act on
        (an iout(2) = 1 makes no layer files), and when the start packs a
        pair far deeper into each other than a packing does."""
        p, warn = self.params, self.warnings.append
        periodic = self.boundary.name == "periodic"
        unused = [
            (p.iout2, "iout(2) = 1 asks for files of the deformation in layers"),
            (p.iout3, "iout(3) = 1 asks for files of the stresses in layers"),
            (p.idef, f"idef = {p.idef} asks for another reference configuration"),
            (p.ivers in (3, 4), f"ivers = {p.ivers} adds lines of extra values"),
            (p.ncownt and periodic, f"ncownt = {p.ncownt} paces non-periodic boundaries"),
        ]
        for index, segment in enumerate(self.scene.segments, start=1):
            where = f"segment {index}" + (f" (line {segment.line})" if segment.line else "")
            unused += [
                (segment.ibodyf and self.body is None, f"{where}: ibodyf = {segment.ibodyf}"),
                (segment.defdot and periodic, f"{where}: defdot = {segment.defdot:g}"),
                (segment.ipts2 and periodic, f"{where}: ipts2 = {segment.ipts2}"),
            ]
        for active, text in unused:
            if active:
                warn(f"Warning: {text}, which oval reads but does not act on; it is ignored.")
        if self.scene.restart is None and np.array_equal(self.bound_r, self.radius):
            i, j = self.contact_pairs()
            touching = self.contacts()
            if touching.size:
                a, b = i[touching], j[touching]
                shift = self.nb_k[touching].astype(np.float64) @ self.cell_matrix().T
                gap = self.pos[b] + shift - self.pos[a]
                distance = np.sqrt(np.sum(gap[:, : self.dim] ** 2, axis=1))
                depth = (self.radius[a] + self.radius[b] - distance) / np.minimum(
                    self.radius[a], self.radius[b])  # fmt: skip
                k = int(np.argmax(depth))
                if depth[k] > 0.1:
                    warn(f"Warning: particles {a[k] + 1} and {b[k] + 1} start {depth[k]:.0%} of "
                         "the smaller radius into each other (a packing's overlaps are below "
                         "1 %); the energy they store will show in the first steps")  # fmt: skip

    def _named_pair(self, a: int, b: int) -> tuple[int, int]:
        """The pair in the order a message names it: the particle of the file
        added later first (a platen file's, §7.4, which put it there)."""
        if b < a:
            a, b = b, a
        assembly = self.scene.assembly
        return (b, a) if assembly.where(b)[0] != assembly.where(a)[0] else (a, b)

    def _other_line(self, b: int, a: int) -> str:
        """`` (line L)`` of particle b, `` (line L of FILE)`` when its file is
        not particle a's; empty when its line is not known."""
        source, line = self.scene.assembly.where(b)
        if line is None:
            return ""
        return f" (line {line})" if source == self.scene.assembly.where(a)[0] else (
            f" (line {line} of {source})")  # fmt: skip

    def _check_coincident(self) -> None:
        """Two particles at one centre have no contact normal: refuse them (a
        particle line written twice), naming both lines."""
        i, j = self.contact_pairs()
        if not i.size:
            return
        shift = self.nb_k[: self.n_candidates].astype(np.float64) @ self.cell_matrix().T
        gap = self.pos[j] + shift - self.pos[i]
        distance = np.sqrt(np.sum(gap[:, : self.dim] ** 2, axis=1))
        twins = np.flatnonzero(distance <= 1e-12 * self.radius[i])
        if twins.size:
            e = int(twins[0])
            a, b = self._named_pair(int(i[e]), int(j[e]))
            also = self._other_line(b, a)
            raise self._particle_error(a, f"and particle {b + 1}{also} have the same centre: "
                                       "a particle written twice?", "x")  # fmt: skip

    # ------------------------------------------------------------------ set-up
    def _load(self, kind, name):
        if not name:
            raise PluginError(f"the scene names no {kind} plugin")
        return self.registry.load(kind, name)

    def _build_state(self) -> None:
        a = self.scene.assembly
        data = self.shape.build(a)
        self.shape_data = data
        n = self.n
        self.pos = np.ascontiguousarray(a.positions, dtype=np.float64).copy()
        if self.dim == 2:
            self.pos[:, 2] = 0.0
        self.vel = np.zeros((n, 3))
        self.omega = np.zeros((n, 3))
        self.orient = np.ascontiguousarray(data.orient, dtype=np.float64)
        if self.dim == 2:
            # cos θ and sin θ beside θ, kept up to date by the rotation integrator
            self.orient[:, 1] = np.cos(self.orient[:, 0])
            self.orient[:, 2] = np.sin(self.orient[:, 0])
        self.force = np.zeros((n, 3))
        self.torque = np.zeros((n, 3))
        self.body_force = np.zeros((n, 3))  # written by a body-force plugin
        self.params_block = np.ascontiguousarray(data.params, dtype=np.float64)
        self.bound_r = np.ascontiguousarray(data.bound_radius, dtype=np.float64)
        self.radius = np.ascontiguousarray(data.mean_radius, dtype=np.float64)
        self.volume_solid = float(np.sum(data.volume))
        self.H0 = np.array(a.xcell, dtype=np.float64)
        if self.dim == 2:
            self.H0[2, :] = 0.0
            self.H0[:, 2] = 0.0
            self.H0[2, 2] = 1.0
        self.F = np.eye(3)
        self.Fdot = np.zeros((3, 3))
        self.F_build = np.eye(3)
        self.stress = np.zeros((3, 3))
        self.stiff = np.zeros((3, 3))
        self.ctrl_mask = np.zeros(6, dtype=np.int64)
        self.ctrl_rate = np.zeros(6)
        self.target = np.zeros(12)  # 6 stress targets, then the servo's 6 integral terms
        self.cparams = np.zeros(1)  # the control plugin's, set at each segment start
        self.fpar = np.zeros(F_SIZE)
        self.ipar = np.zeros(I_SIZE, dtype=np.int64)
        self.acc = np.zeros(A_SIZE)
        self.V0 = self.cell_volume()
        try:
            mparams = self.contact.parameters(
                self.params, self.scene.plugin_params.get(f"contact.{self.contact.name}", {})
            )
        except InputError as exc:
            if exc.file is None and self.scene.runfile:
                raise InputError(exc.detail, file=self.scene.runfile, line=exc.line,
                                 field=exc.field) from exc  # fmt: skip
            raise
        self.mparams = np.ascontiguousarray(mparams, dtype=np.float64)
        # a contact model's reach widens the neighbour search: pairs within it are candidates
        self.reach = contact_reach(self.contact, self.mparams)
        self._check_contact_points()
        self.skin = self.params.sep * float(self.radius.min()) + self.reach
        # the smallest cell width must exceed one particle diameter, or a
        # particle would touch itself
        with np.errstate(all="ignore"):  # a cell of no size is refused in _check_assembly
            widths = self.cell_widths()
        largest = int(np.argmax(self.bound_r))
        outsize = float(self.bound_r[largest] / np.median(self.bound_r))
        if widths.min() <= 2.0 * self.bound_r[largest] and outsize > 10.0:
            raise self._particle_error(
                largest, f"is {2 * self.bound_r[largest]:.4g} wide, wider than the cell "
                f"({', '.join(f'{w:.4g}' for w in widths)}) and {outsize:.3g} times the median "
                "particle: is its size a typing error?", "radius",
            )  # fmt: skip
        if widths.min() <= 2.0 * self.bound_r.max():
            raise InputError(
                f"the cell ({', '.join(f'{w:.4g}' for w in widths)}) is narrower than the largest "
                f"particle ({2 * self.bound_r.max():.4g}); a particle would touch its own image",
                file=a.source,
                line=2,
                field="xcell",
            )

    def cell_matrix(self) -> np.ndarray:
        return self.F @ self.H0

    def cell_volume(self) -> float:
        H = self.cell_matrix()
        if self.dim == 2:
            return float(abs(H[0, 0] * H[1, 1] - H[0, 1] * H[1, 0]))
        return float(abs(np.linalg.det(H)))

    def cell_widths(self) -> np.ndarray:
        inv = np.linalg.inv(self.cell_matrix())
        return 1.0 / np.linalg.norm(inv[: self.dim], axis=1)

    def _settle_time_step(self) -> None:
        """The four dt/rho combinations of manual §8.1.25."""
        p = self.params
        volume = self.shape_data.volume
        rmin = float(self.radius.min())
        self.warnings = []
        self.assigned_mass = None
        dt, rho = p.dt, p.rho
        if rho <= 0.0:
            self.warnings.append(
                "The input value of rho was 0.\nA mass will be automatically assigned."
            )
            if dt <= 0.0:
                self.warnings.append(
                    "The input value of dt was 0.\nA time step will be automatically assigned."
                )
                dt = 1.0
            try:
                m_min = self.contact.mass_for_time_step(dt, rmin, self.mparams)
            except (ZeroDivisionError, OverflowError, ValueError):
                m_min = math.nan  # refused by _check_scales
            rho = m_min / float(volume.min())
            self.assigned_mass = m_min
        self.rho = rho
        with np.errstate(over="ignore", under="ignore", invalid="ignore"):  # checked below
            self.mass = np.ascontiguousarray(rho * volume, dtype=np.float64)
            self.inertia = np.ascontiguousarray(
                self.mass[:, None] * self.shape_data.inertia_per_mass, dtype=np.float64
            )
        try:
            self.dt_max = self.contact.critical_time_step(float(self.mass.min()), rmin,
                                                          self.mparams)  # fmt: skip
        except (ZeroDivisionError, OverflowError, ValueError):
            self.dt_max = math.nan  # an extreme kn: refused by _check_scales
        self._check_scales(dt)
        if dt <= 0.0:
            self.warnings.append(
                "The input value of dt was 0.\nA time step will be automatically assigned."
            )
            dt = 0.8 * self.dt_max
        if dt > self.dt_max * (1.0 + 1e-12):
            raise InputError(
                f"your time step {dt:.5E} exceeds the maximum advised time step "
                f"{self.dt_max:.5E}; reduce dt, or set dt = 0 to have one assigned",
                file=self.scene.runfile or None,
                field="dt",
            )
        self.dt = dt
        rmean = float(self.radius.mean())
        self.fpar[F_DT] = dt
        self.fpar[F_SKIN] = self.skin
        self.fpar[F_REACH] = self.reach
        self._damping_coefficients()
        self.fpar[F_V0] = self.V0
        self.fpar[F_MAXOVERLAP] = 0.5  # overlap guard: half the smaller radius
        self.fpar[F_MAXMOVE] = 0.5  # a move of half the smallest radius in one step is too fast
        self.fpar[F_RMIN] = rmin
        self.fpar[F_RMEAN] = rmean
        self.fpar[F_CHIMAX] = 0.01  # algori=2 near-equilibrium criterion (§8.1.2)
        self.ipar[I_ALGORI] = p.algori
        self.ipar[I_NLOOP1] = p.nloop1 if p.nloop1 > 0 else 3
        self.ipar[I_MAXLOOPS] = 101
        self.ipar[I_DIM] = self.dim
        self.ipar[I_IUPDTM] = max(1, p.iupdtm)

    def _damping_coefficients(self, mean_overlap: float | None = None) -> None:
        """Body damping as fractions of the critical 2·sqrt(m k) (§8.1.20–21);
        rotationally the spring acts at the particle's radius: 2·sqrt(I k r²).
        k is the contact model's normal stiffness, at the assembly's mean
        overlap once it is known (it matters for Hertz contacts)."""
        if mean_overlap:
            k = self.contact.stiffness(self.mparams, overlap=mean_overlap,
                                       rcurv=0.5 * float(self.radius.mean()))  # fmt: skip
        else:
            k = self.contact.stiffness(self.mparams)
        pcrit = self.params.pcrit
        axis = self.inertia[:, 2]
        eta_t = pcrit[0] * 2.0 * np.sqrt(self.mass * k)
        eta_r = pcrit[1] * 2.0 * np.sqrt(axis * k) * self.radius
        self.coef = np.ascontiguousarray(
            damping_coefficients(self.mass, axis, eta_t, eta_r, self.dt)
        )

    def _stage_module(self, kind: str, plugin) -> str:
        """The kernel module a selected plugin fills its stage with, or a
        PluginError naming the plugin when it names none (a plugin written
        before the stages, say) or names one that cannot be imported."""
        module = getattr(plugin, "kernel_module", "")
        key = f"{kind}.{getattr(plugin, 'name', '?')}"
        if not isinstance(module, str) or not module:
            raise PluginError(
                f"plugin '{key}' names no kernel_module: a {kind} plugin gives the import path "
                "of a module with its stage's numba functions (docs/plugin-guide.md §4)"
            )
        try:
            found = importlib.util.find_spec(module) is not None
        except (ImportError, ValueError):
            found = False
        if not found:
            raise PluginError(f"plugin '{key}': its kernel_module '{module}' cannot be imported")
        return module

    def _compose(self) -> None:
        """The scene's kernel: one stage per selected plugin (oval_core.compose)."""
        saved = None
        restart = self.scene.restart
        if restart is not None and restart.get("resume"):
            ipar = restart["arrays"].get("ipar")
            if ipar is not None and len(ipar) > I_THREADS and ipar[I_THREADS] > 0:
                saved = int(ipar[I_THREADS])  # the stopped run's: continue bit for bit
        self.threads = thread_count(self.requested_threads, self.n, saved)
        self.ipar[I_THREADS] = self.threads
        use_threads(self.threads)
        selected = {"shape": self.shape, "contact": self.contact, "boundary": self.boundary,
                    "control": self.control, "body": self.body}  # fmt: skip
        modules = {kind: self._stage_module(kind, plugin)
                   for kind, plugin in selected.items() if plugin is not None}  # fmt: skip
        owners = {}
        for kind, plugin in selected.items():
            if plugin is not None:
                owners.setdefault(modules[kind], f"{kind}.{getattr(plugin, 'name', '?')}")
        rotation = self.shape.rotation
        if ":" in rotation:
            owners.setdefault(rotation.split(":", 1)[0], f"shape.{self.shape.name}")
        plan = KernelPlan(
            shape=modules["shape"],
            contact=modules["contact"],
            boundary=modules["boundary"],
            control=modules["control"],
            rotation=rotation,
            dim=self.dim,
            body=modules.get("body"),
            owners=owners,
            walls=bool(getattr(self.boundary, "walls", False)),
            reach=self.reach > 0.0,
            persistent_history=bool(getattr(self.contact, "persistent_history", False)),
            bond_column=int(getattr(self.contact, "bond_column", None) or 0)
            if getattr(self.contact, "bond_column", None) is not None else -1,
            geometry_history=self.geometry_history,
            geometry_column=self.geometry_column,
            contact_points=self.contact_points,
            threads=self.threads,
            boundary_forces=bool(getattr(self.boundary, "touches_forces", True)),
        )
        self.kernel = compose(plan)
        self.bparams = np.ascontiguousarray(self.boundary.parameters(self), dtype=np.float64)
        self._build_walls()
        self.fparams = (
            np.ascontiguousarray(self.body.parameters(self), dtype=np.float64)
            if self.body is not None
            else np.zeros(1)
        )

    def _build_walls(self) -> None:
        """The boundary's rigid walls (none for periodic sides): the boundary
        places them (it may move the particles into the cell and widen the
        reference cell to the walls), says which directions keep periodic
        images, and the walls get their contact state, with the contact
        model's parameters at the wall friction ``frictw`` (§8.1.17)."""
        import dataclasses

        boundary = self.boundary
        nwall = int(boundary.wall_count(self)) if getattr(boundary, "walls", False) else 0
        wparams = self.mparams.copy()  # unused without walls
        if nwall:
            boundary.place_walls(self)
            self.V0 = self.cell_volume()
            self.fpar[F_V0] = self.V0
            extra = self.scene.plugin_params.get(f"contact.{self.contact.name}", {})
            wall_params = dataclasses.replace(self.params, frict=self.params.frictw)
            wparams = np.ascontiguousarray(self.contact.parameters(wall_params, extra),
                                           dtype=np.float64)  # fmt: skip
        self.periodic = np.ascontiguousarray(boundary.periodic_axes(self), dtype=np.int64)
        width = self.contact.history_size + 1
        self.walls = Walls(
            plane=np.zeros((nwall, 6)), hist=np.zeros((self.n * nwall, width)),
            flag=np.zeros(self.n * nwall, dtype=np.int8), force=np.zeros((nwall, 3)),
            wparams=wparams, work_stress=np.zeros((3, 3)),
        )  # fmt: skip

    def _assign_random_velocities(self) -> None:
        """Random initial velocities of rms ``rmsvel`` (manual §8.1.23–24).

        Angular velocities get about 10 % of rmsvel / mean radius (OVAL's
        ``rotfac = 0.10``); the total momentum and the total angular momentum
        (orbital about the centre of mass plus spins) are made zero; only
        with algori = 1, as the manual says.
        """
        p = self.params
        if p.algori != 1:
            raise InputError(
                f"rmsvel = {p.rmsvel} assigns random velocities, which OVAL allows only "
                "with algori = 1 (manual §8.1.24); set algori = 1 or rmsvel = 0",
                file=self.scene.runfile or None,
                field="rmsvel",
            )
        # the seed is a real number in OVAL; use its bits, so 0.64 and 0.640001 differ
        seed = int(np.frombuffer(np.float64(p.xseed).tobytes(), dtype=np.uint64)[0])
        rng = np.random.default_rng(seed)
        dim, n = self.dim, self.n
        mass = self.mass
        vel = np.zeros((n, 3))
        # unit rms magnitudes before the common scaling below
        vel[:, :dim] = rng.standard_normal((n, dim)) / math.sqrt(dim)
        spin = np.zeros((n, 3))
        if dim == 2:
            spin[:, 2] = rng.standard_normal(n)
        else:
            spin[:] = rng.standard_normal((n, 3)) / math.sqrt(3.0)
        rotfac = 0.10
        spin *= rotfac / float(self.radius.mean())
        vel -= (mass[:, None] * vel).sum(axis=0) / mass.sum()
        # remove the rigid rotation Ω that carries the angular momentum
        r = self.pos - (mass[:, None] * self.pos).sum(axis=0) / mass.sum()
        moment = self.inertia
        if dim == 2:
            total = np.sum(mass * (r[:, 0] * vel[:, 1] - r[:, 1] * vel[:, 0])) + np.sum(
                moment[:, 2] * spin[:, 2]
            )
            inertia = np.sum(mass * (r[:, 0] ** 2 + r[:, 1] ** 2)) + np.sum(moment[:, 2])
            omega = np.array([0.0, 0.0, total / inertia])
        else:
            # each spin's inertia in world axes, R I Rᵀ (aspherical bodies)
            spins = self.world_inertia()
            total = np.sum(mass[:, None] * np.cross(r, vel), axis=0)
            total += np.einsum("njk,nk->j", spins, spin)
            tensor = np.eye(3) * np.sum(mass * np.einsum("ij,ij->i", r, r))
            tensor -= np.einsum("i,ij,ik->jk", mass, r, r)
            tensor += spins.sum(axis=0)
            omega = np.linalg.solve(tensor, total)
        vel -= np.cross(omega, r)
        spin -= omega
        if dim == 2:
            vel[:, 2] = 0.0
            spin[:, :2] = 0.0
        # components a boundary holds (platens, §7.4) start at rest: the kernel
        # would zero them at the first step, and that energy would not be counted
        held = getattr(self.boundary, "held_components", None)
        if held is not None:
            held_vel, held_spin = held(self)
            vel[held_vel] = 0.0
            spin[held_spin] = 0.0
        # one common factor keeps both totals zero (but for what a boundary holds)
        factor = p.rmsvel / math.sqrt(np.mean(np.sum(vel**2, axis=1)))
        self.vel[:] = vel * factor
        self.omega[:] = spin * factor

    # ------------------------------------------------------------- neighbours
    def _rebuild(self, first: bool = False) -> None:
        H = self.cell_matrix()
        n = self.n
        capacity = max(64, n * (4 if self.dim == 2 else 8))
        if not first:
            capacity = max(capacity, int(1.3 * self.n_candidates) + 16)
        start = np.zeros(n + 1, dtype=np.int64)
        while True:
            nb_j = np.zeros(capacity, dtype=np.int64)
            nb_k = np.zeros((capacity, 3), dtype=np.int64)
            count = neighbours.find_pairs(
                self.pos, H, self.bound_r, self.skin, self.dim, start, nb_j, nb_k, self.periodic
            )
            if count <= capacity:
                break
            capacity = int(count * 1.3) + 16
        points = self.contact_points
        if points > 1:
            # each pair once per contact point, in a row (the kernel's point index)
            start, nb_j, nb_k, count = neighbours.repeat_points(start, nb_j, nb_k, count, points)
            capacity = count
        # the model's history columns, the shape's geometry history (if any),
        # then the core's column of the energy each contact has dissipated by sliding
        width = self.contact.history_size + self.geometry_history + 1
        hist = np.zeros((capacity, width))
        cflag = np.zeros(capacity, dtype=np.int8)
        if not first:
            neighbours.transfer_history(
                self.start, self.nb_j, self.nb_k, self.hist, self.cflag,
                start, nb_j, nb_k, hist, cflag, points,
            )  # fmt: skip
        self.start, self.nb_j, self.nb_k, self.hist, self.cflag = start, nb_j, nb_k, hist, cflag
        self.cfn = np.zeros(capacity)
        self.cft = np.zeros((capacity, 3))
        self.cnorm = np.zeros((capacity, 3))
        self.carm = np.zeros((capacity, 3))
        self.n_candidates = int(count)
        self.F_build = self.F.copy()
        self.ipar[I_SINCE_BUILD] = 0
        self.acc[A_DRIFT] = 0.0
        self.nupd += 1

    def kernel_state(self, hist=None, acc=None) -> KernelState:
        """The state the kernel works on (the one place that lists its arrays);
        ``hist``/``acc`` replace the run's own, for an evaluation on copies."""
        particles = Particles(
            self.pos, self.vel, self.omega, self.orient, self.force, self.torque, self.mass,
            self.inertia, self.coef, self.radius, self.params_block, self.body_force,
        )  # fmt: skip
        contacts = Contacts(
            self.start, self.nb_j, self.nb_k, self.hist if hist is None else hist, self.cfn,
            self.cft, self.cnorm, self.carm, self.cflag,
        )  # fmt: skip
        cell = Cell(self.H0, self.F, self.Fdot, self.F_build, self.stress, self.stiff)
        control = Control(self.ctrl_mask, self.ctrl_rate, self.target, self.cparams)
        return KernelState(
            particles, contacts, cell, control, self.mparams, self.bparams, self.fparams,
            self.fpar, self.ipar, self.acc if acc is None else acc, self.walls,
        )  # fmt: skip

    def advance(self, steps: int) -> tuple[int, int]:
        """Run up to ``steps`` deformation steps in the kernel, without outputs
        or neighbour rebuilds; returns the kernel's (status, steps done)."""
        return self.kernel.run_steps(self.kernel_state(), steps, float(self.bound_r.max()))

    def _evaluate(self) -> None:
        status = self.kernel.evaluate(self.kernel_state())
        if status == self.kernel.OVERLAP:
            i, j = self.contact_pairs()
            e = int(self.ipar[I_BAD])
            a, b = self._named_pair(int(i[e]), int(j[e]))
            source, line = self.scene.assembly.where(a)
            where = f" (line {line})" if line is not None else ""
            raise InputError(
                f"particles {a + 1}{where} and {b + 1}{self._other_line(b, a)} overlap by more "
                f"than half the smaller radius ({self.fpar[F_MAXOVERLAP]:g}); the StartFile is "
                "not a valid packing",
                file=source, line=line,
            )
        self._check(status)
        self.pnrgy0 = self.acc[A_POT] / self.V0
        self.knrgy0 = 0.0

    # ------------------------------------------------------ named counters
    @property
    def time(self) -> float:
        """Time since the start of the run (OVAL's ``timer``)."""
        return float(self.acc[A_TIMER])

    @property
    def cycles(self) -> int:
        """Time steps (cycles) done since the start of the run."""
        return int(self.acc[A_CYCLES])

    @property
    def n_contacts(self) -> int:
        """Contacts at the last contact evaluation."""
        return int(self.acc[A_NCONTACT])

    @property
    def mean_overlap(self) -> float:
        """Mean overlap of the contacts at the last contact evaluation."""
        return float(self.acc[A_OVERLAP])

    @property
    def n_boundary_contacts(self) -> int:
        """Contacts with the boundaries (walls, membranes, platens) at the last step."""
        return int(self.acc[A_NBOUNDARY])

    @property
    def body_work(self) -> float:
        """Work done by the body forces since the start of the run."""
        return float(self.acc[A_WORK_BODY])

    @property
    def sliding_dissipation(self) -> float:
        """Energy dissipated by sliding since the start (slidet × V0)."""
        return float(self.acc[A_SLIDE])

    def hold_for(self, steps: int) -> None:
        """Make the present segment's goal a fixed number of deformation steps
        (for driving a run step by step from Python or a test)."""
        self.ipar[I_GOAL_COMP] = -1
        self.ipar[I_GOAL_STEPS] = int(steps)

    @property
    def geometry_history(self) -> int:
        """Columns of per-contact geometry history the shape keeps in ``hist``."""
        return int(getattr(self.shape, "geometry_history", 0) or 0)

    @property
    def contact_points(self) -> int:
        """Contact points per pair the shape declares (entries per pair in the
        candidate list; 1 for the built-in shapes)."""
        return int(getattr(self.shape, "contact_points", 1) or 1)

    def _check_contact_points(self) -> None:
        """Refuse what a multi-point shape cannot be combined with: a contact
        model with a reach (its gap geometry is one point per pair) and a
        geometry history (kept per pair, not per point)."""
        points = getattr(self.shape, "contact_points", 1)
        key = f"shape.{getattr(self.shape, 'name', '?')}"
        if isinstance(points, bool) or not isinstance(points, int) or points < 1:
            raise PluginError(f"{key}: contact_points must be a whole number >= 1, got {points!r}")
        if points == 1:
            return
        if self.reach > 0.0:
            raise PluginError(
                f"{key} has {points} contact points per pair, but contact.{self.contact.name} "
                "acts across a gap (it declares a reach), whose geometry is one point per pair; "
                "choose a contact model without a reach"
            )
        if self.geometry_history > 0:
            raise PluginError(f"{key}: a shape with contact_points > 1 cannot keep a "
                              "geometry_history (it is kept per pair, not per point)")  # fmt: skip

    @property
    def geometry_column(self) -> int:
        """The first of them in ``hist``, after the contact model's (−1: none)."""
        return int(self.contact.history_size) if self.geometry_history > 0 else -1

    # -------------------------------------------------------------- reporting
    def contact_dissipation(self) -> np.ndarray:
        """Energy each candidate entry has dissipated by sliding since its contact formed."""
        return self.hist[: self.n_candidates, -1]

    def contacts(self) -> np.ndarray:
        """Indices (into the candidate list) of the entries now in contact."""
        return np.flatnonzero(self.cflag[: self.n_candidates] != 0)

    def touching_pairs(self, entries: np.ndarray | None = None) -> int:
        """Particle pairs in contact: the entries now in contact (or
        ``entries``), a pair counted once however many of its contact points
        touch (a shape of ``contact_points`` K lists each pair K times in a
        row, so entry e is pair e // K). The coordination number counts
        these: a flat side resting on another is one neighbour, not two."""
        entries = self.contacts() if entries is None else entries
        points = self.contact_points
        if points == 1:
            return int(entries.size)
        return int(np.unique(entries // points).size)

    def contact_pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """(i, j) of each entry of the candidate list."""
        counts = np.diff(self.start)
        i = np.repeat(np.arange(self.n), counts)
        return i, self.nb_j[: self.n_candidates]

    def _summarise_start(self) -> None:
        V = self.cell_volume()
        Vs = self.volume_solid
        in_contact = self.contacts()
        ncontact = in_contact.size
        self.summary_start = {
            "shape_label": getattr(self.shape, "label", self.shape.name),
            "n": self.n,
            "void_ratio": (V - Vs) / Vs,
            "solids_fraction": Vs / V,
            "porosity": 1.0 - Vs / V,
            "volume": V,
            "contacts": int(ncontact),  # contact points (OVAL's ntacts)
            "contact_pairs": self.touching_pairs(in_contact),
            "coordination": 2.0 * self.touching_pairs(in_contact) / self.n,
            # mean overlap over the diameter of the particle of mean size
            # (volume-equivalent): reproduces Table 5 and OVAL's screen output
            "overlap_ratio": float(self.acc[A_OVERLAP]) / self.mean_volume_diameter(),
            "dt": self.dt,
            "dt_max": self.dt_max,
            "mass": self.assigned_mass,
            "warnings": self.warnings,
        }

    def mean_volume_diameter(self) -> float:
        """Diameter of the circle (sphere) whose area (volume) is the mean particle's."""
        mean = self.volume_solid / self.n
        if self.dim == 2:
            return 2.0 * math.sqrt(mean / math.pi)
        return (6.0 * mean / math.pi) ** (1.0 / 3.0)

    def _energy_floor(self) -> float:
        """The least kinetic energy the runaway guard takes for a runaway: every
        particle moving 10⁻⁹ of the smallest radius per time step. Below it,
        what grows is round-off in a gas that carries (next to) no energy;
        a true instability grows past it within a few steps."""
        speed = 1e-9 * float(self.fpar[F_RMIN]) / float(self.dt)
        return 0.5 * float(np.sum(self.mass)) * speed * speed

    def d50(self) -> float:
        """Mass-median diameter (manual §12): half the mass lies in smaller particles."""
        order = np.argsort(self.radius)
        cumulative = np.cumsum(self.shape_data.volume[order])
        k = int(np.searchsorted(cumulative, 0.5 * cumulative[-1]))
        return 2.0 * float(self.radius[order][min(k, self.n - 1)])

    def macro(self, extra: bool = True) -> dict:
        """The macro record of manual §10.3–10.4 for the present state; with
        ``extra`` also the fabric columns of the A-file (§10.1)."""
        acc = self.acc
        now = getattr(self, "snapshot_acc", acc)  # point-in-time values at these positions
        work = getattr(self, "snapshot_work", float(acc[A_WORK]))
        # a boundary's forces may also work on the motion relative to the mean field
        work += float(getattr(self.boundary, "boundary_work", lambda run: 0.0)(self))
        V0 = self.V0
        stress = self.stress.copy()
        defout = self.F - np.eye(3)
        if self.dim == 2:
            stress[2, :] = 0.0
            stress[:, 2] = 0.0
            defout[2, :] = 0.0
            defout[:, 2] = 0.0
        dsteps = acc[A_DSTEPS]
        record = {
            "iout": self.iout,
            "timer": float(acc[A_TIMER]),
            "istep": self.istep,
            "defout": defout,
            "F": self.F.copy(),
            "stress": stress,
            "knrgy": float(now[A_KIN] / V0),
            "pnrgy": float(now[A_POT] / V0),
            "ntacts": int(now[A_NCONTACT]),
            "chi1": float(now[A_CHI1]),
            "chi2": float(now[A_CHI2]),
            "chi3": float(acc[A_CHI3]),
            "chi4": float(acc[A_CHI4]),
            "psi": float(acc[A_PSI]),
            "viscbt": float(acc[A_VISCB] / V0),
            "viscct": float(acc[A_VISCC] / V0),
            "slidet": float(acc[A_SLIDE] / V0),
            "work1t": work / V0,
            "work_body": float(acc[A_WORK_BODY] / V0),  # work of the body forces
            "xloops": float(acc[A_LOOPS] / dsteps) if dsteps > 0 else 1.0,
            "nupd": self.nupd,
            "ipt2": self.n_candidates,
            "sweep": 0.0,
            "nslide": int(now[A_NSLIDE]),
            "step_count": self.step_count,
            "extra": {},
        }
        record["energy_residual"] = self.energy_residual(record)
        # the boundary's own columns (rigid walls: their positions and stresses)
        record["extra"].update(self.boundary.output_columns(self))
        if extra:
            from oval_core.analysis import afile_extra

            # fabric columns always; the particle graph (2D, ~30 ms for 1000
            # particles) when the RunFile asks for it with icirct = 1
            record["extra"].update(afile_extra(self, graph=self.params.icirct == 1))
        return record

    def energy_residual(self, record: dict) -> float:
        """Relative residual of the energy balance since the start of the run:
        work1t + work of the body forces = Δpnrgy + Δknrgy + slidet + viscbt + viscct.

        Relative to the largest flow of energy (the work, the changes of
        stored energy plus the dissipation, or the energy the run started
        with), so a relaxation or a free collision still gets a meaningful
        figure.
        """
        potential = record["pnrgy"] - self.pnrgy0
        kinetic = record["knrgy"] - self.knrgy0
        lost = record["slidet"] + record["viscbt"] + record["viscct"]
        given = record["work1t"] + record.get("work_body", 0.0)
        scale = max(abs(record["work1t"]) + abs(record.get("work_body", 0.0)),
                    abs(potential) + abs(kinetic) + lost, self.pnrgy0 + self.knrgy0,
                    1e-300)  # fmt: skip
        return abs(given - potential - kinetic - lost) / scale

    def _snapshot(self) -> None:
        """Forces, stress and contact state at the present positions, for output.

        The last cycle evaluated the contacts before it moved the particles;
        this evaluates them where the particles are now, on a copy of the
        contact history (so the run itself is not changed), and completes the
        boundary work of the last deformation with the stress after it. The
        record is then one consistent state: F, positions, stress, energies.
        """
        flags = self.cflag.copy()
        acc = self.acc.copy()
        status = self.kernel.evaluate(self.kernel_state(hist=self.hist.copy(), acc=acc))
        self._check(status)
        # contacts that opened at the present positions lose their history, as
        # the next cycle would do
        opened = (flags[: self.n_candidates] != 0) & (self.cflag[: self.n_candidates] == 0)
        if self.reach > 0.0 and getattr(self.contact, "persistent_history", False):
            self.hist[: self.n_candidates, -1][opened] = 0.0
        else:
            # the shape's geometry history is its own: the next cycle keeps it
            columns = np.ones(self.hist.shape[1], dtype=bool)
            if self.geometry_column >= 0:
                columns[self.geometry_column : self.geometry_column + self.geometry_history] = False
            self.hist[: self.n_candidates][np.ix_(opened, columns)] = 0.0
        pending = acc[A_PENDING : A_PENDING + 9].reshape(3, 3)
        self.snapshot_acc = acc
        # with walls the boundary work is the power of the moments' stress (see
        # wall_contacts in the kernel), the stress reported the walls' own
        stress = self.walls.work_stress if self.walls.plane.shape[0] else self.stress
        self.snapshot_work = float(self.acc[A_WORK] + 0.5 * np.sum(stress * pending))
        # the kinetic energy at the same instant: the half-step velocities
        # brought forward by half a step with the forces just evaluated
        vel = self.vel + self.force * (0.5 * self.dt / self.mass[:, None])
        if self.dim == 2:
            spin = self.omega[:, 2] + self.torque[:, 2] * (0.5 * self.dt / self.inertia[:, 2])
            rotational = 0.5 * np.sum(self.inertia[:, 2] * spin**2)
        else:
            spin = self.body_frame(self.omega) + self.body_frame(self.torque) * (
                0.5 * self.dt / self.inertia)  # fmt: skip
            rotational = 0.5 * np.sum(self.inertia * spin**2)
        acc[A_KIN] = 0.5 * np.sum(self.mass * np.sum(vel**2, axis=1)) + rotational

    def world_inertia(self) -> np.ndarray:
        """Each body's inertia tensor in world axes, R I Rᵀ (n, 3, 3), from
        the principal moments ``inertia`` (per unit of what ``inertia``
        holds) and the orientations; diagonal for disks and spheres."""
        if self.dim == 2 or self.shape.rotation in ("planar", "isotropic"):
            tensors = np.zeros((self.n, 3, 3))
            tensors[:, [0, 1, 2], [0, 1, 2]] = self.inertia
            return tensors
        # the columns of Rᵀ: each world axis in body components
        rt = np.stack([self.body_frame(np.tile(axis, (self.n, 1))) for axis in np.eye(3)], axis=2)
        return np.einsum("nkj,nk,nkl->njl", rt, self.inertia, rt)

    def body_frame(self, vectors: np.ndarray) -> np.ndarray:
        """World vectors (n, 3) as the components along each body's principal
        axes, where the moments ``inertia`` hold: Rᵀv with R the orientation
        (body → world), for a shape with its own (aspherical) integrator, so
        ½ Σ I_k ω_k² is ½ ωᵀ R I Rᵀ ω. Disks and spheres (isotropic in the
        plane or in space) get ``vectors`` itself: no cost, the same bits."""
        if self.dim == 2 or self.shape.rotation in ("planar", "isotropic"):
            return vectors
        w, x, y, z = self.orient.T
        rows = np.array([  # the rows of Rᵀ, R = R(q) as in the shape's integrator
            [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y)],
            [2.0 * (x * y - w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + w * x)],
            [2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y)],
        ])  # fmt: skip
        return np.einsum("kjn,nj->nk", rows, vectors)

    def _output(self) -> None:
        self._snapshot()
        from oval_core.formats.restart import capture

        # what an emergency restart file will hold: it starts new runs, but
        # resuming the same path from it would blow up again
        self._good = capture(self, resumable=False)
        record = self.macro()
        self.last_record = record
        self.registry.hook.oval_output(run=self, record=record)
        self.iout += 1
        self.since_output = 0
        self.acc[A_LOOPS] = 0.0
        self.acc[A_DSTEPS] = 0.0

    # ------------------------------------------------------------- segments
    def _start_segment(self, index: int, segment) -> int:
        dim = self.dim
        self.segment_complete = False
        self.since_output = 0
        for c, digit in enumerate(segment.icontr):
            r, s = COMPONENTS[c]
            active = r < dim and s < dim
            self.ctrl_mask[c] = 1 if (digit == "1" and active) else 0
            self.ctrl_rate[c] = segment.defrat[c] if active else 0.0
            self.target[c] = self.stress[r, s]
            self.target[6 + c] = 0.0
        if self.ctrl_mask.any():
            self.control.check_stress_control(self, segment)
            if self.acc[A_NCONTACT] == 0:
                names = [f"sigma_{COMPONENT_NAMES[c]}" for c in range(6) if self.ctrl_mask[c]]
                where = f" (line {segment.line})" if segment.line else ""
                raise SimulationError(
                    f"segment {index}{where} asks to control {', '.join(names)} "
                    "but the assembly has no contacts: a gaseous assembly carries no stress to "
                    "hold (manual §14.8). Compress it under deformation control (icontr digit 0) "
                    "until the particles touch."
                )
        igoal = segment.igoal
        first, second = divmod(igoal, 10)
        if first == 7:
            self.ipar[I_GOAL_COMP] = -1
            steps = int(round(segment.finalv / self.dt))
            if steps < 1:
                raise InputError(
                    f"finalv {segment.finalv} is shorter than one time step ({self.dt:.5E})",
                    file=self.scene.runfile or None,
                    line=segment.line,
                    field="finalv",
                )
            self.ipar[I_GOAL_STEPS] = steps
            self.segment_steps = steps
        else:
            comp = first - 1
            r, s = COMPONENTS[comp]
            if r >= dim or s >= dim:
                raise InputError(
                    f"igoal {igoal} monitors component {COMPONENT_NAMES[comp]}, "
                    f"which a {dim}D assembly does not have",
                    file=self.scene.runfile or None,
                    line=segment.line,
                    field="igoal",
                )
            self.ipar[I_GOAL_COMP] = comp
            self.ipar[I_GOAL_STRESS] = second
            self.fpar[F_GOAL_START] = self.stress[r, s] if second == 1 else self.F[r, s]
            self.fpar[F_FINALV] = segment.finalv
            self._check_goal_direction(segment, comp, second)
            self.segment_steps = None
        self._segment_start_step = self.step_count
        self.ipar[I_KROTAT] = segment.krotat
        self.fpar[F_E0] = (self.pnrgy0 + self.knrgy0) * self.V0 + self._energy_floor()
        self.cparams = np.ascontiguousarray(self.control.parameters(self), dtype=np.float64)
        held = self.ctrl_mask.any() and self.control.needs_stiffness
        self.ipar[I_STIFF] = 1 if held else 0
        return igoal

    def _check_goal_direction(self, segment, comp: int, second: int) -> None:
        """A goal on the quantity the segment drives (a stress held by the
        servo, a deformation given a rate) must lie the way its rate goes:
        one behind it would never be reached."""
        driven = (segment.icontr[comp] == "1") == (second == 1)
        rate = segment.defrat[comp]
        start = float(self.fpar[F_GOAL_START])
        ahead = segment.finalv - start
        if driven and rate != 0.0 and ahead != 0.0 and (ahead > 0.0) != (rate > 0.0):
            what = "sigma" if second == 1 else "F"
            name = COMPONENT_NAMES[comp]
            raise InputError(
                f"igoal {segment.igoal} waits for {what}_{name} to reach finalv = "
                f"{segment.finalv:g}, but it starts at {start:.6g} and rate_{name} = {rate:g} "
                "moves it away: the segment would never end; change the sign of the rate or "
                "finalv", file=self.scene.runfile or None, line=segment.line, field="finalv",
            )  # fmt: skip

    def _check_goal_progress(self, segment) -> None:
        """A goal its rate should reach in N steps that is still unmet after
        10 N + 10 000 steps will not be met (a cohesionless assembly carries
        no tension, a gas no stress): stop, rather than run without end."""
        first, second = divmod(segment.igoal, 10)
        comp = first - 1
        if first == 7 or segment.defrat[comp] == 0.0:
            return
        if (segment.icontr[comp] == "1") != (second == 1):
            return  # the goal watches what the path does not drive: no estimate
        start = float(self.fpar[F_GOAL_START])
        needed = abs(segment.finalv - start) / abs(segment.defrat[comp]) / self.dt
        taken = self.step_count - getattr(self, "_segment_start_step", self.step_count)
        if taken <= 10.0 * needed + 10_000:
            return
        r, s = COMPONENTS[comp]
        what = "sigma" if second == 1 else "F"
        now = float(self.stress[r, s] if second == 1 else self.F[r, s])
        path = self.write_emergency(good=False)
        raise SimulationError(
            f"segment {self.istep} (line {segment.line}) has taken {taken} steps, more than ten "
            f"times the {needed:.0f} its rate needs to take {what}_{COMPONENT_NAMES[comp]} from "
            f"{start:.4g} to finalv = {segment.finalv:g}, and it stands at {now:.4g}: the "
            "assembly cannot follow (a cohesionless assembly carries no tension, a gas no "
            "stress)", restart_file=str(path) if path else None,
        )  # fmt: skip

    def _check(self, status: int) -> None:
        k = self.kernel
        if status in (k.DONE, k.REBUILD, k.GOAL):
            return
        bad = int(self.ipar[I_BAD])
        where = f"at time step {int(self.acc[A_CYCLES])} (segment {self.istep})"
        if status == k.BAD_NUMBER:
            msg = f"a NaN or Inf appeared {where}"
            if bad >= 0:
                msg += f" at particle {bad + 1}"
            msg += "; the time step is probably too large for the stiffness"
        elif status == k.OVERLAP:
            i, j = self.contact_pairs()
            msg = (f"an overlap beyond half a particle radius {where}, between particles "
                   f"{i[bad] + 1} and {j[bad] + 1}; the loading rate or the time step is too "
                   "large, or the contacts too soft")  # fmt: skip
        elif status == k.ENERGY:
            fastest = int(np.argmax(self.mass * np.sum(self.vel**2, axis=1)))
            msg = (f"the kinetic energy grew beyond all the energy the run was given {where} "
                   f"(fastest particle {fastest + 1}); the integration is unstable: the time step "
                   "is too large for the stiffness or the damping")  # fmt: skip
        elif status == k.TOO_FAST:
            msg = (f"a particle moved more than half the smallest radius in one step {where}; "
                   "reduce the time step, rmsvel or the loading rate")  # fmt: skip
        else:
            msg = f"kernel status {status} {where}"
        path = self.write_emergency()
        raise SimulationError(msg, restart_file=str(path) if path else None)

    def write_emergency(self, good: bool = True) -> Path | None:
        """Write a restart C-file: of the last output state when the numbers
        went bad (``good``), else of the present state (an interruption)."""
        from oval_core.formats.restart import write_cfile

        path = self.out_dir / f"C{self.scene.name}.emergency"
        state = self._good if good else None
        if good and state is None:
            return None  # nothing trustworthy to save yet
        try:
            self.out_dir.mkdir(parents=True, exist_ok=True)
            write_cfile(path, self, state)
        except OSError:
            return None
        return path

    def current_assembly(self):
        """The present state as an :class:`~oval_core.scene.Assembly` (for D-files)."""
        from dataclasses import replace

        a = self.scene.assembly
        H = self.cell_matrix()
        rows = self.shape.dfile_rows(self.shape_data, self.pos, self.orient)
        ncol = rows.shape[1]
        npos = self.dim
        nshape = ncol - npos - self.shape.orientation_columns
        pos = np.zeros((self.n, 3))
        pos[:, :npos] = rows[:, nshape : nshape + npos]
        return replace(
            a,
            xcell=H.copy(),
            shape_params=rows[:, :nshape].copy(),
            positions=pos,
            orientations=rows[:, nshape + npos :].copy(),
            shape=self.shape.name,
            source=f"{self.scene.name} at time {self.acc[A_TIMER]:.6g}",
        )

    def write_end_file(self, iend: int) -> Path:
        """The StartFile of iend (§8.1.8): 1 D-file, 2 E-file, 3 C-file."""
        from oval_core.formats.dfile import write_dfile
        from oval_core.formats.restart import write_cfile, write_efile

        name = self.scene.name
        if iend == 1:
            path = self.out_dir / f"D{name}"
            write_dfile(path, self.current_assembly())
        elif iend == 2:
            path = self.out_dir / f"E{name}"
            write_efile(path, self.current_assembly())
        else:
            path = self.out_dir / f"C{name}"
            write_cfile(path, self)
        return path

    # ------------------------------------------------------------------ loop
    def run(self) -> dict:
        """Run every segment; return the summary (also given to oval_run_end).

        A run resumed from a restart file (``oval run --resume``, see
        :func:`oval_core.formats.restart.restore`) starts at the segment and
        step it stopped at and appends to the output files it had written.
        """
        self.out_dir.mkdir(parents=True, exist_ok=True)
        lock = lock_out_dir(self.out_dir)
        hook = self.registry.hook
        started = time.perf_counter()
        stopped = None
        previous = self._catch_signals()
        if self.scene.restart is None:
            # the kinetic energy the run starts with (rmsvel, or velocities a
            # caller set), for the energy balance and the runaway guard
            kinetic = 0.5 * np.sum(self.mass * np.sum(self.vel**2, axis=1))
            kinetic += 0.5 * np.sum(self.inertia * self.body_frame(self.omega) ** 2)
            self.knrgy0 = float(kinetic) / self.V0
        resume = self.resume_point
        self._last_checkpoint = (time.perf_counter(), self.step_count)
        try:
            hook.oval_run_start(run=self)
            if resume is None:
                self._output()
            for index, segment in enumerate(self.scene.segments, start=1):
                if resume is not None and (index < resume[0] or (index == resume[0] and resume[1])):
                    continue  # done before the run stopped
                self.istep = index
                if resume is not None and index == resume[0]:
                    self.segment_complete = False  # continue it where it stopped
                else:
                    self._start_segment(index, segment)
                    hook.oval_segment_start(run=self, segment=segment, index=index)
                self._run_segment(segment)
                self.segment_complete = True
                hook.oval_segment_end(run=self, segment=segment, index=index)
                if segment.idump:
                    from oval_core.formats.restart import write_cfile

                    write_cfile(self.out_dir / f"C{index:03d}-{self.scene.name}", self)
        except KeyboardInterrupt:
            path = self.write_emergency(good=False)
            cause = ("terminated (SIGTERM)" if self._interrupted == "SIGTERM"
                     else "interrupted by the user")  # fmt: skip
            stopped = cause + (f"; restart file {path}" if path else "")
            if path:
                stopped += f" (continue it with: oval run --resume {self.out_dir})"
        except SimulationError as exc:
            stopped = str(exc)
            self._finish_after_error(started, stopped)
            raise
        except OSError as exc:  # a full disk, a quota, a folder made read-only
            stopped = f"could not write {exc.filename or self.out_dir}: {exc.strerror or exc}"
            self._finish_after_error(started, stopped)
            raise SimulationError(stopped) from None
        finally:
            for signum, handler in previous.items():
                signal.signal(signum, handler)
            lock.close()
        return self._finish(started, stopped)

    def _catch_signals(self) -> dict:
        """Ctrl-C (SIGINT) and a batch scheduler's SIGTERM set a flag; the loop
        stops at the end of the kernel batch, never in the middle of a compile
        or of a file being written, and leaves a restart file. A second signal
        stops at once. Returns the handlers to put back."""
        self._interrupted = False
        if threading.current_thread() is not threading.main_thread():
            return {}
        previous = {}
        for signum, name in ((signal.SIGINT, "SIGINT"), (signal.SIGTERM, "SIGTERM")):

            def interrupt(got, frame, name=name):
                if self._interrupted:
                    signal.signal(got, signal.SIG_DFL if got == signal.SIGTERM
                                  else signal.default_int_handler)  # fmt: skip
                    raise KeyboardInterrupt
                self._interrupted = name

            previous[signum] = signal.getsignal(signum)
            signal.signal(signum, interrupt)
        return previous

    def _checkpoint_due(self) -> int | None:
        """Steps the next batch may take before a periodic checkpoint
        (``checkpoint_every``: an int of deformation steps, or a float of
        wall-clock seconds); None when none is asked for. Writes the
        checkpoint ``C<name>.checkpoint`` when one is due."""
        every = self.checkpoint_every
        if not every:
            return None
        at, steps = self._last_checkpoint
        if isinstance(every, int):
            left = steps + every - self.step_count
        else:
            left = 1 if time.perf_counter() - at < every else 0
        if left > 0:
            return left if isinstance(every, int) else None
        from oval_core.formats.restart import write_cfile

        write_cfile(self.out_dir / f"C{self.scene.name}.checkpoint", self)
        self._last_checkpoint = (time.perf_counter(), self.step_count)
        return every if isinstance(every, int) else None

    def _finish_after_error(self, started: float, stopped: str) -> None:
        """End the run's writers after it stopped; a disk that is full stays
        full, so what cannot be written now is not a second error."""
        try:
            self._finish(started, stopped)
        except (OSError, SimulationError):
            pass

    def _finish(self, started: float, stopped) -> dict:
        wall = time.perf_counter() - started
        record = self.macro(extra=False)
        cycles = int(self.acc[A_CYCLES])
        summary = {
            "wall_time": wall,
            "steps": cycles,
            "deformation_steps": self.step_count,
            "particle_steps_per_s": self.n * cycles / wall if wall > 0 else 0.0,
            "chi1": record["chi1"],
            "chi2": record["chi2"],
            "psi": record["psi"],
            "energy_residual": record["energy_residual"],
            "stopped": stopped,
        }
        failed = None
        if stopped is None and self.params.iend:
            try:
                self.write_end_file(self.params.iend)
            except OSError as exc:  # a full disk: the run's other files still end well
                summary["stopped"] = (f"could not write the end file (iend = {self.params.iend}) "
                                      f"in {self.out_dir}: {exc.strerror or exc}")  # fmt: skip
                failed = SimulationError(summary["stopped"])
        self.summary = summary
        self.registry.hook.oval_run_end(run=self, summary=summary)
        if failed is not None:
            raise failed
        return summary

    def _run_segment(self, segment) -> None:
        ipts = max(1, segment.ipts)
        kernel = self.kernel
        use_threads(self.threads)  # another run in this process may have set numba's count
        per_step = bool(self.registry.hook.oval_after_step.get_hookimpls())
        rbound_max = float(self.bound_r.max())
        while True:
            batch = ipts - self.since_output
            due = self._checkpoint_due()
            if due is not None:
                batch = min(batch, due)
            limit = getattr(self.boundary, "batch_limit", lambda run: None)(self)
            if limit is not None:
                batch = min(batch, limit)  # the boundary is updated after limit steps
            if per_step:
                batch = 1
            status, done = kernel.run_steps(self.kernel_state(), batch, rbound_max)
            self.step_count += done
            self.since_output += done
            after = getattr(self.boundary, "after_batch", None)
            if after is not None:
                after(self, done)
            if self._interrupted:
                raise KeyboardInterrupt
            if per_step and done:
                self.registry.hook.oval_after_step(run=self)
            if status == kernel.REBUILD:
                self._rebuild()
                continue
            self._check(status)
            if self.since_output >= ipts:
                self._output()
                self._check_goal_progress(segment)
            if status == kernel.GOAL:
                if self.since_output:
                    self._output()
                return


#: below this many particles a run takes one thread unless told otherwise:
#: the threads' fixed cost per step outweighs their gain (benchmarks/README.md, Threads)
AUTO_THREADS_MIN_PARTICLES = 2000


def available_cores() -> int:
    """The cores this process may run on (its affinity; all cores where unknown)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def parse_threads(value, source: str) -> int:
    """A thread count from ``--threads`` or ``OVAL_THREADS``: a whole number ≥ 1."""
    text = str(value).strip()
    try:
        count = int(text)
    except ValueError:
        count = 0
    if count < 1 or str(count) != text.lstrip("+"):
        raise InputError(f"{source} must be a whole number of threads, 1 or more; got {text!r}")
    return count


def thread_count(requested, n: int, saved: int | None = None) -> int:
    """Threads of the composed kernel: ``requested`` (``--threads``), else
    ``saved`` (the count of the run being resumed), else ``$OVAL_THREADS``,
    else every core this process may use — but one for a scene of fewer than
    :data:`AUTO_THREADS_MIN_PARTICLES` particles. The results depend on the
    count (the order of the force sums), never on how the threads are
    scheduled."""
    if requested is not None:
        return parse_threads(requested, "--threads")
    if saved is not None:
        return saved
    env = os.environ.get("OVAL_THREADS", "").strip()
    if env:
        return parse_threads(env, "OVAL_THREADS")
    return available_cores() if n >= AUTO_THREADS_MIN_PARTICLES else 1


def busy_cores(interval: float = 0.1) -> float | None:
    """How many cores other processes kept busy over ``interval`` seconds
    (this one sleeps meanwhile), from /proc/stat; None where it cannot be read."""
    def sample():
        with open("/proc/stat") as stat:
            fields = [float(v) for v in stat.readline().split()[1:]]
        return sum(fields), fields[3] + (fields[4] if len(fields) > 4 else 0.0)

    try:
        total0, idle0 = sample()
        time.sleep(interval)
        total1, idle1 = sample()
    except (OSError, ValueError, IndexError):
        return None
    if total1 <= total0:
        return None
    return (1.0 - (idle1 - idle0) / (total1 - total0)) * (os.cpu_count() or 1)


#: busy-wait spins of an OpenMP thread between parallel loops before it
#: sleeps (libgomp's GOMP_SPINCOUNT; its default 300k sleeps between steps,
#: "active" means 30 billion): 3M spins are about 0.1 s on this machine
IDLE_SPINS = "3M"


def use_threads(threads: int) -> None:
    """Let numba run the kernel's parallel loops on ``threads`` threads (at
    most the threads numba started; a larger count still gives the same bits,
    its ranges are only shared out over fewer threads)."""
    if threads <= 1:
        return  # a one-thread kernel has no parallel loops: numba's threads stay unstarted
    if "OMP_WAIT_POLICY" not in os.environ and "GOMP_SPINCOUNT" not in os.environ:
        # read by OpenMP when numba starts its threads (below, the first time):
        # how its threads wait between the parallel loops. On free cores
        # spinning ("active") gave 1.7× one thread for 4008 disks, libgomp's
        # default (spin a while, then sleep) 1.3×; but with other jobs on the
        # cores a spinning thread took the core from the working one and a
        # step ran 20× slower than on one thread, where sleeping ("passive")
        # lost little (benchmarks/README.md, Threads). So: spin when the other
        # cores are free as the run starts, sleep when they are not
        busy = busy_cores()
        if busy is not None:
            free = busy + threads <= available_cores() + 0.25
            if free:
                # spin through the gaps between steps, then sleep: "active"
                # spun on for seconds after a run, taking a core from what the
                # process did next (the peer code of oval bench, a notebook)
                os.environ["GOMP_SPINCOUNT"] = IDLE_SPINS
            else:
                os.environ["OMP_WAIT_POLICY"] = "passive"
    import numba

    numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))


class _OutDirLock:
    """An exclusive lock on an output folder, held while a run writes there."""

    def __init__(self, handle) -> None:
        self.handle = handle

    def close(self) -> None:
        if self.handle is not None:
            self.handle.close()  # closing the file releases the lock
            self.handle = None

    def __enter__(self) -> _OutDirLock:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def lock_out_dir(out_dir: Path) -> _OutDirLock:
    """Lock ``out_dir`` for one run (the file ``.oval-lock`` in it), or raise
    InputError naming the process that holds it: two runs writing into one
    folder would interleave their files. The operating system drops the lock
    when the process ends, however it ends (kill -9 included)."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover  (Windows: no advisory locks)
        return _OutDirLock(None)
    path = Path(out_dir) / ".oval-lock"
    try:
        handle = open(path, "a+", encoding="ascii")
    except OSError as exc:
        raise InputError(f"cannot write in the output folder: {exc.strerror}",
                         file=str(out_dir), field="--out") from exc  # fmt: skip
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        handle.seek(0)
        holder = handle.read().strip() or "unknown"
        handle.close()
        raise InputError(
            f"another oval run (process {holder}) is writing into this folder; give each run "
            "its own --out", file=str(out_dir), field="--out",
        ) from None  # fmt: skip
    import os

    handle.seek(0)
    handle.truncate()
    handle.write(f"{os.getpid()}\n")
    handle.flush()
    return _OutDirLock(handle)
