"""Control of the path (manual §8.1–8.2): icontr digits, igoal forms, krotat,
damping, random velocities, the dt/rho rules, algori = 2."""

import math

import numpy as np
import pytest
from conftest import disks, fixed, reference_startfile, scene, spheres

from oval_core.errors import InputError, SimulationError
from oval_core.formats.dfile import read_dfile
from oval_core.hookspecs import hookimpl
from oval_core.run import Run
from oval_core.scene import Segment


class Recorder:
    """Keeps every macro record of a run."""

    def __init__(self):
        self.records = []

    @hookimpl
    def oval_output(self, run, record):
        self.records.append(record)


def recorded(run):
    rec = Recorder()
    run.registry.manager.register(rec, name="recorder")
    return rec


def lattice(n=6, overlap=0.004, shear=0.0):
    """A square lattice of n×n equal disks (r = 0.5), each slightly overlapping."""
    d = 1.0 - overlap
    pos = [[(a + 0.5) * d + shear * (b + 0.5) * d, (b + 0.5) * d] for a in range(n)
           for b in range(n)]  # fmt: skip
    return disks([0.5] * (n * n), pos, [[n * d, shear * n * d], [0, n * d]])


def dense(name="Dcircls_1002_2"):
    return read_dfile(reference_startfile(name))


# --------------------------------------------------------------- stress control
@pytest.mark.parametrize("digit", [0, 1, 3])  # components 11, 22, 12 of a 2D cell
def test_each_stress_digit_holds_its_component(digit):
    """Hold one stress component at its start value while the cell is
    compressed in another: psi stays small and the held component stays put."""
    icontr = ["0"] * 6
    icontr[digit] = "1"
    rates = [0.0] * 6
    drive = 1 if digit != 1 else 0  # compress along x2, or along x1 when σ22 is held
    rates[drive] = -2e-6
    segments = [fixed(20, ipts=20), Segment(icontr="".join(icontr), defrat=tuple(rates),
                                            igoal=70, finalv=600.0, ipts=100)]  # fmt: skip
    run = Run(scene(dense(), segments, algori=2, nloop1=3, rho=0.0, pcrit=(0.05, 0.05, 0.0)))
    rec = recorded(run)
    run.run()
    start = rec.records[1]["stress"]
    end = rec.records[-1]["stress"]
    r, s = [(0, 0), (1, 1), None, (0, 1)][digit]
    p = abs(np.trace(end[:2, :2]) / 2)
    assert abs(end[r, s] - start[r, s]) < 2e-3 * p
    assert rec.records[-1]["psi"] < 1e-3
    # the driven component did change
    d = [(0, 0), (1, 1)][drive]
    assert end[d] < start[d] - 0.05 * abs(start[d])


def test_stress_rate_moves_the_target():
    """A stress rate: σ11 follows target(t) = σ11(start) + rate·t."""
    rate = -2e-8
    segments = [fixed(20, ipts=20),
                Segment(icontr="110000", defrat=(rate, 0, 0, 0, 0, 0), igoal=70,
                        finalv=1000.0, ipts=250)]  # fmt: skip
    run = Run(scene(dense(), segments, algori=2, nloop1=3, rho=0.0, pcrit=(0.05, 0.05, 0.0)))
    rec = recorded(run)
    run.run()
    s0 = rec.records[1]["stress"]
    t0 = rec.records[1]["timer"]
    for r in rec.records[2:]:
        expected = s0[0, 0] + rate * (r["timer"] - t0)
        assert r["stress"][0, 0] == pytest.approx(expected, rel=2e-3)
        assert r["stress"][1, 1] == pytest.approx(s0[1, 1], rel=2e-3)


def test_servo_follows_a_stiffening_assembly_without_overshoot():
    """Isotropic stress ramp to ten times the start pressure: the assembly
    stiffens (more contacts, larger overlaps), the servo keeps up."""
    a = dense()
    run0 = Run(scene(a))
    p0 = -np.trace(run0.macro()["stress"][:2, :2]) / 2
    rate = -9 * p0 / 2000.0
    segments = [fixed(20, ipts=20),
                Segment(icontr="110000", defrat=(rate, rate, 0, 0, 0, 0), igoal=70,
                        finalv=2000.0, ipts=200)]  # fmt: skip
    run = Run(scene(a, segments, algori=2, nloop1=3, rho=0.0, pcrit=(0.05, 0.05, 0.0),
                    frict=0.0))  # fmt: skip
    rec = recorded(run)
    run.run()
    final = rec.records[-1]
    assert -final["stress"][0, 0] == pytest.approx(-rec.records[1]["stress"][0, 0] + 9 * p0,
                                                   rel=1e-2)  # fmt: skip
    assert max(r["psi"] for r in rec.records[2:]) < 1e-2


def test_3d_stress_digits_33_and_plane_strain():
    """3D LoadComp-like: σ11 and σ33 held, F22 compressed."""
    segments = [fixed(20, ipts=20),
                Segment(icontr="101000", defrat=(0, -2e-6, 0, 0, 0, 0), igoal=70,
                        finalv=300.0, ipts=100)]  # fmt: skip
    run = Run(scene(dense("Dsphere_1800"), segments, algori=2, nloop1=3, rho=0.0,
                    pcrit=(0.05, 0.05, 0.0)))  # fmt: skip
    rec = recorded(run)
    run.run()
    start, end = rec.records[1]["stress"], rec.records[-1]["stress"]
    assert end[0, 0] == pytest.approx(start[0, 0], rel=2e-3)
    assert end[2, 2] == pytest.approx(start[2, 2], rel=2e-3)
    assert end[1, 1] < start[1, 1]
    assert run.F[1, 1] == pytest.approx(1 - 300 * 2e-6)


def test_gaseous_assembly_refuses_stress_control():
    rng = np.random.default_rng(0)
    gas = disks([0.1] * 10, rng.uniform(0, 10, (10, 2)), [[10, 0], [0, 10]])
    run = Run(scene(gas, [Segment(icontr="100000", igoal=70, finalv=5.0, ipts=5)]))
    with pytest.raises(SimulationError, match="no contacts"):
        run.run()


# ------------------------------------------------------------------------ igoal
def igoal_run(igoal, finalv, rates, icontr="000000"):
    segment = Segment(icontr=icontr, defrat=rates, igoal=igoal, finalv=finalv, ipts=1)
    run = Run(scene(lattice(), [segment], frict=0.0, rho=10.0, dt=0.0))
    rec = recorded(run)
    run.run()
    return run, rec.records


def test_igoal_fixed_duration_counts_time_steps():
    run, records = igoal_run(74, 7.5, (0,) * 6)  # any second digit: 70-79 mean time
    assert records[-1]["timer"] == pytest.approx(round(7.5 / run.dt) * run.dt)


@pytest.mark.parametrize(("igoal", "finalv", "rates"), [
    (20, 0.999, (0, -1e-4, 0, 0, 0, 0)),   # F22 decreasing through 0.999
    (10, 1.001, (1e-4, 0, 0, 0, 0, 0)),    # F11 increasing through 1.001
    (40, 0.0005, (0, 0, 0, 1e-4, 0, 0)),   # F12 increasing through 0.0005
])  # fmt: skip
def test_igoal_deformation_crossing_from_either_side(igoal, finalv, rates):
    run, records = igoal_run(igoal, finalv, rates)
    r, s = {1: (0, 0), 2: (1, 1), 4: (0, 1)}[igoal // 10]
    value = run.F[r, s]
    step = abs(sum(rates)) * run.dt
    start = 1.0 if r == s else 0.0
    assert (value - finalv) * (start - finalv) <= 0  # crossed
    assert abs(value - finalv) <= step * (1 + 1e-9)  # and stopped on the step that crossed


def test_igoal_stress_crossing():
    """igoal 21: stop when σ22 crosses finalv; compressing makes it more negative."""
    run0 = Run(scene(lattice(), frict=0.0, rho=10.0))
    s22 = run0.macro()["stress"][1, 1]
    finalv = 1.5 * s22
    run, records = igoal_run(21, finalv, (0, -2e-5, 0, 0, 0, 0))
    # the stress of a step is known at the next step's contact evaluation, so
    # the segment ends within one step of the crossing
    assert records[-1]["stress"][1, 1] <= finalv
    assert records[-3]["stress"][1, 1] > finalv
    assert len(records) > 10


def test_igoal_for_a_component_the_cell_lacks_is_refused():
    with pytest.raises(InputError, match="igoal 30.*33"):
        igoal_run(30, 1.0, (0,) * 6)


# ----------------------------------------------------------------------- krotat
@pytest.mark.parametrize("krotat", [0, 1, 2, 3])
def test_krotat_restrains_rotations_translations_or_both(krotat):
    segment = Segment(icontr="000000", defrat=(0, 0, 0, 2e-5, 0, 0), igoal=70, finalv=50.0,
                      ipts=50, krotat=krotat)  # fmt: skip
    rng = np.random.default_rng(5)
    a = lattice()
    a.positions[:, :2] += rng.normal(0, 0.01, (36, 2))  # an irregular lattice moves
    run = Run(scene(a, [segment], frict=0.5, rho=10.0))
    x0 = run.pos.copy()
    run.run()
    spin = 0.5 * (0.0 - 2e-5)  # mean-field spin of simple shear F12: w = (L21 - L12)/2
    fluctuation = run.pos - x0 @ (run.F.T)  # motion beyond the mean field
    if krotat in (1, 3):
        assert np.allclose(run.omega[:, 2], spin, atol=1e-15)
    else:
        assert np.ptp(run.omega[:, 2]) > 0
    if krotat in (2, 3):
        assert np.abs(fluctuation).max() < 1e-12
    else:
        assert np.abs(fluctuation).max() > 1e-9


# ---------------------------------------------------------------------- damping
def damped_run(pcrit, frict=0.5):
    a = lattice()
    run = Run(scene(a, [fixed(300, ipts=300, defrat=(0, -2e-5, 0, 1e-5, 0, 0))], frict=frict,
                    pcrit=pcrit, rho=10.0))  # fmt: skip
    rng = np.random.default_rng(2)
    run.vel[:, :2] = rng.normal(0, 1e-4, (run.n, 2))
    run.omega[:, 2] = rng.normal(0, 1e-4, run.n)
    rec = recorded(run)
    run.run()
    return rec.records[-1]


def test_each_damping_term_dissipates_only_when_on():
    none = damped_run((0, 0, 0))
    assert none["viscbt"] == 0 and none["viscct"] == 0
    translational = damped_run((0.1, 0, 0))
    rotational = damped_run((0, 0.1, 0))
    contact = damped_run((0, 0, 0.1))
    assert translational["viscbt"] > 0 and translational["viscct"] == 0
    assert rotational["viscbt"] > 0 and rotational["viscct"] == 0
    assert contact["viscct"] > 0 and contact["viscbt"] == 0
    assert contact["chi3"] > 0 and translational["chi4"] > 0
    assert none["chi3"] == 0 and none["chi4"] == 0


def test_contact_damping_is_off_while_sliding():
    """With frictionless contacts... with μ tiny every contact slides: no contact
    damping energy is spent on the tangential part, only on the normal one."""
    sliding = damped_run((0, 0, 0.1), frict=1e-6)
    sticking = damped_run((0, 0, 0.1), frict=10.0)
    assert sliding["viscct"] < sticking["viscct"]


# ------------------------------------------------------------ random velocities
@pytest.mark.parametrize("dim", [2, 3])
def test_rmsvel_gives_zero_momentum_and_angular_momentum(dim):
    rng = np.random.default_rng(1)
    points = []
    size = 20 if dim == 2 else 10
    while len(points) < 60:
        p = rng.uniform(0, size, dim)
        gaps = [np.linalg.norm((p - q) - size * np.round((p - q) / size)) for q in points]
        if all(g > 1.1 for g in gaps):
            points.append(p)
    points = np.array(points)
    if dim == 2:
        a = disks([0.5] * 60, points, [[size, 0], [0, size]])
    else:
        a = spheres([0.5] * 60, points, np.eye(3) * size)
    run = Run(scene(a, rmsvel=0.01, xseed=0.64))
    m, v, w = run.mass, run.vel, run.omega
    r = run.pos - (m[:, None] * run.pos).sum(axis=0) / m.sum()
    assert math.sqrt(np.mean((v**2).sum(axis=1))) == pytest.approx(0.01)
    assert np.abs((m[:, None] * v).sum(axis=0)).max() < 1e-15
    angular = (m[:, None] * np.cross(r, v)).sum(axis=0) + (run.inertia * w).sum(axis=0)
    assert np.abs(angular).max() < 1e-15
    spin = math.sqrt(np.mean((w**2).sum(axis=1))) * run.radius.mean() / 0.01
    assert 0.07 < spin < 0.13  # about 10 % of rmsvel / mean radius
    # the same seed gives the same velocities
    again = Run(scene(a, rmsvel=0.01, xseed=0.64))
    assert np.array_equal(again.vel, run.vel)
    other = Run(scene(a, rmsvel=0.01, xseed=0.65))
    assert not np.array_equal(other.vel, run.vel)


def test_rmsvel_needs_algori_1():
    with pytest.raises(InputError, match="algori = 1"):
        Run(scene(lattice(), rmsvel=0.01, algori=2))


# ---------------------------------------------------------------- dt and rho
def test_the_four_dt_rho_rules():
    a = lattice()
    both = Run(scene(a, dt=0.1, rho=10.0))
    assert both.dt == 0.1 and both.rho == 10.0
    auto_dt = Run(scene(a, dt=0.0, rho=10.0))
    assert auto_dt.dt == pytest.approx(0.8 * auto_dt.dt_max)
    assert auto_dt.rho == 10.0
    auto_rho = Run(scene(a, dt=0.3, rho=0.0))
    assert auto_rho.dt == 0.3
    assert auto_rho.dt == pytest.approx(0.8 * auto_rho.dt_max)
    neither = Run(scene(a, dt=0.0, rho=0.0))
    assert neither.dt == 1.0
    assert neither.dt_max == pytest.approx(1.25)
    with pytest.raises(InputError, match="exceeds the maximum advised"):
        Run(scene(a, dt=1.01 * both.dt_max, rho=10.0))
    assert Run(scene(a, dt=0.99 * both.dt_max, rho=10.0)).dt < both.dt_max


# ---------------------------------------------------------------------- algori 2
def test_algori2_cycles_between_nloop1_and_101():
    segments = [fixed(10, ipts=10), Segment(icontr="000000", defrat=(0, -5e-6, 0, 0, 0, 0),
                                            igoal=70, finalv=40.0, ipts=20)]  # fmt: skip
    run = Run(scene(dense(), segments, algori=2, nloop1=5, rho=0.0, pcrit=(0.05, 0.05, 0)))
    rec = recorded(run)
    run.run()
    for r in rec.records[1:]:
        assert 5 <= r["xloops"] <= 101
    # a rate far too fast for equilibrium hits the cap
    fast = [Segment(icontr="000000", defrat=(0, -1e-3, 0, 0, 0, 0), igoal=70, finalv=3.0,
                    ipts=3)]  # fmt: skip
    run = Run(scene(dense(), fast, algori=2, nloop1=3, rho=0.0, pcrit=(0.05, 0.05, 0)))
    rec = recorded(run)
    run.run()
    assert rec.records[-1]["xloops"] == 101


def test_energy_balance_closes_on_a_frictional_biaxial_test():
    """work1t = Δpnrgy + knrgy + slidet + viscbt + viscct within 1 % of work1t."""
    segments = [fixed(20, ipts=20), Segment(icontr="100000", defrat=(0, -1e-6, 0, 0, 0, 0),
                                            igoal=70, finalv=3000.0, ipts=1000)]  # fmt: skip
    for algori in (1, 2):
        run = Run(scene(dense(), segments, algori=algori, nloop1=3, rho=0.0,
                        pcrit=(0.05, 0.05, 0.0), frict=0.5))  # fmt: skip
        rec = recorded(run)
        run.run()
        last = rec.records[-1]
        assert last["slidet"] > 0.2 * last["work1t"]  # friction really works here
        assert last["energy_residual"] < 0.01


def test_each_contact_keeps_the_energy_it_dissipated_by_sliding():
    """The per-contact record sums to the run's slidet, less what contacts
    that opened took with them."""
    segments = [fixed(10, ipts=10), Segment(icontr="100000", defrat=(0, -2e-6, 0, 0, 0, 0),
                                            igoal=70, finalv=300.0, ipts=300)]  # fmt: skip
    run = Run(scene(dense(), segments, algori=1, rho=0.0, pcrit=(0.05, 0.05, 0.0), frict=0.5))
    run.run()
    total = run.sliding_dissipation  # slidet × V0
    per_contact = run.contact_dissipation()
    assert total > 0
    assert per_contact.sum() <= total * (1 + 1e-12)
    assert per_contact.sum() > 0.5 * total
    assert np.all(per_contact[run.cflag[: run.n_candidates] == 0] == 0)
