"""Time integration against analytic two-body results, and the neighbour
search never letting fast particles pass through each other."""

import math

import numpy as np
import pytest
from conftest import disks, fixed, scene, spheres

from oval_core.run import Run


def head_on(speed, dt, steps, frict=0.0, pcrit=(0.0, 0.0, 0.0), gap=0.05, **kw):
    """Two disks of radius 0.5 approaching along x at relative ``speed``."""
    a = disks(
        [0.5, 0.5], [[5.0 - 0.5 - gap / 2, 5.0], [5.0 + 0.5 + gap / 2, 5.0]], [[20, 0], [0, 20]]
    )
    run = Run(scene(a, [fixed(steps, dt, ipts=steps)], dt=dt, frict=frict, pcrit=pcrit, **kw))
    run.vel[0, 0] = speed / 2
    run.vel[1, 0] = -speed / 2
    return run


def test_linear_normal_impact_duration_and_restitution():
    """Undamped linear contact: duration π·sqrt(m*/k), restitution 1."""
    dt = 0.002
    run = head_on(speed=0.01, dt=dt, steps=1, gap=0.0)
    kernel = run.kernel
    k = run.mparams[0]  # stiffness against the overlap (OVAL kn / 2)
    m_eff = run.mass[0] * run.mass[1] / (run.mass[0] + run.mass[1])
    expected = math.pi * math.sqrt(m_eff / k)
    run._start_segment(1, run.scene.segments[0])
    run.hold_for(10**9)
    in_contact = 0
    steps = 0
    was = False
    while steps < 20000:
        status, done = run.advance(1)
        if status == kernel.REBUILD:
            run._rebuild()
            continue
        steps += 1
        touching = run.n_contacts > 0
        if touching:
            in_contact += 1
            was = True
        elif was:
            break
    duration = in_contact * dt
    assert duration == pytest.approx(expected, rel=0.01)
    restitution = (run.vel[1, 0] - run.vel[0, 0]) / 0.01
    assert restitution == pytest.approx(1.0, abs=1e-3)


def test_contact_damping_reduces_restitution():
    dt = 0.002
    runs = {}
    for damping in (0.0, 0.2):
        run = head_on(speed=0.01, dt=dt, steps=4000, gap=0.0, pcrit=(0.0, 0.0, damping))
        run.run()
        runs[damping] = (run.vel[1, 0] - run.vel[0, 0]) / 0.01
    assert runs[0.0] == pytest.approx(1.0, abs=1e-3)
    # a dashpot of damping ratio ζ gives e = exp(-πζ/sqrt(1-ζ²)); the dashpot
    # here acts on the overlap rate, so expect about that value
    zeta = 0.2
    assert runs[0.2] == pytest.approx(math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), abs=0.05)


def _collision_energy_error(dt):
    run = head_on(speed=0.02, dt=dt, steps=int(15 / dt), gap=0.1)
    energy_before = 0.5 * np.sum(run.mass * (run.vel**2).sum(axis=1))
    run.run()
    energy_after = 0.5 * np.sum(run.mass * (run.vel**2).sum(axis=1))
    return abs(energy_after / energy_before - 1.0)


def test_energy_is_conserved_in_frictionless_undamped_collisions():
    """Leapfrog conserves the collision energy to O(dt²): error below 1e-5 at
    550 steps per contact, and about 4× smaller when dt is halved."""
    coarse = _collision_energy_error(0.005)
    fine = _collision_energy_error(0.0025)
    assert coarse < 1e-5
    assert 2.5 < coarse / fine < 6.0


def test_oblique_impact_slides_with_coulomb_limit():
    """A grazing impact with friction: the tangential force never exceeds μ·fn,
    the contact slides, and friction spins both disks the same way."""
    a = disks([0.5, 0.5], [[4.5, 5.0], [5.5, 5.6]], [[20, 0], [0, 20]])
    run = Run(scene(a, [fixed(1, 0.002)], dt=0.002, frict=0.3))
    run.vel[0] = [0.02, 0.05, 0.0]
    run.vel[1] = [-0.02, -0.05, 0.0]
    run._start_segment(1, run.scene.segments[0])
    run.hold_for(10**9)
    ratios = []
    slid = False
    for _ in range(3000):
        status, _done = run.advance(1)
        if status == run.kernel.REBUILD:
            run._rebuild()
            continue
        c = run.contacts()
        if c.size:
            fn = run.cfn[c[0]]
            ft = np.linalg.norm(run.cft[c[0]])
            if fn > 0:
                ratios.append(ft / fn)
            slid |= run.cflag[c[0]] == 2
    assert ratios, "the particles never touched"
    assert max(ratios) <= 0.3 * (1 + 1e-9)
    assert slid
    # friction turns both disks the same way (they roll against each other)
    assert run.omega[0, 2] * run.omega[1, 2] > 0


@pytest.mark.parametrize("dim", [2, 3])
def test_fast_particles_never_pass_through_each_other(dim):
    """Closing their gap by 0.04 per step, faster than the skin (0.025), the
    pair must still collide: the list rebuilds as they go."""
    dt = 0.03
    speed = 0.04 / dt
    if dim == 2:
        a = disks([0.5, 0.5], [[3.0, 5.0], [7.0, 5.0]], [[20, 0], [0, 20]])
    else:
        a = spheres([0.5, 0.5], [[3.0, 5.0, 5.0], [7.0, 5.0, 5.0]], np.eye(3) * 20)
    run = Run(scene(a, [fixed(200, dt, ipts=200)], dt=dt, kn=70.0, frict=0.0, sep=0.05))
    run.vel[0, 0] = speed / 2
    run.vel[1, 0] = -speed / 2
    run.run()
    # they bounced: still in order along x, moving apart
    assert run.pos[0, 0] < run.pos[1, 0]
    assert run.vel[0, 0] < 0 < run.vel[1, 0]


def test_too_fast_is_refused_with_a_restart_file(tmp_path):
    from oval_core.errors import SimulationError

    a = disks([0.5, 0.5], [[3.0, 5.0], [7.0, 5.0]], [[20, 0], [0, 20]])
    run = Run(scene(a, [fixed(20, 0.1)], dt=0.1, kn=1.0), out_dir=tmp_path)
    run.vel[0, 0] = 10.0  # 1 radius per step
    with pytest.raises(SimulationError, match="moved more than half the smallest radius") as err:
        run.run()
    assert err.value.restart_file
    assert (tmp_path / "Ctest.emergency").exists()


def test_a_gas_whose_energy_budget_round_off_has_eaten_is_no_runaway(tmp_path):
    """A gas at rest but for round-off (particles drifting 10⁻¹² of a radius
    per step) whose budget, the start's energy plus the boundary work, has
    come to nothing: the guard waits for a kinetic energy that means motion
    (oval pack's frictionless gas stopped here at p ≈ 1e-15, issue 18 item 9)."""
    from oval_core.kernels.slots import A_WORK

    a = disks([0.5, 0.5], [[3.0, 5.0], [7.0, 5.0]], [[20, 0], [0, 20]])
    run = Run(scene(a, [fixed(50)], frict=0.0, rho=1.0), out_dir=tmp_path)
    run.vel[0, 1] = 1e-12 * 0.5 / run.dt
    run.vel[1, 1] = -run.vel[0, 1]
    run.acc[A_WORK] = -0.5 * float(np.sum(run.mass * np.sum(run.vel**2, axis=1)))
    run.run()
    assert run.time > 49.0  # the whole segment ran


def test_runaway_kinetic_energy_stops_the_run_with_a_restart_file(tmp_path):
    """An unstable step (stiffness raised 400× behind the time-step check): the
    kinetic energy soon exceeds all the energy the run was given, long before
    the overlaps run away; the guard names the cause."""
    from oval_core.errors import SimulationError

    d = 0.996
    pos = [[(a + 0.5) * d, (b + 0.5) * d] for a in range(4) for b in range(4)]
    a = disks([0.5] * 16, pos, [[4 * d, 0], [0, 4 * d]])
    run = Run(scene(a, [fixed(500, ipts=100)], frict=0.0, rho=1.0), out_dir=tmp_path)
    run.mparams[0] *= 400.0
    with pytest.raises(SimulationError, match="kinetic energy grew beyond") as err:
        run.run()
    assert "time step is too large" in str(err.value)
    assert (tmp_path / "Ctest.emergency").exists()
