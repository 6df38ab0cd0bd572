"""control.servo against the conformance kit: rates followed, a held
component pushed towards its target and settling on it."""

from oval_core.testing import ControlSpec, check_control_plugin, parametrize_with_checks
from oval_plugins.control_servo import plugin


@parametrize_with_checks([ControlSpec(plugin)])
def test_conformance(spec, check):
    check(spec)


def test_conformance_with_algori_1_gains():
    """The smaller default gain of algori = 1 settles too (in more steps)."""
    check_control_plugin(ControlSpec(plugin, parameters=lambda: [0.05, 1e-4, 0.005],
                                     settle_steps=2000))  # fmt: skip
