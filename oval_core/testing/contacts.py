"""Conformance checks of contact-model plugins, driven through the numba
``contact_force(overlap, rcurv, mass_i, mass_j, vn, vtx, vty, vtz, nx, ny,
nz, hist, e, dt, mparams)`` and ``reset_history(hist, e)`` of the plugin's
kernel module, with :class:`TwoBodies`: two spheres of radius ``radius``
and mass ``mass`` integrated with the core's leapfrog (velocities at the
half step, as the step kernel hands them to the model).
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from oval_core.api import RunParameters
from oval_core.testing.base import Spec, check, check_plugin

__all__ = ["ContactSpec", "TwoBodies", "check_contact_plugin"]

#: the fraction of the advised step the collisions of the kit use
STEP_FRACTION = 0.05


@dataclass
class ContactSpec(Spec):
    """A contact plugin and how to give it parameters.

    ``parameters(damping, friction)`` returns ``mparams`` for a contact-damping
    fraction of critical (0: none) and a friction coefficient; by default the
    plugin's own ``parameters`` with a RunFile of ``kn = 1``, ``kratio = 0.5``
    (valid for the linear model and as Hertz–Mindlin's G, ν), ``frict`` and
    ``pcrit(3)`` set, and ``extra`` as a TOML scene's plugin parameters.
    ``restitution_tolerance``: how far from 1 an undamped head-on collision
    may rebound (the integrator's error at the kit's step).
    """

    parameters: Callable | None = None
    extra: dict | None = None
    radius: float = 1.0
    mass: float = 1.0
    restitution_tolerance: float = 0.02

    def mparams(self, damping: float = 0.0, friction: float = 0.0) -> np.ndarray:
        if self.parameters is not None:
            return np.ascontiguousarray(self.parameters(damping, friction), dtype=np.float64)
        run = RunParameters(kn=1.0, kratio=0.5, frict=friction, pcrit=(0.0, 0.0, damping))
        return np.ascontiguousarray(
            self.plugin.parameters(run, dict(self.extra or {})), dtype=np.float64
        )

    @property
    def kernels(self):
        return importlib.import_module(self.plugin.kernel_module)

    def history(self, rows: int = 1) -> np.ndarray:
        """A history block as the core allocates it (the model's columns and one more)."""
        return np.zeros((rows, int(self.plugin.history_size) + 1))

    def advised_step(self, mparams) -> float:
        return float(self.plugin.critical_time_step(self.mass, self.radius, mparams))


class TwoBodies:
    """Two spheres (point masses with a radius) meeting through one contact.

    ``x``, ``v`` (2, 3): centres and half-step velocities; ``step()`` computes
    the contact (normal from i = 0 to j = 1, overlap 2R − d, rcurv R/2), calls
    the model, kicks and drifts. ``kinetic()`` is the mid-step kinetic energy
    of the last step, ``elastic`` the stored energy the model reported, and
    ``slide``, ``visc`` the dissipation summed so far.
    """

    def __init__(
        self, spec: ContactSpec, mparams, dt: float, speed: float, oblique: float = 0.0
    ) -> None:
        self.spec = spec
        self.force_kernel = spec.kernels.contact_force
        self.reset = spec.kernels.reset_history
        self.mparams = mparams
        self.dt = dt
        r = spec.radius
        # j starts just out of reach, coming at i along −x (and sliding along y)
        self.x = np.array([[0.0, 0.0, 0.0], [2.0 * r + 2.0 * speed * dt, 0.0, 0.0]])
        self.v = np.array([[0.0, 0.0, 0.0], [-speed, oblique * speed, 0.0]])
        self.hist = spec.history()
        self.touching = False
        self.elastic = 0.0
        self.slide = 0.0
        self.visc = 0.0
        self.mid_kinetic = self._kinetic(self.v)
        self.results: list[tuple] = []

    def _kinetic(self, v) -> float:
        return 0.5 * self.spec.mass * float((v * v).sum())

    def kinetic(self) -> float:
        return self.mid_kinetic

    def step(self):
        spec = self.spec
        b = self.x[1] - self.x[0]
        d = math.sqrt(float(b @ b))
        overlap = 2.0 * spec.radius - d
        force = np.zeros(3)
        result = None
        if overlap > 0.0:
            n = b / d
            rel = self.v[1] - self.v[0]
            vn = float(rel @ n)
            vt = rel - vn * n
            result = self.force_kernel(
                overlap,
                0.5 * spec.radius,
                spec.mass,
                spec.mass,
                vn,
                vt[0],
                vt[1],
                vt[2],
                n[0],
                n[1],
                n[2],
                self.hist,
                0,
                self.dt,
                self.mparams,
            )
            fn, ftx, fty, ftz = result[:4]
            force = fn * n + np.array([ftx, fty, ftz])
            self.elastic = float(result[5])
            self.slide += float(result[6])
            self.visc += float(result[7])
            self.touching = True
            self.results.append(tuple(float(v) for v in result) + (overlap, vn))
        else:
            if self.touching:
                self.reset(self.hist, 0)
            self.touching = False
            self.elastic = 0.0
        old = self.v.copy()
        self.v[1] += force / spec.mass * self.dt
        self.v[0] -= force / spec.mass * self.dt
        self.mid_kinetic = self._kinetic(0.5 * (old + self.v))
        self.x += self.v * self.dt
        return result

    def collide(self, max_steps: int = 200000) -> None:
        """Step until the bodies have met and parted."""
        met = False
        for _ in range(max_steps):
            self.step()
            met = met or self.touching
            if met and not self.touching:
                return
        raise RuntimeError("the bodies did not part")


def _speed(spec: ContactSpec, mparams) -> float:
    """An impact speed that indents about 1e-3 R: R / 400 per advised step."""
    return 2.5e-3 * spec.radius / spec.advised_step(mparams)


def _collision(spec: ContactSpec, damping=0.0, friction=0.0, oblique=0.0, fraction=STEP_FRACTION):
    mparams = spec.mparams(damping, friction)
    dt = fraction * spec.advised_step(mparams)
    speed = _speed(spec, mparams)
    bodies = TwoBodies(spec, mparams, dt, speed, oblique)
    start = bodies.kinetic()
    bodies.collide()
    return bodies, start, speed


def _require_balance(spec: ContactSpec, prop: str, bodies: TwoBodies, start: float, what: str):
    """The kinetic energy a collision lost is what the model reported dissipated (5 %)."""
    lost = start - bodies.kinetic()
    reported = bodies.visc + bodies.slide
    if abs(reported - lost) > 0.05 * lost + 1e-12 * start:
        raise spec.fail(
            prop,
            f"{what} lost {lost:.6g} of kinetic energy; the model reported "
            f"{reported:.6g} dissipated",
        )


@check("contact")
def check_elastic_collision_conserves_energy(spec: ContactSpec) -> None:
    """An undamped, frictionless head-on collision rebounds with restitution 1
    (within the integrator's error), dissipates nothing, and kinetic plus
    stored energy stays the energy it came with."""
    prop = "energy conservation without damping"
    bodies, start, speed = _collision(spec)
    rebound = (bodies.v[1, 0] - bodies.v[0, 0]) / speed
    if abs(rebound - 1.0) > spec.restitution_tolerance:
        raise spec.fail(
            prop,
            f"a head-on collision without damping rebounds with restitution "
            f"{rebound:.6f}, not 1 ± {spec.restitution_tolerance}",
        )
    if abs(bodies.visc) > 1e-12 * start or abs(bodies.slide) > 1e-12 * start:
        raise spec.fail(
            prop,
            f"dissipated {bodies.visc:.3g} (damping) and {bodies.slide:.3g} "
            "(sliding) without damping or friction",
        )
    replay = TwoBodies(spec, bodies.mparams, bodies.dt, speed)
    worst = 0.0
    for _ in range(len(bodies.results) + 4):
        replay.step()
        total = replay.kinetic() + replay.elastic
        worst = max(worst, abs(total - start))
    if worst > 5.0 * spec.restitution_tolerance * start:
        raise spec.fail(
            prop,
            f"kinetic + stored energy strays {worst / start:.3%} from the "
            "energy the collision started with",
        )


@check("contact")
def check_damping_dissipates(spec: ContactSpec) -> None:
    """With contact damping the collision loses kinetic energy (restitution
    below 1), reports it as dvisc (>= 0 every step), and the loss matches."""
    prop = "energy lost with damping"
    bodies, start, speed = _collision(spec, damping=0.3)
    rebound = (bodies.v[1, 0] - bodies.v[0, 0]) / speed
    if not rebound < 1.0 - 2.0 * spec.restitution_tolerance:
        raise spec.fail(prop, f"with damping 0.3 of critical the restitution is {rebound:.6f}")
    negative = [r[7] for r in bodies.results if r[7] < -1e-15 * start]
    if negative:
        raise spec.fail(prop, f"dvisc negative in {len(negative)} steps (e.g. {negative[0]:.3g})")
    _require_balance(spec, prop, bodies, start, "a damped head-on collision")


@check("contact")
def check_coulomb_limit(spec: ContactSpec) -> None:
    """At a held overlap, steady tangential slip (turning once in 3D, then
    reversing) never makes |ft| exceed μ fn; the sliding flag is set when
    the force is at the limit; dslide >= 0; an oblique frictional collision
    balances kinetic energy against the dissipation reported."""
    prop = "Coulomb limit"
    mu = 0.5
    mparams = spec.mparams(0.0, mu)
    dt = STEP_FRACTION * spec.advised_step(mparams)
    hist = spec.history()
    overlap = 1e-3 * spec.radius
    slip = 2e-3 * overlap / dt  # per-step slip of 2e-3 of the overlap
    paths = [(0.0, slip, 0.0)] * 600 + [(0.0, 0.0, slip)] * 300 + [(0.0, -slip, 0.0)] * 900
    slid = False
    for k, vt in enumerate(paths):
        result = _force(spec, mparams, overlap, hist, dt, vt=vt)
        fn, ft, sliding, dslide = result[0], math.hypot(*result[1:4]), int(result[4]), result[6]
        limit = mu * fn
        if ft > limit * (1.0 + 1e-9) + 1e-300:
            raise spec.fail(prop, f"step {k}: |ft| = {ft:.9g} exceeds mu fn = {limit:.9g}")
        if abs(result[1]) > 1e-12 * max(ft, 1e-300):
            raise spec.fail(prop, f"step {k}: a tangential force along n ({result[1]:.3g})")
        if ft >= limit * (1.0 - 1e-9) and limit > 0 and not sliding:
            raise spec.fail(prop, f"step {k}: |ft| is at mu fn but the sliding flag is not set")
        # the flag below the limit, on the first straight path only: after a
        # turn an Iwan model's elements all slip while pointing apart
        if sliding and k < 600 and ft < limit * (1.0 - 1e-6):
            raise spec.fail(prop, f"step {k}: sliding at |ft| = {ft:.9g} < mu fn = {limit:.9g}")
        slid = slid or bool(sliding)
        if dslide < -1e-15 * limit * overlap:
            raise spec.fail(prop, f"step {k}: dslide = {dslide:.3g} < 0")
    if not slid:
        raise spec.fail(prop, f"{len(paths)} steps of slip of 2e-3 of the overlap never slid")
    bodies, start, _ = _collision(spec, friction=mu, oblique=2.0)
    if bodies.slide <= 0.0:
        raise spec.fail(prop, "an oblique frictional collision dissipated nothing by sliding")
    _require_balance(spec, prop, bodies, start, "an oblique frictional collision")


def _force(
    spec: ContactSpec, mparams, overlap, hist, dt, e=0, vn=0.0, vt=(0.0, 0.0, 0.0), n=(1.0, 0, 0)
):
    """``contact_force`` for a contact along ``n`` (x by default) between two of
    the spec's bodies."""
    return spec.kernels.contact_force(
        overlap,
        0.5 * spec.radius,
        spec.mass,
        spec.mass,
        vn,
        vt[0],
        vt[1],
        vt[2],
        float(n[0]),
        float(n[1]),
        float(n[2]),
        hist,
        e,
        dt,
        mparams,
    )


def _turning_normals(steps: int) -> np.ndarray:
    """(2·steps, 3) unit normals: from x, 30° about z in ``steps`` steps, then
    30° about the axis (1, 1, 0)/√2, out of the first plane (a pair of bodies
    orbiting, then tumbling, about each other)."""
    angles = np.radians(30.0) * np.arange(1, steps + 1) / steps
    first = np.column_stack([np.cos(angles), np.sin(angles), np.zeros(steps)])
    axis = np.array([1.0, 1.0, 0.0]) / math.sqrt(2.0)
    start = first[-1]
    # Rodrigues: start turned about axis by each angle
    cross = np.cross(axis, start)
    dot = float(axis @ start)
    second = (
        np.outer(np.cos(angles), start)
        + np.outer(np.sin(angles), cross)
        + np.outer(1.0 - np.cos(angles), axis * dot)
    )
    return np.vstack([first, second])


@check("contact")
def check_rotating_contact(spec: ContactSpec) -> None:
    """A contact whose two bodies turn together (they orbit, then tumble,
    about each other, 60° in all) with no slip between them: the stored
    tangential force turns with the contact. At every step it lies in the
    plane of the present normal, its magnitude and the stored energy stay
    what the slip gave them (a rigid turn stretches no spring), and fn is
    unchanged. A spring left in its old plane keeps a part along the new
    normal: a force no energy account holds (LAMMPS fixed one such bug in
    its granular history)."""
    prop = "tangential force turns with the contact"
    mparams = spec.mparams(0.0, 0.5)
    dt = STEP_FRACTION * spec.advised_step(mparams)
    hist = spec.history()
    overlap = 1e-3 * spec.radius
    slip = (0.0, 2e-3 * overlap / dt, 0.0)  # loads the spring to about a fifth of mu fn
    for _ in range(100):
        loaded = _force(spec, mparams, overlap, hist, dt, vt=slip)
    fn, ft0, energy0 = loaded[0], math.hypot(*loaded[1:4]), loaded[5]
    if not (ft0 > 0.05 * 0.5 * fn) or int(loaded[4]):
        raise spec.fail(prop, f"100 steps of slip gave |ft| = {ft0:.3g} (mu fn = {0.5 * fn:.3g})")
    for k, n in enumerate(_turning_normals(200)):
        result = _force(spec, mparams, overlap, hist, dt, n=n)
        ft = np.array(result[1:4])
        size = float(np.linalg.norm(ft))
        along = abs(float(ft @ n))
        degrees = 30.0 * (k + 1) / 200.0
        if along > 1e-9 * size:
            raise spec.fail(
                prop,
                f"after turning {degrees:.3g}° (step {k}) the tangential force has "
                f"{along / size:.3g} of its size along the new normal",
            )
        if abs(size - ft0) > 1e-6 * ft0 or abs(result[5] - energy0) > 1e-6 * abs(energy0):
            raise spec.fail(
                prop,
                f"a rigid turn of {degrees:.3g}° changed |ft| from {ft0:.9g} to {size:.9g} "
                f"and the stored energy from {energy0:.9g} to {result[5]:.9g}",
            )
        if abs(result[0] - fn) > 1e-12 * fn:
            raise spec.fail(prop, f"a rigid turn changed fn from {fn!r} to {result[0]!r}")


@check("contact")
def check_history_reset(spec: ContactSpec) -> None:
    """``reset_history(hist, e)`` clears row e of the model's columns and no
    other row; a contact formed again starts with no tangential force."""
    prop = "history reset"
    mparams = spec.mparams(0.0, 0.5)
    dt = STEP_FRACTION * spec.advised_step(mparams)
    hist = spec.history(3)
    overlap = 1e-3 * spec.radius
    slip = (0.0, 2e-3 * overlap / dt, 0.0)
    for e in range(3):
        for _ in range(50):
            _force(spec, mparams, overlap, hist, dt, e, vt=slip)
    size = int(spec.plugin.history_size)
    if not np.any(hist[1, :size] != 0.0):
        raise spec.fail(prop, "50 steps of tangential slip left the history row empty")
    before = hist.copy()
    spec.kernels.reset_history(hist, 1)
    if np.any(hist[1, :size] != 0.0):
        raise spec.fail(prop, f"reset_history left row 1 as {hist[1, :size].tolist()}")
    if not (np.array_equal(hist[0], before[0]) and np.array_equal(hist[2], before[2])):
        raise spec.fail(prop, "reset_history(hist, 1) changed other rows")
    ft = math.hypot(*_force(spec, mparams, overlap, hist, dt, 1)[1:4])
    if ft != 0.0:
        raise spec.fail(prop, f"a re-formed contact starts with a tangential force {ft:.3g}")


@check("contact")
def check_force_continuity(spec: ContactSpec) -> None:
    """The normal force and the stored energy go to zero with the overlap
    (no jump where the core starts and stops calling the model)."""
    prop = "force continuity at zero overlap"
    mparams = spec.mparams(0.0, 0.5)
    dt = STEP_FRACTION * spec.advised_step(mparams)
    ref = _force(spec, mparams, 1e-3 * spec.radius, spec.history(), dt)
    tiny = _force(spec, mparams, 1e-12 * spec.radius, spec.history(), dt)
    if not ref[0] > 0.0:
        raise spec.fail(prop, f"no normal force ({ref[0]!r}) at an overlap of 1e-3 R")
    if abs(tiny[0]) > 1e-6 * ref[0]:
        raise spec.fail(
            prop,
            f"fn = {tiny[0]:.6g} at an overlap of 1e-12 R, against "
            f"{ref[0]:.6g} at 1e-3 R: a jump at contact",
        )
    if abs(tiny[5]) > 1e-6 * abs(ref[5]) + 1e-300:
        raise spec.fail(prop, f"stored energy {tiny[5]:.6g} at an overlap of 1e-12 R")


@check("contact")
def check_stiffness(spec: ContactSpec) -> None:
    """kn and kt reported by the kernel are non-negative, kn is the slope
    dfn/dδ, and the plugin's ``stiffness`` agrees with the kernel's kn."""
    prop = "stiffness"
    mparams = spec.mparams(0.0, 0.5)
    dt = STEP_FRACTION * spec.advised_step(mparams)
    rcurv = 0.5 * spec.radius
    for overlap in np.geomspace(1e-5, 1e-2, 7) * spec.radius:
        result = _force(spec, mparams, overlap, spec.history(), dt)
        kn, kt = float(result[8]), float(result[9])
        if not (kn >= 0.0 and kt >= 0.0):
            raise spec.fail(prop, f"kn = {kn!r}, kt = {kt!r} at overlap {overlap:.3g}")
        step = 1e-6 * overlap
        up = _force(spec, mparams, overlap + step, spec.history(), dt)[0]
        down = _force(spec, mparams, overlap - step, spec.history(), dt)[0]
        slope = (up - down) / (2.0 * step)
        if abs(slope - kn) > 1e-4 * abs(slope):
            raise spec.fail(prop, f"kn = {kn:.9g} at overlap {overlap:.3g}, dfn/dδ = {slope:.9g}")
        given = float(spec.plugin.stiffness(mparams, overlap, rcurv))
        if not (given >= 0.0) or abs(given - kn) > 1e-9 * abs(kn):
            raise spec.fail(
                prop,
                f"stiffness(mparams, {overlap:.3g}, {rcurv}) = {given!r}, "
                f"the kernel reports kn = {kn!r}",
            )


@check("contact")
def check_time_step(spec: ContactSpec) -> None:
    """``critical_time_step`` is positive and grows with the mass;
    ``mass_for_time_step(dt)`` makes dt 0.8 of it; and a collision at the
    advised step itself stays stable (its energy bounded)."""
    prop = "time-step consistency"
    mparams = spec.mparams(0.0, 0.0)
    plugin, r = spec.plugin, spec.radius
    steps = [float(plugin.critical_time_step(m, r, mparams)) for m in (0.5, 1.0, 2.0)]
    if not all(s > 0 and math.isfinite(s) for s in steps) or not steps[0] < steps[1] < steps[2]:
        raise spec.fail(prop, f"critical_time_step for masses 0.5, 1, 2: {steps}")
    for dt in (1e-3 * steps[1], steps[1]):
        mass = float(plugin.mass_for_time_step(dt, r, mparams))
        advised = float(plugin.critical_time_step(mass, r, mparams))
        if not dt < advised or abs(dt / advised - 0.8) > 1e-9:
            raise spec.fail(
                prop,
                f"mass_for_time_step({dt:.6g}) = {mass:.6g}, for which the "
                f"advised step is {advised:.6g} (dt should be 0.8 of it)",
            )
    bodies, start, speed = _collision(spec, fraction=1.0)
    if not bodies.kinetic() < 1.5 * start:
        raise spec.fail(
            prop,
            f"a collision at the advised step gains energy: "
            f"{bodies.kinetic() / start:.3f} times what it started with",
        )


def check_contact_plugin(plugin, **spec) -> None:
    """Run every contact check on ``plugin`` (keywords: those of
    :class:`ContactSpec`). Raises AssertionError naming the plugin and each
    property it lacks."""
    check_plugin(plugin, ContactSpec, spec)
