"""Studies behind ``oval bench accuracy`` and ``oval bench stability``.

Stability: a matrix of stiff and extreme cases (:data:`STABILITY_CASES`),
each expected either to run stably (finite state, bounded overlaps, no
energy from nowhere) or to be refused with a message that names the cause.
``tests/stability`` runs the same definitions, so the table that
``oval bench stability`` prints and the tests cannot drift apart.

Accuracy: a work-precision study of one scene: every combination of time
step (fractions of the advised maximum), loading rate (multiples of the
scene's) and algori, each run's error against the analytic solution (the
built-in two-particle impact scenes) or against a reference run (the
slowest rate ÷ 10, the smallest step ÷ 2) on the stress–strain curve, with
its wall time, energy-balance residual and chi1; written as a CSV file and
an SVG diagram (error against wall time, log–log).
"""

from __future__ import annotations

import copy
import csv
import math
import re
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from oval_core.api import (
    Assembly,
    InputError,
    RunParameters,
    Scene,
    Segment,
    SimulationError,
    hookimpl,
)

# ====================================================================== assemblies


def _assembly(kshape, dim, params, positions, cell, orientations=None, beta=None) -> Assembly:
    params = np.asarray(params, dtype=np.float64)
    if params.ndim == 1:
        params = params.reshape(-1, 1)
    n = params.shape[0]
    pos = np.zeros((n, 3))
    pos[:, :dim] = np.asarray(positions, dtype=np.float64)[:, :dim]
    xcell = np.eye(3)
    cell = np.asarray(cell, dtype=np.float64)
    xcell[: cell.shape[0], : cell.shape[1]] = cell
    orient = np.zeros((n, 0)) if orientations is None else np.asarray(orientations, float)
    return Assembly(kshape=kshape, dim=dim, xcell=xcell, shape_params=params, positions=pos,
                    orientations=orient.reshape(n, -1), beta=beta,
                    source="<study>")  # fmt: skip


def disk_lattice(n: int = 8, overlap: float = 0.004, jitter: float = 0.2, seed: int = 1,
                 radius: float = 0.5) -> Assembly:  # fmt: skip
    """n×n disks on a square lattice, neighbours overlapping by ``overlap``
    (a fraction of the diameter) ± ``jitter``·overlap from random offsets."""
    rng = np.random.default_rng(seed)
    spacing = 2 * radius * (1.0 - overlap)
    grid = np.array([[(a + 0.5) * spacing, (b + 0.5) * spacing] for a in range(n)
                     for b in range(n)])  # fmt: skip
    grid += rng.uniform(-1, 1, grid.shape) * 0.5 * jitter * overlap * 2 * radius
    return _assembly(1, 2, [radius] * (n * n), grid, np.eye(2) * n * spacing)


def sphere_lattice(n: int = 3, overlap: float = 0.004, jitter: float = 0.2, seed: int = 1,
                   radius: float = 0.5) -> Assembly:  # fmt: skip
    """n×n×n spheres on a cubic lattice (as :func:`disk_lattice`)."""
    rng = np.random.default_rng(seed)
    spacing = 2 * radius * (1.0 - overlap)
    grid = np.array([[(a + 0.5) * spacing, (b + 0.5) * spacing, (c + 0.5) * spacing]
                     for a in range(n) for b in range(n) for c in range(n)])  # fmt: skip
    grid += rng.uniform(-1, 1, grid.shape) * 0.5 * jitter * overlap * 2 * radius
    return _assembly(4, 3, [radius] * n**3, grid, np.eye(3) * n * spacing)


def size_ratio_assembly(ratio: float = 10.0, overlap: float = 0.004) -> Assembly:
    """Four big disks (r = 1) in a 6×6 cell, the rest filled by small ones
    (r = 1/ratio) on a square lattice; small–small neighbours overlap by
    ``overlap`` of their diameter, big–small pairs by at most 1 % of the small radius."""
    big = 1.0
    small = big / ratio
    spacing = 2 * small * (1.0 - overlap)
    count = int(round(6.0 / spacing))
    side = count * spacing
    centres = np.array([[0.25, 0.25], [0.75, 0.25], [0.25, 0.75], [0.75, 0.75]]) * side
    radii = [big] * 4
    positions = list(centres)
    for a in range(count):
        for b in range(count):
            p = np.array([(a + 0.5) * spacing, (b + 0.5) * spacing])
            if np.min(np.linalg.norm(centres - p, axis=1)) >= big + small - 0.01 * small:
                radii.append(small)
                positions.append(p)
    return _assembly(1, 2, radii, positions, np.eye(2) * side)


def gas(n: int = 7, spacing: float = 3.0, radius: float = 0.5, seed: int = 2) -> Assembly:
    """n×n disks far apart (area fraction π r²/spacing² ≈ 9 %), slightly shuffled."""
    rng = np.random.default_rng(seed)
    grid = np.array([[(a + 0.5) * spacing, (b + 0.5) * spacing] for a in range(n)
                     for b in range(n)])  # fmt: skip
    grid += rng.uniform(-0.3, 0.3, grid.shape)
    return _assembly(1, 2, [radius] * (n * n), grid, np.eye(2) * n * spacing)


def elongated_lattice(kshape: int, ratio: float, nx: int, ny: int, beta: float | None = None,
                      overlap: float = 0.005, tilt: float = 1.0,
                      half_width: float = 0.5) -> Assembly:  # fmt: skip
    """Aligned ovals (kshape 2) or ellipses (kshape 3) on a rectangular lattice.

    D-file columns (manual §9.2.2–3): half-width (ellipse: major radius),
    height/width ratio, x1, x2, θ in degrees. Both shapes reach ±half-width
    along their width axis and ±ratio·half-width across it, so neighbours
    overlap by ``overlap`` of their extent; θ alternates ±``tilt`` degrees.
    """
    sx = 2 * half_width * (1.0 - overlap)
    sy = 2 * half_width * ratio * (1.0 - overlap)
    positions, theta = [], []
    for a in range(nx):
        for b in range(ny):
            positions.append([(a + 0.5) * sx, (b + 0.5) * sy])
            theta.append(tilt if (a + b) % 2 == 0 else -tilt)
    n = nx * ny
    params = np.column_stack([np.full(n, half_width), np.full(n, ratio)])
    return _assembly(kshape, 2, params, positions, np.diag([nx * sx, ny * sy]),
                     orientations=np.array(theta).reshape(n, 1), beta=beta)  # fmt: skip


def oval_ratio_bounds(beta_degrees: float) -> tuple[float, float]:
    """The open interval of height/width ratios of eq. (2), manual §9.1.4, as
    the oval shape plugin states it; (nan, nan) where it is not installed
    (the cases that use it then report themselves skipped)."""
    from oval_core.api import PluginError, Registry

    try:
        oval = Registry().load("shape", "oval")
    except PluginError:
        return math.nan, math.nan
    return oval.ratio_bounds(beta_degrees)


# ============================================================ running a scene


def present_energy(run, record: dict) -> float:
    """Kinetic + stored energy at the present positions (per initial volume).

    The state holds the positions x(n+1) and the mid-step velocities
    v(n+½); the record's stored energy is taken at x(n+1) and its kinetic
    energy at the step's mid-point t(n), which differ by O(dt) while
    contacts work. Here the velocities are brought to t(n+1) with half a
    kick of the forces at x(n+1) (which the output's evaluation left in
    ``run.force``/``run.torque``), so both terms belong to one instant.
    """
    vel = run.vel + 0.5 * run.dt * run.force / run.mass[:, None]
    kinetic = 0.5 * np.sum(run.mass * np.sum(vel[:, : run.dim] ** 2, axis=1))
    if run.dim == 2:
        omega = run.omega[:, 2] + 0.5 * run.dt * run.torque[:, 2] / run.inertia[:, 2]
        kinetic += 0.5 * np.sum(run.inertia[:, 2] * omega**2)
    else:
        # along each body's principal axes, where the moments hold (ovoids)
        omega = run.body_frame(run.omega) + 0.5 * run.dt * run.body_frame(run.torque) / run.inertia
        kinetic += 0.5 * np.sum(run.inertia * omega**2)
    return kinetic / run.V0 + record["pnrgy"]


class Recorder:
    """Keeps the macro records of a run, its mean overlap and
    :func:`present_energy` at each output."""

    def __init__(self) -> None:
        self.records: list[dict] = []
        self.overlaps: list[float] = []
        self.energies: list[float] = []

    @hookimpl
    def oval_output(self, run, record):
        self.records.append(record)
        self.overlaps.append(float(run.mean_overlap))
        self.energies.append(present_energy(run, record))


def make_scene(assembly: Assembly, segments, contact: str = "linear", **params) -> Scene:
    """A scene with OVAL-like defaults; keyword arguments set RunParameters fields."""
    values = dict(algori=1, kn=1.0, kratio=1.0, frict=0.5, sep=0.4, pcrit=(0.05, 0.05, 0.0),
                  rho=1.0, dt=0.0, iupdtm=200)  # fmt: skip
    values.update(params)
    shape = assembly.shape
    return Scene(name="study", params=RunParameters(**values), segments=list(segments),
                 assembly=assembly,
                 plugins={"shape": shape, "contact": contact, "boundary": "periodic",
                          "control": "servo", "writers": []})  # fmt: skip


def compress(strain_per_step: float = 1e-6, steps: int = 300, ipts: int = 50,
             icontr: str = "000000") -> Segment:  # fmt: skip
    """A compression along x2 given per time step; :func:`per_step` turns it
    into a rate and a duration once the run's dt is known."""
    return Segment(icontr=icontr, defrat=(0.0, -strain_per_step, 0.0, 0.0, 0.0, 0.0), igoal=70,
                   finalv=float(steps), ipts=ipts)  # fmt: skip


def per_step(run, metrics=None) -> None:
    """Rates and fixed durations of the scene's segments were given per time
    step; scale them by the run's dt (the dt = 0 rule makes it known only now)."""
    for segment in run.scene.segments:
        segment.defrat = tuple(rate / run.dt for rate in segment.defrat)
        if segment.igoal // 10 == 7:
            segment.finalv = segment.finalv * run.dt


def pair_overlaps(run) -> np.ndarray:
    """Overlaps of the touching pairs of a circle or sphere assembly (periodic images included)."""
    i, j = run.contact_pairs()
    H = run.cell_matrix()
    branch = run.pos[j] - run.pos[i] + run.nb_k[: run.n_candidates] @ H.T
    if run.dim == 2:
        branch[:, 2] = 0.0
    r = run.params_block[:, 0]
    gap = r[i] + r[j] - np.linalg.norm(branch, axis=1)
    return gap[gap > 0.0]


def total_energy(record: dict) -> float:
    """Kinetic + stored energy of a macro record (per initial volume)."""
    return record["knrgy"] + record["pnrgy"]


# ==================================================================== stability


@dataclass(frozen=True)
class StabilityCase:
    """One case of the stability matrix.

    ``scene()`` builds the scene; ``prepare(run, metrics)`` adjusts the run
    before it starts (e.g. :func:`per_step`) and may note what it finds;
    ``expected`` is ``"stable"`` or ``"refused"``; ``match`` a regular
    expression the refusal message must contain; ``check(run, recorder,
    metrics)`` returns None or why a run that finished is not acceptable
    (beyond the common checks of :func:`run_case`); ``requires`` plugin keys
    that must be installed; ``slow`` cases run only when asked for.
    """

    name: str
    description: str
    expected: str
    scene: Callable[[], Scene]
    prepare: Callable | None = per_step
    match: str | None = None
    check: Callable | None = None
    requires: tuple[str, ...] = ()
    slow: bool = False


@dataclass
class CaseResult:
    name: str
    expected: str
    outcome: str  # "stable", "refused", "unstable" or "skipped"
    message: str
    wall: float = 0.0
    metrics: dict = field(default_factory=dict)

    @property
    def agrees(self) -> bool:
        """The outcome is the expected one (and a refusal names its cause)."""
        return self.outcome == self.expected


def missing_plugins(keys) -> list[str]:
    """Those of ``keys`` (``kind.name``) that are not installed or do not import."""
    from oval_core.api import Registry

    missing = []
    for key in keys:
        kind, _, name = key.partition(".")
        try:
            Registry().load(kind, name)
        except Exception:  # not installed (PluginError), or not importable yet
            missing.append(key)
    return missing


#: energy gained beyond the work done (relative to the largest of the energies
#: and flows) above which a finished run is judged unstable: leapfrog's energy
#: is conserved to O((ω dt)²) only, a few % at 0.8 of the advised step in a
#: dense vibrating assembly, while an instability grows without bound
GAIN_LIMIT = 0.05


def run_case(case: StabilityCase, out_dir: str | Path | None = None) -> CaseResult:
    """Run one case and judge it.

    A run that finishes must have a finite state, a mean overlap below 5 %
    of the mean radius, and no energy from nowhere: kinetic + stored energy
    at the end at most what it started with plus the boundary work
    (+ :data:`GAIN_LIMIT` of the largest of these and the dissipation).
    Energies are :func:`present_energy` at the outputs. The energy balance
    (end − start − work + dissipation, relative) is reported, not judged: it
    measures accuracy. A refusal (InputError or
    SimulationError) is an outcome of its own; its message is reported.
    """
    if out_dir is None:  # emergency restart files of refused runs go to a scratch folder
        with tempfile.TemporaryDirectory() as scratch:
            return run_case(case, scratch)
    from oval_core.api import Run

    missing = missing_plugins(case.requires)
    if missing:
        return CaseResult(case.name, case.expected, "skipped",
                          f"plugin {', '.join(missing)} not installed")  # fmt: skip
    started = time.perf_counter()
    recorder = Recorder()
    metrics: dict = {}
    try:
        run = Run(case.scene(), out_dir=out_dir)
        run.registry.manager.register(recorder, name="study-recorder")
        if case.prepare is not None:
            case.prepare(run, metrics)
        run.run()
    except (InputError, SimulationError) as exc:
        message = str(exc)
        restart = getattr(exc, "restart_file", None)
        if restart:  # the scratch folder's file is of no use in a table
            message = message.replace(f" (emergency restart file written: {restart})",
                                      "; emergency restart file written")  # fmt: skip
        if case.match and not re.search(case.match, message):
            message = f"{message} [does not name the expected cause: /{case.match}/]"
            return CaseResult(case.name, case.expected, "refused-unclear", message,
                              time.perf_counter() - started)  # fmt: skip
        return CaseResult(case.name, case.expected, "refused", message,
                          time.perf_counter() - started)  # fmt: skip
    wall = time.perf_counter() - started
    last = recorder.records[-1]
    start_energy, end_energy = recorder.energies[0], recorder.energies[-1]
    lost = last["slidet"] + last["viscbt"] + last["viscct"]
    scale = max(abs(start_energy), abs(end_energy), abs(last["work1t"]), lost, 1e-300)
    metrics.update({
        "steps": int(run.cycles),
        "dt": run.dt,
        "dt_max": run.dt_max,
        "mean_overlap": float(max(recorder.overlaps) / run.radius.mean()),
        "energy_gain": (end_energy - start_energy - last["work1t"]) / scale,
        "balance": abs(end_energy - start_energy - last["work1t"] + lost) / scale,
        "energy_residual": float(run.summary["energy_residual"]),
    })  # fmt: skip
    problems = []
    if not (np.all(np.isfinite(run.pos)) and np.all(np.isfinite(run.vel))):
        problems.append("positions or velocities not finite")
    if metrics["mean_overlap"] > 0.05:
        problems.append(f"mean overlap {metrics['mean_overlap']:.3g} of the radius")
    if metrics["energy_gain"] > GAIN_LIMIT:
        problems.append(f"energy grew by {metrics['energy_gain']:.3g} beyond the work done")
    if case.check is not None:
        extra = case.check(run, recorder, metrics)
        if extra:
            problems.append(extra)
    if problems:
        return CaseResult(case.name, case.expected, "unstable", "; ".join(problems), wall, metrics)
    summary = (f"{metrics['steps']} steps at dt = {run.dt:.3g} ({run.dt / run.dt_max:.2f} of the "
               f"advised), mean overlap {metrics['mean_overlap']:.2g} r, energy balance "
               f"{metrics['balance']:.1e}")  # fmt: skip
    return CaseResult(case.name, case.expected, "stable", summary, wall, metrics)


# ----------------------------------------------------------- case builders


#: lattice overlap (fraction of the diameter) of the Hertz cases: 0.1 % of the
#: radius, where the Rayleigh step is stable (README of contact.hertz_mindlin)
HERTZ_OVERLAP = 0.0005


def _lattice(contact, overlap=None):
    if overlap is None:
        overlap = HERTZ_OVERLAP if contact == "hertz_mindlin" else 0.004
    return disk_lattice(overlap=overlap)


def _lattice_case(contact, stiffness, overlap=None, **params):
    def scene():
        values = dict(kn=stiffness, kratio=0.25 if contact == "hertz_mindlin" else 1.0)
        values.update(params)
        return make_scene(_lattice(contact, overlap), [compress()], contact=contact, **values)

    return scene


def _spheres_case(contact, stiffness, overlap):
    def scene():
        kratio = 0.25 if contact == "hertz_mindlin" else 1.0
        return make_scene(sphere_lattice(overlap=overlap), [compress()], contact=contact,
                          kn=stiffness, kratio=kratio)  # fmt: skip

    return scene


def _dt_case(fraction, contact="linear", stiffness=1.0):
    """The lattice with dt = ``fraction`` × the advised maximum (masses from rho = 1)."""

    def scene():
        from oval_core.api import Run

        kratio = 0.25 if contact == "hertz_mindlin" else 1.0
        probe = Run(make_scene(_lattice(contact), [compress()], contact=contact, kn=stiffness,
                               kratio=kratio))  # fmt: skip
        return make_scene(_lattice(contact), [compress()], contact=contact, kn=stiffness,
                          kratio=kratio, dt=fraction * probe.dt_max)  # fmt: skip

    return scene


def _note_overlaps(run, metrics):
    per_step(run)
    metrics["max_overlap_start"] = float(pair_overlaps(run).max() / run.radius.min())


def _relaxes(run, recorder, metrics):
    """The largest overlap fell by a quarter at least (towards the mean, which
    the fixed cell keeps)."""
    metrics["max_overlap_end"] = float(pair_overlaps(run).max() / run.radius.min())
    if not metrics["max_overlap_end"] < 0.75 * metrics["max_overlap_start"]:
        return (f"the largest overlap went from {metrics['max_overlap_start']:.3g} to "
                f"{metrics['max_overlap_end']:.3g} of the radius: it did not relax")  # fmt: skip
    return None


def _overlapped_scene(contact="linear", stiffness=1.0, fraction=0.0):
    """The lattice jittered so that the largest overlaps reach 5 % of the radius
    (mean 2.5 %), held in a fixed cell with body damping: the overlaps even out.
    ``fraction`` > 0 sets dt to that fraction of the advised maximum."""

    def scene():
        from oval_core.api import Run

        assembly = disk_lattice(overlap=0.0125, jitter=1.0, seed=3)
        kratio = 0.25 if contact == "hertz_mindlin" else 1.0
        values = dict(contact=contact, kn=stiffness, kratio=kratio, pcrit=(0.1, 0.1, 0.0))
        dt = 0.0
        if fraction > 0.0:
            dt = fraction * Run(make_scene(assembly, [compress(0.0, steps=1)], **values)).dt_max
        return make_scene(assembly, [compress(0.0, steps=1000, ipts=100)], dt=dt, **values)

    return scene


def _shaken_scene(rmsvel):
    def scene():
        return make_scene(disk_lattice(), [compress(0.0, steps=50, ipts=10)], rmsvel=rmsvel,
                          frict=0.0, pcrit=(0.0, 0.0, 0.0))  # fmt: skip

    return scene


def _four_particle_scene():
    return make_scene(disk_lattice(n=2), [compress(steps=400)])


def _gas_stress_scene():
    segment = Segment(icontr="110000", defrat=(0.0,) * 6, igoal=70, finalv=10.0, ipts=5)
    return make_scene(gas(n=4), [segment])


#: the elastic gas: steps, time step (fraction of the advised) and the allowed
#: drift of kinetic + stored energy. Both cover the same time, so the same
#: collisions; the short one at 10× the step. Leapfrog's energy error goes
#: as (ω dt)², so 100× the long case's (measured 2.6e-7 → 2.6e-5); measured
#: 3.0e-5 (a linear contact's force kinks at first touch, so the error also
#: depends on where in a step each collision starts): bound 1e-4. A
#: first-order error would show as ~1e-3 (measured 1.5e-3 at 0.8 of the step).
GAS_LONG = (100_000, 0.01, 1e-6)
GAS_SHORT = (10_000, 0.1, 1e-4)


def gas_case_name(steps: int) -> str:
    """``elastic gas 1e4`` for 10 000 steps."""
    return f"elastic gas 1e{round(math.log10(steps))}"


def _elastic_gas_scene(steps, fraction):
    """49 frictionless, undamped disks (linear contacts) with random velocities
    (rmsvel 0.005, overlaps up to ~2 % of the radius) at 9 % area fraction."""

    def scene():
        from oval_core.api import Run

        values = dict(frict=0.0, pcrit=(0.0, 0.0, 0.0))
        probe = Run(make_scene(gas(), [compress(0.0, steps=1)], **values))
        dt = fraction * probe.dt_max
        segment = Segment(igoal=70, finalv=steps * dt, ipts=max(1, steps // 400))
        return make_scene(gas(), [segment], rmsvel=0.005, dt=dt, **values)

    return scene


def _conserves(bound):
    """Kinetic + stored energy (:func:`present_energy`) at every output within
    ``bound`` of the start (relative), collisions in progress included."""

    def check(run, recorder, metrics):
        energies = np.array(recorder.energies)
        metrics["energy_drift"] = float(np.max(np.abs(energies / energies[0] - 1.0)))
        metrics["records_in_collision"] = sum(1 for r in recorder.records if r["ntacts"] > 0)
        if metrics["records_in_collision"] < 10:
            return "too few collisions to judge"
        if metrics["energy_drift"] > bound:
            return (f"kinetic + stored energy drifted by {metrics['energy_drift']:.2e} "
                    f"(allowed {bound:.0e})")  # fmt: skip
        return None

    return check


def _shape_case(kshape, ratio, nx, ny, beta=None):
    def scene():
        assembly = elongated_lattice(kshape, ratio, nx, ny, beta=beta)
        return make_scene(assembly, [compress(steps=300)])

    return scene


def _stability_cases() -> list[StabilityCase]:
    cases = []
    for kn in (1e-3, 1.0, 1e3, 1e6, 1e9):
        cases.append(StabilityCase(
            f"linear kn={kn:g}", f"64 disks, linear kn = {kn:g}, dt = 0 (auto), rho = 1; "
            "compression 1e-6 per step", "stable", _lattice_case("linear", kn)))  # fmt: skip
    for g in (1e-3, 1e3, 1e9):
        cases.append(StabilityCase(
            f"hertz G={g:g}", f"64 disks, Hertz-Mindlin G = {g:g}, nu = 0.25, dt = 0 (auto)",
            "stable", _lattice_case("hertz_mindlin", g)))  # fmt: skip
    for contact in ("linear", "hertz_mindlin"):
        label = "linear" if contact == "linear" else "hertz"
        stiffness = 1.0 if contact == "linear" else 1e3
        cases.append(StabilityCase(
            f"{label} dt=0.99 max", "dt just below the advised maximum", "stable",
            _dt_case(0.99, contact, stiffness)))  # fmt: skip
        cases.append(StabilityCase(
            f"{label} dt=1.01 max", "dt just above the advised maximum", "refused",
            _dt_case(1.01, contact, stiffness),
            match="exceeds the maximum advised time step"))  # fmt: skip
    for contact, stiffness, overlap in (
        ("linear", 1.0, 0.004),
        ("hertz_mindlin", 1e3, HERTZ_OVERLAP),
    ):
        label = "linear" if contact == "linear" else "hertz"
        cases.append(StabilityCase(
            f"27 spheres {label}", f"3×3×3 jittered spheres, {label}, dt = 0 (auto), compression",
            "stable", _spheres_case(contact, stiffness, overlap)))  # fmt: skip
    cases.append(StabilityCase(
        "size ratio 1:10", "4 disks r = 1 among ~500 of r = 0.1, compression", "stable",
        lambda: make_scene(size_ratio_assembly(), [compress(steps=300)])))  # fmt: skip
    cases.append(StabilityCase(
        "overlap 5% linear", "initial overlaps up to 5 % of the radius, fixed cell, damped",
        "stable", _overlapped_scene(), prepare=_note_overlaps, check=_relaxes))  # fmt: skip
    cases.append(StabilityCase(
        "overlap 5% hertz", "the same with Hertz-Mindlin (G = 1e3) at dt = 0.25 of the "
        "Rayleigh step (its range ends near 0.5 % overlap at 0.8)", "stable",
        _overlapped_scene("hertz_mindlin", 1e3, fraction=0.25), prepare=_note_overlaps,
        check=_relaxes))  # fmt: skip
    cases.append(StabilityCase(
        "hertz sticking 0.8%", "Hertz-Mindlin lattice at 0.8 % overlap, mu = 100 (no slip), "
        "dt = 0.8 of the Rayleigh step: the contact-rotation mode is unstable", "refused",
        _lattice_case("hertz_mindlin", 1e3, overlap=0.004, frict=100.0),
        match="kinetic energy grew beyond"))  # fmt: skip
    cases.append(StabilityCase(
        "rmsvel=0.02", "random velocities rms 0.02 (algori = 1) on the lattice", "stable",
        _shaken_scene(0.02)))  # fmt: skip
    cases.append(StabilityCase(
        "rmsvel=5", "random velocities rms 5 (algori = 1): 1.4 radii per step", "refused",
        _shaken_scene(5.0), match="moved more than half the smallest radius"))  # fmt: skip
    cases.append(StabilityCase(
        "4 particles", "2×2 disks in a periodic cell: each pair touches through two images",
        "stable", _four_particle_scene))  # fmt: skip
    cases.append(StabilityCase(
        "gas holds stress", "16 disks far apart asked to hold σ11, σ22", "refused",
        _gas_stress_scene, prepare=None, match="no contacts"))  # fmt: skip
    for (steps, fraction, bound), slow in ((GAS_SHORT, False), (GAS_LONG, True)):
        cases.append(StabilityCase(
            gas_case_name(steps), f"49 disks, frictionless, undamped, "
            f"{steps} steps at dt = {fraction} of the advised: energy drift < {bound:.0e}",
            "stable", _elastic_gas_scene(steps, fraction), prepare=None,
            check=_conserves(bound), slow=slow))  # fmt: skip
    bounds = {beta: oval_ratio_bounds(beta) for beta in (1.0, 45.0, 89.0)}
    lo, hi = bounds[45.0]
    for label, ratio, nx, ny, beta in (
        ("oval ratio at eq.(2) low", lo * 1.001, 4, 6, 45.0),
        ("oval ratio at eq.(2) high", hi * 0.999, 6, 3, 45.0),
        ("oval beta=1", 0.5, 4, 4, 1.0),
        ("oval beta=89", 1.6, 4, 3, 89.0),
    ):  # fmt: skip
        cases.append(StabilityCase(
            label, f"aligned ovals, beta = {beta:g}°, height/width {ratio:.5g} "
            f"(eq. 2: {bounds[beta][0]:.4g} … {bounds[beta][1]:.4g})",
            "stable", _shape_case(2, ratio, nx, ny, beta),
            requires=("shape.oval",)))  # fmt: skip
    cases.append(StabilityCase(
        "oval ratio outside eq.(2)", "beta = 45°, height/width 0.40 < tan(22.5°)", "refused",
        _shape_case(2, 0.40, 4, 6, 45.0), match=r"(?i)ratio|eq\.? ?\(2\)|beta|β",
        requires=("shape.oval",)))  # fmt: skip
    cases.append(StabilityCase(
        "ellipse ratio 0.2", "aligned ellipses, minor/major 0.2", "stable",
        _shape_case(3, 0.2, 4, 8), requires=("shape.ellipse",)))  # fmt: skip
    return cases


#: the stability matrix: tests/stability and ``oval bench stability`` run these
STABILITY_CASES: list[StabilityCase] = _stability_cases()


def stability_case(name: str) -> StabilityCase:
    for case in STABILITY_CASES:
        if case.name == name:
            return case
    raise KeyError(name)


def stability_table(results: list[CaseResult]) -> str:
    """The table ``oval bench stability`` prints."""
    rows = [("case", "expected", "outcome", "message")]
    for r in results:
        mark = "" if r.agrees or r.outcome == "skipped" else "  <-- UNEXPECTED"
        rows.append((r.name, r.expected, r.outcome + mark, r.message))
    widths = [max(len(row[c]) for row in rows) for c in range(3)]
    lines = []
    for k, row in enumerate(rows):
        lines.append("  ".join(v.ljust(w) for v, w in zip(row[:3], widths, strict=True))
                     + "  " + row[3])  # fmt: skip
        if k == 0:
            lines.append("  ".join("-" * w for w in widths) + "  " + "-" * 7)
    return "\n".join(lines)


def run_stability(names=None, include_slow: bool = False, out_dir: str | Path | None = None,
                  progress=None) -> list[CaseResult]:  # fmt: skip
    """Run the matrix (or the named cases); ``progress(result)`` after each."""
    results = []
    for case in STABILITY_CASES:
        if names and case.name not in names:
            continue
        if case.slow and not include_slow and not names:
            continue
        result = run_case(case, out_dir=out_dir)
        results.append(result)
        if progress is not None:
            progress(result)
    return results


# ===================================================================== accuracy

#: built-in scenes with an analytic solution: a head-on impact of two equal particles
IMPACT_SCENES = {
    "impact-linear": dict(dim=2, contact="linear", kn=1.0, kratio=1.0),
    "impact-hertz": dict(dim=3, contact="hertz_mindlin", kn=1.0e3, kratio=0.25),
}
#: impact speed at rate 1× (relative, along the line of centres)
IMPACT_SPEED = 0.01
DEFAULT_FRACTIONS = (0.2, 0.4, 0.8)
DEFAULT_RATES = (1.0, 3.0, 10.0)
DEFAULT_ALGORI = (1, 2)


@dataclass
class AccuracyPoint:
    """One run of the work-precision study (a row of the CSV file)."""

    scene: str
    kind: str  # "analytic", "reference-based" or "reference"
    algori: int
    dt_fraction: float
    rate: float
    dt: float = 0.0
    deformation_steps: int = 0
    cycles: int = 0
    wall_s: float = 0.0
    error: float = math.nan
    energy_residual: float = math.nan
    chi1: float = math.nan
    status: str = "ok"
    message: str = ""
    curve: tuple | None = field(default=None, repr=False)


CSV_COLUMNS = ("scene", "kind", "algori", "dt_fraction", "rate", "dt", "deformation_steps",
               "cycles", "wall_s", "error", "energy_residual", "chi1", "status",
               "message")  # fmt: skip


def load_study_scene(first: str, second: str | None = None) -> tuple[str, Scene | dict]:
    """(label, scene) of a SCENE argument: a built-in impact scene's name
    (see :data:`IMPACT_SCENES`), a TOML scene, or a RunFile and a StartFile
    (as two arguments, or one string with a space between them)."""
    if second is None and first in IMPACT_SCENES:
        return first, IMPACT_SCENES[first]
    if second is None and " " in first.strip() and not Path(first).exists():
        first, second = first.split(None, 1)
    if second is None:
        from oval_core.api import read_scene_toml

        if Path(first).suffix != ".toml":
            raise InputError(f"a SCENE is a built-in name ({', '.join(IMPACT_SCENES)}), a .toml "
                             "scene, or a RunFile and its StartFile", file=first)  # fmt: skip
        scene = read_scene_toml(first)
        return Path(first).stem, scene
    from oval_core.api import scene_from_legacy

    scene = scene_from_legacy(first, second)
    return f"{Path(first).name}+{Path(second).name}", scene


def _quiet(scene: Scene) -> Scene:
    scene = copy.deepcopy(scene)
    scene.plugins = dict(scene.plugins)
    scene.plugins["writers"] = []
    return scene


def _warm(run) -> None:
    """Run ``run`` one step, so that the timed runs after it find the kernel compiled."""
    run.scene.segments = [Segment(igoal=70, finalv=run.dt, ipts=1)]
    run.run()


def _impact(spec: dict, fraction: float, rate: float, out_dir) -> AccuracyPoint:
    """A head-on impact at IMPACT_SPEED × rate; error of the peak overlap."""
    from oval_core.api import Run

    dim = spec["dim"]
    radius = 0.5
    params = dict(kn=spec["kn"], kratio=spec["kratio"], frict=0.0, pcrit=(0.0, 0.0, 0.0))
    if dim == 2:
        assembly = _assembly(1, 2, [radius, radius], [[5 - radius, 5], [5 + radius, 5]],
                             np.eye(2) * 20)  # fmt: skip
    else:
        assembly = _assembly(4, 3, [radius, radius], [[5 - radius, 5, 5], [5 + radius, 5, 5]],
                             np.eye(3) * 20)  # fmt: skip
    contact = spec["contact"]
    probe = Run(make_scene(assembly, [compress(0.0, steps=1)], contact=contact, **params),
                out_dir=out_dir)  # fmt: skip
    speed = IMPACT_SPEED * rate
    m_eff = probe.mass[0] / 2
    if contact == "linear":
        omega = math.sqrt(probe.mparams[0] / m_eff)
        peak, duration = speed / omega, math.pi / omega
    else:
        estar, rstar = probe.mparams[0], radius / 2
        peak = (15.0 * m_eff * speed**2 / (16.0 * estar * math.sqrt(rstar))) ** 0.4
        integral = 0.4 * math.gamma(0.4) * math.gamma(0.5) / math.gamma(0.9)
        duration = 2.0 * integral * peak / speed
    dt = fraction * probe.dt_max
    steps = int(math.ceil(1.5 * duration / dt))
    segment = Segment(igoal=70, finalv=steps * dt, ipts=1)
    run = Run(make_scene(assembly, [segment], contact=contact, dt=dt, **params), out_dir=out_dir)
    run.vel[0, 0] = speed / 2
    run.vel[1, 0] = -speed / 2
    recorder = Recorder()
    run.registry.manager.register(recorder, name="study-recorder")
    summary = run.run()
    depth = max(recorder.overlaps)  # one contact: the mean overlap is its overlap
    restitution = (run.vel[1, 0] - run.vel[0, 0]) / speed
    return AccuracyPoint(
        scene="", kind="analytic", algori=1, dt_fraction=fraction, rate=rate, dt=dt,
        deformation_steps=run.step_count, cycles=int(run.cycles),
        wall_s=summary["wall_time"], error=abs(depth / peak - 1.0),
        # the core's residual is relative to the energy flows, which a free
        # elastic impact does not have: use the change of the total energy
        energy_residual=abs(recorder.energies[-1] / recorder.energies[0] - 1.0),
        chi1=float(run.macro()["chi1"]), message=f"restitution error {abs(restitution - 1.0):.2e}",
    )  # fmt: skip


def _axial_component(scene: Scene) -> tuple[int, list[int]]:
    """The diagonal component driven hardest (largest |rate| × duration of a
    strain-controlled digit) and the other diagonal components."""
    dim = scene.assembly.dim
    drive = np.zeros(3)
    for segment in scene.segments:
        for c in range(dim):
            if segment.icontr[c] == "0":
                span = segment.finalv if segment.igoal // 10 == 7 else 1.0
                drive[c] += abs(segment.defrat[c]) * span
    axial = int(np.argmax(drive[:dim]))
    return axial, [c for c in range(dim) if c != axial]


def stress_strain(records: list[dict], axial: int, lateral: list[int]) -> tuple:
    """(axial strain, q/p0) of the loading: axial strain −(F_aa − 1), positive
    in compression; q = σ_aa − mean lateral σ; p0 the mean stress where the
    axial strain starts to grow (negative in compression, so q/p0 > 0 in
    compression). Only records where the strain grows are kept."""
    strain = np.array([-r["defout"][axial, axial] for r in records])
    stress = np.array([r["stress"] for r in records])
    diag = np.array([[s[c, c] for c in [axial, *lateral]] for s in stress])
    q = diag[:, 0] - diag[:, 1:].mean(axis=1)
    keep = [0]
    for k in range(1, len(strain)):
        if strain[k] > strain[keep[-1]]:
            keep.append(k)
    start = keep[0]
    if len(keep) > 1:
        start = max(0, keep[1] - 1)
    p0 = diag[start].mean()
    if p0 == 0.0:
        p0 = -1.0
    return strain[keep], q[keep] / p0


def curve_error(curve, reference, points: int = 200) -> float:
    """RMS difference of q/p0 against the reference over their common strain range."""
    strain, ratio = curve
    ref_strain, ref_ratio = reference
    top = min(strain.max(), ref_strain.max())
    bottom = max(strain.min(), ref_strain.min())
    if not top > bottom:
        return math.nan
    grid = np.linspace(bottom, top, points)
    difference = np.interp(grid, strain, ratio) - np.interp(grid, ref_strain, ref_ratio)
    return float(np.sqrt(np.mean(difference**2)))


def _variant(scene: Scene, algori: int, dt: float, rho: float, rate: float,
             scene_dt: float, duration: float) -> Scene:  # fmt: skip
    """The scene at this algori, dt (masses fixed by rho) and rate × its loading
    rates: a fixed-duration loading segment lasts duration / rate as long, so
    the path's strains are the same; about 100 outputs per such segment."""
    scene = _quiet(scene)
    scene.params = replace(scene.params, algori=algori, dt=dt, rho=rho, rmsvel=0.0)
    segments = []
    for segment in scene.segments:
        timed = segment.igoal // 10 == 7
        loading = any(r != 0.0 for r in segment.defrat)
        finalv = segment.finalv
        if timed and loading:  # the same path, faster; a pause keeps its length
            finalv = max(segment.finalv * duration / rate, dt)
        if timed:
            ipts = max(1, int(finalv / dt) // 100)
        else:
            ipts = max(1, int(round(segment.ipts * scene_dt / dt / rate)))
        segments.append(replace(segment, defrat=tuple(r * rate for r in segment.defrat),
                                finalv=finalv, ipts=ipts, idump=0, imicro=0,
                                iplot=0))  # fmt: skip
    scene.segments = segments
    return scene


def _loading_run(label, scene, algori, fraction, rate, dt, rho, scene_dt, duration, axial,
                 lateral, out_dir, kind="reference-based") -> AccuracyPoint:  # fmt: skip
    from oval_core.api import Run

    point = AccuracyPoint(scene=label, kind=kind, algori=algori, dt_fraction=fraction,
                          rate=rate, dt=dt)  # fmt: skip
    try:
        run = Run(_variant(scene, algori, dt, rho, rate, scene_dt, duration), out_dir=out_dir)
        recorder = Recorder()
        run.registry.manager.register(recorder, name="study-recorder")
        summary = run.run()
    except (InputError, SimulationError) as exc:
        point.status, point.message = "refused", str(exc)
        return point
    point.deformation_steps = run.step_count
    point.cycles = int(run.cycles)
    point.wall_s = summary["wall_time"]
    point.energy_residual = float(summary["energy_residual"])
    point.chi1 = float(run.macro()["chi1"])
    point.curve = stress_strain(recorder.records, axial, lateral)
    return point


def accuracy_study(first: str, second: str | None = None, fractions=DEFAULT_FRACTIONS,
                   rates=DEFAULT_RATES, algoris=DEFAULT_ALGORI, duration: float = 1.0,
                   slowdown: float = 10.0, refine: float = 2.0, out_dir: str | Path | None = None,
                   progress=None) -> list[AccuracyPoint]:  # fmt: skip
    """Run the work-precision sweep of a SCENE (see :func:`load_study_scene`).

    ``fractions`` of the advised time step, ``rates`` × the scene's loading
    rates (for the impact scenes: × the impact speed), ``algoris``;
    ``duration`` scales every fixed-duration loading segment (to study a
    shorter path; pauses without loading keep their length); the reference
    run is ``slowdown`` × slower than the slowest rate with ``refine`` ×
    smaller a step than the smallest (algori 1).
    ``progress(point)`` is called after each run. The first point of the
    returned list is the reference run (reference-based studies).
    """
    if out_dir is None:  # emergency restart files of refused runs go to a scratch folder
        with tempfile.TemporaryDirectory() as scratch:
            return accuracy_study(first, second, fractions, rates, algoris, duration, slowdown,
                                  refine, scratch, progress)  # fmt: skip
    from oval_core.api import Run

    label, scene = load_study_scene(first, second)
    points: list[AccuracyPoint] = []

    def done(point):
        points.append(point)
        if progress is not None:
            progress(point)

    if isinstance(scene, dict):
        _impact(scene, max(fractions), 1.0, out_dir)  # compiles the kernel
        for fraction in fractions:
            for rate in rates:
                point = _impact(scene, fraction, rate, out_dir)
                point.scene = label
                done(point)
        for algori in algoris:
            if algori != 1:
                done(AccuracyPoint(scene=label, kind="analytic", algori=algori, dt_fraction=0,
                                   rate=0, status="n/a", message="algori 2 relaxes between "
                                   "deformation steps; an impact has none"))  # fmt: skip
        return points
    probe = Run(_quiet(scene), out_dir=out_dir)  # settles dt and rho
    dt_max, rho, scene_dt = probe.dt_max, probe.rho, probe.dt
    _warm(probe)
    axial, lateral = _axial_component(scene)
    reference = _loading_run(label, scene, 1, min(fractions) / refine, min(rates) / slowdown,
                             min(fractions) / refine * dt_max, rho, scene_dt, duration, axial,
                             lateral, out_dir, kind="reference")  # fmt: skip
    reference.error = 0.0
    done(reference)
    if reference.status != "ok":
        raise SimulationError(f"the reference run failed: {reference.message}")
    for algori in algoris:
        for fraction in fractions:
            for rate in rates:
                point = _loading_run(label, scene, algori, fraction, rate, fraction * dt_max,
                                     rho, scene_dt, duration, axial, lateral,
                                     out_dir)  # fmt: skip
                if point.status == "ok":
                    point.error = curve_error(point.curve, reference.curve)
                done(point)
    return points


def write_csv(points: list[AccuracyPoint], path: str | Path) -> Path:
    path = Path(path)
    with path.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow(CSV_COLUMNS)
        for p in points:
            writer.writerow([getattr(p, c) if not isinstance(getattr(p, c), float)
                             else f"{getattr(p, c):.6g}" for c in CSV_COLUMNS])  # fmt: skip
    return path


#: colours of the loading rates in the diagram (colour-blind safe, Okabe–Ito)
RATE_COLOURS = ("#0072B2", "#E69F00", "#009E73", "#CC79A7", "#D55E00", "#56B4E9")


def _decades(low: float, high: float) -> tuple[float, float]:
    lo = math.floor(math.log10(low))
    hi = math.ceil(math.log10(high))
    if hi - lo < 1:
        hi = lo + 1
    return lo, hi


def write_svg(points: list[AccuracyPoint], path: str | Path, title: str = "") -> Path:
    """The work-precision diagram: error against wall time, log–log.

    Marker shape: algori (circle 1, square 2); colour: loading rate; lines
    join the runs of one algori and rate; each point is labelled with its
    time-step fraction.
    """
    import svgwrite

    path = Path(path)
    good = [p for p in points if p.kind != "reference" and p.status == "ok"
            and p.error > 0 and p.wall_s > 0 and math.isfinite(p.error)]  # fmt: skip
    width, height = 720, 500
    left, right, top, bottom = 90, 180, 50, 70
    drawing = svgwrite.Drawing(str(path), size=(width, height), profile="full")
    drawing.add(drawing.rect((0, 0), (width, height), fill="white"))
    drawing.add(drawing.text(title or "work-precision", insert=(left, 28), font_size=16,
                             font_family="sans-serif"))  # fmt: skip
    plot_w, plot_h = width - left - right, height - top - bottom
    if not good:
        drawing.add(drawing.text("no run gave a finite error", insert=(left + 20, top + 40),
                                 font_size=14, font_family="sans-serif"))  # fmt: skip
        drawing.save()
        return path
    tx0, tx1 = _decades(min(p.wall_s for p in good), max(p.wall_s for p in good))
    ty0, ty1 = _decades(min(p.error for p in good), max(p.error for p in good))

    def x_of(value):
        return left + (math.log10(value) - tx0) / (tx1 - tx0) * plot_w

    def y_of(value):
        return top + plot_h - (math.log10(value) - ty0) / (ty1 - ty0) * plot_h

    axes = drawing.g(stroke="black", stroke_width=1, fill="none")
    axes.add(drawing.rect((left, top), (plot_w, plot_h)))
    drawing.add(axes)
    font = dict(font_size=12, font_family="sans-serif")
    for k in range(int(tx0), int(tx1) + 1):
        x = x_of(10.0**k)
        drawing.add(drawing.line((x, top + plot_h), (x, top + plot_h + 5), stroke="black"))
        drawing.add(drawing.line((x, top), (x, top + plot_h), stroke="#dddddd"))
        drawing.add(drawing.text(f"1e{k}", insert=(x - 12, top + plot_h + 20), **font))
    for k in range(int(ty0), int(ty1) + 1):
        y = y_of(10.0**k)
        drawing.add(drawing.line((left - 5, y), (left, y), stroke="black"))
        drawing.add(drawing.line((left, y), (left + plot_w, y), stroke="#dddddd"))
        drawing.add(drawing.text(f"1e{k}", insert=(left - 40, y + 4), **font))
    kind = good[0].kind
    ylabel = ("relative error of the peak overlap" if kind == "analytic"
              else "RMS error of q/p0 against the reference")  # fmt: skip
    xlabel = drawing.text("wall time of the run (s)", insert=(left + plot_w / 2 - 70, height - 25),
                          **font)  # fmt: skip
    drawing.add(xlabel)
    label = drawing.text(ylabel, insert=(0, 0), **font)
    label.rotate(-90)
    label.translate(-(top + plot_h / 2 + 110), 30)
    drawing.add(label)
    rates = sorted({p.rate for p in good})
    colour = {rate: RATE_COLOURS[k % len(RATE_COLOURS)] for k, rate in enumerate(rates)}
    for algori in sorted({p.algori for p in good}):
        for rate in rates:
            series = sorted((p for p in good if p.algori == algori and p.rate == rate),
                            key=lambda p: p.dt_fraction)  # fmt: skip
            if len(series) > 1:
                drawing.add(drawing.polyline(
                    [(x_of(p.wall_s), y_of(p.error)) for p in series], stroke=colour[rate],
                    fill="none", stroke_width=1,
                    stroke_dasharray="4,3" if algori == 2 else "none"))  # fmt: skip
            for p in series:
                x, y = x_of(p.wall_s), y_of(p.error)
                if algori == 1:
                    drawing.add(drawing.circle((x, y), 5, fill=colour[rate], stroke="black"))
                else:
                    drawing.add(drawing.rect((x - 5, y - 5), (10, 10), fill=colour[rate],
                                             stroke="black"))  # fmt: skip
                drawing.add(drawing.text(f"{p.dt_fraction:g}", insert=(x + 7, y - 6),
                                         font_size=9, font_family="sans-serif"))  # fmt: skip
    # legend
    lx, ly = left + plot_w + 20, top + 10
    drawing.add(drawing.text("marker: algori", insert=(lx, ly), **font))
    drawing.add(drawing.circle((lx + 8, ly + 18), 5, fill="white", stroke="black"))
    drawing.add(drawing.text("1 (solid line)", insert=(lx + 20, ly + 22), **font))
    drawing.add(drawing.rect((lx + 3, ly + 33), (10, 10), fill="white", stroke="black"))
    drawing.add(drawing.text("2 (dashed)", insert=(lx + 20, ly + 42), **font))
    drawing.add(drawing.text("colour: loading rate", insert=(lx, ly + 72), **font))
    for k, rate in enumerate(rates):
        y = ly + 90 + 18 * k
        drawing.add(drawing.circle((lx + 8, y - 4), 5, fill=colour[rate], stroke="black"))
        drawing.add(drawing.text(f"{rate:g}× the scene's", insert=(lx + 20, y), **font))
    y = ly + 110 + 18 * len(rates)
    drawing.add(drawing.text("label: dt / advised", insert=(lx, y), **font))
    drawing.save()
    return path
