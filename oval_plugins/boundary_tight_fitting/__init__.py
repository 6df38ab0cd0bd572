"""Tight-fitting particle boundaries (manual §7.2, §8.1.4 ``ncownt``,
§8.2.8 ``iflexc`` digits 1–5, §8.1.17 ``frictw``), 2D.

Which sides: ``iflexc`` read as :mod:`boundary.rigid_flat <oval_plugins.boundary_rigid_flat>`
and the examples of §8.2.8 read it — the units digit is the two x1 faces
(left and right, ``iflexc = 1`` … ``5``), the tens digit the two x2 faces
(bottom and top, ``10`` … ``50``); the other pair stays periodic. (The
manual's prose calls the first digit "left and right" and §7.2 writes
``iflexc = 40`` for side boundaries; oval follows the examples, as its
walls do.) Both digits (``11`` … ``55``) make all four sides at once: one
ring of boundary particles around the assembly, each particle on the face
its outward normal points at, with that face's digit as its mode.

When: at the start of the first segment whose ``iflexc`` is not 0, the
periodic cell is broken (never recovered, as in OVAL): the strings of
boundary particles are found from the particle graph's load-bearing
framework (:mod:`.strings` says exactly which particles), every particle is
moved by whole cell edges into the strip between them (a periodic image),
the contacts across the seam are removed and the direction loses its
images. The cell's edge in that direction is then made the membrane's width
— the area enclosed by the strings' branch vectors over one period — so the
stress of the assembly (−(1/V)Σ f⊗l over every contact, the one the servo
holds and the A- and B-files report) is the stress on the boundary: in
equilibrium it equals the strings' forces over their area. (Four sides:
the cell is cut in both directions and scaled alike in both to the ring's
area.) Later segments give 0 (keep the modes) or other digits 1–5 on the
same sides (change them).

Modes (the digit): 1 stress — a membrane on the branch vectors between
consecutive string particles, each particle pushed by half the traction
σ·n ℓ of its two branches; σ's component normal to the strings is the
servo's target when the segment holds it (icontr digit 1; the servo then
keeps the cell's width on the membrane's) and its value at the break
otherwise, the other components stay at their values at the break (no
"hydrofracturing" by the growing axial stress). 2 and 3 displacement —
the string particles' centres follow F exactly (3: they turn with the
cell's spin, ½ of the F12 rate). 4 and 5 — the same normal to the strings;
along them a particle is held while the force needed stays within
``frictw`` times its normal reaction, and slides against that limit beyond.

``ncownt`` (§8.1.4): every ``ncownt`` deformation steps the strings are
found again in the present topology (0: never). The boundary's work on the
motion relative to the mean field (the membrane, the holding and friction
forces) is counted in work1t, so the energy balance closes as with periodic
sides. A C-file restart or ``--resume`` continues a broken cell bit for
bit (``restart_arrays``: the kernel's bparams).
"""

from __future__ import annotations

import math

import numpy as np

from oval_core.api import BoundaryPlugin, InputError, hookimpl

from .kernels import (
    B_ACTIVE,
    B_AXIS,
    B_FORCE,
    B_FRICTW,
    B_HEADER,
    B_LASTF,
    B_MODE,
    B_MODE2,
    B_NHIGH,
    B_NLOW,
    B_NSLIDE,
    B_RATE,
    B_SIGMA,
    B_WORK,
    P_DT,
    P_FORCE,
    P_MODE,
    P_NORMAL,
    P_PARTICLE,
    P_POS,
    P_SHIFT,
    P_SIGN,
    P_SIZE,
    P_VEL,
)
from .strings import (
    Strings,
    cut_ring,
    cut_strings,
    find_ring,
    find_strings,
    membrane_area,
    ring_area,
    ring_normals,
)

KEY = "boundary.tight_fitting"
SIDES = {0: "x1 faces (left and right)", 1: "x2 faces (bottom and top)", 2: "four sides"}


def sides_of(iflexc: int) -> tuple[int, int, int] | None:
    """(broken direction, mode of the x1 faces, mode of the x2 faces) of an
    ``iflexc``: the units digit the x1 faces, the tens digit the x2 faces;
    the direction 0 (x1 faces), 1 (x2 faces) or 2 (both: four sides); None
    for 0."""
    tens, units = divmod(int(iflexc), 10)
    if not (tens or units):
        return None
    return (2 if tens and units else 0 if units else 1), units, tens


class TightFitting(BoundaryPlugin):
    name = "tight_fitting"
    kernel_module = "oval_plugins.boundary_tight_fitting.kernels"

    @staticmethod
    def _where(scene):
        return scene.runfile or scene.startfile or None

    # ------------------------------------------------------------ the scene
    def check(self, run) -> None:
        scene = run.scene
        where = self._where(scene)
        if run.dim != 2:
            raise InputError("tight-fitting boundaries (iflexc digits 1-5) are 2D only "
                             "(manual §7.2)", file=where, field="iflexc")  # fmt: skip
        if scene.params.nplatn:
            raise InputError(
                f"nplatn = {scene.params.nplatn} asks for external-particle boundaries, which "
                "tight-fitting boundaries do not combine with; set nplatn = 0",
                file=where, field="nplatn",
            )  # fmt: skip
        saved = self._saved(run)
        axis = int(saved[B_AXIS]) if saved is not None else None
        for segment in scene.segments:
            sides = sides_of(segment.iflexc)
            if sides is None:
                continue
            tens, units = divmod(segment.iflexc, 10)
            if 9 in (tens, units):
                raise InputError(
                    f"iflexc = {segment.iflexc}: boundary.tight_fitting makes tight-fitting "
                    "boundaries (digits 1-5) on the x1 faces, the x2 faces or all four sides; "
                    "rigid walls beside them are not built",
                    file=where, line=segment.line, field="iflexc",
                )  # fmt: skip
            if max(sides[1:]) > 5:
                raise InputError(f"iflexc = {segment.iflexc}: a tight-fitting digit is 1-5 "
                                 "(manual §8.2.8)", file=where, line=segment.line,
                                 field="iflexc")  # fmt: skip
            if axis is not None and sides[0] != axis:
                made = "the C-file's run" if saved is not None else "an earlier segment"
                raise InputError(
                    f"iflexc = {segment.iflexc} asks for tight-fitting boundaries on the "
                    f"{SIDES[sides[0]]}, but {made} made them on the {SIDES[axis]}; "
                    "the periodic cell is broken once (a later segment gives 0 or a digit on "
                    "the same sides)", file=where, line=segment.line, field="iflexc",
                )  # fmt: skip
            axis = sides[0]
        if axis is None:
            raise InputError(
                f"{KEY} needs a segment that makes the boundary: iflexc = 1-5 (x1 faces) or "
                "10-50 (x2 faces) on the segment at whose start the cell is broken",
                file=where, line=scene.segments[0].line if scene.segments else None,
                field="iflexc",
            )  # fmt: skip
        if int(scene.params.ncownt) < 0:
            raise InputError(f"ncownt = {scene.params.ncownt}: expected the steps between "
                             "updates of the boundary, 0 (never) or more", file=where,
                             field="ncownt")  # fmt: skip

    def parameters(self, run) -> np.ndarray:
        """Periodic until the break (see :mod:`.kernels` for the layout); a
        restart's C-file gives the broken state back (:meth:`restore_arrays`)."""
        return np.zeros(B_HEADER)

    @staticmethod
    def _saved(run) -> np.ndarray | None:
        """The bparams of a broken cell that a restart's C-file holds, or None."""
        restart = run.scene.restart
        saved = (restart or {}).get("boundary_arrays", {}).get("bparams")
        return saved if saved is not None and saved[B_ACTIVE] else None

    def periodic_axes(self, run) -> np.ndarray:
        periodic = np.ones(3, dtype=np.int64)
        saved = self._saved(run)
        if saved is not None:
            periodic[int(saved[B_AXIS])] = 0  # the C-file's cell was broken
        return periodic

    # ------------------------------------------------------------ restarts
    def restart_arrays(self, run) -> dict:
        """Once the cell is broken: ``bparams`` (the strings, the mode, the
        membrane's stress, the booked work and the kernel's per-particle
        memory) and ``since`` (steps since the strings were found); nothing
        before, so a periodic C-file restarts any periodic run."""
        if not run.bparams[B_ACTIVE]:
            return {}
        return {"bparams": run.bparams.copy(),
                "since": np.array([float(getattr(run, "tight_since", 0))])}  # fmt: skip

    def restore_arrays(self, run, arrays: dict) -> None:
        saved = arrays.get("bparams")
        if saved is None or not saved[B_ACTIVE]:
            return
        run.bparams = np.ascontiguousarray(saved, dtype=np.float64).copy()
        run.periodic[int(saved[B_AXIS])] = 0
        run.tight_since = int(arrays.get("since", np.zeros(1))[0])
        run.tight_strings = self._strings_of(run.bparams)

    @staticmethod
    def _strings_of(bparams) -> Strings:
        """The strings a bparams holds (for outputs after a restart)."""
        blocks = bparams[B_HEADER:].reshape(-1, P_SIZE)
        nlow = int(bparams[B_NLOW])
        particles = blocks[:, P_PARTICLE].astype(np.int64)
        shifts = blocks[:, P_SHIFT].astype(np.int64)
        return Strings(axis=int(bparams[B_AXIS]), low=particles[:nlow], low_shift=shifts[:nlow],
                       high=particles[nlow:], high_shift=shifts[nlow:],
                       wrap=np.zeros(0, dtype=np.int64), offset=0.0, outside=0, cut=0)  # fmt: skip

    # ------------------------------------------------------------ the break
    @hookimpl
    def oval_segment_start(self, run, segment, index: int) -> None:
        sides = sides_of(segment.iflexc)
        broken = bool(run.bparams[B_ACTIVE])
        if sides is None and not broken:
            return
        if not broken:
            self.break_cell(run, sides[0], segment)
        if sides is not None:
            run.bparams[B_MODE], run.bparams[B_MODE2] = sides[1], sides[2]
            self._set_modes(run.bparams)
        self._hold_normal_stress(run)

    @staticmethod
    def _set_modes(bparams) -> None:
        """Each string particle's mode: its side's digit."""
        blocks = bparams[B_HEADER:].reshape(-1, P_SIZE)
        digits = np.array([bparams[B_MODE], bparams[B_MODE2]])
        blocks[:, P_MODE] = digits[blocks[:, P_NORMAL].astype(np.int64)]

    def _hold_normal_stress(self, run) -> None:
        """The membrane's components normal to its sides: the servo's targets
        (and rates) when this segment holds them, else they keep their value."""
        axis = int(run.bparams[B_AXIS])
        for d in (0, 1) if axis == 2 else (axis,):
            component = d  # 11 or 22 in the order of icontr
            if run.ctrl_mask[component]:
                run.bparams[B_SIGMA + d] = run.target[component]
                run.bparams[B_RATE + d] = run.ctrl_rate[component]
            else:
                run.bparams[B_RATE + d] = 0.0
        run.bparams[B_LASTF : B_LASTF + 3] = (run.F[0, 0], run.F[0, 1], run.F[1, 1])

    def _fractional(self, run) -> np.ndarray:
        return (run.pos @ np.linalg.inv(run.cell_matrix()).T)[:, :2]

    def _edges(self, run, framework: bool):
        """The contacts (i, j, shift (m, 2), branch (m, 2)): of the
        load-bearing framework of the periodic cell, or all of them."""
        from oval_core.api import contact_table, particle_graph

        table = contact_table(run)
        rows = np.arange(table["i"].size)
        if framework:
            graph = particle_graph(table, run.n, cell=run.cell_matrix())
            rows = graph.rows
        return (table["i"][rows], table["j"][rows], table["shift"][rows, :2],
                table["branch"][rows, :2])  # fmt: skip

    def break_cell(self, run, axis: int, segment) -> None:
        """Break the periodic cell in ``axis`` (see the module)."""
        creation = run.stress.copy()  # the stress when the boundary is made
        stored = self._stored_energy(run)
        a, b, shift, branch = self._edges(run, framework=True)
        if axis == 2:
            strings = find_ring(self._fractional(run), a, b, shift, branch)
        else:
            strings = find_strings(self._fractional(run), a, b, shift, branch, axis)
        if strings is None:
            raise InputError(
                f"iflexc = {segment.iflexc}: the assembly has no load-bearing framework with a "
                f"closed string of contacting particles on the {SIDES[axis]}; "
                "tight-fitting boundaries need a dense assembly in equilibrium (manual "
                "§8.2.8: equilibrate it in a periodic segment first)",
                file=self._where(run.scene), line=segment.line, field="iflexc",
            )  # fmt: skip
        if axis == 2:
            self._cut_ring(run, strings)
        else:
            self._cut_strip(run, strings, axis)
        run._rebuild()  # the seam's contacts are gone: no images across it
        bparams = self._bparams(run, strings)
        bparams[B_ACTIVE] = 1.0
        bparams[B_AXIS] = axis
        bparams[B_FRICTW] = run.params.frictw
        # the membrane's stress: the stress at the break
        bparams[B_SIGMA : B_SIGMA + 3] = (creation[0, 0], creation[1, 1], creation[0, 1])
        run.bparams = bparams
        run.tight_strings = strings
        run.tight_since = 0
        # the contacts across the seam take their stored energy with them: the
        # boundary's work, so that the energy balance holds across the break
        run.bparams[B_WORK] = self._stored_energy(run) - stored
        found = (f"a ring of {strings.low.size} particles" if axis == 2 else
                 f"strings of {strings.low.size} and {strings.high.size} particles")  # fmt: skip
        run.warnings.append(
            f"Tight-fitting boundaries on the {SIDES[axis]} (segment {run.istep}): {found}, "
            f"{strings.cut} contacts across the seam removed, {strings.outside} particles "
            f"left outside the {'ring' if axis == 2 else 'strings'}"
            + (" (not confined by it)" if strings.outside else "")
        )

    @staticmethod
    def _cut_strip(run, strings, axis) -> None:
        """Every particle into the strip (a periodic image), the low string
        to the cell's face through the origin (a uniform translation changes
        no branch), the cell's edge to the membrane's width."""
        H = run.cell_matrix()
        edge = H[:, axis].copy()
        run.pos -= strings.wrap[:, None] * edge[None, :]
        i_all, j_all = run.contact_pairs()
        m = run.n_candidates
        run.nb_k[:m, axis] += strings.wrap[j_all[:m]] - strings.wrap[i_all]
        s = (run.pos @ np.linalg.inv(H).T)[:, :2]
        run.pos -= float(np.mean(s[strings.low, axis])) * edge[None, :]
        area = membrane_area(run.pos, strings.low, strings.low_shift, strings.high,
                             strings.high_shift, H[:2, 1 - axis])  # fmt: skip
        run.H0[:, axis] *= area / run.cell_volume()
        run.periodic[axis] = 0

    @staticmethod
    def _cut_ring(run, ring) -> None:
        """Every particle into the cell between the seams (a periodic image),
        the cell scaled alike in both directions to the ring's area, and the
        ring's centre to the cell's (a uniform translation)."""
        H = run.cell_matrix()
        run.pos[:, :2] -= ring.wrap @ H[:2, :2].T
        i_all, j_all = run.contact_pairs()
        m = run.n_candidates
        run.nb_k[:m, :2] += ring.wrap[j_all[:m]] - ring.wrap[i_all]
        scale = math.sqrt(ring_area(run.pos, ring.low) / run.cell_volume())
        run.H0[:, :2] *= scale
        H = run.cell_matrix()
        centre = run.pos[ring.low, :2].mean(axis=0)
        run.pos[:, :2] += 0.5 * (H[:2, 0] + H[:2, 1]) - centre
        run.periodic[:2] = 0

    @staticmethod
    def _stored_energy(run) -> float:
        """The contacts' stored energy at the present positions (an output
        snapshot's evaluation, on copies of the contact history)."""
        run._snapshot()
        return float(run.macro(extra=False)["pnrgy"]) * run.V0

    @staticmethod
    def _bparams(run, strings, old=None) -> np.ndarray:
        """A bparams with these strings (the header copied from ``old``)."""
        particles = np.concatenate([strings.low, strings.high])
        shifts = np.concatenate([strings.low_shift, strings.high_shift])
        bparams = np.zeros(B_HEADER + P_SIZE * particles.size)
        if old is not None:
            bparams[:B_HEADER] = old[:B_HEADER]
        bparams[B_NLOW] = strings.low.size
        bparams[B_NHIGH] = strings.high.size
        blocks = bparams[B_HEADER:].reshape(-1, P_SIZE)
        blocks[:, P_PARTICLE] = particles
        blocks[:, P_SHIFT] = shifts
        blocks[:, P_POS] = np.nan  # nothing to book before the first call
        nlow = strings.low.size
        if strings.axis < 2:
            # a string's outward normal: towards decreasing s_axis for the low one
            low_sign = 1.0 if strings.axis == 0 else -1.0
            blocks[:nlow, P_SIGN], blocks[nlow:, P_SIGN] = low_sign, -low_sign
            blocks[:, P_NORMAL] = strings.axis
        else:
            # a ring runs counter-clockwise: outward is the branch turned by −90°
            blocks[:, P_SIGN] = -1.0
            outward = ring_normals(run.pos, strings.low)
            blocks[:, P_NORMAL] = np.abs(outward[:, 1]) > np.abs(outward[:, 0])
        TightFitting._set_modes(bparams)
        return bparams

    # ------------------------------------------------------------ ncownt
    def batch_limit(self, run) -> int | None:
        """Steps until the strings are found again (``ncownt``), or None."""
        ncownt = int(run.params.ncownt)
        if not ncownt or not run.bparams[B_ACTIVE]:
            return None
        return max(1, ncownt - getattr(run, "tight_since", 0))

    def after_batch(self, run, steps: int) -> None:
        ncownt = int(run.params.ncownt)
        if not ncownt or not run.bparams[B_ACTIVE]:
            return
        run.tight_since = getattr(run, "tight_since", 0) + steps
        if run.tight_since >= ncownt:
            run.tight_since = 0
            self.refind(run)

    def refind(self, run) -> None:
        """Find the strings again in the present topology (§8.1.4)."""
        axis = int(run.bparams[B_AXIS])
        a, b, shift, branch = self._edges(run, framework=False)
        s = self._fractional(run)
        if axis == 2:
            strings = cut_ring(s, a, b, shift, branch, cut=False)
        else:
            strings = cut_strings(s, a, b, shift, branch, axis, 0.0, cut=False)
        if strings is None:
            return  # keep the strings the run has
        old = run.bparams
        blocks = old[B_HEADER:].reshape(-1, P_SIZE)
        # the last step's work of the old strings' forces, as the kernel would book it
        moved = ~np.isnan(blocks[:, P_POS])
        index = blocks[:, P_PARTICLE].astype(np.int64)
        velocity = run.vel[index, :2]
        booked = (
            0.5
            * blocks[:, P_DT]
            * np.sum(
                blocks[:, P_FORCE : P_FORCE + 2] * (blocks[:, P_VEL : P_VEL + 2] + velocity), axis=1
            )
        )
        moved &= np.any(run.pos[index, :2] != blocks[:, P_POS : P_POS + 2], axis=1)
        bparams = self._bparams(run, strings, old)
        bparams[B_WORK] += float(np.sum(booked[moved]))
        run.bparams = bparams
        run.tight_strings = strings

    # ------------------------------------------------------------ outputs
    def boundary_particles(self, run) -> np.ndarray:
        """(n,) bool: True for the string particles (none before the break)."""
        flags = np.zeros(run.n, dtype=bool)
        if run.bparams[B_ACTIVE]:
            blocks = run.bparams[B_HEADER:].reshape(-1, P_SIZE)
            flags[blocks[:, P_PARTICLE].astype(np.int64)] = True
        return flags

    def membrane_segments(self, run) -> tuple[np.ndarray, np.ndarray]:
        """The membrane (manual §7.2: the branch vectors between consecutive
        string particles that the boundary stress acts on): ``start`` (m, 3),
        the centre of a string particle, and ``branch`` (m, 3), to the next
        one's centre (its image along the strings), for each branch with a
        mode-1 particle at an end; none before the break or without mode 1."""
        bparams = run.bparams
        none = np.zeros((0, 3)), np.zeros((0, 3))
        if not bparams[B_ACTIVE]:
            return none
        blocks = bparams[B_HEADER:].reshape(-1, P_SIZE)
        axis = int(bparams[B_AXIS])
        H = run.cell_matrix()
        period = H[:, 1 - axis] if axis < 2 else np.zeros(3)  # along the strings; a ring: none
        nlow = int(bparams[B_NLOW])
        starts, branches = [], []
        for first, count in ((0, nlow), (nlow, int(bparams[B_NHIGH]))):
            for s in range(count):
                block, nxt = blocks[first + s], blocks[first + (s + 1) % count]
                if block[P_MODE] != 1 and nxt[P_MODE] != 1:
                    continue
                i, j = int(block[P_PARTICLE]), int(nxt[P_PARTICLE])
                starts.append(run.pos[i])
                branches.append(run.pos[j] - run.pos[i] + block[P_SHIFT] * period)
        if not starts:
            return none
        return np.array(starts, dtype=np.float64), np.array(branches, dtype=np.float64)

    def boundary_snapshot(self, run) -> dict:
        """The G-file's and archive's ``boundary/membrane_start`` and
        ``membrane_branch`` (:meth:`membrane_segments`)."""
        start, branch = self.membrane_segments(run)
        return {"membrane_start": start, "membrane_branch": branch}

    def boundary_work(self, run) -> float:
        """The work of the boundary's forces on the motion relative to the
        mean field since the break (the part V σ:L does not hold)."""
        return float(run.bparams[B_WORK])

    def _scene_axis(self, run) -> int:
        """The direction the scene breaks (2: both), from its path or its C-file."""
        saved = self._saved(run)
        if saved is not None:
            return int(saved[B_AXIS])
        for segment in run.scene.segments:
            sides = sides_of(segment.iflexc)
            if sides is not None:
                return sides[0]
        return 0

    def output_columns(self, run) -> dict:
        """Once the cell is broken: ``tight_area``, the membrane's area (the
        strings' branch vectors over one period, or the ring's polygon); per
        string of one pair of sides (``low``: left or bottom, ``high``: right
        or top) ``tight_<side>_n`` its particles, ``tight_<side>_pos`` their
        mean coordinate across the strings and ``tight_<side>_stress`` the
        boundary's net force on it normal to the strings over the cell face's
        area (compression negative, as OVAL's stresses); with four sides
        ``tight_n`` the ring's particles and ``tight_x1lo_stress`` …
        ``tight_x2hi_stress`` the same per face over the span of its
        particles' centres along it (a ring particle belongs to the pair of
        faces its outward normal pointed at when the ring was found, and to
        the one of the two on its side of the ring's centre); ``tight_nslide`` string
        particles sliding (modes 4, 5). All 0 before the break (the A-file
        has the same columns throughout)."""
        bparams = run.bparams
        ring = self._scene_axis(run) == 2
        if ring:
            names = ("tight_area", "tight_n", "tight_x1lo_stress", "tight_x1hi_stress",
                     "tight_x2lo_stress", "tight_x2hi_stress", "tight_nslide")  # fmt: skip
        else:
            names = ("tight_area", "tight_low_n", "tight_low_pos", "tight_low_stress",
                     "tight_high_n", "tight_high_pos", "tight_high_stress",
                     "tight_nslide")  # fmt: skip
        if not bparams[B_ACTIVE] or getattr(run, "tight_strings", None) is None:
            return dict.fromkeys(names, 0.0)  # periodic still: the columns are 0
        strings = run.tight_strings
        H = run.cell_matrix()
        inverse = np.linalg.inv(H)
        volume = run.cell_volume()
        if ring:
            columns = {"tight_area": ring_area(run.pos, strings.low),
                       "tight_n": int(strings.low.size)}  # fmt: skip
            blocks = bparams[B_HEADER:].reshape(-1, P_SIZE)
            xy = run.pos[strings.low, :2]
            centre = xy.mean(axis=0)
            for d in (0, 1):
                normal = inverse[d, :2] / np.linalg.norm(inverse[d, :2])
                tangent = H[:2, 1 - d] / np.linalg.norm(H[:2, 1 - d])
                on_face = blocks[:, P_NORMAL] == d
                for name, side in (("lo", -1.0), ("hi", 1.0)):
                    # which of the two faces: the side of the ring's centre it is on
                    mine = on_face & (np.sign((xy - centre) @ normal) == side)
                    force = float(np.sum(blocks[mine, P_FORCE : P_FORCE + 2] @ normal))
                    # the face's length: the span of its particles' centres along it
                    along = xy[mine] @ tangent
                    length = float(np.ptp(along)) if along.size > 1 else 0.0
                    value = side * force / length if length > 0.0 else 0.0
                    columns[f"tight_x{d + 1}{name}_stress"] = value
            columns["tight_nslide"] = int(bparams[B_NSLIDE])
            return columns
        axis = int(bparams[B_AXIS])
        normal = inverse[axis, :2] / np.linalg.norm(inverse[axis, :2])
        area = volume * np.linalg.norm(inverse[axis, :2])
        columns = {"tight_area": membrane_area(run.pos, strings.low, strings.low_shift,
                                               strings.high, strings.high_shift,
                                               H[:2, 1 - axis])}  # fmt: skip
        for side, name, particles in ((0, "low", strings.low), (1, "high", strings.high)):
            force = bparams[B_FORCE + 2 * side : B_FORCE + 2 * side + 2] @ normal
            columns[f"tight_{name}_n"] = int(particles.size)
            columns[f"tight_{name}_pos"] = float(np.mean(run.pos[particles, axis]))
            columns[f"tight_{name}_stress"] = float((-force if side == 0 else force) / area)
        columns["tight_nslide"] = int(bparams[B_NSLIDE])
        return columns


plugin = TightFitting()

__all__ = ["plugin", "TightFitting", "sides_of"]
