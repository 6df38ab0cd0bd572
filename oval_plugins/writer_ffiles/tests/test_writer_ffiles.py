"""The F-files against the manual's layouts (§10.5–10.7), on short runs of OVAL's
1002-circle and 1800-sphere samples, and read back."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from oval_core.api import (
    IN_GRAPH,
    Run,
    RunParameters,
    Scene,
    Segment,
    contact_table,
    fabric,
    hookimpl,
    particle_graph,
    quaternion_rotation_vector,
    read_dfile,
)
from oval_core.testing import WriterSpec, parametrize_with_checks
from oval_plugins.writer_ffiles import (
    FA_LAYOUT,
    FB_2D,
    FB_3D_OVOID,
    FB_3D_SPHERE,
    FC_2D,
    FC_3D_OVOID,
    FC_3D_SPHERE,
    FD_LAYOUT,
    FILE_IDENTIFIER,
    TSTAR,
    ffile_names,
    field_columns,
    line_width,
    read_fa,
    read_fb,
    read_fc,
    read_fd,
    write_ffiles,
)
from oval_plugins.writer_ffiles import plugin as ffiles_plugin

STARTFILES = Path(__file__).resolve().parents[3].parent / "shared" / "reference" / "startfiles"

# The manual's format statements, as printed.
MANUAL = {
    "Fa": "i3,/,1pe14.7,/,9(3(1pe25.17),/),i2,/,3(1pe17.9,/)",  # §10.6.1
    "Fb2": "i7,4(1pe17.9),1(1pe18.9)",  # §10.6.2
    "Fc2": "4(i7),2(i8),2(1pe17.9),5(1pe13.5)",  # §10.6.3
    "Fd": "i7",  # §10.6.4
    "Fb3s": "4(1pe17.9),3(1pe18.9e3)",  # §10.7.2 spheres
    "Fb3o": "7(1pe17.9),3(1pe18.9e3)",  # §10.7.2 ovoids
    "Fc3s": "2i7,3(1pe17.9),4(1pe13.5)",  # §10.7.3 spheres
    "Fc3o": "2i7,3(1pe17.9),10(1pe13.5)",  # §10.7.3 ovoids
}


def expand(fmt: str) -> list[list[str]]:
    """Expand repeat counts of a format statement; split it into lines at '/'."""
    group = re.compile(r"(\d+)\(([^()]*)\)")
    while True:
        new = group.sub(lambda m: ",".join([m.group(2)] * int(m.group(1))), fmt)
        if new == fmt:
            break
        fmt = new
    fmt = re.sub(r"(?<![\d.p])(\d+)(i\d+)", lambda m: ",".join([m.group(2)] * int(m.group(1))),
                 fmt)  # 2i7 -> i7,i7  # fmt: skip
    lines, current = [], []
    for item in fmt.split(","):
        item = item.strip()
        if item == "/":
            lines.append(current)
            current = []
        elif item:
            current.append(item)
    if current:
        lines.append(current)
    return lines


def descriptors(layout) -> list[str]:
    return [d for _, d in layout]


def startfile(name: str) -> Path:
    path = STARTFILES / name
    if not path.exists():
        pytest.skip(f"{path} is not available (../shared absent)")
    return path


def make_scene(assembly, segments, writers=("ffiles",)) -> Scene:
    params = RunParameters(algori=1, kn=1.0, kratio=1.0, frict=0.5, sep=0.4, rho=0.0, dt=0.0)
    shape = {1: "circle", 4: "sphere"}[assembly.kshape]
    return Scene(name="test", params=params, segments=list(segments), assembly=assembly,
                 plugins={"shape": shape, "contact": "linear", "boundary": "periodic",
                          "control": "servo", "writers": list(writers)})  # fmt: skip


class Capture:
    """The state each F-file was written from."""

    def __init__(self) -> None:
        self.states = {}

    @hookimpl
    def oval_segment_start(self, run, segment, index):
        table = contact_table(run)
        self.states[index] = {
            "table": table,
            "graph": particle_graph(run) if run.dim == 2 else None,
            "fabric": fabric(table, run.n, run.dim),
            "pos": run.pos.copy(),
            "orient": run.orient.copy(),
            "radius": run.radius.copy(),
            "H": run.cell_matrix(),
            "F": run.F.copy(),
            "stress": run.macro()["stress"],
            "timer": float(run.time),
        }


def short_run(tmp_path_factory, name, segments):
    out = tmp_path_factory.mktemp(name)
    run = Run(make_scene(read_dfile(startfile(name)), segments), out_dir=out)
    capture = Capture()
    run.registry.manager.register(capture, name="test.capture")
    run.run()
    return out, capture.states, run


@pytest.fixture(scope="module")
def circles(tmp_path_factory):
    segments = [
        Segment(igoal=70, finalv=5.0, ipts=5, imicro=1, iplot=1),
        Segment(icontr="000000", defrat=(0.0, -1e-4, 0.0, 0.0, 0.0, 0.0), igoal=70,
                finalv=20.0, ipts=10, imicro=1),
        Segment(igoal=70, finalv=2.0, ipts=2, imicro=1),  # after the compression
        Segment(igoal=70, finalv=2.0, ipts=2, imicro=0),
    ]  # fmt: skip
    return short_run(tmp_path_factory, "Dcircls_1002_2", segments)


@pytest.fixture(scope="module")
def spheres(tmp_path_factory):
    segments = [Segment(igoal=70, finalv=3.0, ipts=3, imicro=1)]
    return short_run(tmp_path_factory, "Dsphere_1800", segments)


# ----------------------------------------------------------- layouts
def test_fa_layout_is_the_manual_format_plus_beta():
    manual = expand(MANUAL["Fa"])
    ours = [descriptors(line) for line in FA_LAYOUT]
    # the format has 15 lines (and a trailing '/'); the variables are 16: beta
    # gets a 16th line in the descriptor of kn, kratio and frict
    assert len(ours) == 16
    assert ours[:15] == manual[:15]
    assert ours[15] == ["1pe17.9"]
    assert [line[0][0] for line in FA_LAYOUT[-4:]] == ["kn", "kratio", "frict", "beta"]


@pytest.mark.parametrize(
    "key, layout",
    [("Fb2", FB_2D), ("Fc2", FC_2D), ("Fd", FD_LAYOUT), ("Fb3s", FB_3D_SPHERE),
     ("Fb3o", FB_3D_OVOID), ("Fc3s", FC_3D_SPHERE), ("Fc3o", FC_3D_OVOID)],
)  # fmt: skip
def test_line_layouts_are_the_manual_formats(key, layout):
    assert [descriptors(layout)] == expand(MANUAL[key])


def test_field_order_follows_the_manual():
    assert [n for n, _ in FC_2D] == ["V1", "V2", "F1", "F2", "P1", "P2", "branch1", "branch2",
                                     "c_eta1", "c_eta2", "fn", "ft1", "ft2"]  # fmt: skip
    assert [n for n, _ in FB_2D] == ["hv", "half_width", "ratio", "x1", "x2", "theta"]
    assert [n for n, _ in FC_3D_OVOID][5:] == ["rx1", "rx2", "rx3", "fn", "ft1", "ft2", "ft3",
                                               "c_eta1", "c_eta2", "c_eta3"]  # fmt: skip
    assert TSTAR == ("Tstar", "1pe13.5")


def test_field_columns_of_the_2d_fc_line():
    spans = field_columns(FC_2D)
    assert spans[:7] == [("V1", 0, 7), ("V2", 7, 14), ("F1", 14, 21), ("F2", 21, 28),
                         ("P1", 28, 36), ("P2", 36, 44), ("branch1", 44, 61)]  # fmt: skip
    assert spans[-1] == ("ft2", 130, 143)
    assert line_width(FC_2D) == 143 and line_width(FB_2D) == 93


def test_names():
    assert ffile_names(5, "Load1", 2) == {"Fa": "Fa005Load1", "Fb": "Fb005Load1",
                                          "Fc": "Fc005Load1", "Fd": "Fd005Load1"}  # fmt: skip
    assert ffile_names(12, "x", 3) == {"Fa": "Fa012x", "Fb": "Fb012x", "Fc": "Fc012x"}


# ------------------------------------------------------- columns of real files
def _pattern(descriptor: str) -> re.Pattern:
    """The exact text a right-justified field of this descriptor can hold."""
    m = re.fullmatch(r"i(\d+)", descriptor)
    if m:
        return re.compile(r"^ *-?\d+$")
    m = re.fullmatch(r"1pe(\d+)\.(\d+)(?:e(\d+))?", descriptor)
    digits, exponent = int(m.group(2)), int(m.group(3) or 2)
    return re.compile(rf"^ *-?\d\.\d{{{digits}}}E[+-]\d{{{exponent}}}$")


def check_columns(path: Path, layouts):
    """Every line has the width of its layout, every field matches its descriptor."""
    lines = path.read_text().split("\n")
    assert lines[-1] == ""
    lines = lines[:-1]
    if not isinstance(layouts, list):
        layouts = [layouts] * len(lines)
    assert len(lines) == len(layouts)
    for number, (line, layout) in enumerate(zip(lines, layouts, strict=True), start=1):
        assert len(line) == line_width(layout), (path.name, number)
        for (name, start, end), (_, descriptor) in zip(field_columns(layout), layout,
                                                       strict=True):  # fmt: skip
            text = line[start:end]
            assert _pattern(descriptor).match(text), (path.name, number, name, text)
            assert len(text) == end - start
    return lines


def test_2d_files_are_written_at_segments_with_imicro(circles):
    out, states, _ = circles
    names = sorted(p.name for p in out.iterdir() if p.name.startswith("F"))
    assert names == sorted(f"F{k}{i:03d}test" for k in "abcd" for i in (1, 2, 3))
    assert sorted(states) == [1, 2, 3, 4]


def test_2d_columns_match_the_edit_descriptors(circles):
    out, states, _ = circles
    for index in (1, 2, 3):
        check_columns(out / f"Fa{index:03d}test", list(FA_LAYOUT))
        fb = check_columns(out / f"Fb{index:03d}test", FB_2D)
        fc = check_columns(out / f"Fc{index:03d}test", FC_2D)
        fd = check_columns(out / f"Fd{index:03d}test", FD_LAYOUT)
        assert len(fb) == 1002
        assert len(fc) == states[index]["table"]["i"].size
        assert len(fd) == states[index]["graph"].n_faces


def test_fa_round_trip(circles):
    out, states, run = circles
    for index in (1, 2, 3):
        fa = read_fa(out / f"Fa{index:03d}test")
        state = states[index]
        assert fa["file_identifier"] == FILE_IDENTIFIER
        assert fa["timer"] == pytest.approx(state["timer"], rel=1e-7, abs=1e-12)
        np.testing.assert_allclose(fa["xcell"], state["H"], rtol=1e-16)
        np.testing.assert_allclose(fa["def"], state["F"], rtol=1e-16)
        np.testing.assert_allclose(fa["stress"], state["stress"], rtol=1e-16)
        assert (fa["kshape"], fa["kn"], fa["kratio"], fa["frict"], fa["beta"]) == (
            1, 1.0, 1.0, 0.5, 0.0)  # fmt: skip
    # the third file is after the compression: F22 < 1, and the cell is F·xcell0
    fa2 = read_fa(out / "Fa003test")
    assert fa2["def"][1, 1] == pytest.approx(1.0 - 1e-4 * 20)
    np.testing.assert_allclose(fa2["xcell"], fa2["def"] @ run.H0, rtol=1e-15)


def test_fb_round_trip(circles):
    out, states, _ = circles
    for index in (1, 2, 3):
        fb = read_fb(out / f"Fb{index:03d}test")
        state = states[index]
        np.testing.assert_allclose(fb["x"], state["pos"][:, :2], rtol=1e-9)
        np.testing.assert_allclose(fb["half_width"], state["radius"], rtol=1e-9)
        np.testing.assert_array_equal(fb["ratio"], 1.0)
        np.testing.assert_allclose(fb["theta"], state["orient"][:, 0], rtol=1e-9, atol=1e-300)
        graph = state["graph"]
        np.testing.assert_array_equal(fb["hv"], graph.hv_rows())
        assert np.all((fb["hv"] == 0) == (graph.excluded != IN_GRAPH))


def test_fc_round_trip(circles):
    out, states, _ = circles
    for index in (1, 2, 3):
        fc = read_fc(out / f"Fc{index:03d}test")
        table, graph = states[index]["table"], states[index]["graph"]
        np.testing.assert_array_equal(fc["V1"], table["i"] + 1)
        np.testing.assert_array_equal(fc["V2"], table["j"] + 1)
        dcel = graph.dcel(table["i"], table["j"])
        for k, name in enumerate(("V1", "V2", "F1", "F2", "P1", "P2")):
            np.testing.assert_array_equal(fc[name], dcel[:, k])
        np.testing.assert_allclose(fc["branch"], table["branch"][:, :2], rtol=1e-9)
        np.testing.assert_allclose(fc["c_eta"], table["normal"][:, :2], rtol=1e-5, atol=1e-300)
        np.testing.assert_allclose(fc["fn"], table["fn"], rtol=1e-5)
        # ftold acts on V1: the negative of the force on j
        np.testing.assert_allclose(fc["ft"], -table["ft"][:, :2], rtol=1e-5, atol=1e-300)
        assert "Tstar" not in fc


def test_fd_points_to_an_edge_of_each_void_cell(circles):
    out, _, _ = circles
    for index in (1, 2, 3):
        fc = read_fc(out / f"Fc{index:03d}test")
        hf = read_fd(out / f"Fd{index:03d}test")
        faces = np.arange(1, hf.size + 1)
        assert np.all((fc["F1"][hf - 1] == faces) | (fc["F2"][hf - 1] == faces))


def test_the_files_alone_give_a_torus_graph(circles):
    """Euler's relation and the face walks from the Fb/Fc/Fd columns, no oval code."""
    out, _, _ = circles
    for index in (1, 2, 3):
        fb = read_fb(out / f"Fb{index:03d}test")
        fc = read_fc(out / f"Fc{index:03d}test")
        hf = read_fd(out / f"Fd{index:03d}test")
        edges = np.flatnonzero(fc["F1"] > 0) + 1
        V, E, F = np.count_nonzero(fb["hv"]), edges.size, hf.size
        assert V - E + F == 0
        # walk every face from its hf row: V1->V2 has F1 on its left; at the
        # head take the next contact clockwise (P2 at V2, P1 at V1)
        seen = set()
        for f, row in enumerate(hf.tolist(), start=1):
            side = (row, 0 if fc["F1"][row - 1] == f else 1)
            start = side
            while True:
                r, s = side
                assert (fc["F1"] if s == 0 else fc["F2"])[r - 1] == f
                assert side not in seen
                seen.add(side)
                tip = fc["V2"][r - 1] if s == 0 else fc["V1"][r - 1]
                nxt = int(fc["P2"][r - 1] if s == 0 else fc["P1"][r - 1])
                side = (nxt, 0 if fc["V1"][nxt - 1] == tip else 1)
                if side == start:
                    break
        assert len(seen) == 2 * E


def test_fabric_from_the_fc_file_agrees_with_fabric(circles):
    out, states, _ = circles
    for index in (1, 2, 3):
        fc = read_fc(out / f"Fc{index:03d}test")
        count = np.bincount(fc["V1"], minlength=1003) + np.bincount(fc["V2"], minlength=1003)
        keep = (count[fc["V1"]] >= 2) & (count[fc["V2"]] >= 2)
        b = fc["branch"][keep]
        d = b / np.linalg.norm(b, axis=1)[:, None]
        A = d.T @ d / keep.sum()
        # the force on V1 is -fn·c_eta + ftold; its magnitude is the contact's
        f = np.linalg.norm(-fc["fn"][keep, None] * fc["c_eta"][keep] + fc["ft"][keep], axis=1)
        fbar = math.sqrt(np.sum(f**2) / keep.sum())
        strong = f > fbar
        A_s = d[strong].T @ d[strong] / keep.sum()
        fab = states[index]["fabric"]
        assert np.trace(A) == pytest.approx(1.0)
        np.testing.assert_allclose(A, fab["A"][:2, :2], atol=1e-8)
        np.testing.assert_allclose(A_s, fab["A_s"][:2, :2], atol=2e-3)
        assert strong.sum() == pytest.approx(fab["n_strong"], abs=2)


def test_tstar_column_from_the_contact_plugin(tmp_path, monkeypatch):
    segments = [Segment(igoal=70, finalv=1.0, ipts=1)]
    run = Run(make_scene(read_dfile(startfile("Dcircls_1002_2")), segments, writers=()),
              out_dir=tmp_path)  # fmt: skip
    run.hist[:, 0] = np.arange(run.hist.shape[0]) * 1e-3
    monkeypatch.setattr(run.contact, "tstar_column", 0, raising=False)
    paths = write_ffiles(run, 7)
    assert paths["Fc"].name == "Fc007test"
    lines = check_columns(paths["Fc"], FC_2D + (TSTAR,))
    fc = read_fc(paths["Fc"])
    entry = contact_table(run)["entry"]
    np.testing.assert_allclose(fc["Tstar"], entry * 1e-3, rtol=1e-5)
    assert len(lines[0]) == 156


# ----------------------------------------------------------------- 3D
def test_3d_files(spheres):
    out, states, _ = spheres
    names = sorted(p.name for p in out.iterdir() if p.name.startswith("F"))
    assert names == ["Fa001test", "Fb001test", "Fc001test"]
    check_columns(out / "Fa001test", list(FA_LAYOUT))
    check_columns(out / "Fb001test", FB_3D_SPHERE)
    check_columns(out / "Fc001test", FC_3D_SPHERE)
    state = states[1]
    fa = read_fa(out / "Fa001test")
    assert fa["kshape"] == 4
    np.testing.assert_allclose(fa["xcell"], state["H"])
    fb = read_fb(out / "Fb001test")
    np.testing.assert_allclose(fb["radius"], state["radius"], rtol=1e-9)
    np.testing.assert_allclose(fb["x"], state["pos"], rtol=1e-9)
    theta = quaternion_rotation_vector(state["orient"])
    np.testing.assert_allclose(fb["theta"], theta, rtol=1e-9, atol=1e-300)
    fc = read_fc(out / "Fc001test")
    table = state["table"]
    assert fc["V1"].size == table["i"].size > 5000
    np.testing.assert_array_equal(fc["V1"], table["i"] + 1)
    np.testing.assert_array_equal(fc["V2"], table["j"] + 1)
    np.testing.assert_allclose(fc["branch"], table["branch"], rtol=1e-9)
    np.testing.assert_allclose(fc["fn"], table["fn"], rtol=1e-5)
    np.testing.assert_allclose(fc["ft"], -table["ft"], rtol=1e-5, atol=1e-300)
    # 3D fabric from the file: at least 3 contacts per particle
    count = np.bincount(fc["V1"], minlength=1801) + np.bincount(fc["V2"], minlength=1801)
    keep = (count[fc["V1"]] >= 3) & (count[fc["V2"]] >= 3)
    d = fc["branch"][keep] / np.linalg.norm(fc["branch"][keep], axis=1)[:, None]
    np.testing.assert_allclose(d.T @ d / keep.sum(), state["fabric"]["A"], atol=1e-8)


def test_reader_takes_three_digit_exponents(tmp_path):
    path = tmp_path / "Fd"
    line = "      1      2      0      0       0       0  1.000000000E+00  2.000000000E+00"
    line += "  1.00000E+00  0.00000E+00  1.50000-120 -2.00000E-01  3.00000E-01"
    path.write_text(line + "\n")
    fc = read_fc(path)
    assert fc["fn"][0] == 1.5e-120
    assert fc["ft"][0, 0] == -0.2


def test_plugin_object_is_what_the_registry_loads_and_its_hooks_match_the_specs():
    """The registry's ``writer.ffiles`` is this object, and pluggy accepts its
    hook implementations against oval_core/hookspecs.py (a misspelt hook or
    argument name is refused)."""
    import pluggy

    from oval_core import hookspecs
    from oval_core.registry import Registry
    from oval_plugins.writer_ffiles import plugin

    assert Registry().load("writer", "ffiles") is plugin
    manager = pluggy.PluginManager("oval")
    manager.add_hookspecs(hookspecs)
    manager.register(plugin, name="writer.ffiles")
    manager.check_pending()
    assert manager.get_hookcallers(plugin)


# ------------------------------------------------------------ conformance
def read_any(path):
    """The reader of an F-file by the start of its name (Fa, Fb, Fc, Fd)."""
    readers = {"Fa": read_fa, "Fb": read_fb, "Fc": read_fc, "Fd": read_fd}
    return readers[Path(path).name[:2]](path)


@parametrize_with_checks(
    [
        WriterSpec(
            ffiles_plugin, files=("Fa*", "Fb*", "Fc*", "Fd*"), read=read_any, segment={"imicro": 1}
        )
    ]  # fmt: skip
)
def test_conformance(spec, check):
    """The kit's writer checks: the four F-files of each imicro segment appear,
    read back, and survive a run stopped by an error."""
    check(spec)
