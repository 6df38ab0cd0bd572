"""The rotational kinetic energy of ovoids is ½ ωᵀ R I Rᵀ ω: the principal
moments hold in each body's frame, not along the world axes.

A free prolate ovoid spun about a world axis that is none of its principal
axes keeps its energy and angular momentum exactly (the integrator's free
rotor is exact); the run's knrgy must say so and agree with the energy from
the world inertia tensor I_t (1 − a aᵀ) + I_a a aᵀ. Reading the body moments
along the world axes (½ Σ I_k ω_k², world ω) gives another number at the
start and one that changes while the body precesses: an energy residual of
the order of the energy itself."""

import numpy as np
import pytest

from oval_core.api import Assembly, RunParameters, Scene, Segment, hookimpl
from oval_core.run import Run


class Recorder:
    def __init__(self):
        self.records = []

    @hookimpl
    def oval_output(self, run, record):
        self.records.append(record)


def free_ovoids(gammas_degrees, ratio=1.6, steps=400, every=100, frict=0.5, positions=None):
    """Ovoids of half-width 0.5 far apart in a periodic cube of side 100,
    axes at (γ1, γ2) degrees; a run of ``steps`` steps, nothing deformed."""
    gamma = np.asarray(gammas_degrees, dtype=float).reshape(-1, 2)
    n = gamma.shape[0]
    if positions is None:
        positions = np.column_stack([np.arange(n) * 20.0 + 10.0, np.full(n, 50.0),
                                     np.full(n, 50.0)])  # fmt: skip
    assembly = Assembly(kshape=5, dim=3, xcell=np.eye(3) * 100.0,
                        shape_params=np.column_stack([np.full(n, 0.5), np.full(n, ratio)]),
                        positions=positions, orientations=gamma, beta=45.0,
                        source="<test>")  # fmt: skip
    params = RunParameters(algori=1, kn=1.0, kratio=1.0, frict=frict, sep=0.4,
                           pcrit=(0.0, 0.0, 0.0), rho=1.0, dt=0.0, iupdtm=200)  # fmt: skip
    scene = Scene(name="free", params=params,
                  segments=[Segment(igoal=70, finalv=float(steps), ipts=every)],
                  assembly=assembly,
                  plugins={"shape": "ovoid", "contact": "linear", "boundary": "periodic",
                           "control": "servo", "writers": []})  # fmt: skip
    return Run(scene)


def axes(orient):
    w, x, y, z = np.asarray(orient).T
    return np.column_stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])


def world_inertia(run):
    """(n, 3, 3) I_t (1 − a aᵀ) + I_a a aᵀ of each body, from its axis a."""
    a = axes(run.orient)
    i_t, i_a = run.inertia[:, 0], run.inertia[:, 2]
    outer = np.einsum("ni,nj->nij", a, a)
    return i_t[:, None, None] * (np.eye(3) - outer) + i_a[:, None, None] * outer


def spun_run(steps=400):
    # axis a along x and in the x–y diagonal: ω = (1, 0.3, 1)/10 is on neither a
    run = free_ovoids([(90.0, 0.0), (90.0, 45.0)], steps=steps)
    run.omega[:] = np.array([0.1, 0.03, 0.1])
    recorder = Recorder()
    run.registry.manager.register(recorder, name="recorder")
    momentum = np.einsum("nij,nj->ni", world_inertia(run), run.omega)
    energy = 0.5 * np.einsum("ni,ni->", momentum, run.omega) / run.V0
    run.run()
    return run, recorder.records, momentum, energy


def test_free_prolate_spinning_off_its_axes_keeps_the_energy_the_world_tensor_gives():
    run, records, momentum, energy = spun_run()
    assert run.inertia[0, 2] < run.inertia[0, 0]  # prolate: a different axial moment
    assert run.knrgy0 == pytest.approx(energy, rel=1e-13)
    for record in records:
        assert record["knrgy"] == pytest.approx(energy, rel=1e-12)
        assert record["energy_residual"] < 1e-12
    # the body precessed: ω (world) moved while L = I_world ω stayed
    now = np.einsum("nij,nj->ni", world_inertia(run), run.omega)
    assert np.abs(run.omega - np.array([0.1, 0.03, 0.1])).max() > 1e-3
    assert now == pytest.approx(momentum, rel=1e-12, abs=1e-15)


def test_the_world_axis_reading_would_not_balance():
    """The check above has teeth: ½ Σ I_k ω_k² with the world components of
    ω is another energy at the start and drifts as the body precesses."""
    run, records, _momentum, energy = spun_run()
    naive = 0.5 * np.sum(run.inertia * run.omega**2) / run.V0
    assert abs(naive - energy) > 0.01 * energy


def test_aligned_ovoid_and_spheres_keep_the_plain_sum():
    """With the axis along x3 the body and world frames agree: the same
    energy as ½ Σ I_k ω_k² (and a sphere scene takes that sum as it is)."""
    run = free_ovoids([(0.0, 0.0)], steps=10, every=10)
    run.omega[:] = np.array([0.1, 0.03, 0.1])
    plain = 0.5 * np.sum(run.inertia * run.omega**2) / run.V0
    run.run()
    assert run.knrgy0 == pytest.approx(plain, rel=1e-14)


def test_a_frictionless_oblique_collision_balances_its_energy():
    """Two spinning prolate ovoids at crossed axes hit off-centre: the contact
    force has a lever arm, so the torque turns kinetic energy of translation
    into rotation about non-principal world axes and back. Without friction
    or damping, work 0 = Δpnrgy + Δknrgy to the time step's order (measured
    5e-5; ½ Σ I_k ω_k² along the world axes gave 8e-2)."""
    positions = np.array([[50.0, 50.0, 50.0], [51.75, 50.35, 50.2]])
    run = free_ovoids([(60.0, 20.0), (120.0, -70.0)], steps=3000, every=100, frict=0.0,
                      positions=positions)  # fmt: skip
    run.vel[0], run.vel[1] = [2e-3, 0.0, 0.0], [-2e-3, 0.0, 0.0]
    run.omega[0] = [0.0, 2e-3, 1e-3]
    recorder = Recorder()
    run.registry.manager.register(recorder, name="recorder")
    run.run()
    first, last = recorder.records[0], recorder.records[-1]
    translational = 0.5 * np.sum(run.mass * np.sum(run.vel**2, axis=1)) / run.V0
    assert translational < 0.95 * first["knrgy"]  # they hit, and the spins took some
    assert last["pnrgy"] < 1e-3 * first["knrgy"]  # and parted
    assert max(r["energy_residual"] for r in recorder.records) < 1e-3


def test_spheres_take_the_world_components_as_they_are():
    """Spheres (and disks) skip the turn: the same arrays, so the same bits."""
    assembly = Assembly(kshape=4, dim=3, xcell=np.eye(3) * 100.0,
                        shape_params=np.array([[0.5], [0.6]]),
                        positions=np.array([[10.0, 50.0, 50.0], [30.0, 50.0, 50.0]]),
                        orientations=np.zeros((2, 0)), source="<test>")  # fmt: skip
    params = RunParameters(algori=1, kn=1.0, kratio=1.0, frict=0.5, sep=0.4,
                           pcrit=(0.0, 0.0, 0.0), rho=1.0, dt=0.0, iupdtm=200)  # fmt: skip
    run = Run(Scene(name="spheres", params=params, segments=[Segment(igoal=70, finalv=1.0)],
                    assembly=assembly,
                    plugins={"shape": "sphere", "contact": "linear", "boundary": "periodic",
                             "control": "servo", "writers": []}))  # fmt: skip
    assert run.body_frame(run.omega) is run.omega
    assert run.body_frame(run.torque) is run.torque
