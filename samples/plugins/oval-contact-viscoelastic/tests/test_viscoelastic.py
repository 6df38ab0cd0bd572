"""contact.linear_viscoelastic on its own: oval's conformance kit, the kernel
against its formulas, the parameters, the advised time step, and (when the
distribution is installed, so oval finds its entry point) a head-on impact."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from oval_core.api import PluginError, RunParameters
from oval_core.testing import ContactSpec, parametrize_with_checks

if importlib.util.find_spec("oval_contact_viscoelastic") is None:
    # collected from a plain checkout beside other folders (pytest then reads
    # the enclosing project's settings, not this distribution's pythonpath)
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from oval_contact_viscoelastic import plugin  # noqa: E402
from oval_contact_viscoelastic.kernels import contact_force, reset_history  # noqa: E402

M = 2.0  # mass of each particle: m_eff = 1


def force(overlap, vn, mparams, vt=(0.0, 0.0, 0.0), hist=None, dt=0.01):
    """contact_force for a contact along x between two particles of mass M."""
    if hist is None:
        hist = np.zeros((1, 3))
    return contact_force(overlap, 0.5, M, M, vn, vt[0], vt[1], vt[2], 1.0, 0.0, 0.0,
                         hist, 0, dt, mparams)  # fmt: skip


def params(zeta=0.2, frict=0.0, pcrit3=0.0, **extra):
    run = RunParameters(kn=2.0, kratio=0.5, frict=frict, pcrit=(0.0, 0.0, pcrit3))
    return plugin.parameters(run, {"zeta": zeta, **extra})


def conformance_parameters(damping, friction):
    """mparams for the kit: its damping fraction is the dashpot's zeta."""
    return plugin.parameters(RunParameters(kn=1.0, kratio=0.5, frict=friction), {"zeta": damping})


@parametrize_with_checks([ContactSpec(plugin, parameters=conformance_parameters)])
def test_conformance(spec, check):
    """Every property oval asks of a contact model (oval_core.testing)."""
    check(spec)


def test_parameters_follow_oval_conventions():
    p = params(zeta=0.3, frict=0.4, pcrit3=0.05)
    kn, kt, mu, zeta_n, zeta_t, inv_kt = p
    assert kn == 1.0  # OVAL's kn multiplies the indentation, half the overlap
    assert kt == 0.5  # kratio · kn
    assert mu == 0.4
    assert zeta_n == pytest.approx(0.35)  # zeta + pcrit(3)
    assert zeta_t == 0.05
    assert inv_kt == 2.0
    default = plugin.parameters(RunParameters(), {})
    assert default[3] == 0.2


@pytest.mark.parametrize(
    "extra",
    [{"zeta": -0.1}, {"zeta": "0.2"}, {"zeta": True}, {"zetta": 1}, {"kn": 0.0}, {"frict": -1}],
)
def test_bad_parameters_are_plugin_errors(extra):
    with pytest.raises(PluginError, match="contact.linear_viscoelastic"):
        plugin.parameters(RunParameters(), extra)


def test_normal_force_is_spring_plus_dashpot():
    p = params(zeta=0.2)
    eta = 2.0 * 0.2 * math.sqrt(1.0 * 1.0)  # 2·zeta·sqrt(m_eff·kn)
    overlap, vn = 0.01, -0.02  # closing
    fn, ftx, fty, ftz, sliding, energy, dslide, dvisc, kn, kt, fvisc = force(overlap, vn, p)
    assert fn == pytest.approx(1.0 * overlap + eta * 0.02)
    assert (ftx, fty, ftz, sliding, dslide) == (0.0, 0.0, 0.0, 0, 0.0)
    assert energy == pytest.approx(0.5 * 1.0 * overlap**2)
    assert dvisc == pytest.approx(eta * vn * vn * 0.01)  # power eta·vn², over dt
    assert fvisc == pytest.approx(eta * 0.02)
    assert kn == 1.0


def test_no_tension_when_opening_fast():
    p = params(zeta=0.5)
    fn, *_, dvisc, _, _, fvisc = force(0.001, 1.0, p)
    assert fn == 0.0
    assert fvisc == pytest.approx(0.001)  # the dashpot cancels the spring, no more
    assert dvisc == pytest.approx(0.001 * 1.0 * 0.01)


def test_zero_zeta_is_the_linear_spring():
    p = params(zeta=0.0)
    fn, *_, dvisc, _, _, fvisc = force(0.01, -0.5, p)
    assert fn == pytest.approx(0.01)
    assert dvisc == 0.0 and fvisc == 0.0


def test_slider_caps_the_tangential_force_and_reset_clears_it():
    p = params(zeta=0.2, frict=0.5)
    hist = np.zeros((1, 3))
    # a large tangential slip in one step: the spring would exceed mu·fn
    result = force(0.01, 0.0, p, vt=(0.0, 10.0, 0.0), hist=hist)
    fn, ftx, fty, ftz, sliding, energy, dslide = result[:7]
    assert sliding == 1
    limit = 0.5 * 1.0 * 0.01  # frict · kn · overlap
    assert math.hypot(ftx, fty, ftz) == pytest.approx(limit)
    # the slider takes the spring energy the cap cut off: (trial² − limit²) / (2 kt)
    trial = 0.5 * 10.0 * 0.01  # kt · slip
    assert dslide == pytest.approx((trial**2 - limit**2) / (2 * 0.5))
    assert energy == pytest.approx(0.5 * 1.0 * 0.01**2 + limit**2 / (2 * 0.5))
    assert fty < 0.0  # opposes the slip of j relative to i
    assert hist[0, 1] == pytest.approx(fty)
    reset_history(hist, 0)
    assert (hist == 0.0).all()


def test_advised_step_shrinks_with_damping():
    undamped = params(zeta=0.0)
    damped = params(zeta=0.2)
    base = plugin.critical_time_step(1.0, 0.5, undamped)
    assert base == pytest.approx(0.4 * math.sqrt(1.0 / 2.0))  # contact.linear's rule
    ratio = plugin.critical_time_step(1.0, 0.5, damped) / base
    assert ratio == pytest.approx(math.sqrt(1.04) - 0.2)
    # the mass oval assigns for dt makes dt 0.8 of the advised step
    mass = plugin.mass_for_time_step(1.0, 0.5, damped)
    assert plugin.critical_time_step(mass, 0.5, damped) == pytest.approx(1.25)


def test_head_on_impact_restitution():
    from oval_core.api import find_plugins

    info = find_plugins().get("contact.linear_viscoelastic")
    if info is None:
        pytest.skip("the distribution is not installed (pip install .): oval cannot find it")
    from oval_core.api import Assembly, Run, Scene, Segment

    dt, speed = 0.01, 0.1
    assembly = Assembly(kshape=1, dim=2, xcell=np.diag([20.0, 20.0, 1.0]),
                        shape_params=np.ones((2, 1)),
                        positions=np.array([[8.0, 10.0, 0.0], [12.0, 10.0, 0.0]]),
                        orientations=np.zeros((2, 0)))  # fmt: skip
    scene = Scene(
        name="impact",
        params=RunParameters(kn=1.0, frict=0.0, rho=1.0, dt=dt, pcrit=(0.0, 0.0, 0.0)),
        segments=[Segment(igoal=70, finalv=32.0, ipts=3200)],
        assembly=assembly,
        plugins={"shape": "circle", "contact": "linear_viscoelastic", "boundary": "periodic",
                 "control": "servo", "writers": []},
        plugin_params={"contact.linear_viscoelastic": {"zeta": 0.1}},
    )  # fmt: skip
    run = Run(scene)
    run.vel[0, 0], run.vel[1, 0] = speed / 2, -speed / 2
    run.run()
    restitution = (run.vel[1, 0] - run.vel[0, 0]) / speed
    # exp(-pi·zeta/sqrt(1 - zeta²)) = 0.73 for zeta = 0.1, a bit more without tension
    assert restitution == pytest.approx(math.exp(-math.pi * 0.1 / math.sqrt(0.99)), abs=0.06)
