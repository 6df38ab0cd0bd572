"""contact.bond on its own: oval's conformance kit (with and without bonds),
the kernel against the law (tension across a gap up to the strength, shear
up to the shear strength, breakage and where its energy goes, the slider of
an unbonded contact), the parameters and their errors, the advised step."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from oval_core.api import PluginError, RunParameters
from oval_core.testing import ContactSpec, parametrize_with_checks

if importlib.util.find_spec("oval_contact_bond") is None:
    # collected from a plain checkout beside other folders (pytest then reads
    # the enclosing project's settings, not this distribution's pythonpath)
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from oval_contact_bond import plugin  # noqa: E402
from oval_contact_bond.kernels import (  # noqa: E402
    BONDED,
    BROKEN,
    H_BOND,
    contact_force,
    reset_history,
)

M = 2.0  # mass of each particle: m_eff = 1
KN = 2.0  # OVAL's kn: the spring against the overlap is kn / 2 = 1
STRENGTH = 1e-3
SHEAR = 5e-4


def params(**extra):
    run = RunParameters(kn=KN, kratio=0.5, frict=0.5, pcrit=(0.0, 0.0, 0.0))
    return plugin.parameters(run, {"strength": STRENGTH, "shear_strength": SHEAR, **extra})


def force(overlap, mparams, hist, vn=0.0, vt=(0.0, 0.0, 0.0), dt=0.01):
    """contact_force for a contact along x between two particles of mass M."""
    return contact_force(overlap, 0.5, M, M, vn, vt[0], vt[1], vt[2], 1.0, 0.0, 0.0,
                         hist, 0, dt, mparams)  # fmt: skip


def history():
    return np.zeros((1, plugin.history_size + 1))


@parametrize_with_checks([
    # without bonds: the linear spring and Coulomb slider, every property
    ContactSpec(plugin, extra={"bonding": 0}),
    # with bonds forming where surfaces meet (the kit's bodies meet and part;
    # it calls the model only while they overlap)
    ContactSpec(plugin, expected_failures={
        "check_coulomb_limit": "a bonded contact carries shear beyond mu fn, with no slider, "
                               "up to its shear strength (then it breaks)"}),
])  # fmt: skip
def test_conformance(spec, check):
    """Every property oval asks of a contact model (oval_core.testing)."""
    check(spec)


def test_parameters_follow_oval_conventions_and_default_the_reach():
    p = params()
    assert p[0] == 1.0  # OVAL's kn multiplies the indentation, half the overlap
    assert p[1] == 0.5  # kratio · kn
    assert plugin.reach(p) == pytest.approx(1.5 * STRENGTH / 1.0)
    assert plugin.stiffness(p) == 1.0
    default = plugin.parameters(RunParameters(), {})
    assert default[4] == 1e-3 and default[5] == 1e-3  # shear strength defaults to strength
    assert plugin.reach(params(reach=0.01)) == 0.01


@pytest.mark.parametrize("extra, message", [
    ({"strenght": 1e-3}, "unknown parameter"),
    ({"strength": 0.0}, "strength = 0.0"),
    ({"strength": "big"}, "strength = 'big'"),
    ({"bonding": 3}, "bonding = 3"),
    ({"bonding": True}, "bonding = True"),
    ({"reach": 5e-4}, "must exceed strength / \\(kn/2\\)"),
    ({"kratio": -1}, "kratio = -1"),
])  # fmt: skip
def test_bad_parameters_are_plugin_errors(extra, message):
    with pytest.raises(PluginError, match=message):
        params(**extra)


def test_a_bond_pulls_across_the_gap_until_its_strength_then_breaks_booking_its_energy():
    p = params()
    hist = history()
    fn, *_ = force(1e-4, p, hist)  # first touch: the bond forms
    assert fn == pytest.approx(1e-4) and hist[0, H_BOND] == BONDED
    for gap in np.linspace(0.0, 0.999 * STRENGTH, 50):
        fn, _, _, _, sliding, energy, dslide, dvisc, kn, _, _ = force(-gap, p, hist)
        assert fn == pytest.approx(-gap)  # kn · overlap, in tension
        assert energy == pytest.approx(0.5 * gap * gap)
        assert (sliding, dslide, dvisc, kn) == (0, 0.0, 0.0, 1.0)
    gap = 1.001 * STRENGTH
    fn, ftx, fty, ftz, sliding, energy, dslide, dvisc, *_ = force(-gap, p, hist)
    assert (fn, ftx, fty, ftz, energy) == (0.0, 0.0, 0.0, 0.0, 0.0)
    assert dvisc == pytest.approx(0.5 * gap * gap)  # the bond's energy, as contact dissipation
    assert hist[0, H_BOND] == BROKEN
    # broken for good: no pull, and touching again does not bond it
    assert force(-1e-4, p, hist)[0] == 0.0
    assert force(1e-4, p, hist)[0] == pytest.approx(1e-4) and hist[0, H_BOND] == BROKEN
    assert force(-1e-4, p, hist)[0] == 0.0


def test_an_unbonded_pair_never_pulls():
    for bonding in (0, 2):  # 2: the kernel forms no bond; the run's start does
        p = params(bonding=bonding)
        hist = history()
        assert force(1e-4, p, hist)[0] == pytest.approx(1e-4)
        assert hist[0, H_BOND] == 0.0
        result = force(-1e-4, p, hist, vt=(0.0, 1.0, 0.0))
        assert result[:4] == (0.0, 0.0, 0.0, 0.0) and not hist[0, :3].any()


def test_a_bond_carries_shear_without_slider_up_to_its_shear_strength():
    p = params()
    hist = history()
    overlap, slip, dt = 1e-4, 1e-3, 0.01  # kt · slip · dt = 5e-6 a step
    loads = []
    for _ in range(200):
        result = force(overlap, p, hist, vt=(0.0, slip, 0.0), dt=dt)
        loads.append((-result[2], result[4], hist[0, H_BOND]))
        if hist[0, H_BOND] != BONDED:
            break
    ft, sliding, state = np.array(loads).T
    assert ft[-2] > 9 * 0.5 * overlap  # far beyond mu fn = 5e-5 while bonded, no sliding
    assert not sliding[:-1].any() and ft[-2] <= SHEAR
    # the step past the shear strength: broken, and the slider caps it at mu fn
    assert state[-1] == BROKEN and sliding[-1] == 1
    assert ft[-1] == pytest.approx(0.5 * overlap)


def test_a_bond_breaks_in_shear_across_a_gap_and_books_both_springs():
    p = params()
    hist = history()
    force(0.0, p, hist)  # bonded where the surfaces meet
    gap = 2e-4
    hist[0, 1] = -0.99 * SHEAR  # a loaded shear spring
    result = force(-gap, p, hist, vt=(0.0, 1.0, 0.0), dt=0.01)  # + 5e-3 of shear
    assert hist[0, H_BOND] == BROKEN and result[0] == 0.0
    trial = 0.99 * SHEAR + 0.5 * 1.0 * 0.01
    assert result[7] == pytest.approx(0.5 * gap * gap + 0.5 * trial * trial / 0.5)


def test_reset_history_forgets_the_bond():
    p = params()
    hist = np.zeros((2, plugin.history_size + 1))
    contact_force(1e-4, 0.5, M, M, 0.0, 0.0, 1e-3, 0.0, 1.0, 0.0, 0.0, hist, 1, 0.01, p)
    assert hist[1, H_BOND] == BONDED and hist[1, 1] != 0.0
    reset_history(hist, 1)
    assert not hist.any()


def test_advised_step_is_the_linear_models():
    p = params()
    assert plugin.critical_time_step(1.0, 0.5, p) == pytest.approx(0.4 * math.sqrt(1.0 / KN))
    mass = plugin.mass_for_time_step(1.0, 0.5, p)
    assert plugin.critical_time_step(mass, 0.5, p) == pytest.approx(1.25)
