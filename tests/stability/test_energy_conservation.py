"""Frictionless, undamped collisions in a dilute gas of 49 disks conserve
kinetic + elastic energy (the leapfrog's O(dt²) error, no drift).

Both versions cover the same time and the same collisions; the default one
takes 10× the time step of the long one (see ``GAS_SHORT``/``GAS_LONG`` in
:mod:`oval_core.apps.studies` for the bounds and their measurement).
"""

from __future__ import annotations

import pytest

from oval_core.apps import studies


def _drift(steps, tmp_path):
    result = studies.run_case(studies.stability_case(studies.gas_case_name(steps)), tmp_path)
    assert result.outcome == "stable", result.message
    assert result.metrics["records_in_collision"] >= 10
    return result.metrics["energy_drift"]


def test_elastic_gas_conserves_energy_over_1e4_steps(tmp_path):
    steps, _, bound = studies.GAS_SHORT
    assert _drift(steps, tmp_path) < bound


@pytest.mark.slow
def test_elastic_gas_conserves_energy_over_1e5_steps(tmp_path):
    steps, _, bound = studies.GAS_LONG
    assert bound <= 1e-6
    assert _drift(steps, tmp_path) < bound


def test_energy_error_is_second_order(tmp_path):
    """The same gas over the same time at 0.1 and 0.05 of the advised step:
    the drift falls by about 4 (a first-order error would halve it)."""
    drifts = []
    for fraction in (0.1, 0.05):
        steps = int(round(studies.GAS_SHORT[0] * studies.GAS_SHORT[1] / fraction))
        case = studies.StabilityCase("gas", "", "stable",
                                     studies._elastic_gas_scene(steps, fraction), prepare=None,
                                     check=studies._conserves(1.0))  # fmt: skip
        result = studies.run_case(case, out_dir=tmp_path)
        drifts.append(result.metrics["energy_drift"])
    assert 2.5 < drifts[0] / drifts[1] < 8.0, drifts
