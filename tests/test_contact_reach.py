"""Contact models with a reach (acting across a gap) and persistent history:
a linear law with a cohesive bond, as a drop-in plugin, on two disks (and two
spheres) pulled apart; a law with no reach compiles and runs as before."""

from __future__ import annotations

import math
import sys
import textwrap

import numpy as np
import pytest
from conftest import disks, fixed, scene, spheres

from oval_core.compose import KernelPlan, compose, kernel_source
from oval_core.errors import PluginError
from oval_core.kernels.slots import A_POT
from oval_core.run import Run
from oval_core.scene import Segment

#: the drop-in: a linear normal spring whose pair bonds when it first touches;
#: the bond pulls (fn = kn · overlap < 0 across a gap) until the tension
#: exceeds its strength, then breaks for good (history column 0: 1 bonded,
#: −1 broken, kept while the pair is within the reach); a bonded pair may
#: store a negative surface energy (``surface``)
BOND_PLUGIN = """
import math

import numpy as np

from oval_core.api import ContactPlugin


class Bond(ContactPlugin):
    name = "bond"
    imodel = 0
    kernel_module = "bondpkg.kernels"
    history_size = 1
    persistent_history = True
    bond_column = 0

    def parameters(self, run_params, extra):
        return np.array([float(extra.get("kn", 1.0)), float(extra.get("strength", 0.0)),
                         float(extra.get("reach", 0.0)), float(extra.get("bonding", 1.0)),
                         float(extra.get("surface", 0.0))])

    def reach(self, mparams):
        return float(mparams[2])

    def critical_time_step(self, mass_min, radius_min, mparams):
        return 0.4 * math.sqrt(mass_min / float(mparams[0]))

    def mass_for_time_step(self, dt, radius_min, mparams):
        return float(mparams[0]) * (dt / 0.32) ** 2

    def stiffness(self, mparams, overlap=0.0, rcurv=1.0):
        return float(mparams[0])


plugin = Bond()
"""

BOND_KERNELS = """
from numba import njit


@njit(cache=True)
def reset_history(hist, e):
    hist[e, 0] = 0.0


@njit(cache=True, inline="always")
def contact_force(overlap, rcurv, mass_i, mass_j, vn, vtx, vty, vtz, nx, ny, nz, hist, e, dt,
                  mparams):
    kn = mparams[0]
    state = hist[e, 0]
    if state == 0.0 and overlap >= 0.0 and mparams[3] > 0.0:
        state = 1.0  # the bond forms where the surfaces meet
    fn = 0.0
    if overlap > 0.0 or state > 0.0:
        fn = kn * overlap
        if -fn > mparams[1]:  # tension beyond the strength: the bond breaks
            state = -1.0
            fn = 0.0
    hist[e, 0] = state
    energy = 0.5 * fn * fn / kn
    if state > 0.0:
        energy -= mparams[4]  # a bond's surface energy: stored energy below zero
    return fn, 0.0, 0.0, 0.0, 0, energy, 0.0, 0.0, kn, 0.0, 0.0
"""

#: the built-in linear model with a reach of 1e-300: the reach path of the
#: kernel, which must give the very bits of the no-reach path
TINY_REACH_PLUGIN = """
from oval_plugins.contact_linear import Linear


class TinyReach(Linear):
    name = "tiny_reach"

    def reach(self, mparams):
        return 1e-300


plugin = TinyReach()
"""

KN = 1.0
STRENGTH = 4e-3
REACH = 1e-2


@pytest.fixture
def bond_plugins(tmp_path, monkeypatch):
    """Install the drop-ins 'contact.bond' and 'contact.tiny_reach'."""
    package = tmp_path / "bondpkg"
    package.mkdir()
    (package / "__init__.py").write_text(textwrap.dedent(BOND_PLUGIN))
    (package / "kernels.py").write_text(textwrap.dedent(BOND_KERNELS))
    (package / "tiny.py").write_text(textwrap.dedent(TINY_REACH_PLUGIN))
    folder = tmp_path / "plugins.d"
    folder.mkdir()
    (folder / "bond.toml").write_text(
        '[plugin]\nname = "contact.bond"\ntarget = "bondpkg:plugin"\n'
    )
    (folder / "tiny.toml").write_text(
        '[plugin]\nname = "contact.tiny_reach"\ntarget = "bondpkg.tiny:plugin"\n'
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("OVAL_PLUGINS_PATH", str(folder))
    yield
    for name in [m for m in sys.modules if m.startswith("bondpkg")]:
        del sys.modules[name]


def bond_run(assembly, segments, bonding=1.0, dt=0.02, surface=0.0, **params):
    sc = scene(assembly, segments, contact="bond", dt=dt, rho=1.0, **params)
    sc.plugin_params["contact.bond"] = {"kn": KN, "strength": STRENGTH, "reach": REACH,
                                        "bonding": bonding, "surface": surface}  # fmt: skip
    return Run(sc)


def pair_entry(run) -> int:
    """The candidate entry of the pair (0, 1), direct image, or −1."""
    i, j = run.contact_pairs()
    for e in range(run.n_candidates):
        if i[e] == 0 and j[e] == 1 and not run.nb_k[e].any():
            return e
    return -1


def steps(run, count):
    """Advance ``count`` time steps one at a time (each one records its
    contact forces), rebuilding the neighbour list when asked; yields after
    each step."""
    # the energy given to the bodies, for the runaway-energy guard (as Run.run does)
    run.knrgy0 = 0.5 * float(np.sum(run.mass * np.sum(run.vel**2, axis=1))) / run.V0
    run._start_segment(1, run.scene.segments[0])
    run.hold_for(10**9)
    done = 0
    while done < count:
        status, _ = run.advance(1)
        if status == run.kernel.REBUILD:
            run._rebuild()
            continue
        assert status == 0, status
        done += 1
        yield


def pulled_apart(assembly, radius, bonding, rate=2e-4, count=4000):
    """Two touching bodies carried apart by the cell's stretch along x (their
    own motion held: krotat 3): the (overlap, fn, bond state, contacts)
    of each step, from the forces the kernel recorded."""
    segment = Segment(icontr="000000", defrat=(rate, 0.0, 0.0, 0.0, 0.0, 0.0), igoal=70,
                      finalv=1e9, ipts=1, krotat=3)  # fmt: skip
    run = bond_run(assembly, [segment], bonding=bonding, iupdtm=7)
    rows = []
    # the step evaluates the contact where the bodies were before it moved them
    gap = float(np.linalg.norm(run.pos[1] - run.pos[0])) - 2.0 * radius
    for _ in steps(run, count):
        e = pair_entry(run)
        if gap < REACH:
            assert e >= 0, "a pair within the reach must stay a candidate"
            arm = float(np.linalg.norm(run.carm[e]))
            overlap = 2.0 * (radius - arm)  # the arm of i is r_i − overlap / 2
            assert overlap == pytest.approx(-gap, abs=1e-12)
        state = float(run.hist[e, 0]) if e >= 0 else 0.0
        rows.append((-gap, float(run.cfn[e]) if gap < REACH else 0.0, state, run.n_contacts))
        gap = float(np.linalg.norm(run.pos[1] - run.pos[0])) - 2.0 * radius
    return run, np.array(rows)


def two_disks():
    return disks([0.5, 0.5], [[1.5, 2.0], [2.5, 2.0]], [[4, 0], [0, 4]])


def two_spheres():
    return spheres([0.5, 0.5], [[1.5, 2.0, 2.0], [2.5, 2.0, 2.0]], np.diag([4.0, 4.0, 4.0]))


@pytest.mark.parametrize("assembly", [two_disks, two_spheres], ids=["disks", "spheres"])
def test_a_bonded_pair_holds_until_its_strength_then_separates(bond_plugins, assembly):
    run, rows = pulled_apart(assembly(), 0.5, bonding=1.0)
    overlap, fn, state, contacts = rows.T
    gap_break = STRENGTH / KN
    bonded = state > 0
    assert bonded[0] and not bonded[-1]
    # while bonded: the law, in tension across the gap, and the pair is a contact
    assert np.allclose(fn[bonded], KN * overlap[bonded], rtol=1e-9, atol=1e-15)
    assert fn[bonded].min() < -0.95 * STRENGTH  # it pulled up to (near) its strength
    assert np.all(contacts[bonded] == 1)
    # it broke at the strength: the first step past it
    first = int(np.argmin(bonded))
    assert -overlap[first - 1] <= gap_break < -overlap[first]
    # broken: no force, not a contact; the broken mark kept while within the
    # reach (persistent history), the history cleared beyond it
    assert np.all(fn[first:] == 0.0) and np.all(contacts[first:] == 0)
    within = -overlap[first:] < REACH
    assert np.all(state[first:][within] == -1.0)
    assert within.any() and not within.all()
    assert np.all(state[first:][~within] == 0.0)
    assert run.nupd > 5, "the bond's history must survive neighbour-list rebuilds"


@pytest.mark.parametrize("assembly", [two_disks, two_spheres], ids=["disks", "spheres"])
def test_an_unbonded_pair_never_pulls(bond_plugins, assembly):
    _, rows = pulled_apart(assembly(), 0.5, bonding=0.0)
    overlap, fn, state, contacts = rows.T
    assert np.all(fn >= 0.0)
    apart = overlap < 0.0
    assert apart.sum() > 100 and np.all(fn[apart] == 0.0) and np.all(contacts[apart] == 0)
    assert np.all(state == 0.0)


def flung_apart(speed, count, dt=0.002, surface=0.0):
    """Two free disks, touching, flung apart at relative ``speed``."""
    run = bond_run(two_disks(), [fixed(10**6, dt)], dt=dt, surface=surface)
    run.vel[0, 0] = -0.5 * speed
    run.vel[1, 0] = 0.5 * speed
    gaps = []
    for _ in steps(run, count):
        gaps.append(run.pos[1, 0] - run.pos[0, 0] - 1.0)
    return run, np.array(gaps)


def test_a_bond_holds_a_slow_pair_and_lets_a_fast_one_go_with_its_energy(bond_plugins):
    mass = float(np.pi * 0.25)  # rho = 1, r = 0.5
    reduced = 0.5 * mass
    capacity = 0.5 * STRENGTH**2 / KN  # the bond's stored energy at its strength
    slow = 0.5 * math.sqrt(2.0 * capacity / reduced)  # a quarter of the capacity
    run, gaps = flung_apart(slow, 12000)
    period = 2.0 * math.pi * math.sqrt(reduced / KN)
    assert 12000 * run.dt > 5 * period
    amplitude = slow * math.sqrt(reduced / KN)
    assert gaps.max() == pytest.approx(amplitude, rel=0.02)  # it oscillates, bound
    assert run.n_contacts == 1 and run.hist[pair_entry(run), 0] == 1.0
    fast = 2.0 * math.sqrt(2.0 * capacity / reduced)  # four times the capacity
    run, gaps = flung_apart(fast, 5000)
    assert gaps[-1] > 10 * REACH and run.n_contacts == 0
    # it leaves with what the bond did not take: v² = v0² − 2 capacity / m*
    expected = math.sqrt(fast**2 - 2.0 * capacity / reduced)
    assert run.vel[1, 0] - run.vel[0, 0] == pytest.approx(expected, rel=0.01)


def test_a_shape_without_gap_geometry_is_refused_naming_both_plugins(bond_plugins):
    plan = KernelPlan(shape="oval_plugins.shape_oval.kernels", contact="bondpkg.kernels",
                      boundary="oval_plugins.boundary_periodic.kernels",
                      control="oval_plugins.control_servo.kernels", rotation="planar", dim=2,
                      reach=True, owners={"oval_plugins.shape_oval.kernels": "shape.oval",
                                          "bondpkg.kernels": "contact.bond"})  # fmt: skip
    with pytest.raises(PluginError) as caught:
        compose(plan)
    message = str(caught.value)
    assert "\n" not in message
    for piece in ("contact.bond", "shape.oval", "reach", "pair_gap"):
        assert piece in message, (piece, message)


def test_a_no_reach_scene_composes_no_gap_stage():
    """A contact with no reach: the shape's pair_gap is not even imported, and
    the reach, persistence and bond switches are off whatever else is set."""
    common = dict(
        shape="oval_plugins.shape_circle.kernels",
        contact="oval_plugins.contact_linear.kernels",
        boundary="oval_plugins.boundary_periodic.kernels",
        control="oval_plugins.control_servo.kernels",
        rotation="planar",
        dim=2,
    )
    source = kernel_source(KernelPlan(**common))
    assert "HAS_REACH = False" in source and "PERSISTENT_HISTORY = False" in source
    assert "from oval_core.kernels.null_stages import pair_gap" in source
    assert kernel_source(KernelPlan(**common, persistent_history=True, bond_column=2)) == source
    reach = kernel_source(KernelPlan(**common, reach=True))
    assert "from oval_plugins.shape_circle.kernels import pair_gap" in reach


def test_the_reach_path_gives_the_bits_of_the_no_reach_path(bond_plugins, tmp_path):
    """The built-in linear model, and the same with a reach of 1e-300 (so the
    kernel takes the reach path: pair_gap, the bond and guard switches):
    the same B-file, bit for bit."""
    from test_dropin_plugins import lattice_scene

    files = {}
    for contact in ("linear", "tiny_reach"):
        sc = lattice_scene(["bfile"], name="reach")
        sc.plugins["contact"] = contact
        Run(sc, out_dir=tmp_path / contact).run()
        files[contact] = (tmp_path / contact / "Breach").read_bytes()
    assert len(files["linear"]) > 1000
    assert files["tiny_reach"] == files["linear"]


def test_negative_stored_energy_is_no_runaway(bond_plugins):
    """A bond whose stored energy is below zero (a surface energy ten times
    the energy given to the pair): the runaway-energy guard, which took the
    kinetic energy for more than the run was given, lets it run (every step
    returns DONE) and the stored energy is reported negative."""
    mass = float(np.pi * 0.25)
    capacity = 0.5 * STRENGTH**2 / KN
    speed = 0.5 * math.sqrt(2.0 * capacity / (0.5 * mass))
    kinetic = 0.25 * mass * speed**2  # each body at speed / 2
    run, gaps = flung_apart(speed, 4000, surface=10.0 * kinetic)
    assert run.n_contacts == 1 and gaps.max() < STRENGTH / KN
    assert run.acc[A_POT] < 0.0  # the stored energy of the last step
