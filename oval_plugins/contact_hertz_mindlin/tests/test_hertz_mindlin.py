"""Hertz–Mindlin contacts (imodel = 5) against analytic contact mechanics.

Normal impact (Hertz 1882; Johnson 1985 §11.4), a static overlap, Mindlin's
tangential stiffness and the Mindlin–Deresiewicz hysteresis loop (Masing
rules), oblique impacts in the sticking and the gross-sliding regimes
(Maw, Barber & Fawcett 1976), the order of the time integration, and a run
on OVAL's own assembly of 1800 spheres.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from oval_core.api import Assembly, InputError, Run, RunParameters, Scene, Segment
from oval_core.testing import ContactSpec, parametrize_with_checks
from oval_plugins.contact_hertz_mindlin import moduli, plugin
from oval_plugins.contact_hertz_mindlin.kernels import contact_force

SHARED = Path(__file__).resolve().parents[3].parent / "shared"
G, NU = 1.0e3, 0.25
ESTAR, GSTAR = moduli(G, NU)
#: ∫₀¹ dx / sqrt(1 − x^{5/2}): the Hertz impact lasts 2·this·δ_max / v
HERTZ_INTEGRAL = 0.4 * math.gamma(0.4) * math.gamma(0.5) / math.gamma(0.9)


# ------------------------------------------------------------ conformance
@parametrize_with_checks([ContactSpec(plugin, extra={"G": G, "nu": NU})])
def test_conformance(spec, check):
    """The kit's contact checks: energy with and without damping, the Coulomb
    limit (with a turning slip), history reset, continuity, stiffness, time step."""
    check(spec)


# ------------------------------------------------------------------ helpers
def _assembly(dim, radii, positions, cell):
    radii = np.asarray(radii, dtype=float)
    n = radii.size
    pos = np.zeros((n, 3))
    pos[:, :dim] = np.asarray(positions, dtype=float)[:, :dim]
    xcell = np.eye(3)
    cell = np.asarray(cell, dtype=float)
    xcell[: cell.shape[0], : cell.shape[1]] = cell
    return Assembly(kshape=1 if dim == 2 else 4, dim=dim, xcell=xcell,
                    shape_params=radii.reshape(n, 1), positions=pos,
                    orientations=np.zeros((n, 0)), source="<test>")  # fmt: skip


def _scene(assembly, steps, dt, contact="hertz_mindlin", **params):
    values = dict(algori=1, kn=G, kratio=NU, frict=0.0, sep=0.4, pcrit=(0.0, 0.0, 0.0),
                  rho=1.0, dt=dt, iupdtm=200)  # fmt: skip
    values.update(params)
    segment = Segment(igoal=70, finalv=steps * dt, ipts=max(1, steps))
    shape = "circle" if assembly.kshape == 1 else "sphere"
    return Scene(name="test", params=RunParameters(**values), segments=[segment],
                 assembly=assembly,
                 plugins={"shape": shape, "contact": contact, "boundary": "periodic",
                          "control": "servo", "writers": []})  # fmt: skip


def pair(dim, vn, dt, steps, vt=0.0, radius=0.5, contact="hertz_mindlin", **params):
    """Two equal particles just touching along x, closing at ``vn`` and
    sliding past each other at ``vt`` (along y)."""
    centre = 5.0
    positions = [[centre - radius, centre, centre], [centre + radius, centre, centre]]
    a = _assembly(dim, [radius, radius], positions, np.eye(dim) * 20.0)
    run = Run(_scene(a, steps, dt, contact=contact, **params))
    run.vel[0, :2] = [vn / 2, vt / 2]
    run.vel[1, :2] = [-vn / 2, -vt / 2]
    return run


def hertz_impact(run, vn):
    """(δ_max, contact duration) of the undamped head-on impact of ``run``'s pair."""
    m_eff = run.mass[0] * run.mass[1] / (run.mass[0] + run.mass[1])
    rstar = 0.5 * run.radius[0]
    peak = (15.0 * m_eff * vn**2 / (16.0 * ESTAR * math.sqrt(rstar))) ** 0.4
    return peak, 2.0 * HERTZ_INTEGRAL * peak / vn


def step_through(run, steps, each=None):
    """Advance ``run`` one time step at a time, calling ``each(run)`` after each."""
    # the kinetic energy given to the run, as Run.run() counts it (runaway guard)
    kinetic = 0.5 * np.sum(run.mass * np.sum(run.vel**2, axis=1))
    run.knrgy0 = float(kinetic + 0.5 * np.sum(run.inertia * run.omega**2)) / run.V0
    run._start_segment(1, run.scene.segments[0])
    run.hold_for(10**9)
    done = 0
    while done < steps:
        status, n = run.advance(1)
        if status == run.kernel.REBUILD:
            run._rebuild()
            continue
        run._check(status)
        done += n
        if each is not None and each(run) is False:
            break


def contact_point_velocity(run):
    """Velocity of particle 1's contact point relative to particle 0's (pair along x)."""
    r = run.radius[0]
    arm0 = np.array([r, 0.0, 0.0])
    arm1 = -arm0
    return (run.vel[1] + np.cross(run.omega[1], arm1)) - (run.vel[0] + np.cross(run.omega[0], arm0))


class Inputs:
    kn, kratio, frict, pcrit = G, NU, 0.5, (0.0, 0.0, 0.0)


def kernel_state(overlap=1e-3, rcurv=0.25, frict=0.5):
    """mparams and a fresh history row for calling the kernel directly."""
    inputs = Inputs()
    inputs.frict = frict
    mparams = plugin.parameters(inputs, {})
    hist = np.zeros((1, plugin.history_size))
    return mparams, hist


def shear(hist, mparams, overlap, rcurv, slip, steps, dt=1.0):
    """Move j past i by ``slip`` along y in ``steps`` steps at a fixed overlap.

    Returns one row per step: (tangential displacement so far, the force
    resisting it (−f_y on j), dissipation of the step, stored energy, kt).
    """
    rows = []
    ds = slip / steps
    for _ in range(steps):
        out = contact_force(overlap, rcurv, 1.0, 1.0, 0.0, 0.0, ds / dt, 0.0, 1.0, 0.0, 0.0,
                            hist, 0, dt, mparams)  # fmt: skip
        rows.append((ds, -out[2], out[6], out[5], out[9]))
    rows = np.array(rows)
    rows[:, 0] = np.cumsum(rows[:, 0])
    return rows


# ----------------------------------------------------------------- inputs
@pytest.mark.parametrize(
    ("field", "values"),
    [("kn", dict(kn=0.0)), ("kn", dict(kn=-5.0)), ("kratio", dict(kratio=0.6)),
     ("kratio", dict(kratio=-1.0)), ("frict", dict(frict=-0.1))],
)  # fmt: skip
def test_bad_moduli_are_refused_naming_the_field(field, values):
    inputs = Inputs()
    for key, value in values.items():
        setattr(inputs, key, value)
    with pytest.raises(InputError) as err:
        plugin.parameters(inputs, {})
    assert err.value.field == field
    if field != "frict":
        assert "imodel=5" in str(err.value)
        assert ("shear modulus G" if field == "kn" else "Poisson ratio nu") in str(err.value)


def test_moduli_and_rayleigh_step():
    """E* = E / 2(1 − ν²), G* = G / 2(2 − ν); the advised step is the
    Rayleigh step of the smallest particle, and dt = 0 gives 0.8 of it."""
    estar, gstar = moduli(G, NU)
    young = 2.0 * G * (1.0 + NU)
    assert estar == pytest.approx(young / (2.0 * (1.0 - NU**2)), rel=1e-14)
    assert gstar == pytest.approx(G / (2.0 * (2.0 - NU)), rel=1e-14)
    mparams, _ = kernel_state()
    radius, rho = 0.3, 2.5
    mass = rho * 4.0 / 3.0 * math.pi * radius**3
    rayleigh = math.pi * radius / (0.1631 * NU + 0.8766) * math.sqrt(rho / G)
    assert plugin.critical_time_step(mass, radius, mparams) == pytest.approx(rayleigh, rel=1e-14)
    m = plugin.mass_for_time_step(0.01, radius, mparams)
    assert 0.8 * plugin.critical_time_step(m, radius, mparams) == pytest.approx(0.01, rel=1e-13)
    run = pair(3, 0.0, 0.0, 1)
    assert run.dt == pytest.approx(0.8 * run.dt_max, rel=1e-14)
    assert run.dt_max == pytest.approx(
        math.pi * 0.5 / (0.1631 * NU + 0.8766) * math.sqrt(1.0 / G), rel=1e-12
    )


def test_disks_take_the_time_step_of_the_sphere_of_their_mass():
    """A disk of mass m and radius r gets the step of the sphere (m, r): the
    collision of two disks then lasts as many steps as that of two spheres."""
    disks = pair(2, 0.0, 0.0, 1)
    spheres = pair(3, 0.0, 0.0, 1, rho=disks.mass[0] / (4.0 / 3.0 * math.pi * 0.125))
    assert spheres.mass[0] == pytest.approx(disks.mass[0], rel=1e-14)
    assert disks.dt_max == pytest.approx(spheres.dt_max, rel=1e-14)


# ----------------------------------------------------------------- normal
def test_static_overlap_gives_the_hertz_force_energy_and_stress():
    """Two spheres in a row in a periodic cell narrower than two diameters:
    each touches the other twice, with the overlap exactly δ."""
    radius, overlap = 0.5, 2e-3
    spacing = 2 * radius - overlap
    a = _assembly(3, [radius, radius], [[1.0, 2.0, 2.0], [1.0 + spacing, 2.0, 2.0]],
                  np.diag([2 * spacing, 4.0, 4.0]))  # fmt: skip
    run = Run(_scene(a, 1, 0.0, frict=0.5))
    contacts = run.contacts()
    assert contacts.size == 2
    rstar = radius / 2
    force = 4.0 / 3.0 * ESTAR * math.sqrt(rstar) * overlap**1.5
    assert run.cfn[contacts] == pytest.approx([force, force], rel=1e-12)
    assert np.abs(run.cft[contacts]).max() == 0.0
    volume = run.cell_volume()
    assert run.macro()["pnrgy"] * run.V0 == pytest.approx(
        2 * 8.0 / 15.0 * ESTAR * math.sqrt(rstar) * overlap**2.5, rel=1e-12
    )
    # σ = −(1/V) Σ f ⊗ l: compression along x only
    assert run.stress[0, 0] == pytest.approx(-2 * force * spacing / volume, rel=1e-12)
    assert abs(run.stress[1, 1]) < 1e-15 and abs(run.stress[2, 2]) < 1e-15
    # the stiffness the core asks for: dfn/dδ = 2 E* sqrt(R* δ)
    assert plugin.stiffness(run.mparams, overlap, rstar) == pytest.approx(
        2 * ESTAR * math.sqrt(rstar * overlap), rel=1e-14
    )
    assert plugin.stiffness(run.mparams) == pytest.approx(2 * ESTAR * 1e-2, rel=1e-14)


@pytest.mark.parametrize("dim", [3, 2])
def test_head_on_impact_lasts_the_hertz_time_and_restitutes_fully(dim):
    """t_c = 2.868 (m*² / (R* E*² v))^{1/5} within 1 %, restitution 1."""
    vn = 0.01
    probe = pair(dim, vn, 0.0, 1)
    peak, duration = hertz_impact(probe, vn)
    m_eff = probe.mass[0] / 2
    assert duration == pytest.approx(2.868 * (m_eff**2 / (0.25 * ESTAR**2 * vn)) ** 0.2, rel=2e-4)
    dt = duration / 500
    run = pair(dim, vn, dt, 1)
    in_contact = []
    peak_seen = []

    def watch(r):
        in_contact.append(r.n_contacts > 0)
        peak_seen.append(1.0 - (r.pos[1, 0] - r.pos[0, 0]))
        return not (len(in_contact) > 10 and not in_contact[-1])

    step_through(run, 2000, watch)
    assert sum(in_contact) * dt == pytest.approx(duration, rel=0.01)
    assert max(peak_seen) == pytest.approx(peak, rel=1e-3)
    restitution = (run.vel[1, 0] - run.vel[0, 0]) / vn
    assert restitution == pytest.approx(1.0, abs=1e-4)


def test_contact_damping_takes_energy_and_reports_it():
    vn = 0.01
    probe = pair(3, vn, 0.0, 1)
    _, duration = hertz_impact(probe, vn)
    dt = duration / 300
    results = {}
    for damping in (0.0, 0.1, 0.3):
        run = pair(3, vn, dt, 900, pcrit=(0.0, 0.0, damping))
        run.run()
        results[damping] = ((run.vel[1, 0] - run.vel[0, 0]) / vn, run.macro())
    assert results[0.0][0] == pytest.approx(1.0, abs=1e-4)
    assert 1.0 > results[0.1][0] > results[0.3][0] > 0.3
    for damping in (0.1, 0.3):
        restitution, record = results[damping]
        m_eff = probe.mass[0] / 2
        lost = 0.5 * m_eff * vn**2 * (1 - restitution**2)
        # the dashpot works on the half-step velocity: O(dt) from the exact loss
        assert record["viscct"] * run.V0 == pytest.approx(lost, rel=1e-2)
        assert record["energy_residual"] < 5e-3


# ------------------------------------------------------------- tangential
def test_mindlin_stiffness_at_small_tangential_displacement():
    """kt = 8 G* sqrt(R* δ) at the first micro-displacement, at several overlaps."""
    for overlap, rcurv in ((1e-3, 0.25), (4e-4, 0.1), (2e-2, 1.0)):
        mparams, hist = kernel_state(overlap, rcurv)
        k0 = 8.0 * GSTAR * math.sqrt(rcurv * overlap)
        slip = 1e-6 * overlap
        rows = shear(hist, mparams, overlap, rcurv, slip, 1)
        assert rows[0, 1] / slip == pytest.approx(k0, rel=1e-12)
        assert rows[0, 4] == pytest.approx(k0, rel=1e-12)  # the kt it reports
        assert rows[0, 2] == 0.0  # no dissipation while every element sticks


def _mindlin_loading(s, limit, s_max):
    return limit * (1.0 - (1.0 - np.clip(s / s_max, 0.0, 1.0)) ** 1.5)


def test_tangential_loading_unloading_follows_mindlin_deresiewicz():
    """Load to 0.8 s_max, unload to −0.8 s_max, reload: Mindlin's curve,
    Masing's branches (twice the curve, from the reversal), a closed loop
    whose dissipated energy is its area, and T* kept at the reversal."""
    overlap, rcurv, mu = 1e-3, 0.25, 0.5
    mparams, hist = kernel_state(overlap, rcurv, mu)
    normal = 4.0 / 3.0 * ESTAR * math.sqrt(rcurv) * overlap**1.5
    limit = mu * normal
    s_max = 3.0 * limit / (2.0 * 8.0 * GSTAR * math.sqrt(rcurv * overlap))
    amp = 0.8 * s_max
    load = shear(hist, mparams, overlap, rcurv, amp, 2000)
    assert hist[0, plugin.tstar_column] == 0.0  # no reversal yet
    unload = shear(hist, mparams, overlap, rcurv, -2 * amp, 4000)
    unload[:, 0] += amp
    peak = load[-1, 1]
    assert hist[0, plugin.tstar_column] == pytest.approx(peak, rel=1e-12)
    reload = shear(hist, mparams, overlap, rcurv, 2 * amp, 4000)
    reload[:, 0] -= amp
    # the virgin curve and the two Masing branches, within the Iwan model's 0.3 % (of μN)
    assert np.abs(load[:, 1] - _mindlin_loading(load[:, 0], limit, s_max)).max() < 3e-3 * limit
    branch_down = peak - 2 * _mindlin_loading((amp - unload[:, 0]) / 2, limit, s_max)
    branch_up = -peak + 2 * _mindlin_loading((amp + reload[:, 0]) / 2, limit, s_max)
    assert np.abs(unload[:, 1] - branch_down).max() < 6e-3 * limit
    assert np.abs(reload[:, 1] - branch_up).max() < 6e-3 * limit
    assert unload[-1, 1] == pytest.approx(-peak, rel=1e-3)  # symmetric
    assert reload[-1, 1] == pytest.approx(peak, rel=1e-9)  # the loop closes (Masing)
    assert np.abs(np.r_[load[:, 1], unload[:, 1], reload[:, 1]]).max() <= limit * (1 + 1e-12)
    # hysteresis: the reloading branch lies above the unloading one
    s = np.linspace(-0.9 * amp, 0.9 * amp, 41)
    up = np.interp(s, reload[:, 0], reload[:, 1])
    down = np.interp(s, unload[::-1, 0], unload[::-1, 1])
    assert np.all(up > down)
    # the energy dissipated over the cycle is the loop's area (Mindlin–Deresiewicz)
    s_fine = np.linspace(-amp, amp, 20001)
    area = np.trapezoid(
        (-peak + 2 * _mindlin_loading((amp + s_fine) / 2, limit, s_max))
        - (peak - 2 * _mindlin_loading((amp - s_fine) / 2, limit, s_max)),
        s_fine,
    )
    dissipated = unload[:, 2].sum() + reload[:, 2].sum()
    assert dissipated == pytest.approx(area, rel=0.02)
    assert np.all(np.r_[load[:, 2], unload[:, 2], reload[:, 2]] >= 0.0)
    # the stored energy is back where it was at the top of the loading
    assert reload[-1, 3] == pytest.approx(load[-1, 3], rel=1e-9)


def test_gross_sliding_caps_the_force_and_dissipates_mu_fn_per_slip():
    overlap, rcurv, mu = 1e-3, 0.25, 0.3
    mparams, hist = kernel_state(overlap, rcurv, mu)
    limit = mu * 4.0 / 3.0 * ESTAR * math.sqrt(rcurv) * overlap**1.5
    rows = shear(hist, mparams, overlap, rcurv, 1e-3, 2000)
    assert rows[-1, 1] == pytest.approx(limit, rel=1e-12)
    last = rows[-500:]
    assert last[:, 2].sum() == pytest.approx(limit * (last[-1, 0] - rows[-501, 0]), rel=1e-9)


def test_frictionless_contacts_carry_no_tangential_force():
    mparams, hist = kernel_state(frict=0.0)
    rows = shear(hist, mparams, 1e-3, 0.25, 1e-4, 10)
    assert np.all(rows[:, 1] == 0.0) and np.all(rows[:, 2] == 0.0)
    assert np.all(hist[0, :2] == 0.0) and np.all(hist[0, 3:] == 0.0)


def _oblique(mu, vt_over_vn):
    vn = 0.01
    probe = pair(3, vn, 0.0, 1)
    _, duration = hertz_impact(probe, vn)
    dt = duration / 400
    run = pair(3, vn, dt, 1, vt=vt_over_vn * vn, frict=mu)
    before = contact_point_velocity(run)
    ratios, sliding, normals, overlaps = [], [], [], []

    def watch(r):
        c = r.contacts()
        if c.size:
            fn = r.cfn[c[0]]
            if fn > 0:
                ratios.append(np.linalg.norm(r.cft[c[0]]) / fn)
            sliding.append(r.cflag[c[0]] == 2)
            normals.append(r.cnorm[c[0]].copy())
            overlaps.append(fn)
        return not (len(sliding) > 10 and not c.size)

    step_through(run, 3000, watch)
    # the line of centres turns a little as the spheres pass: the frame of
    # the contact at its deepest
    normal = normals[int(np.argmax(overlaps))]
    tangent = np.array([-normal[1], normal[0], 0.0])
    frame = np.array([normal, tangent, [0.0, 0.0, 1.0]])
    return (run, frame @ before, frame @ contact_point_velocity(run), np.array(ratios),
            np.array(sliding), frame)  # fmt: skip


def test_oblique_impact_with_small_friction_slides_throughout():
    """ψ ≫ 1: gross sliding from first touch to separation, so the tangential
    impulse is μ times the normal one (Maw, Barber & Fawcett 1976)."""
    mu = 0.05
    run, before, after, ratios, sliding, frame = _oblique(mu, 0.5)
    assert ratios.max() <= mu * (1 + 1e-12)
    assert sliding.mean() > 0.98
    # Δv_t / Δv_n of the centres = impulse ratio; the contact points' tangential
    # change is (1 + m r² / I) = 3.5 times larger (solid spheres)
    change = frame @ (run.vel[1] - run.vel[0] - np.array([-0.01, -0.005, 0.0]))
    assert change[1] / change[0] == pytest.approx(mu, rel=1e-3)
    assert (after[1] - before[1]) / (after[0] - before[0]) == pytest.approx(3.5 * mu, rel=2e-3)
    assert after[1] * before[1] > 0  # still sliding the same way


def no_slip_rebound(vn, vt, m_eff, rstar, steps=20000):
    """Tangential contact-point velocity after an impact that never slips.

    Reference solution by RK4 of the two-sphere equations: Hertz normal
    force; Mindlin's no-slip tangential stiffness 8 G* a acting on the
    increments while the contact grows, and the force carried as T ∝ a
    while it shrinks; the contact point's tangential mass m*/3.5.
    """

    def rate(state):
        overlap, closing, force, slip_rate = state
        overlap = max(overlap, 0.0)
        radius = math.sqrt(rstar * overlap)
        growth = 0.5 * math.sqrt(rstar / overlap) * closing if overlap > 0 else 0.0
        shrink = force / radius * min(growth, 0.0) if radius > 0 else 0.0
        return np.array([
            closing,
            -4.0 / 3.0 * ESTAR * math.sqrt(rstar) * overlap**1.5 / m_eff,
            -8.0 * GSTAR * radius * slip_rate + shrink,
            3.5 * force / m_eff,
        ])  # fmt: skip

    peak = (15.0 * m_eff * vn**2 / (16.0 * ESTAR * math.sqrt(rstar))) ** 0.4
    duration = 2.0 * HERTZ_INTEGRAL * peak / vn
    h = 1.05 * duration / steps
    state = np.array([0.0, vn, 0.0, vt])
    for _ in range(steps):
        k1 = rate(state)
        k2 = rate(state + 0.5 * h * k1)
        k3 = rate(state + 0.5 * h * k2)
        k4 = rate(state + h * k3)
        new = state + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        if new[0] <= 0.0 and new[1] < 0.0:
            return new[3]
        state = new
    raise AssertionError("the reference impact did not end")


def test_oblique_impact_with_large_friction_sticks():
    """ψ ≪ 1: the contact sticks; with μ large it never slides and the
    tangential rebound is the no-slip solution's; with μ = 2 it slides only
    at the last instants, when the normal force vanishes."""
    vn, ratio = 0.01, 0.2
    reference = no_slip_rebound(vn, -ratio * vn, m_eff=math.pi / 12, rstar=0.25)
    for mu, slid in ((1e3, 0.0), (2.0, 0.01)):
        _, before, after, ratios, sliding, _ = _oblique(mu, ratio)
        assert ratios.max() <= mu * (1 + 1e-12)
        assert sliding.mean() <= slid
        assert after[0] == pytest.approx(vn, rel=1e-3)
        assert after[1] / before[1] == pytest.approx(reference / before[1], rel=0.02)


# --------------------------------------------------------------- integration
def _peak_overlap_error(contact, steps):
    """|δ(t_peak) − δ_max| / δ_max after ``steps`` steps from first touch.

    The pair starts exactly touching, so the first force is zero and the
    staggered leapfrog velocity is second-order right from the start; the
    peak time and depth are analytic: π/2·sqrt(m*/k) and v sqrt(m*/k)
    (linear), t_c/2 and δ_max (Hertz).
    """
    vn = 0.01
    if contact == "linear":
        probe = pair(2, vn, 0.01, 1, contact="linear", kn=1.0, kratio=1.0)
        omega = math.sqrt(probe.mparams[0] / (probe.mass[0] / 2))
        peak, time = vn / omega, 0.5 * math.pi / omega
        run = pair(2, vn, time / steps, steps, contact="linear", kn=1.0, kratio=1.0)
    else:
        probe = pair(3, vn, 0.0, 1)
        peak, duration = hertz_impact(probe, vn)
        run = pair(3, vn, 0.5 * duration / steps, steps)
    run.run()
    overlap = 2 * run.radius[0] - (run.pos[1, 0] - run.pos[0, 0])
    return abs(overlap / peak - 1.0)


@pytest.mark.parametrize("contact", ["linear", "hertz_mindlin"])
def test_leapfrog_is_second_order_in_the_time_step(contact):
    steps = np.array([25, 50, 100, 200, 400])
    errors = np.array([_peak_overlap_error(contact, int(n)) for n in steps])
    slope = -np.polyfit(np.log(steps), np.log(errors), 1)[0]
    assert 1.7 < slope < 2.3, (slope, errors)


# -------------------------------------------------------------- assemblies
def _reference(name):
    path = SHARED / "reference" / "startfiles" / name
    if not path.exists():
        pytest.skip(f"{path} is not available (../shared absent)")
    from oval_core.formats.dfile import read_dfile

    return read_dfile(path)


def _assembly_run(assembly, steps, **params):
    values = dict(algori=1, kn=30.0, kratio=0.25, frict=0.5, sep=0.4, pcrit=(0.05, 0.05, 0.0),
                  rho=1.0, dt=0.0, iupdtm=200, imodel=5)  # fmt: skip
    values.update(params)
    shape = "circle" if assembly.kshape == 1 else "sphere"
    segment = Segment(icontr="000000", defrat=(0.0, -1e-5, 0.0, 0.0, 0.0, 0.0), igoal=70,
                      finalv=1.0, ipts=50)  # fmt: skip
    run = Run(Scene(name="test", params=RunParameters(**values), segments=[segment],
                    assembly=assembly,
                    plugins={"shape": shape, "contact": "hertz_mindlin", "boundary": "periodic",
                             "control": "servo", "writers": []}))  # fmt: skip
    segment.finalv = steps * run.dt
    return run


def test_sphere_assembly_runs_stably_with_the_assigned_step():
    """OVAL's Dsphere_1800 with G = 30, ν = 0.25: at the file's overlaps
    (3.2e-4 of D50) this Hertz force matches the linear kn = 1 force the file
    was made with. 200 steps of compression at dt = 0.8 of the Rayleigh step."""
    run = _assembly_run(_reference("Dsphere_1800"), 200)
    start = run.macro()
    overlap0 = run.mean_overlap
    summary = run.run()
    end = run.macro()
    assert summary["stopped"] is None and summary["steps"] == 200
    assert np.all(np.isfinite(run.pos)) and np.all(np.isfinite(run.vel))
    assert run.mean_overlap < 3.0 * overlap0  # the mean overlap stays of the file's size
    assert end["ntacts"] > 0.9 * start["ntacts"]
    assert end["stress"][1, 1] < start["stress"][1, 1] < 0.0  # compressed harder along x2
    assert summary["energy_residual"] < 3e-3  # measured: 9e-4
    assert end["knrgy"] < 1e-3 * end["pnrgy"]


def test_frictional_disk_assembly_balances_its_energy():
    """A 2D biaxial compression of OVAL's 1002 circles: the work of the
    boundary is the stored, kinetic and dissipated energy (micro-slip and
    sliding included) to within 0.3 % (measured: 4e-4)."""
    run = _assembly_run(_reference("Dcircls_1002_2"), 600, kn=30.0)
    summary = run.run()
    record = run.macro()
    assert summary["stopped"] is None
    assert record["slidet"] > 0.02 * record["work1t"] > 0.0
    assert summary["energy_residual"] < 3e-3
