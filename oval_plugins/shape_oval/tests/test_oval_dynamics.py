"""Ovals in motion: energy and angular momentum through collisions, spin from
off-centre contacts, and a LoadComp-like compression of OVAL's dense sample."""

from __future__ import annotations

import numpy as np
import pytest
from oval_helpers import ovals, reference_startfile, scene

from oval_core.api import Run, Segment, hookimpl, read_dfile


def fixed(steps, dt):
    return Segment(igoal=70, finalv=steps * dt, ipts=steps)


def kinetic(run):
    translation = 0.5 * np.sum(run.mass * (run.vel[:, :2] ** 2).sum(axis=1))
    rotation = 0.5 * np.sum(run.inertia[:, 2] * run.omega[:, 2] ** 2)
    return translation + rotation


def angular_momentum(run):
    x, v = run.pos, run.vel
    return float(np.sum(run.mass * (x[:, 0] * v[:, 1] - x[:, 1] * v[:, 0]))
                 + np.sum(run.inertia[:, 2] * run.omega[:, 2]))  # fmt: skip


def collide(dt, ratios=(0.6, 0.6), thetas=(20.0, -50.0), positions=((5.0, 5.0), (5.8, 5.3)),
            velocities=((0.01, 0.0), (-0.01, 0.0)), spins=(0.0, 0.0), beta=30.0,
            time=12.0):  # fmt: skip
    """Two ovals (half-width 0.5) collide, frictionless and undamped."""
    assembly = ovals([0.5, 0.5], ratios, positions, thetas, beta=beta, cell=20.0)
    steps = int(round(time / dt))
    run = Run(scene(assembly, [fixed(steps, dt)], dt=dt, frict=0.0))
    run.vel[:, :2] = velocities
    run.omega[:, 2] = spins
    before = (kinetic(run), angular_momentum(run), run.vel.copy())
    run.run()
    return run, before


def _energy_error(dt):
    run, (energy, _momentum, velocities) = collide(dt, spins=(0.003, -0.002))
    assert not np.allclose(run.vel, velocities)  # they did collide
    assert run.summary_start["contacts"] == 0 and run.n_contacts == 0  # and separated
    return abs(kinetic(run) / energy - 1.0)


def test_energy_is_conserved_in_frictionless_undamped_collisions():
    """Translational + rotational kinetic energy after the collision equals that
    before to 1e-5 (dt = 0.002, ~1200 steps per contact) and 1e-6 (dt = 0.001).
    (The error is O(dt²) with a factor that depends on where in a step the
    contact opens and closes, so it does not halve cleanly with dt.)"""
    assert _energy_error(0.002) < 1e-5
    assert _energy_error(0.001) < 1e-6


def test_off_centre_collision_spins_the_oval_and_keeps_angular_momentum():
    """A round oval strikes a flat oval (ratio 0.5) off its centre, frictionless:
    the normal force acts at the real contact point, not through the centre,
    so the flat oval turns (clockwise, hit from above on its right); total
    angular momentum Σ m x × v + I ω is unchanged."""
    run, (_energy, momentum, _v) = collide(
        0.004, ratios=(0.5, 1.0), thetas=(0.0, 0.0), positions=((5.0, 5.0), (5.35, 5.8)),
        velocities=((0.0, 0.0), (0.0, -0.02)), time=20.0,
    )  # fmt: skip
    assert run.omega[0, 2] < 0.0
    impulse_moment = run.mass[1] * 0.02 * 0.35
    assert abs(run.inertia[0, 2] * run.omega[0, 2]) > 0.05 * impulse_moment
    assert angular_momentum(run) == pytest.approx(momentum, rel=1e-12)


class Recorder:
    def __init__(self):
        self.records = []

    @hookimpl
    def oval_output(self, run, record):
        self.records.append(record)


def test_loadcomp_like_compression_of_the_dense_oval_sample():
    """Dovals_1002_2d: 20 steps to settle, then F22 at −5e-7 per step with σ11
    held (icontr 100000), algori 2, nloop1 3, auto time step and mass: both
    stresses compressive, σ22 rising, σ11 held, chi1 below 0.01."""
    segments = [fixed(20, 1.0),
                Segment(icontr="100000", defrat=(0.0, -5e-7, 0.0, 0.0, 0.0, 0.0), igoal=70,
                        finalv=200.0, ipts=50)]  # fmt: skip
    assembly = read_dfile(reference_startfile("Dovals_1002_2d"))
    run = Run(scene(assembly, segments, algori=2, nloop1=3, rho=0.0, pcrit=(0.05, 0.05, 0.0)))
    recorder = Recorder()
    run.registry.manager.register(recorder, name="recorder")
    run.run()
    start, end = recorder.records[1], recorder.records[-1]
    assert end["stress"][0, 0] < 0 and end["stress"][1, 1] < 0
    assert end["stress"][1, 1] < 1.3 * start["stress"][1, 1]
    assert end["stress"][0, 0] == pytest.approx(start["stress"][0, 0], rel=0.01)
    assert end["chi1"] < 0.01
    assert end["ntacts"] > 2000
    assert end["energy_residual"] < 0.01
