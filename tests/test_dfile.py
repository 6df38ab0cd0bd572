"""The legacy D-file StartFile (manual §9): the samples byte for byte, the layout, errors."""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from oval_core.errors import InputError
from oval_core.formats.dfile import format_dfile, read_dfile, write_dfile
from oval_core.scene import Assembly

SHARED = Path(__file__).resolve().parents[1].parent / "shared"
STARTFILES = SHARED / "reference" / "startfiles"
SAMPLES = sorted(STARTFILES.glob("D*")) if STARTFILES.is_dir() else []
needs_shared = pytest.mark.skipif(not STARTFILES.is_dir(), reason="../shared is absent")
SAMPLE_PARAMS = [pytest.param(p, id=p.name) for p in SAMPLES] or [
    pytest.param(None, marks=pytest.mark.skip(reason="../shared is absent"))
]


def bits_equal(a: np.ndarray, b: np.ndarray) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and bool(np.all(a.view(np.int64) == b.view(np.int64)))


def same_assembly(a: Assembly, b: Assembly) -> bool:
    return (
        a.kshape == b.kshape
        and a.dim == b.dim
        and a.beta == b.beta
        and all(
            bits_equal(getattr(a, k), getattr(b, k))
            for k in ("xcell", "shape_params", "positions", "orientations")
        )
    )


def write(tmp_path: Path, text: str, name: str = "Dtest") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


# --------------------------------------------------------------------------- the samples


def test_all_ten_samples_are_there():
    if not STARTFILES.is_dir():
        pytest.skip("../shared is absent")
    assert len(SAMPLES) == 10


@pytest.mark.parametrize("sample", SAMPLE_PARAMS)
def test_sample_round_trip_is_byte_exact(tmp_path, sample):
    assembly = read_dfile(sample)
    out = tmp_path / sample.name
    write_dfile(out, assembly)
    assert out.read_bytes() == sample.read_bytes()


@pytest.mark.parametrize("sample", SAMPLE_PARAMS)
def test_sample_written_afresh_reads_back_bit_exact(tmp_path, sample):
    assembly = read_dfile(sample)
    fresh = dataclasses.replace(assembly)  # a new object: no remembered spelling
    text = format_dfile(fresh)
    original = sample.read_text().splitlines()
    written = text.splitlines()
    # same layout: same number of lines, same line lengths, same field columns
    assert [len(line) for line in written] == [len(line) for line in original]
    assert same_assembly(read_dfile(write(tmp_path, text)), assembly)


@needs_shared
def test_circle_sample_values():
    assembly = read_dfile(STARTFILES / "Dcircls_1002_2")
    assert (assembly.kshape, assembly.dim, assembly.n, assembly.beta) == (1, 2, 1002, None)
    assert assembly.xcell[0, 0] == 2.97703143874021730e01 == assembly.xcell[1, 1]
    assert assembly.xcell[2, 2] == 1.0
    assert np.all(assembly.xcell[np.tril_indices(3, -1)] == 0)
    assert assembly.shape_params.shape == (1002, 1)
    assert assembly.shape_params[0, 0] == 3.13454063710418570e-01
    assert assembly.positions[0].tolist() == [1.71808487138605380e01, 2.16944835798332460e01, 0]
    assert assembly.orientations.shape == (1002, 0)
    assert assembly.lines[0] == 4 and assembly.lines[-1] == 1005
    assert assembly.source == str(STARTFILES / "Dcircls_1002_2")


@needs_shared
def test_oval_sample_values():
    assembly = read_dfile(STARTFILES / "Dovals_1002_1d")
    assert (assembly.kshape, assembly.dim, assembly.beta) == (2, 2, 30.0)
    assert assembly.shape_params.shape == (1002, 2) and assembly.orientations.shape == (1002, 1)
    assert assembly.orientations[0, 0] == 1.08932531681516110e02
    assert assembly.lines[0] == 5


@needs_shared
def test_ovoid_sample_particles_span_two_lines():
    assembly = read_dfile(STARTFILES / "DOblate_1800")
    assert (assembly.kshape, assembly.dim, assembly.n, assembly.beta) == (5, 3, 1800, 45.0)
    assert assembly.shape_params.shape == (1800, 2) and assembly.orientations.shape == (1800, 2)
    assert assembly.lines[:3].tolist() == [5, 7, 9]
    assert assembly.orientations[0].tolist() == [6.25516587930614070e01, -8.52985652260964860e01]
    assert assembly.positions[0, 2] == 2.96971012385432010e00


@needs_shared
def test_sphere_sample():
    assembly = read_dfile(STARTFILES / "Dsphere_1800")
    assert (assembly.kshape, assembly.dim, assembly.beta) == (4, 3, None)
    assert assembly.shape_params.shape == (1800, 1) and assembly.orientations.shape == (1800, 0)
    assert assembly.positions.shape == (1800, 3) and assembly.lines[1] == 5


@needs_shared
def test_a_changed_value_is_written_afresh(tmp_path):
    sample = STARTFILES / "Dcircls_1002_2"
    assembly = read_dfile(sample)
    assembly.positions[1, 0] += 1.0
    written = format_dfile(assembly).splitlines()
    original = sample.read_text().splitlines()
    changed = [i for i, (a, b) in enumerate(zip(written, original, strict=True)) if a != b]
    assert changed == [4]  # only the second particle's line
    assert written[4][25:50] == f"{assembly.positions[1, 0]:.16E}".replace("E", "0E").rjust(25)
    again = read_dfile(write(tmp_path, "\n".join(written) + "\n"))
    assert again.positions[1, 0] == assembly.positions[1, 0]


@needs_shared
def test_a_copy_keeps_the_spelling():
    sample = STARTFILES / "Dovals_1002_2d"
    assert format_dfile(copy.deepcopy(read_dfile(sample))) == sample.read_text()


# --------------------------------------------------------------------------- layout


def circles() -> Assembly:
    return Assembly(
        kshape=1,
        dim=2,
        xcell=np.array(
            [[29.770314387402173, 0.5, 0.0], [0.0, 29.770314387402173, 0.0], [0.0, 0.0, 1.0]]
        ),
        shape_params=np.array([[0.31345406371041857], [0.5]]),
        positions=np.array([[17.180848713860538, 21.694483579833246, 0.0], [-1e-120, 3.0, 0.0]]),
        orientations=np.zeros((2, 0)),
    )


def test_layout_of_a_fresh_file():
    # 17 correctly rounded digits and a 0; note 0.31345406371041857 comes out
    # ...560E-01 where the sample files, written by OVAL, say ...570E-01
    text = format_dfile(circles())
    assert text == (
        "1\n"
        "     2  2.97703143874021730E+01  2.97703143874021730E+01  1.00000000000000000E+00\n"
        "        5.00000000000000000E-01  0.00000000000000000E+00  0.00000000000000000E+00\n"
        "  3.13454063710418560E-01  1.71808487138605380E+01  2.16944835798332460E+01\n"
        "  5.00000000000000000E-01 -9.99999999999999980-121  3.00000000000000000E+00\n"
    )


def test_three_digit_exponents_read_back(tmp_path):
    assembly = read_dfile(write(tmp_path, format_dfile(circles())))
    assert same_assembly(assembly, circles())
    assert assembly.xcell[0, 1] == 0.5


def test_ovoid_layout_wraps_four_and_three():
    assembly = Assembly(
        kshape=5,
        dim=3,
        xcell=np.diag([10.0, 10.0, 10.0]),
        shape_params=np.array([[0.4, 0.8]]),
        positions=np.array([[1.0, 2.0, 3.0]]),
        orientations=np.array([[60.0, -85.0]]),
        beta=45.0,
    )
    lines = format_dfile(assembly).splitlines()
    assert [len(line) for line in lines] == [1, 81, 81, 25, 100, 75]
    assert lines[3] == "  4.50000000000000000E+01"


def test_write_rejects_inconsistent_assemblies():
    bad = dataclasses.replace(circles(), orientations=np.zeros((2, 1)))
    with pytest.raises(ValueError, match="3 numbers per particle"):
        format_dfile(bad)
    oval = dataclasses.replace(
        circles(), kshape=2, shape_params=np.ones((2, 2)), orientations=np.zeros((2, 1))
    )
    with pytest.raises(ValueError, match="beta"):
        format_dfile(oval)


# --------------------------------------------------------------------------- free format

HEADER = "1\n3 6.0 6.0 1.0\n0. 0. 0.\n"


def test_token_stream_across_lines(tmp_path):
    one_per_line = HEADER + "\n".join("0.5 1.0 1.0 0.5 3.0 1.0 0.5 1.0 3.0".split()) + "\n"
    all_on_one = HEADER + "0.5 1.0 1.0 0.5 3.0 1.0 0.5 1.0 3.0\n"
    ragged = HEADER + "0.5\n1.0 1.0 0.5\n\n3.0   1.0\n0.5 1.0 3.0\n"
    assemblies = [
        read_dfile(write(tmp_path, t, f"D{i}"))
        for i, t in enumerate((one_per_line, all_on_one, ragged))
    ]
    for assembly in assemblies:
        assert assembly.n == 3
        assert assembly.shape_params[:, 0].tolist() == [0.5, 0.5, 0.5]
        assert assembly.positions.tolist() == [[1, 1, 0], [3, 1, 0], [1, 3, 0]]
    assert assemblies[0].lines.tolist() == [4, 7, 10]
    assert assemblies[1].lines.tolist() == [4, 4, 4]
    assert assemblies[2].lines.tolist() == [4, 5, 8]


def test_fortran_d_exponents_and_short_forms(tmp_path):
    text = (
        "1   circles\n"
        "     1  2.97703143874021730D+01  2.97703143874021730d+01  1.D0\n"
        "      0. .5 -0.0\n"
        "  3.13454063710418570D-01  1.7D1 2\n"
    )
    assembly = read_dfile(write(tmp_path, text))
    assert assembly.xcell[0, 0] == assembly.xcell[1, 1] == 29.770314387402173
    assert assembly.xcell[0, 2] == 0.5
    assert assembly.positions[0].tolist() == [17.0, 2.0, 0.0]


def test_ellipse_and_crlf(tmp_path):
    path = tmp_path / "Dell"
    path.write_bytes(b"3\r\n1 5. 5. 1.\r\n0. 0. 0.\r\n0.5 1.0 2.0 2.0 30.\r\n")
    assembly = read_dfile(path)
    assert (assembly.kshape, assembly.dim, assembly.beta) == (3, 2, None)
    assert assembly.shape_params.tolist() == [[0.5, 1.0]]
    assert assembly.orientations.tolist() == [[30.0]]


def test_2d_ignores_xcell33(tmp_path):
    assembly = read_dfile(write(tmp_path, "1\n1 5. 5. 0.\n0. 0. 0.\n0.5 1. 1.\n"))
    assert assembly.xcell[2, 2] == 0.0


# --------------------------------------------------------------------------- errors


def assert_error(error: InputError, path: Path, line, field, *parts):
    assert (error.file, error.line, error.field) == (str(path), line, field)
    text = str(error)
    assert str(path) in text
    if line is not None:
        assert f"line {line}" in text
    if field is not None:
        assert f"field '{field}'" in text
    for part in parts:
        assert part in text, text


MALFORMED = [
    # (text, line, field, expected)
    ("", 1, "kshape", "the file is empty"),
    ("\n", 1, "kshape", "got a blank line"),
    ("0\n", 1, "kshape", "got '0'"),
    ("6\n", 1, "kshape", "expected kshape 1 (circle), 2 (oval)"),
    ("x\n", 1, "kshape", "got 'x'"),
    ("1\n", 2, "np", "the file ends at line 1"),
    ("1\n0 5. 5. 1.\n0. 0. 0.\n", 2, "np", "(an integer >= 1), got '0'"),
    ("1\n2.5 5. 5. 1.\n0. 0. 0.\n", 2, "np", "got '2.5'"),
    ("1\n1 5. 5.\n0. 0. 0.\n", 2, "xcell(3,3)", "expected 4 fields (np, xcell(1,1)"),
    ("1\n1 5. 5. 1. 2.\n0. 0. 0.\n", 2, "xcell(3,3)", "got 5"),
    ("1\n1 5. -5. 1.\n0. 0. 0.\n", 2, "xcell(2,2)", "a cell spacing > 0, got '-5.'"),
    ("4\n1 5. 5. 0.\n0. 0. 0.\n", 2, "xcell(3,3)", "a cell spacing > 0, got '0.'"),
    ("1\n1 5. five 1.\n0. 0. 0.\n", 2, "xcell(2,2)", "expected a real number, got 'five'"),
    ("1\n1 5. 5. 1.\n", 3, "xcell(1,2)", "the file ends at line 2"),
    ("1\n1 5. 5. 1.\n0. 0.\n", 3, "xcell(2,3)", "expected 3 fields"),
    ("1\n1 5. 5. 1.\n0. x 0.\n", 3, "xcell(1,3)", "got 'x'"),
    ("2\n1 5. 5. 1.\n0. 0. 0.\n", 4, "beta", "the file ends at line 3"),
    ("2\n1 5. 5. 1.\n0. 0. 0.\n0.\n", 4, "beta", "0 < beta <= 90, got '0.'"),
    ("5\n1 5. 5. 5.\n0. 0. 0.\n90.5\n", 4, "beta", "got '90.5'"),
    ("2\n1 5. 5. 1.\n0. 0. 0.\n-30.\n", 4, "beta", "got '-30.'"),
    ("2\n1 5. 5. 1.\n0. 0. 0.\n30. 40.\n", 4, "beta", "expected 1 field (beta), got 2"),
    ("1\n3 5. 5. 1.\n0. 0. 0.\n0.5 1. 1.\n0.5 2. 2.\n",
     5, "radius", "expected 3 particles of 3 fields, the file ends after particle 2"),
    ("1\n3 5. 5. 1.\n0. 0. 0.\n0.5 1. 1.\n0.5 2. 2.\n0.5 3.\n",
     6, "x2", "the file ends after particle 2 (particle 3 has 2 of its 3)"),
    ("1\n1 5. 5. 1.\n0. 0. 0.\n", 3, "radius", "expected 1 particles of 3 fields"),
    ("1\n2 5. 5. 1.\n0. 0. 0.\n0.5 1. 1.\n0.5 2. 2.\n0.5\n",
     6, "np", "found 1 more field ('0.5'…) after particle 2"),
    ("1\n2 5. 5. 1.\n0. 0. 0.\n0.5 1. 1.\nabc 2. 2.\n",
     5, "radius", "expected a real number for particle 2, got 'abc'"),
    ("1\n2 5. 5. 1.\n0. 0. 0.\n0.5 1. 1.\n0.5 2. 2,0\n", 5, "x2", "got '2,0'"),
    ("1\n2 5. 5. 1.\n0. 0. 0.\n0.5 1. 1.\n0. 2. 2.\n",
     5, "radius", "expected a radius > 0 for particle 2, got '0.'"),
    ("4\n1 5. 5. 5.\n0. 0. 0.\n-0.5 1. 1. 1.\n", 4, "radius", "a radius > 0"),
    ("2\n1 5. 5. 1.\n0. 0. 0.\n30.\n0.5 0. 1. 1. 0.\n", 5, "ratio", "a ratio > 0"),
    ("2\n1 5. 5. 1.\n0. 0. 0.\n30.\n-0.5 1. 1. 1. 0.\n", 5, "half-width", "a half-width > 0"),
    ("3\n1 5. 5. 1.\n0. 0. 0.\n0.5 1.2 1. 1. 0.\n",
     4, "ratio", "0 < ratio <= 1 for particle 1, got '1.2'"),
    ("5\n1 5. 5. 5.\n0. 0. 0.\n45.\n0.5 -1.\n1. 1. 1. 0. 0.\n", 5, "ratio", "a ratio > 0"),
    ("5\n1 5. 5. 5.\n0. 0. 0.\n45.\n0.5 1.\n1. 1. 1. 0. zero\n", 6, "gamma2", "got 'zero'"),
    ("1\n1 5. 5. 1.\n0. 0. 0.\n0.5 nan 1.\n", 4, "x1", "got 'nan'"),
]  # fmt: skip


@pytest.mark.parametrize("text, line, field, expected", MALFORMED)
def test_malformed(tmp_path, text, line, field, expected):
    path = write(tmp_path, text)
    with pytest.raises(InputError) as info:
        read_dfile(path)
    assert_error(info.value, path, line, field, expected)


def test_oval_ratio_bounds_are_left_to_the_plugin(tmp_path):
    # ratio 3 is outside eq. (2) for beta = 30, but the reader does not judge it
    assembly = read_dfile(write(tmp_path, "2\n1 5. 5. 1.\n0. 0. 0.\n30.\n0.5 3. 1. 1. 0.\n"))
    assert assembly.shape_params.tolist() == [[0.5, 3.0]]


def test_truncated_sample(tmp_path):
    if not STARTFILES.is_dir():
        pytest.skip("../shared is absent")
    lines = (STARTFILES / "Dcircls_1002_2").read_text().splitlines()[:-5]
    path = write(tmp_path, "\n".join(lines) + "\n")
    with pytest.raises(InputError) as info:
        read_dfile(path)
    assert_error(
        info.value,
        path,
        1000,
        "radius",
        "expected 1002 particles of 3 fields, the file ends after particle 997",
    )


def test_missing_file(tmp_path):
    path = tmp_path / "Dnothing"
    with pytest.raises(InputError) as info:
        read_dfile(path)
    assert_error(info.value, path, None, None, "file not found")
