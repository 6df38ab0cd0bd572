"""The TOML scene front end: reading, defaults, errors, and round trips."""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path

import numpy as np
import pytest

from oval_core.errors import InputError
from oval_core.formats.dfile import read_dfile, write_dfile
from oval_core.formats.legacy import scene_from_legacy
from oval_core.formats.runfile import read_runfile
from oval_core.formats.toml_scene import format_scene_toml, read_scene_toml, write_scene_toml
from oval_core.scene import Assembly, RunParameters, Segment

LOADCOMP = Path(__file__).resolve().parents[1] / "samples" / "runfiles" / "LoadComp"

FULL = """\
name = "LoadComp"            # core name for output files
startfile = "../startfiles/Dtiny"

[plugins]
shape = "circle"
contact = "linear"
boundary = "periodic"
control = "servo"
writers = ["afile", "bfile", "screen"]

[params]
title = "a test"
algori = 2
kn = 1.0
frict = 0.5
sep = 0.4
pcrit = [0.05, 0.05, 0]
iupdtm = 200
nloop1 = 8

[[segment]]
icontr = "000000"
defrat = [0,0,0,0,0,0]
igoal = 70
finalv = 10.0
ipts = 2

[[segment]]
icontr = "100000"
defrat = [0.0, -5e-7, 0.0, 0.0, 0.0, 0.0]
igoal = 70
finalv = 10000.0
ipts = 50

[plugin_params."contact.linear"]
damping = 0.1
"""


def tiny_assembly(kshape: int = 1) -> Assembly:
    if kshape == 1:
        return Assembly(
            kshape=1,
            dim=2,
            xcell=np.diag([4.0, 4.0, 1.0]),
            shape_params=np.array([[0.5], [0.6]]),
            positions=np.array([[1.0, 1.0, 0.0], [2.5, 2.0, 0.0]]),
            orientations=np.zeros((2, 0)),
        )
    return Assembly(
        kshape=5,
        dim=3,
        xcell=np.diag([4.0, 4.0, 4.0]),
        shape_params=np.array([[0.5, 0.8]]),
        positions=np.array([[1.0, 1.0, 1.0]]),
        orientations=np.array([[10.0, 20.0]]),
        beta=45.0,
    )


@pytest.fixture
def layout(tmp_path):
    """scenes/ and startfiles/Dtiny side by side."""
    (tmp_path / "scenes").mkdir()
    (tmp_path / "startfiles").mkdir()
    write_dfile(tmp_path / "startfiles" / "Dtiny", tiny_assembly())
    return tmp_path


def scene_file(layout: Path, text: str, name: str = "LoadComp.toml") -> Path:
    path = layout / "scenes" / name
    path.write_text(text)
    return path


def assert_error(error: InputError, path: Path, line, field, *parts):
    assert (error.file, error.line, error.field) == (str(path), line, field)
    text = str(error)
    for part in parts:
        assert part in text, text


def line_of(path: Path, fragment: str, after: int = 0) -> int:
    lines = path.read_text().splitlines()
    return next(i for i, line in enumerate(lines, start=1) if i > after and fragment in line)


# --------------------------------------------------------------------------- reading


def test_full_scene(layout):
    path = scene_file(layout, FULL)
    scene = read_scene_toml(path)
    assert scene.name == "LoadComp"
    assert scene.runfile == str(path)
    assert scene.startfile == str((layout / "startfiles" / "Dtiny").resolve())
    assert scene.assembly.n == 2 and scene.assembly.kshape == 1
    assert scene.plugins == {
        "shape": "circle",
        "contact": "linear",
        "boundary": "periodic",
        "control": "servo",
        "writers": ["afile", "bfile", "screen"],
    }
    assert scene.plugin_params == {"contact.linear": {"damping": 0.1}}
    params = scene.params
    assert (params.title, params.algori, params.iupdtm, params.nloop1) == ("a test", 2, 200, 8)
    assert params.pcrit == (0.05, 0.05, 0.0) and all(isinstance(v, float) for v in params.pcrit)
    assert isinstance(params.kn, float) and params.kratio == RunParameters().kratio
    first, second = scene.segments
    assert (first.icontr, first.igoal, first.finalv, first.ipts) == ("000000", 70, 10.0, 2)
    assert first.defrat == (0.0,) * 6 and isinstance(first.defrat[0], float)
    assert second.defrat[1] == -5e-7 and second.ipts == 50
    assert first.line == line_of(path, "[[segment]]")
    assert second.line == line_of(path, "[[segment]]", first.line)


def test_same_as_the_legacy_pair(layout):
    legacy = scene_from_legacy(LOADCOMP, layout / "startfiles" / "Dtiny")
    params, segments = read_runfile(LOADCOMP)
    text = FULL.replace('title = "a test"', f'title = "{params.title}"')
    scene = read_scene_toml(scene_file(layout, text))
    assert scene.params == legacy.params
    assert [dataclasses.replace(s, line=None) for s in scene.segments] == [
        dataclasses.replace(s, line=None) for s in segments
    ]
    assert scene.plugins == legacy.plugins


def test_defaults(layout):
    path = scene_file(layout, 'startfile = "../startfiles/Dtiny"\n[[segment]]\n', "Minimal.toml")
    scene = read_scene_toml(path)
    assert scene.name == "Minimal"
    assert scene.params == RunParameters()
    assert scene.segments == [Segment(line=2)]
    assert scene.plugins["shape"] == "circle" and scene.plugins["contact"] == "linear"
    assert scene.plugins["writers"] == ["afile", "bfile", "screen"]
    assert scene.plugin_params == {}


def test_plugin_defaults_follow_kshape_and_imodel(layout):
    write_dfile(layout / "startfiles" / "Dovoid", tiny_assembly(5))
    text = 'startfile = "../startfiles/Dovoid"\n[params]\nimodel = 5\n[[segment]]\n'
    scene = read_scene_toml(scene_file(layout, text))
    assert scene.plugins["shape"] == "ovoid" and scene.plugins["contact"] == "hertz_mindlin"
    text += '[plugins]\nshape = "my_ovoid"\nwriters = []\n'
    scene = read_scene_toml(scene_file(layout, text))
    assert scene.plugins["shape"] == "my_ovoid" and scene.plugins["writers"] == []


def test_short_icontr_and_nloop1_zero(layout):
    text = FULL.replace('icontr = "100000"', 'icontr = "100"').replace("nloop1 = 8", "nloop1 = 0")
    scene = read_scene_toml(scene_file(layout, text))
    assert scene.segments[1].icontr == "000100" and scene.params.nloop1 == 3


def test_ivers_extras(layout):
    text = FULL.replace(
        "algori = 2",
        "algori = 2\nivers = 4\nextra_ints = [1, 2, 3, 4, 5]\n"
        "extra_reals = [1, 2, 3, 4, 5, 6, 7, 8.5]",
    )
    scene = read_scene_toml(scene_file(layout, text))
    assert scene.params.extra_ints == (1, 2, 3, 4, 5)
    assert scene.params.extra_reals == (1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.5)


# --------------------------------------------------------------------------- errors


def test_unknown_params_key(layout):
    path = scene_file(layout, FULL.replace("frict = 0.5", "frict = 0.5\nfriction = 0.3"))
    with pytest.raises(InputError) as info:
        read_scene_toml(path)
    assert_error(
        info.value,
        path,
        line_of(path, "friction"),
        "friction",
        "unknown key 'friction' in [params]",
        "allowed keys: title, algori",
        "frictw",
    )


def test_unknown_segment_key_names_the_line_in_its_segment(layout):
    path = scene_file(layout, FULL.replace("ipts = 50", "ipts = 50\nfinal = 3.0"))
    with pytest.raises(InputError) as info:
        read_scene_toml(path)
    assert_error(
        info.value,
        path,
        line_of(path, "final = 3.0"),
        "final",
        "[[segment]] number 2",
        "allowed keys: icontr, defrat, igoal",
    )


@pytest.mark.parametrize(
    "old, new, key, words",
    [
        ('name = "LoadComp"', 'name = "LoadComp"\nnmae = "x"', "nmae", "in the scene"),
        ('control = "servo"', 'control = "servo"\nwriter = ["afile"]', "writer", "[plugins]"),
    ],
)
def test_unknown_keys_elsewhere(layout, old, new, key, words):
    path = scene_file(layout, FULL.replace(old, new))
    with pytest.raises(InputError) as info:
        read_scene_toml(path)
    assert_error(info.value, path, line_of(path, f"{key} ="), key, f"unknown key '{key}'", words)


BAD_VALUES = [
    # (old, new, key, expected text)
    ("algori = 2", "algori = 3", "algori", "expected 1 or 2, got 3"),
    ("algori = 2", "algori = 2.0", "algori", "expected an integer for algori, got 2.0"),
    ("algori = 2", "algori = true", "algori", "expected an integer"),
    ("kn = 1.0", 'kn = "stiff"', "kn", "expected a finite real number for kn, got 'stiff'"),
    ("kn = 1.0", "kn = 0.0", "kn", "expected a real number > 0"),
    ("kn = 1.0", "kn = nan", "kn", "a finite real number"),
    ("sep = 0.4", "sep = -0.4", "sep", "expected a real number > 0"),
    ("pcrit = [0.05, 0.05, 0]", "pcrit = [0.05, 0.05]", "pcrit", "a list of 3 numbers"),
    ("pcrit = [0.05, 0.05, 0]", "pcrit = [0.05, -1, 0]", "pcrit", "pcrit(2): expected"),
    ("pcrit = [0.05, 0.05, 0]", "pcrit = 0.05", "pcrit", "a list of 3 numbers"),
    ('title = "a test"', "title = 3", "title", "expected a string"),
    ("iupdtm = 200", "iupdtm = 0", "iupdtm", "an integer >= 1"),
    ('icontr = "100000"', "icontr = 100000", "icontr", "a string of six digits"),
    ('icontr = "100000"', 'icontr = "120000"', "icontr", "six digits 0 (deformation rate)"),
    ("ipts = 50", "ipts = 0", "ipts", "expected an integer >= 1, got 0"),
    ("igoal = 70\nfinalv = 10000.0", "igoal = 5", "igoal", "expected a two-digit integer"),
    ("ipts = 50", "ipts = 50\niflexc = 6", "iflexc", "each 0-5 or 9"),
    ("defrat = [0.0, -5e-7, 0.0, 0.0, 0.0, 0.0]", "defrat = [0.0, -5e-7]", "defrat",
     "a list of 6 numbers"),
    ("defrat = [0.0, -5e-7, 0.0, 0.0, 0.0, 0.0]", 'defrat = [0.0, "x", 0, 0, 0, 0]', "defrat",
     "defrat[1]"),
    ("writers = [\"afile\", \"bfile\", \"screen\"]", 'writers = "afile"', "writers",
     "a list of writer names"),
    ('shape = "circle"', "shape = 1", "shape", "expected a plugin name"),
]  # fmt: skip


@pytest.mark.parametrize("old, new, key, expected", BAD_VALUES)
def test_bad_values(layout, old, new, key, expected):
    assert old in FULL
    path = scene_file(layout, FULL.replace(old, new))
    with pytest.raises(InputError) as info:
        read_scene_toml(path)
    after = 0
    if key in Segment.__dataclass_fields__:  # the changes are in the second segment
        after = line_of(path, "[[segment]]", line_of(path, "[[segment]]"))
    assert_error(info.value, path, line_of(path, f"{key} =", after), key, expected)


def test_ivers_needs_its_extras(layout):
    path = scene_file(layout, FULL.replace("algori = 2", "algori = 2\nivers = 3"))
    with pytest.raises(InputError) as info:
        read_scene_toml(path)
    assert_error(
        info.value,
        path,
        line_of(path, "ivers ="),
        "ivers",
        "ivers=3 needs 5 values in extra_ints, got 0",
    )


def test_plugin_params_must_be_tables(layout):
    text = FULL.replace(
        '[plugin_params."contact.linear"]\ndamping = 0.1\n', "[plugin_params]\nshape = 3\n"
    )
    path = scene_file(layout, text)
    with pytest.raises(InputError) as info:
        read_scene_toml(path)
    assert_error(info.value, path, line_of(path, "shape = 3"), "shape", "expected a table")


def test_missing_startfile_key(layout):
    path = scene_file(layout, FULL.replace('startfile = "../startfiles/Dtiny"\n', ""))
    with pytest.raises(InputError) as info:
        read_scene_toml(path)
    assert_error(info.value, path, None, "startfile", "expected the key startfile")


def test_startfile_not_found(layout):
    path = scene_file(layout, FULL.replace("Dtiny", "Dmissing"))
    with pytest.raises(InputError) as info:
        read_scene_toml(path)
    assert_error(info.value, path, 2, "startfile", "StartFile not found", "Dmissing")


def test_errors_in_the_dfile_name_the_dfile(layout):
    dfile = layout / "startfiles" / "Dtiny"
    dfile.write_text("7\n")
    with pytest.raises(InputError) as info:
        read_scene_toml(scene_file(layout, FULL))
    assert_error(info.value, dfile.resolve(), 1, "kshape", "got '7'")


def test_no_segments(layout):
    text = FULL.split("[[segment]]")[0]
    path = scene_file(layout, text)
    with pytest.raises(InputError) as info:
        read_scene_toml(path)
    assert_error(info.value, path, None, "segment", "at least one [[segment]]")


def test_not_toml(layout):
    path = scene_file(layout, FULL.replace("kn = 1.0", "kn = = 1.0"))
    with pytest.raises(InputError) as info:
        read_scene_toml(path)
    assert info.value.file == str(path) and info.value.line == line_of(path, "kn = =")
    assert "not valid TOML" in str(info.value)


@pytest.mark.parametrize("istart", [2, 3])
def test_istart_must_match_the_startfile(layout, istart):
    path = scene_file(layout, FULL.replace("algori = 2", f"algori = 2\nistart = {istart}"))
    with pytest.raises(InputError) as info:
        read_scene_toml(path)
    assert_error(
        info.value,
        path,
        line_of(path, "istart ="),
        "istart",
        f"istart = {istart}",
        "set istart = 1",
    )


def test_missing_file(tmp_path):
    path = tmp_path / "none.toml"
    with pytest.raises(InputError) as info:
        read_scene_toml(path)
    assert_error(info.value, path, None, None, "file not found")


# --------------------------------------------------------------------------- writing


def strip_lines(segments):
    return [dataclasses.replace(s, line=None) for s in segments]


def assert_same_scene(a, b):
    assert a.name == b.name
    assert repr(a.params) == repr(b.params)  # bit for bit, -0.0 included
    assert repr(strip_lines(a.segments)) == repr(strip_lines(b.segments))
    assert a.plugins == b.plugins and a.plugin_params == b.plugin_params
    assert Path(a.startfile).resolve() == Path(b.startfile).resolve()


def test_round_trip(layout):
    scene = read_scene_toml(scene_file(layout, FULL))
    out = layout / "scenes" / "again.toml"
    write_scene_toml(scene, out)
    again = read_scene_toml(out)
    assert_same_scene(again, scene)
    assert tomllib.loads(out.read_text())["startfile"] == "../startfiles/Dtiny"
    write_scene_toml(again, layout / "scenes" / "third.toml")
    assert (layout / "scenes" / "third.toml").read_text() == out.read_text()


def test_round_trip_of_awkward_values(layout):
    scene = read_scene_toml(scene_file(layout, FULL))
    scene.name = 'odd "name"\\ with\ttabs'
    scene.params = dataclasses.replace(
        scene.params,
        title="ünïcode \x7f \x01 'quotes'",
        kn=1e-300,
        rho=5e-324,
        xseed=-0.0,
        dt=0.1 + 0.2,
        ivers=4,
        extra_ints=(1, -2, 3, 4, 2**40),
        extra_reals=(1.5,) * 8,
    )
    scene.segments[0] = dataclasses.replace(scene.segments[0], finalv=-1.7976931348623157e308)
    scene.plugin_params = {
        "contact.linear": {"damping": 0.1, "flags": [True, False], "nested": {"a b": 1}},
        "writer.bfile": {"every": 10, "name": "x.y", "empty": {}},
    }
    out = layout / "elsewhere" / "deep" / "scene.toml"
    out.parent.mkdir(parents=True)
    write_scene_toml(scene, out)
    again = read_scene_toml(out)
    assert_same_scene(again, scene)
    assert tomllib.loads(out.read_text())["startfile"] == "../../startfiles/Dtiny"


def test_legacy_to_toml(layout, tmp_path):
    legacy = scene_from_legacy(LOADCOMP, layout / "startfiles" / "Dtiny")
    out = layout / "scenes" / "LoadComp.toml"
    write_scene_toml(legacy, out)
    scene = read_scene_toml(out)
    assert_same_scene(scene, legacy)
    assert scene.assembly.n == legacy.assembly.n
    assert np.array_equal(scene.assembly.positions, read_dfile(legacy.startfile).positions)


def test_write_rejects_unknown_plugin_kinds(layout):
    scene = read_scene_toml(scene_file(layout, FULL))
    scene.plugins["plot"] = "cell_def"
    with pytest.raises(ValueError, match="plot"):
        format_scene_toml(scene, layout / "x.toml")


def test_write_needs_a_startfile(layout):
    scene = read_scene_toml(scene_file(layout, FULL))
    scene.startfile = ""
    with pytest.raises(ValueError, match="no startfile"):
        format_scene_toml(scene, layout / "x.toml")
