"""Runs of a few bodies against closed forms derived here, independently of
the code under test: the tangential spring turning with a rotating contact,
an oblique sliding impact (friction's direction, the Coulomb limit, the
spin from the inertia of each shape), the damped two-body oscillator
(critical damping, OVAL's kn on the indentation), simple shear of a frozen
lattice (the mean field across the branch, inside the cell and across its
boundary) and a restart that keeps the tangential history.

Each of these is one of the mutants of ``benchmarks/mutants.py`` that the
suite once let through or caught by one test only.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import disks, fixed, scene, spheres

from oval_core.run import Run
from oval_core.scene import Assembly, Segment


def start(run: Run) -> Run:
    """Ready the run for stepping one deformation step at a time."""
    run._start_segment(1, run.scene.segments[0])
    run.hold_for(10**9)
    return run


def step(run: Run) -> None:
    """One step (rebuilding the neighbour list when the kernel asks)."""
    while True:
        status, _done = run.advance(1)
        if status == run.kernel.REBUILD:
            run._rebuild()
            continue
        return


def observe(run: Run) -> dict:
    """Contacts at the present positions and the macro record (energies)."""
    run._snapshot()
    return run.macro(extra=False)


def ovals(positions, thetas_degrees, half_width=0.5, ratio=0.6, beta=30.0, cell=20.0):
    n = len(positions)
    pos = np.zeros((n, 3))
    pos[:, :2] = np.asarray(positions, dtype=float)
    return Assembly(kshape=2, dim=2, xcell=np.eye(3) * cell,
                    shape_params=np.column_stack([np.full(n, half_width), np.full(n, ratio)]),
                    positions=pos, orientations=np.asarray(thetas_degrees, float).reshape(n, 1),
                    beta=beta, source="<test>")  # fmt: skip


# ------------------------------------------------ a contact that turns as it loads
GLANCING = {
    # shape: (assembly, velocity of j relative to i, spin of both); j starts
    # below i's line and slides past it, pressed in by 1.5 % of the diameter
    # at most, both bodies rolling at 0.8 of the rate that would cancel the slip
    "circle": lambda: (disks([0.5, 0.5], [[9.5, 10.0], [10.485, 9.8]], np.eye(2) * 20),
                       (0.0, 0.2, 0.0), (0.0, 0.0, 0.16)),
    "sphere": lambda: (spheres([0.5, 0.5], [[9.5, 10.0, 10.0], [10.485, 9.88, 9.84]],
                               np.eye(3) * 20), (0.0, 0.12, 0.16), (0.0, -0.128, 0.096)),
    "oval": lambda: (ovals([[9.5, 10.0], [10.285, 9.8]], [0.0, 90.0]), (0.0, 0.2, 0.0),
                     (0.0, 0.0, 0.16)),
}  # fmt: skip


def glancing(shape: str) -> dict:
    """Step a glancing impact of GLANCING[shape] through; per step in contact:
    the angle the normal turned, |ft|/fn, |ft·n|/|ft|, the relative error of
    the energy balance and whether the contact slid."""
    assembly, rel, spin = GLANCING[shape]()
    dt = 0.0025
    run = start(Run(scene(assembly, [fixed(1, dt)], dt=dt, frict=5.0, kn=1.0)))
    run.vel[0] = -0.5 * np.asarray(rel)
    run.vel[1] = 0.5 * np.asarray(rel)
    run.omega[:] = spin
    first = given = None
    rows = []
    for _ in range(4000):
        step(run)
        record = observe(run)
        total = sum(record[k] for k in ("knrgy", "pnrgy", "slidet", "viscct", "viscbt"))
        given = total if given is None else given
        c = run.contacts()
        if c.size == 0:
            if first is not None:
                break
            continue
        e = c[0]
        n, ft = run.cnorm[e], run.cft[e]
        first = n.copy() if first is None else first
        magnitude = float(np.linalg.norm(ft))
        rows.append((math.degrees(math.acos(min(1.0, float(n @ first)))),
                     magnitude / run.cfn[e], abs(float(ft @ n)) / magnitude if magnitude else 0.0,
                     abs(total - given) / given, run.cflag[e] == 2))  # fmt: skip
    assert rows, "the bodies never touched"
    turned, loaded, along, residual, sliding = map(np.array, zip(*rows, strict=True))
    return dict(turned=turned, loaded=loaded, along=along, residual=residual, sliding=sliding)


@pytest.mark.parametrize("shape", sorted(GLANCING))
def test_tangential_force_stays_in_the_plane_of_a_turning_contact(shape):
    """A glancing impact with friction that holds: as the pair rolls past,
    the contact normal turns by more than ten degrees while the tangential
    spring is loaded. At every step the tangential force must stay
    perpendicular to the present normal (a spring never turned into the new
    plane keeps a part along the new normal), and while the contact sticks
    the energy balance must close: without damping, kinetic plus stored
    energy stays the kinetic energy they came with (the spring's part along
    the normal does work that no account holds)."""
    got = glancing(shape)
    assert got["turned"].max() > 12.0, f"the normal turned only {got['turned'].max():.1f} degrees"
    assert got["loaded"].max() > 0.05, "the tangential spring was barely loaded"
    worst = got["along"].max()
    assert worst < 1e-9, f"the tangential force has {worst:.3g} of its size along the normal"
    # from the first step that sticks to the first that slides again
    sticks = np.flatnonzero(~got["sliding"])[0]
    stuck = np.zeros_like(got["sliding"])
    stuck[sticks:] = np.cumsum(got["sliding"][sticks:]) == 0
    assert np.ptp(got["turned"][stuck]) > 5.0
    residual = got["residual"][stuck].max()
    assert residual < 2e-5, f"the energy balance is off by {residual:.3g} of the energy"


def test_energy_balance_closes_while_a_shrinking_contact_slides():
    """The same impact to its end: as the bodies part, fn falls and the
    Coulomb limit cuts the stuck spring; the energy the spring loses must be
    booked as sliding dissipation, so the balance still closes. Counting only
    the slip power -ft·vt dt left 1.6e-3 of the energy unbooked; the
    return-mapping count (the cap times the plastic slip) leaves 1.2e-4.
    That rest is not the slider's count (booking the spring's whole energy
    drop instead gives the same 1.2e-4) and is left open; the sticking
    phase above closes to 2e-5."""
    got = glancing("circle")
    assert got["sliding"].any()
    residual = got["residual"][:-1].max()
    assert residual < 2e-4, f"the energy balance is off by {residual:.3g} of the energy"


# ------------------------------------------------ an oblique impact that slides throughout
SLIDING = {
    # shape: (the bodies touching at a lateral offset dy, inertia over m r²)
    "circle": (lambda dy: disks([0.5, 0.5], [[9.5, 10.0], [10.5, 10.0 + dy]], np.eye(2) * 20),
               0.5),
    "sphere": (lambda dy: spheres([0.5, 0.5], [[9.5, 10.0, 10.0], [10.5, 10.0 + dy, 10.0]],
                                  np.eye(3) * 20), 0.4),
}  # fmt: skip


@pytest.mark.parametrize("shape", sorted(SLIDING))
def test_oblique_sliding_impact_against_its_closed_form(shape):
    """Two equal bodies (mass m, radius r, inertia κ m r²) meet head-on at
    closing speed v0 while j slides past i at u along y, spins zero. Without
    damping the normal impulse is J = 2 m* v0 = m v0; when the contact
    slides throughout (u > 2 μ v0 (1 + 1/κ)), friction is μ J against the
    slip: j's y-velocity drops by μ J / m, i's rises by as much, and both
    bodies spin counter-clockwise by r μ J / (κ m r²). The friction's sign,
    the μ in the Coulomb limit and the inertia of the shape each change
    these numbers. (The bodies start touching, offset by half the lateral
    travel of the contact, π √(m*/k) u, so that the normal turns through
    x symmetrically.)"""
    make, kappa = SLIDING[shape]
    mu, v0, u, kn, dt = 0.3, 0.01, 0.03, 1000.0, 0.001
    assert u > 2 * mu * v0 * (1 + 1 / kappa) * 1.2  # sliding throughout, with a margin
    mass = (math.pi * 0.25) if shape == "circle" else (4.0 / 3.0 * math.pi * 0.125)
    duration = math.pi * math.sqrt(0.5 * mass / (0.5 * kn))
    run = start(Run(scene(make(-0.5 * u * duration), [fixed(1, dt)], dt=dt, frict=mu, kn=kn)))
    assert run.mass[0] == pytest.approx(mass)
    run.vel[0] = [0.5 * v0, -0.5 * u, 0.0]
    run.vel[1] = [-0.5 * v0, 0.5 * u, 0.0]
    before = run.vel.copy()
    touched = False
    for _ in range(3000):
        step(run)
        touched = touched or run.n_contacts > 0
        if touched and run.n_contacts == 0:
            break
    assert touched and run.n_contacts == 0
    m, r = run.mass[0], 0.5
    impulse = m * v0
    dv = run.vel - before
    assert dv[1, 0] == pytest.approx(impulse / m, rel=2e-3)  # restitution 1
    assert dv[1, 1] == pytest.approx(-mu * impulse / m, rel=0.01)
    assert dv[0, 1] == pytest.approx(mu * impulse / m, rel=0.01)
    spin = r * mu * impulse / (kappa * m * r * r)
    assert run.omega[:, 2] == pytest.approx([spin, spin], rel=0.01)
    assert run.sliding_dissipation > 0.0


# ------------------------------------------------ the damped two-body oscillator
@pytest.mark.parametrize("zeta", [0.1, 0.4])
def test_peak_overlap_of_a_damped_impact_follows_the_damped_oscillator(zeta):
    """Two disks closing at v0 with contact damping pcrit(3) = ζ: while they
    approach, the overlap δ obeys m* δ'' + 2ζ √(m* k) δ' + k δ = 0 with
    k = kn / 2 (OVAL's kn multiplies the indentation, half the overlap), so
    it peaks at t* = atan(√(1−ζ²)/ζ) / ω_d with
    δ_max = v0/ω0 · exp(−ζ ω0 t*), ω0 = √(k/m*), ω_d = ω0 √(1−ζ²)."""
    kn, v0, dt = 2.0, 0.01, 0.0005
    a = disks([0.5, 0.5], [[9.5, 10.0], [10.5, 10.0]], np.eye(2) * 20)
    run = start(Run(scene(a, [fixed(1, dt)], dt=dt, kn=kn, frict=0.0, pcrit=(0.0, 0.0, zeta))))
    run.vel[0, 0], run.vel[1, 0] = 0.5 * v0, -0.5 * v0
    k = kn / 2
    m_star = 0.5 * run.mass[0]
    omega0 = math.sqrt(k / m_star)
    omega_d = omega0 * math.sqrt(1 - zeta**2)
    t_peak = math.atan(math.sqrt(1 - zeta**2) / zeta) / omega_d
    expected = v0 / omega0 * math.exp(-zeta * omega0 * t_peak)
    peak = 0.0
    for _ in range(int(3 * t_peak / dt)):
        step(run)
        peak = max(peak, 1.0 - float(run.pos[1, 0] - run.pos[0, 0]))
    assert peak == pytest.approx(expected, rel=2e-3)


# ------------------------------------------------ simple shear of a frozen lattice
def _lattice_forces(time: float, rate: float = 1e-4, kn: float = 2.0, kratio: float = 0.5):
    d = 0.99
    pos = [[0.5 * d, 0.5 * d], [1.5 * d, 0.5 * d], [0.5 * d, 1.5 * d], [1.5 * d, 1.5 * d]]
    segment = Segment(icontr="000000", defrat=(0, 0, 0, rate, 0, 0), igoal=70, finalv=time,
                      ipts=20, krotat=3)  # fmt: skip
    run = Run(scene(disks([0.5] * 4, pos, np.eye(2) * 2 * d), [segment], dt=1.0, rho=100.0,
                    frict=2.0, kn=kn, kratio=kratio))  # fmt: skip
    run.run()
    observe(run)
    c = run.contacts()
    return run, c, run.cnorm[c].copy(), run.cft[c].copy()


def test_frozen_lattice_in_simple_shear_loads_every_contact_by_the_mean_field():
    """Four disks on a square lattice of spacing d in a 2×2 cell, every
    particle held to the mean field (krotat 3: no fluctuation, the spin of
    the mean field, −γ'/2), sheared at γ' (F12). At a vertical contact
    (branch b = d e2) the mean field across the branch, L·b = γ' d e1, less
    the spins' part, γ'/2 · (|a_i| + |a_j|) = γ' d / 2, slides the contact
    at γ' d / 2 along +x; at a horizontal one only the spins act: γ' d / 2
    along +y. So every contact, the two of each kind across the cell's
    boundary too, loads its tangential spring at kt d / 2 per unit of γ
    (kt = kratio kn / 2), against the slip on the upper (right) particle.
    Measured between two shear strains, so that the first steps (where the
    spins and the mean field start) do not count."""
    runs = [_lattice_forces(t) for t in (20.0, 60.0)]
    (first, c, normal, ft0), (last, c1, _, ft1) = runs
    assert np.array_equal(c, c1) and c.size == 8
    vertical = np.abs(normal[:, 1]) > 0.9
    across = first.nb_k[c, 1] != 0
    assert vertical.sum() == 4 and (vertical & across).sum() == 2
    gamma = last.F[0, 1] - first.F[0, 1]
    assert gamma == pytest.approx(4e-3)
    rate = 0.5 * 0.5 * 2.0 * 0.99 / 2  # kt d / 2
    up = np.sign(normal[:, 1])
    right = np.sign(normal[:, 0])
    gained = ft1 - ft0
    np.testing.assert_allclose(gained[vertical, 0] * up[vertical], -rate * gamma, rtol=2e-3)
    np.testing.assert_allclose(gained[~vertical, 1] * right[~vertical], -rate * gamma, rtol=2e-3)


# ------------------------------------------------ a restart keeps the tangential history
def _sheared_lattice(tmp_path, finalv):
    d = 0.99
    pos = [[0.5 * d, 0.5 * d], [1.5 * d, 0.5 * d], [0.5 * d, 1.5 * d], [1.5 * d, 1.5 * d]]
    segment = Segment(icontr="000000", defrat=(0, 0, 0, 1e-4, 0, 0), igoal=70, finalv=finalv,
                      ipts=10, krotat=3)  # fmt: skip
    return Run(scene(disks([0.5] * 4, pos, np.eye(2) * 2 * d), [segment], dt=1.0, rho=100.0,
                     frict=0.5), out_dir=tmp_path)  # fmt: skip


def test_restart_file_carries_the_tangential_springs(tmp_path):
    """A sheared lattice with stuck tangential springs, written to a C-file
    and read into a fresh run: every contact's stored spring comes back as it
    was, and ten more steps give the tangential forces of the run that went
    on without stopping (2 kt γ d on the vertical contacts, not kt γ d)."""
    from oval_core.formats.restart import read_cfile, restore, write_cfile

    run = _sheared_lattice(tmp_path, 10.0)
    run.run()
    stored = run.hist[: run.n_candidates, :3].copy()
    assert np.abs(stored).max() > 0
    path = write_cfile(tmp_path / "Clattice", run)
    again = _sheared_lattice(tmp_path, 10.0)
    restore(again, read_cfile(path))
    np.testing.assert_array_equal(again.hist[: again.n_candidates, :3], stored)
    again.run()
    whole = _sheared_lattice(tmp_path, 20.0)
    whole.run()
    for r in (again, whole):
        observe(r)
    c = whole.contacts()
    assert np.array_equal(again.contacts(), c)
    np.testing.assert_allclose(again.cft[c], whole.cft[c], rtol=1e-9, atol=1e-15)
    assert np.abs(whole.cft[c]).max() > 1.5 * np.abs(stored).max()
