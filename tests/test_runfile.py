"""The legacy RunFile (manual §8): reading Fig. 1, variants, every error class, round trips."""

from __future__ import annotations

import dataclasses
import itertools
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from oval_core.errors import InputError
from oval_core.formats.dfile import write_dfile
from oval_core.formats.legacy import scene_from_legacy
from oval_core.formats.runfile import (
    GENERAL_LINES,
    format_runfile,
    fortran_int,
    fortran_real,
    read_runfile,
    write_runfile,
)
from oval_core.scene import Assembly, RunParameters, Segment

LOADCOMP = Path(__file__).resolve().parents[1] / "samples" / "runfiles" / "LoadComp"
LINES = LOADCOMP.read_text().splitlines()
BLANK = 30  # the blank line after dt in Fig. 1
FIRST_SEGMENT = 36


def write(tmp_path: Path, lines: list[str], name: str = "Run") -> Path:
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n")
    return path


def replace_first_token(line: str, token: str) -> str:
    old = line.split()[0]
    return line.replace(old, token, 1)


def with_line(number: int, text: str, lines: list[str] = LINES) -> list[str]:
    out = list(lines)
    out[number - 1] = text
    return out


def without_line_numbers(segments: list[Segment]) -> list[Segment]:
    return [dataclasses.replace(s, line=None) for s in segments]


# --------------------------------------------------------------------------- Fig. 1


def test_loadcomp_from_the_manual_parses():
    params, segments = read_runfile(LOADCOMP)
    assert params.title == "Prototype RunFile for the DEM program Oval"
    assert (params.algori, params.ivers, params.iupdtm, params.nloop1) == (2, 1, 200, 8)
    assert (params.istart, params.iend, params.imodel, params.nplatn) == (1, 0, 0, 0)
    assert (params.kn, params.kratio, params.frict, params.frictw) == (1.0, 1.0, 0.5, 0.5)
    assert (params.rho, params.sep, params.xseed, params.rmsvel) == (0.0, 0.4, 0.64, 0.0)
    assert params.pcrit == (0.05, 0.05, 0.0)
    assert params.rfree == (0.0, 0.0, 0.0)
    assert params.dt == 0.0
    assert params.extra_ints == () and params.extra_reals == ()

    assert len(segments) == 2
    first, second = segments
    assert (first.icontr, first.igoal, first.finalv, first.ipts) == ("000000", 70, 10.0, 2)
    assert first.defrat == (0.0,) * 6
    assert first.line == FIRST_SEGMENT
    assert second.icontr == "100000"
    assert second.defrat == (0.0, -5e-7, 0.0, 0.0, 0.0, 0.0)
    assert (second.igoal, second.finalv, second.ipts) == (70, 10000.0, 50)
    assert (second.krotat, second.idump, second.iflexc, second.imicro) == (0, 0, 0, 0)
    assert (second.ibodyf, second.defdot, second.ipts2, second.iplot) == (0, 0.0, 0, 0)
    assert second.stress_controlled == (True, False, False, False, False, False)
    assert second.line == FIRST_SEGMENT + 1


def test_the_sample_is_the_manual_figure_with_its_blank_line():
    assert LINES[0] == "Prototype RunFile for the DEM program Oval"
    assert LINES[BLANK - 1] == ""
    assert LINES[BLANK - 2].split()[:3] == ["0.", ":", "dt"]


def test_without_the_blank_line(tmp_path):
    lines = LINES[: BLANK - 1] + LINES[BLANK:]
    params, segments = read_runfile(write(tmp_path, lines))
    assert params == read_runfile(LOADCOMP)[0]
    assert [s.line for s in segments] == [FIRST_SEGMENT - 1, FIRST_SEGMENT]
    assert without_line_numbers(segments) == without_line_numbers(read_runfile(LOADCOMP)[1])


def test_a_blank_first_comment_line_is_not_taken_for_the_fig1_blank(tmp_path):
    # No separator, but the first of the five comment lines is blank: the
    # fifth line after it is a segment line, so the blank is a comment line.
    lines = LINES[: BLANK - 1] + ["", "c2", "c3", "c4", "c5"] + LINES[FIRST_SEGMENT - 1 :]
    params, segments = read_runfile(write(tmp_path, lines))
    assert len(segments) == 2 and segments[0].line == FIRST_SEGMENT - 1


def test_blank_lines_and_trailing_whitespace_among_segments(tmp_path):
    lines = LINES[:FIRST_SEGMENT] + ["", "   "] + [LINES[FIRST_SEGMENT] + "   \t", ""]
    _, segments = read_runfile(write(tmp_path, lines))
    assert [s.line for s in segments] == [FIRST_SEGMENT, FIRST_SEGMENT + 3]


def test_crlf_line_ends(tmp_path):
    path = tmp_path / "Crlf"
    path.write_bytes(("\r\n".join(LINES) + "\r\n").encode())
    assert read_runfile(path) == read_runfile(LOADCOMP)


def test_many_segments(tmp_path):
    rows = [
        f"{i % 2}00000  0. -1.0D-07 0. 0. 0. 0. 70 0 {i + 1}. 5 0 0 0 0 0. 0 0" for i in range(250)
    ]
    _, segments = read_runfile(write(tmp_path, LINES[:35] + rows))
    assert len(segments) == 250
    assert segments[-1].finalv == 250.0 and segments[-1].icontr == "100000"
    assert segments[3].defrat[1] == -1.0e-7
    assert [s.line for s in segments] == list(range(36, 286))


@pytest.mark.parametrize("ivers", [0, 2])
def test_ivers_0_and_2_behave_as_1(tmp_path, ivers):
    params, segments = read_runfile(write(tmp_path, with_line(3, f"  {ivers}  : ivers")))
    assert params.ivers == ivers and params.extra_ints == () and len(segments) == 2


def test_ivers_3_adds_five_integer_lines(tmp_path):
    extra = [f" {v}   : extra" for v in (1, -2, 3, 40, 5)]
    lines = with_line(3, "  3   : ivers")
    lines = lines[:29] + extra + lines[29:]
    params, segments = read_runfile(write(tmp_path, lines))
    assert params.ivers == 3
    assert params.extra_ints == (1, -2, 3, 40, 5) and params.extra_reals == ()
    assert [s.line for s in segments] == [41, 42]


def test_ivers_4_adds_five_integers_and_eight_reals(tmp_path):
    ints = [f" {v}" for v in range(1, 6)]
    reals = [" 0.", " 1.5D+00", " -2e-3", " .25", " 7", " 1.0d-3", " 3.", " 8.0E1"]
    lines = with_line(3, "  4   : ivers")
    lines = lines[:29] + ints + reals + lines[29:]
    params, segments = read_runfile(write(tmp_path, lines))
    assert params.extra_ints == (1, 2, 3, 4, 5)
    assert params.extra_reals == (0.0, 1.5, -2e-3, 0.25, 7.0, 1e-3, 3.0, 80.0)
    assert all(isinstance(v, float) for v in params.extra_reals)
    assert segments[0].line == FIRST_SEGMENT + 13


def test_nloop1_zero_means_three(tmp_path):
    params, _ = read_runfile(write(tmp_path, with_line(14, "  0  : nloop1")))
    assert params.nloop1 == 3


@pytest.mark.parametrize(
    "token, value",
    [("0.", 0.0), (".5", 0.5), ("1.0D-03", 1e-3), ("1.0d-3", 1e-3), ("5e-7", 5e-7),
     ("-5.0e-7", -5e-7), ("2", 2.0), ("+1.5E+02", 150.0), ("1.0-120", 1e-120), ("3.d0", 3.0)],
)  # fmt: skip
def test_fortran_real_spellings(tmp_path, token, value):
    assert fortran_real(token) == value
    lines = with_line(FIRST_SEGMENT, f"000000 {token} 0. 0. 0. 0. 0. 70 0 10. 2 0 0 0 0 0. 0 0")
    _, segments = read_runfile(write(tmp_path, lines))
    assert segments[0].defrat[0] == value


@pytest.mark.parametrize("token", ["abc", "1.0.0", "nan", "inf", "1e", "1_0", "", "D5", "1D+999"])
def test_not_fortran_reals(token):
    assert fortran_real(token) is None


def test_fortran_int():
    assert fortran_int("02") == 2 and fortran_int("-3") == -3 and fortran_int("+4") == 4
    assert fortran_int("2.5") is None and fortran_int("2.") is None and fortran_int("1e3") is None


def test_short_icontr_is_padded_with_zeros(tmp_path):
    lines = with_line(FIRST_SEGMENT, "100 0. 0. 0. 0. 0. 0. 70 0 10. 2 0 0 0 0 0. 0 0")
    _, segments = read_runfile(write(tmp_path, lines))
    assert segments[0].icontr == "000100"


@pytest.mark.parametrize("igoal", [10, 11, 21, 60, 61, 70, 74, 78, 79])
def test_valid_igoal(tmp_path, igoal):
    lines = with_line(FIRST_SEGMENT, f"000000 0. 0. 0. 0. 0. 0. {igoal} 0 10. 2 0 0 0 0 0. 0 0")
    assert read_runfile(write(tmp_path, lines))[1][0].igoal == igoal


@pytest.mark.parametrize("iflexc", [0, 1, 2, 3, 4, 5, 9, 10, 20, 50, 90, 99, 11, 55, 19, 94])
def test_valid_iflexc(tmp_path, iflexc):
    lines = with_line(FIRST_SEGMENT, f"000000 0. 0. 0. 0. 0. 0. 70 0 10. 2 0 {iflexc} 0 0 0. 0 0")
    assert read_runfile(write(tmp_path, lines))[1][0].iflexc == iflexc


# --------------------------------------------------------------------------- errors


def assert_error(error: InputError, path: Path, line: int | None, field: str | None, *parts):
    assert error.file == str(path)
    assert error.line == line
    assert error.field == field
    text = str(error)
    assert str(path) in text
    if line is not None:
        assert f"line {line}" in text
    if field is not None:
        assert f"field '{field}'" in text
    for part in parts:
        assert part in text, text


def segment_line(**changes) -> str:
    fields = {
        "icontr": "100000",
        "defrat": "0. -5.0e-7 0. 0. 0. 0.",
        "igoal": "70",
        "krotat": "0",
        "finalv": "10000.",
        "ipts": "50",
        "idump": "0",
        "iflexc": "0",
        "imicro": "0",
        "ibodyf": "0",
        "defdot": "0.",
        "ipts2": "0",
        "iplot": "0",
    }
    fields.update(changes)
    return " ".join(fields.values())


GENERAL_ERRORS = [
    # (line, token, field, expected text)
    (2, "2.5", "algori", "expected an integer (i16), got '2.5'"),
    (2, "3", "algori", "expected 1 or 2, got 3"),
    (3, "5", "ivers", "expected 0, 1, 2, 3 or 4, got 5"),
    (5, "x", "iout(2)", "expected an integer (i16), got 'x'"),
    (7, "4", "istart", "expected 1, 2 or 3, got 4"),
    (8, "-1", "iend", "expected 0, 1, 2 or 3, got -1"),
    (10, "0", "iupdtm", "expected an integer >= 1, got 0"),
    (12, "2", "imodel", "expected 0, 1 (linear) or 5 (Hertz-Mindlin), got 2"),
    (13, "-1", "nplatn", "expected an integer >= 0, got -1"),
    (14, "-3", "nloop1", "expected an integer >= 0, got -3"),
    (15, "abc", "kn", "expected a real number (f16.7), got 'abc'"),
    (15, "0.", "kn", "expected a real number > 0, got 0.0"),
    (16, "-1.", "kratio", "expected a real number >= 0"),
    (17, "-0.1", "frict", "expected a real number >= 0, got -0.1"),
    (18, "-0.1", "frictw", "expected a real number >= 0"),
    (19, "-1D0", "rho", "expected a real number >= 0, got -1.0"),
    (20, "0", "sep", "expected a real number > 0, got 0.0"),
    (22, "-0.05", "pcrit(2)", "expected a real number >= 0"),
    (25, "-1.", "rmsvel", "expected a real number >= 0"),
    (27, "1.2.3", "rfree2", "expected a real number (f16.7), got '1.2.3'"),
    (29, "-1.", "dt", "expected a real number >= 0, got -1.0"),
]


@pytest.mark.parametrize("line, token, field, expected", GENERAL_ERRORS)
def test_general_field_errors(tmp_path, line, token, field, expected):
    path = write(tmp_path, with_line(line, replace_first_token(LINES[line - 1], token)))
    with pytest.raises(InputError) as info:
        read_runfile(path)
    assert_error(info.value, path, line, field, expected)


def test_field_names_match_their_lines():
    assert GENERAL_LINES["istart"] == 7 and GENERAL_LINES["dt"] == 29
    assert GENERAL_LINES["pcrit(1)"] == 21 and GENERAL_LINES["kn"] == 15


def test_blank_parameter_line(tmp_path):
    path = write(tmp_path, with_line(10, "   "))
    with pytest.raises(InputError) as info:
        read_runfile(path)
    assert_error(info.value, path, 10, "iupdtm", "expected an integer (i16), got a blank line")


@pytest.mark.parametrize(
    "keep, line, field",
    [(0, 1, "title"), (1, 2, "algori"), (20, 21, "pcrit(1)"), (28, 29, "dt")],
)
def test_file_too_short_names_the_missing_line_and_field(tmp_path, keep, line, field):
    path = write(tmp_path, LINES[:keep]) if keep else tmp_path / "Empty"
    if not keep:
        path.write_text("")
    with pytest.raises(InputError) as info:
        read_runfile(path)
    ends = f"the file ends at line {keep}" if keep else "the file is empty"
    assert_error(info.value, path, line, field, ends)


def test_missing_extra_lines_of_ivers_4(tmp_path):
    lines = with_line(3, " 4 : ivers")[:29] + [" 1", " 2", " 3", " 4", " 5", " 0."]
    path = write(tmp_path, lines)
    with pytest.raises(InputError) as info:
        read_runfile(path)
    assert_error(info.value, path, 36, "extra_reals(2)", "the file ends at line 35")


def test_missing_comment_lines(tmp_path):
    path = write(tmp_path, LINES[:32])
    with pytest.raises(InputError) as info:
        read_runfile(path)
    assert_error(info.value, path, 35, None, "5 comment lines", "the file ends at line 32")


def test_no_segments(tmp_path):
    path = write(tmp_path, LINES[:35] + ["", "  "])
    with pytest.raises(InputError) as info:
        read_runfile(path)
    assert_error(info.value, path, 38, "icontr", "at least one segment line")


SEGMENT_ERRORS = [
    # (segment line, field, expected text)
    ("000000 0. 0. 0. 0. 0. 0. 70 0 10. 2 0", "iflexc",
     "expected 18 fields on a segment line (icontr, 6 defrat, igoal, krotat, finalv, ipts, "
     "idump, iflexc, imicro, ibodyf, defdot, ipts2, iplot), got 12"),
    (segment_line(iplot="0 0"), None, "expected 18 fields on a segment line"),
    (segment_line(icontr="120000"), "icontr", "six digits 0 (deformation rate) or 1"),
    (segment_line(icontr="1000000"), "icontr", "got '1000000'"),
    (segment_line(icontr="10a000"), "icontr", "got '10a000'"),
    (segment_line(icontr="-10000"), "icontr", "got '-10000'"),
    (segment_line(defrat="0. -5.x-7 0. 0. 0. 0."), "defrat(2)",
     "expected a real number, got '-5.x-7'"),
    (segment_line(defrat="0. 0. 0. 0. 0. abc"), "defrat(6)", "got 'abc'"),
    (segment_line(igoal="7"), "igoal", "expected a two-digit integer"),
    (segment_line(igoal="01"), "igoal", "got 1"),
    (segment_line(igoal="22"), "igoal", "got 22"),
    (segment_line(igoal="80"), "igoal", "got 80"),
    (segment_line(igoal="70.5"), "igoal", "expected an integer, got '70.5'"),
    (segment_line(krotat="4"), "krotat", "expected 0, 1, 2 or 3, got 4"),
    (segment_line(finalv="ten"), "finalv", "expected a real number, got 'ten'"),
    (segment_line(ipts="0"), "ipts", "expected an integer >= 1, got 0"),
    (segment_line(idump="2"), "idump", "expected 0 or 1, got 2"),
    (segment_line(iflexc="6"), "iflexc", "each 0-5 or 9"),
    (segment_line(iflexc="66"), "iflexc", "got 66"),
    (segment_line(iflexc="100"), "iflexc", "got 100"),
    (segment_line(imicro="2"), "imicro", "expected 0 or 1, got 2"),
    (segment_line(ibodyf="1."), "ibodyf", "expected an integer, got '1.'"),
    (segment_line(defdot="x"), "defdot", "expected a real number, got 'x'"),
    (segment_line(ipts2="?"), "ipts2", "expected an integer"),
    (segment_line(iplot="a"), "iplot", "expected an integer"),
]  # fmt: skip


@pytest.mark.parametrize("text, field, expected", SEGMENT_ERRORS)
def test_segment_errors(tmp_path, text, field, expected):
    path = write(tmp_path, with_line(FIRST_SEGMENT + 1, text))
    with pytest.raises(InputError) as info:
        read_runfile(path)
    assert_error(info.value, path, FIRST_SEGMENT + 1, field, expected)


def test_missing_file(tmp_path):
    path = tmp_path / "NoSuchRun"
    with pytest.raises(InputError) as info:
        read_runfile(path)
    assert_error(info.value, path, None, None, "file not found")


# --------------------------------------------------------------------------- writing


def test_loadcomp_round_trip(tmp_path):
    params, segments = read_runfile(LOADCOMP)
    path = tmp_path / "LoadComp"
    write_runfile(path, params, segments)
    params2, segments2 = read_runfile(path)
    assert repr(params2) == repr(params)
    assert without_line_numbers(segments2) == without_line_numbers(segments)
    text = path.read_text().splitlines()
    assert text[1].split()[:4] == ["2", ":", "algori", "|"]
    assert text[20].split()[:3] == ["0.05", ":", "pcrit(1)"]
    assert text[29].startswith("  ") and "imicro" in text[29]  # the comment header
    assert text[34].split()[0] == "000000" and len(text[35].split()) == 18


def test_write_is_stable(tmp_path):
    params, segments = read_runfile(LOADCOMP)
    first, second = tmp_path / "a", tmp_path / "b"
    write_runfile(first, params, segments)
    write_runfile(second, *read_runfile(first))
    assert first.read_bytes() == second.read_bytes()


def test_write_rejects_inconsistent_input():
    params, segments = read_runfile(LOADCOMP)
    with pytest.raises(ValueError):
        format_runfile(dataclasses.replace(params, title="two\nlines"), segments)
    with pytest.raises(ValueError):
        format_runfile(dataclasses.replace(params, ivers=3), segments)
    with pytest.raises(ValueError):
        format_runfile(params, [])


finite = st.floats(allow_nan=False, allow_infinity=False)
nonneg = st.floats(min_value=0.0, allow_nan=False, allow_infinity=False)
positive = st.floats(min_value=0.0, exclude_min=True, allow_nan=False, allow_infinity=False)
anyint = st.integers(min_value=-(10**12), max_value=10**12)
title_text = st.text(
    alphabet=st.characters(exclude_categories=("Cs",), exclude_characters="\n\r"), max_size=80
).map(str.rstrip)


@st.composite
def run_parameters(draw) -> RunParameters:
    ivers = draw(st.sampled_from([0, 1, 2, 3, 4]))
    return RunParameters(
        title=draw(title_text),
        algori=draw(st.sampled_from([1, 2])),
        ivers=ivers,
        ncownt=draw(anyint),
        iout2=draw(anyint),
        iout3=draw(anyint),
        istart=draw(st.sampled_from([1, 2, 3])),
        iend=draw(st.sampled_from([0, 1, 2, 3])),
        idef=draw(anyint),
        iupdtm=draw(st.integers(min_value=1, max_value=10**9)),
        icirct=draw(anyint),
        imodel=draw(st.sampled_from([0, 1, 5])),
        nplatn=draw(st.integers(min_value=0, max_value=100)),
        nloop1=draw(st.integers(min_value=1, max_value=10**6)),
        kn=draw(positive),
        kratio=draw(nonneg),
        frict=draw(nonneg),
        frictw=draw(nonneg),
        rho=draw(nonneg),
        sep=draw(positive),
        pcrit=tuple(draw(st.lists(nonneg, min_size=3, max_size=3))),
        xseed=draw(finite),
        rmsvel=draw(nonneg),
        rfree=tuple(draw(st.lists(finite, min_size=3, max_size=3))),
        dt=draw(nonneg),
        extra_ints=tuple(draw(st.lists(anyint, min_size=5, max_size=5))) if ivers >= 3 else (),
        extra_reals=tuple(draw(st.lists(finite, min_size=8, max_size=8))) if ivers == 4 else (),
    )


VALID_IGOAL = [10 * a + b for a in range(1, 7) for b in (0, 1)] + list(range(70, 80))
VALID_IFLEXC = [10 * a + b for a, b in itertools.product((0, 1, 2, 3, 4, 5, 9), repeat=2)]


@st.composite
def segments(draw) -> Segment:
    return Segment(
        icontr=draw(st.text(alphabet="01", min_size=6, max_size=6)),
        defrat=tuple(draw(st.lists(finite, min_size=6, max_size=6))),
        igoal=draw(st.sampled_from(VALID_IGOAL)),
        krotat=draw(st.integers(0, 3)),
        finalv=draw(finite),
        ipts=draw(st.integers(min_value=1, max_value=10**6)),
        idump=draw(st.integers(0, 1)),
        iflexc=draw(st.sampled_from(VALID_IFLEXC)),
        imicro=draw(st.integers(0, 1)),
        ibodyf=draw(anyint),
        defdot=draw(finite),
        ipts2=draw(anyint),
        iplot=draw(anyint),
    )


@settings(max_examples=150, deadline=None)
@given(params=run_parameters(), path_segments=st.lists(segments(), min_size=1, max_size=12))
def test_round_trip_property(tmp_path_factory, params, path_segments):
    path = tmp_path_factory.mktemp("prop") / "Run"
    write_runfile(path, params, path_segments)
    params2, segments2 = read_runfile(path)
    # repr compares the floats bit for bit (it tells -0.0 from 0.0)
    assert repr(params2) == repr(params)
    assert repr(without_line_numbers(segments2)) == repr(path_segments)
    extra = 5 if params.ivers >= 3 else 0
    extra += 8 if params.ivers == 4 else 0
    assert [s.line for s in segments2] == [35 + extra + i for i in range(len(path_segments))]


# --------------------------------------------------------------------------- scene_from_legacy


def tiny_dfile(path: Path) -> Path:
    xcell = np.diag([4.0, 4.0, 1.0])
    assembly = Assembly(
        kshape=1,
        dim=2,
        xcell=xcell,
        shape_params=np.array([[0.5], [0.6]]),
        positions=np.array([[1.0, 1.0, 0.0], [2.5, 2.0, 0.0]]),
        orientations=np.zeros((2, 0)),
    )
    write_dfile(path, assembly)
    return path


def test_scene_from_legacy(tmp_path):
    dfile = tiny_dfile(tmp_path / "DLoadComp")
    scene = scene_from_legacy(LOADCOMP, dfile)
    assert scene.name == "LoadComp"
    assert scene.plugins == {
        "shape": "circle",
        "contact": "linear",
        "boundary": "periodic",
        "control": "servo",
        "writers": ["afile", "bfile", "screen"],
    }
    assert scene.params == read_runfile(LOADCOMP)[0]
    assert len(scene.segments) == 2 and scene.assembly.n == 2
    assert scene.runfile == str(LOADCOMP) and scene.startfile == str(dfile)


def test_scene_from_legacy_hertz_mindlin(tmp_path):
    path = write(tmp_path, with_line(12, "  5  : imodel"), "Hertz")
    scene = scene_from_legacy(path, tiny_dfile(tmp_path / "DHertz"))
    assert scene.plugins["contact"] == "hertz_mindlin" and scene.name == "Hertz"


@pytest.mark.parametrize("istart, words", [(2, "binary E-file"), (3, "binary C-file")])
def test_scene_from_legacy_istart_must_match_the_startfile(tmp_path, istart, words):
    """istart 2/3 read binary E-/C-files: a text D-file is refused, naming istart."""
    path = write(tmp_path, with_line(7, f"  {istart}   : istart"))
    with pytest.raises(InputError) as info:
        scene_from_legacy(path, tiny_dfile(tmp_path / "DRun"))
    assert_error(info.value, path, 7, "istart", words, "set istart = 1")
