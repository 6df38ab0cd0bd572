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
