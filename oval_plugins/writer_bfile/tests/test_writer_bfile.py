"""The B-file against the manual's formats (§10.3, §10.4) and a round trip."""

from __future__ import annotations

import re
from types import SimpleNamespace

import numpy as np
import pytest

import oval_core
from oval_core.api import RunParameters
from oval_core.testing import WriterSpec, parametrize_with_checks
from oval_plugins.writer_bfile import (
    FORMAT_2D,
    FORMAT_3D,
    LAYOUT_2D,
    LAYOUT_3D,
    BFileWriter,
    field_columns,
    format_header,
    format_record,
    read_bfile,
    read_bfile_header,
)
from oval_plugins.writer_bfile import plugin as bfile_plugin

# The manual's format statements, copied as printed (§10.3 and §10.4).
MANUAL_FORMAT_2D = """
1pe14.7, 1x, 1pe14.6, 1pe14.6, 1pe14.6, 1pe14.6, i9,/,
2x,1pe9.2, 4x, 1pe14.6, 1pe14.6, 1pe14.6, 1pe14.6, 1pe9.2,/,
2x,1pe9.2, 1pe9.2, 1pe9.2, 1pe14.6, 1pe14.6, 1pe14.6, 0pf9.2
"""
MANUAL_FORMAT_3D = """
1pe14.7,  1x,  1pe14.6,  1pe14.6,  1pe14.6,  1pe14.6,  i7,/,
1pe15.2,  1pe14.6,  1pe14.6,  1pe14.6,  1pe14.6,  1pe14.6,  /,
1pe15.2,  1pe14.6,  1pe14.6,  1pe14.6,  1pe14.6,  1pe14.6,  /,
1pe15.2,  1pe14.6,  1pe14.6,  1pe14.6,  1pe14.6,  1pe14.6,  /,
1pe15.2,  1pe14.2,  1pe14.6,  1pe14.6,  1pe14.6,  0pf14.2
"""

# The manual's example records, as printed. The transcription of the manual
# has lost and gained blanks (runs of spaces came out as about two), so these
# lines do not have the widths of the format: e.g. the 2D first line should
# start with one blank (1pe14.7 of a 13-character number) and have three
# between timer and defout(1,1) (the 1x plus one), and i9 puts five blanks
# before 1623, not two. The values and their digits are what we compare to
# these; the columns are checked against the format itself (EXPECTED_*).
MANUAL_EXAMPLE_2D = [
    "1.0320000E-04  5.948067E-05 -1.984000E-04  0.000000E+00  4.212188E-04  1623",
    " 6.49E-04      -1.551593E+04 -2.071540E+04 -2.774535E+01  9.690910E+00  3.29E-07",
    " 1.03E-03  0.00E+00  7.11E-04  6.519467E-03  5.346882E-02  2.655151E+00  3.00",
]
MANUAL_EXAMPLE_3D = [
    "2.6000000E-05  5.313745E-06 -5.000000E-05  0.000000E+00  6.161242E-05  5168",
    "   9.65E-05  0.000000E+00  0.000000E+00  0.000000E+00  4.398784E+02",
    "   1.13E-04 -5.684897E+05 -6.075969E+05 -5.778599E+05  2.126770E-02",
    "   0.00E+00 -2.138418E+04  5.103270E+03 -1.097130E+04  2.574228E+01",
    "   6.82E-05      5.10E-07  2.169865E-02  0.000000E+00      30.00",
]

# The same records as a Fortran compiler writes them with the formats above
# (worked out by hand from the edit descriptors: every field right-justified
# in its width).
EXPECTED_2D = [
    " 1.0320000E-04   5.948067E-05 -1.984000E-04  0.000000E+00  4.212188E-04     1623",
    "   6.49E-04     -1.551593E+04 -2.071540E+04 -2.774535E+01  9.690910E+00 3.29E-07",
    "   1.03E-03 0.00E+00 7.11E-04  6.519467E-03  5.346882E-02  2.655151E+00     3.00",
]
EXPECTED_3D = [
    " 2.6000000E-05   5.313745E-06 -5.000000E-05  0.000000E+00  6.161242E-05   5168",
    "       9.65E-05  0.000000E+00  0.000000E+00  0.000000E+00  4.398784E+02",
    "       1.13E-04 -5.684897E+05 -6.075969E+05 -5.778599E+05  2.126770E-02",
    "       0.00E+00 -2.138418E+04  5.103270E+03 -1.097130E+04  2.574228E+01",
    "       6.82E-05      5.10E-07  2.169865E-02  0.000000E+00         30.00",
]


def record_2d() -> dict:
    """The manual's 2D example record (§10.3)."""
    defout = np.zeros((3, 3))
    defout[0, 0], defout[1, 1], defout[0, 1] = 5.948067e-05, -1.984e-04, 0.0
    stress = np.zeros((3, 3))
    stress[0, 0], stress[1, 1] = -1.551593e04, -2.071540e04
    stress[0, 1] = stress[1, 0] = -2.774535e01
    return {
        "timer": 1.032e-04,
        "defout": defout,
        "knrgy": 4.212188e-04,
        "ntacts": 1623,
        "chi1": 6.49e-04,
        "stress": stress,
        "pnrgy": 9.690910,
        "psi": 3.29e-07,
        "chi2": 1.03e-03,
        "chi3": 0.0,
        "chi4": 7.11e-04,
        "viscbt": 6.519467e-03,
        "viscct": 0.0,
        "slidet": 5.346882e-02,
        "work1t": 2.655151,
        "xloops": 3.0,
    }


def record_3d() -> dict:
    """The manual's 3D example record (§10.4)."""
    defout = np.zeros((3, 3))
    defout[0, 0], defout[1, 1], defout[2, 2] = 5.313745e-06, -5.0e-05, 0.0
    stress = np.zeros((3, 3))
    stress[0, 0], stress[1, 1], stress[2, 2] = -5.684897e05, -6.075969e05, -5.778599e05
    stress[0, 1] = stress[1, 0] = -2.138418e04
    stress[0, 2] = stress[2, 0] = 5.103270e03
    stress[1, 2] = stress[2, 1] = -1.097130e04
    return {
        "timer": 2.6e-05,
        "defout": defout,
        "knrgy": 6.161242e-05,
        "ntacts": 5168,
        "chi1": 9.65e-05,
        "pnrgy": 4.398784e02,
        "chi2": 1.13e-04,
        "stress": stress,
        "slidet": 2.126770e-02,
        "chi3": 0.0,
        "work1t": 2.574228e01,
        "chi4": 6.82e-05,
        "psi": 5.10e-07,
        "viscbt": 2.169865e-02,
        "viscct": 0.0,
        "xloops": 30.0,
    }


def fake_run(tmp_path, dim: int) -> SimpleNamespace:
    scene = SimpleNamespace(
        name="Load1", startfile="/data/samples/Dcircls_1002_2", params=RunParameters()
    )
    return SimpleNamespace(
        out_dir=tmp_path, dim=dim, scene=scene, n=1002, dt=1.0, summary_start={},
        progress_total=None,
    )  # fmt: skip


def descriptors(manual_format: str) -> list[list[str]]:
    """Edit descriptors of a format statement, split into lines at '/'."""
    lines = []
    for chunk in manual_format.split("/"):
        items = [d.strip() for d in chunk.split(",") if d.strip()]
        if items:
            lines.append(items)
    return lines


def test_layout_2d_is_the_manual_format():
    assert [[d for _, d in line] for line in LAYOUT_2D] == descriptors(MANUAL_FORMAT_2D)


def test_layout_3d_is_the_manual_format_less_one_field_on_lines_2_to_5():
    # See LAYOUT_3D: the manual's variables and example have five values on
    # lines 2-5, its format statement six descriptors; one 1pe14.6 goes.
    manual = descriptors(MANUAL_FORMAT_3D)
    ours = [[d for _, d in line] for line in LAYOUT_3D]
    assert ours[0] == manual[0]
    for mine, theirs in zip(ours[1:], manual[1:], strict=True):
        theirs = list(theirs)
        theirs.remove("1pe14.6")
        assert mine == theirs


@pytest.mark.parametrize(
    "dim, record, example, expected",
    [
        (2, record_2d(), MANUAL_EXAMPLE_2D, EXPECTED_2D),
        (3, record_3d(), MANUAL_EXAMPLE_3D, EXPECTED_3D),
    ],
)
def test_record_matches_manual_example(dim, record, example, expected):
    lines = format_record(dim, record).split("\n")
    assert lines[-1] == ""
    lines = lines[:-1]
    # the manual's values, with its digits and exponents
    assert [line.split() for line in lines] == [line.split() for line in example]
    # the columns of the format
    assert lines == expected


@pytest.mark.parametrize("dim, record", [(2, record_2d()), (3, record_3d())])
def test_every_field_sits_in_its_columns(dim, record):
    layout = LAYOUT_2D if dim == 2 else LAYOUT_3D
    lines = format_record(dim, record).split("\n")[:-1]
    for line, spans, fields in zip(lines, field_columns(dim), layout, strict=True):
        width = sum(
            int(re.search(r"(\d+)(?:\.\d+)?$", d.rstrip("x") or "1").group(1)) for _, d in fields
        )
        assert len(line) == width
        tokens = line.split()
        assert len(tokens) == len(spans)
        for (name, start, end), token in zip(spans, tokens, strict=True):
            # right-justified: the field's text ends at the last column of its width
            assert line[start:end].strip() == token, name
            assert line[end - 1] != " ", name
            assert line[start:end].startswith(" ") or line[start] == "-", name


def test_field_columns_2d():
    spans = field_columns(2)
    assert spans[0] == [
        ("timer", 0, 14),
        ("defout11", 15, 29),
        ("defout22", 29, 43),
        ("defout12", 43, 57),
        ("knrgy", 57, 71),
        ("ntacts", 71, 80),
    ]
    assert spans[1][0] == ("chi1", 2, 11)
    assert spans[1][1] == ("stress11", 15, 29)
    assert spans[2][-1] == ("xloops", 71, 80)


def test_header_line():
    line = format_header(2, "Dcircls_1002_2")
    assert len(line) == 4 + 2 + 50 + 2 + 20
    assert line[0:4] == "   2"
    assert line[4:6] == "  "
    assert line[6:56] == "Dcircls_1002_2".ljust(50)
    assert line[56:58] == "  "
    assert line[58:78] == f"oval-{oval_core.__version__}".ljust(20)
    assert format_header(3, "Dsphere_1800")[0:4] == "   3"
    # a name longer than the a50 field is cut, as Fortran does
    assert format_header(2, "x" * 60)[6:58] == "x" * 50 + "  "


@pytest.mark.parametrize("dim", [2, 3])
def test_writer_hooks_write_header_and_flush_each_record(tmp_path, dim):
    writer = BFileWriter()
    run = fake_run(tmp_path, dim)
    record = record_2d() if dim == 2 else record_3d()
    writer.oval_run_start(run=run)
    writer.oval_output(run=run, record=record)
    path = tmp_path / "BLoad1"
    # before run end: the record must already be on disk
    text = path.read_text()
    lines = text.split("\n")
    assert lines[0] == format_header(dim, "Dcircls_1002_2")
    assert lines[1:-1] == (EXPECTED_2D if dim == 2 else EXPECTED_3D)
    writer.oval_output(run=run, record=record)
    writer.oval_run_end(run=run, summary={})
    assert len(path.read_text().split("\n")) == 1 + 2 * (3 if dim == 2 else 5) + 1
    header = read_bfile_header(path)
    assert header == {
        "format": FORMAT_2D if dim == 2 else FORMAT_3D,
        "startfile": "Dcircls_1002_2",
        "version": f"oval-{oval_core.__version__}",
    }


def test_run_end_without_start_is_harmless(tmp_path):
    """A run that failed before its start hook (e.g. a refused StartFile) still
    gets oval_run_end: no file appears, nothing is kept open, and a later run
    of the same writer starts its B-file as usual."""
    writer = BFileWriter()
    run = fake_run(tmp_path, 2)
    assert writer.oval_run_end(run=run, summary={"stopped": "boom"}) is None
    assert list(tmp_path.iterdir()) == []
    assert writer._files == {}
    writer.oval_run_start(run=run)
    writer.oval_run_end(run=run, summary={})
    assert read_bfile_header(tmp_path / "BLoad1")["startfile"] == "Dcircls_1002_2"


def random_record(rng, dim: int) -> dict:
    defout = np.triu(rng.normal(scale=1e-2, size=(3, 3)))
    stress = rng.normal(scale=1e4, size=(3, 3))
    stress = stress + stress.T
    if dim == 2:
        defout[2, :] = defout[:, 2] = 0.0
        stress[2, :] = stress[:, 2] = 0.0
    record = {"timer": rng.uniform(0, 1e3), "defout": defout, "stress": stress}
    for key in ("knrgy", "pnrgy", "chi1", "chi2", "chi3", "chi4", "viscbt", "viscct"):
        record[key] = rng.uniform(0, 1) * 10.0 ** rng.integers(-8, 3)
    for key in ("psi", "slidet", "work1t"):
        record[key] = rng.normal() * 10.0 ** rng.integers(-8, 3)
    record["ntacts"] = int(rng.integers(0, 100000))
    record["xloops"] = float(rng.uniform(1, 101))
    return record


# relative precision of each field's edit descriptor (half a unit of the last digit)
def _tolerance(descriptor: str) -> tuple[float, float]:
    digits = int(descriptor.split(".")[1])
    if "f" in descriptor:
        return 0.0, 0.5 * 10.0**-digits + 1e-12
    return 0.5 * 10.0**-digits * 1.0001, 0.0


@pytest.mark.parametrize("dim", [2, 3])
def test_round_trip(tmp_path, dim):
    rng = np.random.default_rng(7)
    records = [random_record(rng, dim) for _ in range(20)]
    writer = BFileWriter()
    run = fake_run(tmp_path, dim)
    writer.oval_run_start(run=run)
    for record in records:
        writer.oval_output(run=run, record=record)
    writer.oval_run_end(run=run, summary={})
    data = read_bfile(tmp_path / "BLoad1")

    layout = LAYOUT_2D if dim == 2 else LAYOUT_3D
    assert ("viscct" in data) == (dim == 3)
    assert data["defout"].shape == (20, 3, 3)
    assert data["ntacts"].dtype == np.int64
    np.testing.assert_array_equal(data["ntacts"], [r["ntacts"] for r in records])
    for line in layout:
        for name, descriptor in line:
            if name is None or name == "ntacts":
                continue
            rtol, atol = _tolerance(descriptor)
            if name.startswith(("defout", "stress")):
                i, j = int(name[-2]) - 1, int(name[-1]) - 1
                got = data[name[:-2]][:, i, j]
                want = [r[name[:-2]][i, j] for r in records]
            else:
                got, want = data[name], [r[name] for r in records]
            np.testing.assert_allclose(got, want, rtol=rtol, atol=atol, err_msg=name)
    # stress comes back symmetric; defout keeps only what the file holds
    np.testing.assert_array_equal(data["stress"], np.transpose(data["stress"], (0, 2, 1)))
    assert np.all(data["defout"][:, 1, 0] == 0.0)


def test_reader_drops_an_incomplete_last_record(tmp_path):
    run = fake_run(tmp_path, 2)
    writer = BFileWriter()
    writer.oval_run_start(run=run)
    writer.oval_output(run=run, record=record_2d())
    writer.oval_run_end(run=run, summary={})
    path = tmp_path / "BLoad1"
    with open(path, "a") as handle:
        handle.write(EXPECTED_2D[0] + "\n")
    data = read_bfile(path)
    assert len(data["timer"]) == 1
    assert data["ntacts"][0] == 1623
    assert data["xloops"][0] == 3.0


def test_reader_names_a_bad_field(tmp_path):
    path = tmp_path / "Bbad"
    bad = EXPECTED_2D[0][:57] + "   garbage!!!" + EXPECTED_2D[0][70:]
    path.write_text(format_header(2, "D") + "\n" + "\n".join([bad, *EXPECTED_2D[1:]]) + "\n")
    with pytest.raises(ValueError, match="line 2: field 'knrgy'"):
        read_bfile(path)


def test_reader_wants_dim_for_an_unknown_format_integer(tmp_path):
    path = tmp_path / "Bold"
    header = "   7" + format_header(2, "D")[4:]
    path.write_text(header + "\n" + "\n".join(EXPECTED_2D) + "\n")
    with pytest.raises(ValueError, match="pass dim=2 or dim=3"):
        read_bfile(path)
    assert read_bfile(path, dim=2)["ntacts"][0] == 1623


def test_plugin_object_is_what_the_registry_loads_and_its_hooks_match_the_specs():
    """The registry's ``writer.bfile`` is this object, and pluggy accepts its
    hook implementations against oval_core/hookspecs.py (a misspelt hook or
    argument name is refused)."""
    import pluggy

    from oval_core import hookspecs
    from oval_core.registry import Registry
    from oval_plugins.writer_bfile import plugin

    assert Registry().load("writer", "bfile") is plugin
    manager = pluggy.PluginManager("oval")
    manager.add_hookspecs(hookspecs)
    manager.register(plugin, name="writer.bfile")
    manager.check_pending()
    assert manager.get_hookcallers(plugin)


def test_reader_splits_touching_fields(tmp_path):
    # a negative psi fills its 1pe9.2 field and touches pnrgy: columns, not blanks
    record = dict(record_2d(), psi=-3.29e-07)
    run = fake_run(tmp_path, 2)
    writer = BFileWriter()
    writer.oval_run_start(run=run)
    writer.oval_output(run=run, record=record)
    writer.oval_run_end(run=run, summary={})
    text = (tmp_path / "BLoad1").read_text().split("\n")
    assert text[2].endswith("9.690910E+00-3.29E-07")
    data = read_bfile(tmp_path / "BLoad1")
    assert data["psi"][0] == -3.29e-07
    assert data["pnrgy"][0] == 9.690910


# ------------------------------------------------------------ conformance
#: the record fields a B-file holds as the record has them (it keeps one shear
#: stress, filled in symmetrically, and no 3D-only terms in 2D)
BFILE_FIELDS = ("timer", "defout", "knrgy", "pnrgy", "ntacts", "chi1", "chi2", "chi3", "chi4",
                "psi", "viscbt", "slidet", "work1t", "xloops")  # fmt: skip


@parametrize_with_checks(
    [WriterSpec(bfile_plugin, files=("B*",), read=read_bfile, records=True, fields=BFILE_FIELDS)]
)
def test_conformance(spec, check):
    """The kit's writer checks: the B-file appears, reads back (through the
    reader derived from the same layout) as the run's records to the format's
    digits, and is complete after a run stopped by an error."""
    check(spec)
