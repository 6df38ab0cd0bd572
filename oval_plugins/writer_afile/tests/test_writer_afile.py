"""The A-file: header block, column labels, rows, extra columns, round trip."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

import oval_core
from oval_core.api import RunParameters
from oval_core.testing import WriterSpec, parametrize_with_checks
from oval_plugins.writer_afile import AFileWriter, read_afile, standard_columns
from oval_plugins.writer_afile import plugin as afile_plugin

B_QUANTITIES = [
    "knrgy", "pnrgy", "chi1", "chi2", "chi3", "chi4", "psi", "viscbt", "viscct", "slidet",
    "work1t", "xloops",
]  # fmt: skip


def fake_run(tmp_path, dim: int) -> SimpleNamespace:
    params = RunParameters(title="Biaxial test\tof circles", kn=1.0e5, kratio=0.5, frict=0.5)
    scene = SimpleNamespace(
        name="Load1", runfile="/runs/Load1", startfile="/data/Dcircls_1002_2", params=params
    )
    return SimpleNamespace(
        out_dir=tmp_path, dim=dim, scene=scene, n=1002, dt=0.25, summary_start={},
        progress_total=None,
    )  # fmt: skip


def make_record(k: int, dim: int, extra: dict | None = None) -> dict:
    defout = np.zeros((3, 3))
    stress = np.zeros((3, 3))
    defout[0, 0], defout[1, 1], defout[0, 1] = 1e-4 * k, -2e-4 * k, 3e-4 * k
    stress[0, 0], stress[1, 1] = -100.0 - k, -200.0 - k
    stress[0, 1] = stress[1, 0] = 0.1 * k
    if dim == 3:
        defout[2, 2], defout[0, 2], defout[1, 2] = -5e-5 * k, 1e-5 * k, 2e-5 * k
        stress[2, 2] = -300.0 - k
        stress[0, 2] = stress[2, 0] = 0.2 * k
        stress[1, 2] = stress[2, 1] = 0.3 * k
    record = {
        "timer": 2.0 * k,
        "istep": 1 + k // 3,
        "defout": defout,
        "stress": stress,
        "ntacts": 1600 + k,
        "iout": k,
        "nupd": 1,
        "ipt2": 18108,
        "sweep": 0.0,
    }
    for n, key in enumerate(B_QUANTITIES):
        record[key] = (n + 1) * 1.1e-3 * (k + 1) / 3.0
    if extra is not None:
        record["extra"] = extra
    return record


def test_standard_columns():
    assert standard_columns(2) == [
        "timer", "istep", "F11-1", "F22-1", "F12", "S11", "S22", "S12", "ntacts",
        *B_QUANTITIES,
    ]  # fmt: skip
    assert standard_columns(3) == [
        "timer", "istep", "F11-1", "F22-1", "F33-1", "F12", "F13", "F23",
        "S11", "S22", "S33", "S12", "S13", "S23", "ntacts", *B_QUANTITIES,
    ]  # fmt: skip


def test_exact_text_2d(tmp_path):
    run = fake_run(tmp_path, 2)
    writer = AFileWriter()
    writer.oval_run_start(run=run)
    writer.oval_output(run=run, record=make_record(1, 2))
    # flushed: the row is on disk before the run ends
    lines = (tmp_path / "ALoad1.txt").read_text().split("\n")
    writer.oval_run_end(run=run, summary={})
    assert lines[:10] == [
        "title\tBiaxial test of circles",  # the tab of the title would split the cell
        "RunFile\tLoad1",
        "StartFile\tDcircls_1002_2",
        "particles\t1002",
        "dim\t2",
        "kn\t100000.0",
        "kratio\t0.5",
        "frict\t0.5",
        "dt\t0.25",
        f"version\toval-{oval_core.__version__}",
    ]
    assert lines[10] == "\t".join(standard_columns(2))
    record = make_record(1, 2)
    expected = ["2.0", "1", "0.0001", "-0.0002", "0.0003", "-101.0", "-201.0", "0.1", "1601"]
    expected += [repr(record[key]) for key in B_QUANTITIES]
    assert lines[11].split("\t") == expected
    assert lines[12] == ""


@pytest.mark.parametrize("dim", [2, 3])
def test_round_trip_with_extra_columns(tmp_path, dim):
    run = fake_run(tmp_path, dim)
    writer = AFileWriter()
    writer.oval_run_start(run=run)
    records = []
    for k in range(6):
        extra = {"F(1,1)": 0.5 + 0.01 * k, "F(2,2)": 0.5 - 0.01 * k, "v": 0.3}
        if k == 4:
            del extra["v"]  # missing later: an empty cell
        if k == 5:
            extra["late"] = 1.0  # not in the first record: not written
        records.append(make_record(k, dim, extra))
        writer.oval_output(run=run, record=records[-1])
    writer.oval_run_end(run=run, summary={})

    header, columns = read_afile(tmp_path / "ALoad1.txt")
    assert header["title"] == "Biaxial test of circles"
    assert header["RunFile"] == "Load1"
    assert header["StartFile"] == "Dcircls_1002_2"
    assert header["particles"] == 1002 and header["dim"] == dim
    assert header["kn"] == 1.0e5 and header["kratio"] == 0.5
    assert header["frict"] == 0.5 and header["dt"] == 0.25
    assert list(columns) == standard_columns(dim) + ["F(1,1)", "F(2,2)", "v"]

    np.testing.assert_array_equal(columns["timer"], [r["timer"] for r in records])
    assert columns["istep"].dtype == np.int64 and columns["ntacts"].dtype == np.int64
    np.testing.assert_array_equal(columns["istep"], [r["istep"] for r in records])
    np.testing.assert_array_equal(columns["ntacts"], [r["ntacts"] for r in records])
    parts = [("F11-1", 0, 0), ("F22-1", 1, 1), ("F12", 0, 1)]
    parts += [("S11", 0, 0), ("S22", 1, 1), ("S12", 0, 1)]
    if dim == 3:
        parts += [("F33-1", 2, 2), ("F13", 0, 2), ("F23", 1, 2)]
        parts += [("S33", 2, 2), ("S13", 0, 2), ("S23", 1, 2)]
    for label, i, j in parts:
        source = "defout" if label.startswith("F") else "stress"
        np.testing.assert_array_equal(columns[label], [r[source][i, j] for r in records], label)
    for key in B_QUANTITIES:  # repr: bit-exact
        np.testing.assert_array_equal(columns[key], [r[key] for r in records], key)
    np.testing.assert_array_equal(columns["F(1,1)"], [0.5 + 0.01 * k for k in range(6)])
    v = columns["v"]
    assert np.isnan(v[4]) and np.all(v[[0, 1, 2, 3, 5]] == 0.3)


def test_a_run_without_records_still_has_the_label_line(tmp_path):
    run = fake_run(tmp_path, 3)
    writer = AFileWriter()
    writer.oval_run_start(run=run)
    writer.oval_run_end(run=run, summary={"stopped": "NaN in forces"})
    header, columns = read_afile(tmp_path / "ALoad1.txt")
    assert header["dim"] == 3
    assert list(columns) == standard_columns(3)
    assert all(len(values) == 0 for values in columns.values())


def test_extra_label_clashing_with_a_standard_column(tmp_path):
    run = fake_run(tmp_path, 2)
    writer = AFileWriter()
    writer.oval_run_start(run=run)
    with pytest.raises(ValueError, match="chi1"):
        writer.oval_output(run=run, record=make_record(0, 2, {"chi1": 1.0}))
    writer.oval_run_end(run=run, summary={})


def test_reader_names_a_short_row(tmp_path):
    path = tmp_path / "Abad.txt"
    path.write_text("title\tx\ntimer\tistep\n1.0\n")
    with pytest.raises(ValueError, match="line 3: 1 cells, expected 2"):
        read_afile(path)


def test_plugin_object_is_what_the_registry_loads_and_its_hooks_match_the_specs():
    """The registry's ``writer.afile`` is this object, and pluggy accepts its
    hook implementations against oval_core/hookspecs.py (a misspelt hook or
    argument name is refused)."""
    import pluggy

    from oval_core import hookspecs
    from oval_core.registry import Registry
    from oval_plugins.writer_afile import plugin

    assert Registry().load("writer", "afile") is plugin
    manager = pluggy.PluginManager("oval")
    manager.add_hookspecs(hookspecs)
    manager.register(plugin, name="writer.afile")
    manager.check_pending()
    assert manager.get_hookcallers(plugin)


# ------------------------------------------------------------ conformance
@parametrize_with_checks(
    [WriterSpec(afile_plugin, files=("A*.txt",), read=read_afile, records=True)]
)
def test_conformance(spec, check):
    """The kit's writer checks: the A-file appears, reads back as the run's
    records, and is complete after a run stopped by an error."""
    check(spec)
