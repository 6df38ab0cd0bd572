"""contact.linear against the conformance kit, and OVAL's conventions
(kn multiplies the indentation; frict = 0 turns friction off)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from oval_core.api import RunParameters
from oval_core.testing import ContactSpec, parametrize_with_checks
from oval_plugins.contact_linear import plugin
from oval_plugins.contact_linear.kernels import contact_force

SPEC = ContactSpec(plugin)


@parametrize_with_checks([SPEC])
def test_conformance(spec, check):
    check(spec)


def test_kn_multiplies_the_indentation():
    """fn = kn · overlap / 2 and kt = kratio · kn / 2 (§8.1.14)."""
    mparams = plugin.parameters(RunParameters(kn=4.0, kratio=0.5, frict=0.3), {})
    assert mparams[0] == 2.0 and mparams[1] == 1.0 and mparams[2] == 0.3
    result = contact_force(0.01, 0.5, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0,
                           np.zeros((1, 4)), 0, 0.1, mparams)  # fmt: skip
    assert result[0] == pytest.approx(2.0 * 0.01)


def test_no_friction_means_no_tangential_force():
    mparams = plugin.parameters(RunParameters(kn=1.0, frict=0.0), {})
    hist = np.zeros((1, 4))
    result = contact_force(0.01, 0.5, 1.0, 1.0, 0.0, 0.0, 5.0, 0.0, 1.0, 0.0, 0.0,
                           hist, 0, 0.1, mparams)  # fmt: skip
    assert result[1:5] == (0.0, 0.0, 0.0, 0) and not hist.any()


def test_advised_step_is_ovals():
    """OVAL's LoadComp: kn = 1, dt = 1 assigns m = 9.76563 and advises 1.25."""
    mparams = plugin.parameters(RunParameters(kn=1.0), {})
    mass = plugin.mass_for_time_step(1.0, 0.5, mparams)
    assert mass == pytest.approx(9.765625)
    assert plugin.critical_time_step(mass, 0.5, mparams) == pytest.approx(1.25)
    assert plugin.critical_time_step(1.0, 0.5, mparams) == pytest.approx(0.4 / math.sqrt(1.0))


def _sliding_pair(fn_overlap, vty, hist, mparams, dt=0.1):
    # normal along x, tangential velocity of j relative to i along y
    return contact_force(fn_overlap, 0.5, 1.0, 1.0, 0.0, 0.0, vty, 0.0, 1.0, 0.0, 0.0,
                         hist, 0, dt, mparams)  # fmt: skip


def test_steady_sliding_dissipates_mu_fn_times_the_slip():
    """Eq. (12): a contact sliding at a constant normal force dissipates
    μ fn |v_t| dt each step."""
    mparams = plugin.parameters(RunParameters(kn=2.0, kratio=1.0, frict=0.4), {})
    hist = np.zeros((1, 4))
    for _ in range(200):  # load the spring up to the cap, then slide
        result = _sliding_pair(0.01, 0.05, hist, mparams)
    fn = result[0]
    assert result[4] == 1  # sliding
    assert result[6] == pytest.approx(0.4 * fn * 0.05 * 0.1, rel=1e-12)


def test_a_falling_cap_counts_the_slip_it_causes():
    """A contact sliding at its cap whose normal force then falls with no
    tangential motion: the spring slips back to the new cap, and that slip
    μ fn_new · (|f_t| − μ fn_new)/kt is dissipated. Counting only μ fn |v_t|
    dt (0 here) lost it, and the energy balance with it."""
    mparams = plugin.parameters(RunParameters(kn=2.0, kratio=1.0, frict=0.4), {})
    kt = mparams[1]
    hist = np.zeros((1, 4))
    for _ in range(200):
        _sliding_pair(0.01, 0.05, hist, mparams)
    held = math.hypot(hist[0, 0], hist[0, 1])
    result = _sliding_pair(0.006, 0.0, hist, mparams)  # fn falls, nothing moves
    cap = 0.4 * result[0]
    assert math.hypot(result[1], result[2]) == pytest.approx(cap)
    assert result[6] == pytest.approx(cap * (held - cap) / kt, rel=1e-12)
    # and what the spring gave up is that dissipation plus a second-order rest
    released = 0.5 * (held**2 - cap**2) / kt
    assert result[6] <= released
    assert released - result[6] == pytest.approx(0.5 * (held - cap) ** 2 / kt, rel=1e-9)
