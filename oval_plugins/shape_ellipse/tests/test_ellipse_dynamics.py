"""Ellipses in motion: energy and angular momentum through collisions, spin
from off-centre contacts, and a small assembly compressed in a run."""

from __future__ import annotations

import numpy as np
import pytest
from ellipse_helpers import ellipses, scene

from oval_core.api import Run, Segment, hookimpl
from oval_plugins.shape_ellipse import Ellipse


def fixed(steps, dt):
    return Segment(igoal=70, finalv=steps * dt, ipts=steps)


def kinetic(run):
    translation = 0.5 * np.sum(run.mass * (run.vel[:, :2] ** 2).sum(axis=1))
    return translation + 0.5 * np.sum(run.inertia[:, 2] * run.omega[:, 2] ** 2)


def angular_momentum(run):
    x, v = run.pos, run.vel
    return float(np.sum(run.mass * (x[:, 0] * v[:, 1] - x[:, 1] * v[:, 0]))
                 + np.sum(run.inertia[:, 2] * run.omega[:, 2]))  # fmt: skip


def collide(dt, ratios=(0.5, 0.5), thetas=(20.0, -50.0), positions=((5.0, 5.0), (5.75, 5.3)),
            velocities=((0.01, 0.0), (-0.01, 0.0)), spins=(0.0, 0.0), time=12.0):  # fmt: skip
    """Two ellipses (major radius 0.5) collide, frictionless and undamped."""
    assembly = ellipses([0.5, 0.5], ratios, positions, thetas, cell=20.0)
    steps = int(round(time / dt))
    run = Run(scene(assembly, [fixed(steps, dt)], dt=dt, frict=0.0))
    assert run.summary_start["contacts"] == 0
    run.vel[:, :2] = velocities
    run.omega[:, 2] = spins
    before = (kinetic(run), angular_momentum(run), run.vel.copy())
    run.run()
    return run, before


def _energy_error(dt):
    run, (energy, _momentum, velocities) = collide(dt, spins=(0.003, -0.002))
    assert not np.allclose(run.vel, velocities)  # they did collide
    assert run.n_contacts == 0  # and separated
    assert Ellipse.solver_counts(run.shape_data) == {"deep": 0, "capped": 0}
    return abs(kinetic(run) / energy - 1.0)


def test_energy_is_conserved_in_frictionless_undamped_collisions():
    """Kinetic energy (translation + rotation) after the collision equals that
    before to 1e-5 at dt = 0.002 and 1e-6 at dt = 0.001."""
    assert _energy_error(0.002) < 1e-5
    assert _energy_error(0.001) < 1e-6


def test_off_centre_collision_spins_the_ellipse_and_keeps_angular_momentum():
    """A round ellipse (ratio 1) strikes a flat one (ratio 0.4) off its centre,
    frictionless: the flat one turns clockwise (hit from above on its right),
    and Σ m x × v + I ω is unchanged."""
    run, (_energy, momentum, _v) = collide(
        0.004, ratios=(0.4, 1.0), thetas=(0.0, 0.0), positions=((5.0, 5.0), (5.3, 5.8)),
        velocities=((0.0, 0.0), (0.0, -0.02)), time=20.0,
    )  # fmt: skip
    assert run.omega[0, 2] < 0.0
    impulse_moment = run.mass[1] * 0.02 * 0.3
    assert abs(run.inertia[0, 2] * run.omega[0, 2]) > 0.05 * impulse_moment
    assert angular_momentum(run) == pytest.approx(momentum, rel=1e-12)


class Recorder:
    def __init__(self):
        self.records = []

    @hookimpl
    def oval_output(self, run, record):
        self.records.append(record)


def test_a_lattice_of_ellipses_compresses_without_trouble():
    """36 ellipses (ratio 0.6) on a slightly overlapping lattice, compressed in
    x2 with σ11 held (algori 2): compressive stresses, the σ22 load grows,
    balance (chi1) below 0.01 at the end, no solve outside its proven range."""
    n, a, ratio = 6, 0.5, 0.6
    spacing = (2 * a - 2e-3, 2 * a * ratio - 2e-3)
    positions = [[(p + 0.5) * spacing[0], (q + 0.5) * spacing[1]] for p in range(n)
                 for q in range(n)]  # fmt: skip
    assembly = ellipses([a] * n * n, ratio, positions, 0.0, cell=1.0)
    assembly.xcell[0, 0] = n * spacing[0]
    assembly.xcell[1, 1] = n * spacing[1]
    segments = [fixed(20, 1.0),
                Segment(icontr="100000", defrat=(0.0, -5e-6, 0.0, 0.0, 0.0, 0.0), igoal=70,
                        finalv=300.0, ipts=100)]  # fmt: skip
    run = Run(scene(assembly, segments, algori=2, nloop1=3, rho=0.0, pcrit=(0.05, 0.05, 0.0)))
    recorder = Recorder()
    run.registry.manager.register(recorder, name="recorder")
    run.run()
    start, end = recorder.records[1], recorder.records[-1]
    assert end["stress"][0, 0] < 0 and end["stress"][1, 1] < 0
    assert end["stress"][1, 1] < 1.2 * start["stress"][1, 1]
    assert end["chi1"] < 0.01
    assert Ellipse.solver_counts(run.shape_data) == {"deep": 0, "capped": 0}
