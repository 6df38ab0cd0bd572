"""``oval bench accuracy`` and ``oval bench stability`` (oval_core.apps.studies) on tiny sweeps."""

from __future__ import annotations

import csv
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import disks

from oval_core.apps import studies
from oval_core.cli import main
from oval_core.formats.dfile import write_dfile

SVG = "{http://www.w3.org/2000/svg}"

TINY_SCENE = """\
name = "tiny"
startfile = "Dtiny"

[plugins]
writers = []

[params]
algori = 1
kn = 1.0
kratio = 1.0
frict = 0.5
rho = 0.0
dt = 0.0
nloop1 = 3
pcrit = [0.05, 0.05, 0.0]

[[segment]]
icontr = "000000"
igoal = 70
finalv = 2.0
ipts = 1

[[segment]]
icontr = "100000"
defrat = [0.0, -1.0e-4, 0.0, 0.0, 0.0, 0.0]
igoal = 70
finalv = 40.0
ipts = 10
"""


@pytest.fixture
def tiny_scene(tmp_path):
    """36 slightly overlapping disks on a lattice, then compressed along x2
    with σ11 held: a LoadComp in miniature."""
    d = 0.996
    pos = [[(a + 0.5) * d, (b + 0.5) * d] for a in range(6) for b in range(6)]
    write_dfile(tmp_path / "Dtiny", disks([0.5] * 36, pos, [[6 * d, 0], [0, 6 * d]]))
    path = tmp_path / "tiny.toml"
    path.write_text(TINY_SCENE, encoding="utf-8")
    return path


def _rows(path):
    with open(path, newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def _svg_texts(path):
    root = ET.parse(path).getroot()
    return root, [t.text for t in root.iter(f"{SVG}text")]


# --------------------------------------------------------------- accuracy
def test_curve_error_is_the_rms_difference_of_q_over_p0():
    strain = np.linspace(0.0, 1e-3, 11)
    records = []
    for e in strain:
        stress = np.diag([-1.0, -1.0 - 500.0 * e, 0.0])
        records.append({"defout": np.diag([0.0, -e, 0.0]), "stress": stress})
    axial, lateral = 1, [0]
    curve = studies.stress_strain(records, axial, lateral)
    assert np.allclose(curve[0], strain[:])  # strain grows throughout
    assert np.allclose(curve[1], 500.0 * strain)  # (σ22 − σ11)/p0 with p0 = −1
    shifted = (curve[0], curve[1] + 0.01)
    assert studies.curve_error(shifted, curve) == pytest.approx(0.01, rel=1e-12)
    assert studies.curve_error(curve, curve) == 0.0


def test_bench_accuracy_on_the_analytic_impact(tmp_path):
    """Two disks, linear contacts: the peak-overlap error against the exact
    solution falls with dt (second order: about 16× from 0.8 to 0.2)."""
    result = CliRunner().invoke(main, ["bench", "accuracy", "impact-linear", "--dt-fractions",
                                       "0.2,0.8", "--rates", "1", "--algori", "1", "--out",
                                       str(tmp_path)])  # fmt: skip
    assert result.exit_code == 0, result.output
    rows = _rows(tmp_path / "accuracy.csv")
    assert [r["kind"] for r in rows] == ["analytic", "analytic"]
    errors = {float(r["dt_fraction"]): float(r["error"]) for r in rows}
    assert 8.0 < errors[0.8] / errors[0.2] < 64.0
    residual = {float(r["dt_fraction"]): float(r["energy_residual"]) for r in rows}
    assert residual[0.2] < 2e-3 and residual[0.2] < residual[0.8] < 0.05
    assert all(float(r["wall_s"]) > 0.0 for r in rows)
    root, texts = _svg_texts(tmp_path / "work_precision.svg")
    assert "wall time of the run (s)" in texts
    assert "relative error of the peak overlap" in texts
    assert len(list(root.iter(f"{SVG}circle"))) >= 2


def test_bench_accuracy_on_a_scene_against_its_reference_run(tmp_path, tiny_scene):
    out = tmp_path / "study"
    result = CliRunner().invoke(main, ["bench", "accuracy", str(tiny_scene), "--dt-fractions",
                                       "0.4,0.8", "--rates", "1,3", "--algori", "1,2",
                                       "--out", str(out)])  # fmt: skip
    assert result.exit_code == 0, result.output
    rows = _rows(out / "accuracy.csv")
    assert list(rows[0]) == list(studies.CSV_COLUMNS)
    assert rows[0]["kind"] == "reference"
    assert float(rows[0]["rate"]) == pytest.approx(0.1)  # 10× slower than the slowest
    assert float(rows[0]["dt_fraction"]) == pytest.approx(0.2)  # half the smallest step
    runs = rows[1:]
    assert len(runs) == 8 and all(r["status"] == "ok" for r in runs)
    assert {(int(r["algori"]), float(r["dt_fraction"]), float(r["rate"])) for r in runs} == {
        (a, f, v) for a in (1, 2) for f in (0.4, 0.8) for v in (1.0, 3.0)
    }
    for r in runs:
        assert 0.0 < float(r["error"]) < 1.0
        assert float(r["energy_residual"]) < 0.05
        assert np.isfinite(float(r["chi1"]))
    # the same path at 3× the rate needs a third of the loading steps (the
    # pause of 2 time units keeps its length)
    steps = {(int(r["algori"]), float(r["dt_fraction"]), float(r["rate"])):
             int(r["deformation_steps"]) for r in runs}  # fmt: skip
    pause = round(2.0 / float(runs[0]["dt"]))
    assert steps[(1, 0.4, 1.0)] - pause == pytest.approx(3 * (steps[(1, 0.4, 3.0)] - pause),
                                                         abs=3)  # fmt: skip
    # algori 2 relaxes between deformation steps: more cycles than steps
    cycles = {(int(r["algori"]), float(r["dt_fraction"]), float(r["rate"])): int(r["cycles"])
              for r in runs}  # fmt: skip
    assert cycles[(2, 0.4, 1.0)] >= 3 * steps[(2, 0.4, 1.0)]
    # faster loading is further from the quasi-static reference
    errors = {(int(r["algori"]), float(r["dt_fraction"]), float(r["rate"])): float(r["error"])
              for r in runs}  # fmt: skip
    assert errors[(1, 0.4, 3.0)] > errors[(1, 0.4, 1.0)]
    root, texts = _svg_texts(out / "work_precision.svg")
    assert "RMS error of q/p0 against the reference" in texts
    assert len(list(root.iter(f"{SVG}circle"))) >= 4  # algori 1 (+ the legend's)
    assert len(list(root.iter(f"{SVG}rect"))) >= 4 + 2  # algori 2, background, frame


def test_a_scene_argument_is_a_toml_file_a_pair_or_a_builtin(tmp_path, tiny_scene):
    label, scene = studies.load_study_scene(str(tiny_scene))
    assert label == "tiny" and scene.assembly.n == 36
    assert studies.load_study_scene("impact-hertz")[1]["contact"] == "hertz_mindlin"
    with pytest.raises(studies.InputError, match="built-in name"):
        studies.load_study_scene(str(tmp_path / "Dtiny"))


# -------------------------------------------------------------- stability
def test_bench_stability_prints_the_table():
    result = CliRunner().invoke(main, ["bench", "stability", "linear kn=1", "gas holds stress",
                                       "rmsvel=5"])  # fmt: skip
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert lines[0].split()[:4] == ["case", "expected", "outcome", "message"]
    body = {line.split("  ")[0]: line for line in lines[2:]}
    assert set(body) == {"linear kn=1", "gas holds stress", "rmsvel=5"}
    assert "stable    stable" in body["linear kn=1"]
    assert "no contacts" in body["gas holds stress"]
    assert "moved more than half the smallest radius" in body["rmsvel=5"]


def test_bench_stability_refuses_an_unknown_case():
    result = CliRunner().invoke(main, ["bench", "stability", "no such case"])
    assert result.exit_code == 2
    assert "unknown stability case" in result.output


def test_bench_throughput_still_needs_startfiles():
    result = CliRunner().invoke(main, ["bench", "throughput"])
    assert result.exit_code == 2
    assert "STARTFILE" in result.output
