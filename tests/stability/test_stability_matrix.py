"""The stability matrix of :mod:`oval_core.apps.studies`: stiff and extreme cases,
each a stable run or a refusal that names its cause.

The cases are defined once, in ``oval_core.apps.studies.STABILITY_CASES``; ``oval
bench stability`` prints the same table. Cases whose shape plugin is not
installed (ovals, ellipses) are skipped.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from oval_core.apps import studies


def _params():
    for case in studies.STABILITY_CASES:
        marks = [pytest.mark.slow] if case.slow else []
        yield pytest.param(case, id=case.name, marks=marks)


@pytest.mark.parametrize("case", list(_params()))
def test_case_is_stable_or_clearly_refused(case, tmp_path):
    result = studies.run_case(case, out_dir=tmp_path)
    if result.outcome == "skipped":
        pytest.skip(result.message)
    assert result.outcome == case.expected, result.message
    if case.expected == "refused":
        assert re.search(case.match, result.message), result.message
    else:
        assert result.metrics["steps"] > 0
        assert result.metrics["energy_gain"] <= studies.GAIN_LIMIT
        assert result.metrics["mean_overlap"] < 0.05


def test_linear_stiffness_sweep_is_scale_free(tmp_path):
    """dt = 0 makes kn a choice of time unit: from kn = 1e-3 to 1e9 the same
    number of steps gives the same overlaps and the same energy balance."""
    results = [studies.run_case(c, out_dir=tmp_path) for c in studies.STABILITY_CASES
               if c.name.startswith("linear kn=")]  # fmt: skip
    assert len(results) == 5
    overlaps = np.array([r.metrics["mean_overlap"] for r in results])
    balance = np.array([r.metrics["balance"] for r in results])
    assert np.ptp(overlaps) < 1e-9 * overlaps.mean()
    assert np.ptp(balance) < 1e-6


def test_dt_limits_bracket_the_advised_step(tmp_path):
    """Just below the advised maximum runs, just above is refused, and the
    refusal quotes the maximum that the stable run used 0.99 of."""
    for model in ("linear", "hertz"):
        below = studies.run_case(studies.stability_case(f"{model} dt=0.99 max"), tmp_path)
        above = studies.run_case(studies.stability_case(f"{model} dt=1.01 max"), tmp_path)
        assert below.outcome == "stable" and above.outcome == "refused"
        quoted = float(re.search(r"maximum advised time step ([0-9.E+-]+)", above.message)[1])
        assert quoted == pytest.approx(below.metrics["dt_max"], rel=1e-5)
        assert below.metrics["dt"] == pytest.approx(0.99 * below.metrics["dt_max"], rel=1e-12)


def test_overlaps_of_five_percent_relax(tmp_path):
    for name in ("overlap 5% linear", "overlap 5% hertz"):
        result = studies.run_case(studies.stability_case(name), tmp_path)
        assert result.outcome == "stable", result.message
        assert result.metrics["max_overlap_start"] == pytest.approx(0.045, abs=0.005)
        assert result.metrics["max_overlap_end"] < 0.75 * result.metrics["max_overlap_start"]


def test_the_table_lists_every_case_with_its_verdict(tmp_path):
    names = ["linear kn=1", "gas holds stress"]
    results = studies.run_stability(names=names, out_dir=tmp_path)
    table = studies.stability_table(results)
    lines = table.splitlines()
    assert lines[0].split()[:4] == ["case", "expected", "outcome", "message"]
    assert len(lines) == 2 + len(names)
    assert "no contacts" in lines[-1] and "UNEXPECTED" not in table
