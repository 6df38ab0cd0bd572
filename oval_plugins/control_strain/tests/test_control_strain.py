"""control.strain against the conformance kit: it holds no stress, so only
the deformation rates are checked."""

from oval_core.testing import ControlSpec, parametrize_with_checks
from oval_plugins.control_strain import plugin


@parametrize_with_checks([ControlSpec(plugin, holds_stress=False)])
def test_conformance(spec, check):
    check(spec)
