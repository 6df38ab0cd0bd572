"""boundary.external_particles (manual §7.4): the platen files are read
exactly and every bad line is refused in one line naming the file, line and
field; constrained platens follow F exactly; the servo holds the stress
between the platens, which is each platen's force over its area; the
energy balance closes; a periodic scene never imports the plugin."""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from oval_core.api import Assembly, InputError, RunParameters, hookimpl
from oval_core.scene import Scene, Segment
from oval_core.testing import BoundarySpec, parametrize_with_checks
from oval_plugins.boundary_external_particles import plugin
from oval_plugins.boundary_external_particles.platens import read_platen_file

KEY = "boundary.external_particles"


@parametrize_with_checks([BoundarySpec(plugin)])
def test_conformance(spec, check):
    check(spec)


# ------------------------------------------------------------------ the files
GOOD = """1          ipvers
1, 1 0 0 0 1   ixfix(1-3) ithfix(1-3)
2          idirec
3          nplt

0.5 1.0 -0.5 0.0
5.0D-01  2.0  -0.5  0.0   trailing words are ignored, as a list-directed read does
0.25,3.5,-0.25
"""


def test_a_platen_file_is_read_exactly(tmp_path):
    path = tmp_path / "P"
    path.write_text(GOOD)
    platen = read_platen_file(path, 2)
    assert platen.ixfix.tolist() == [1, 1, 0] and platen.ithfix.tolist() == [0, 0, 1]
    assert platen.idirec == 1
    assert platen.radius.tolist() == [0.5, 0.5, 0.25]
    assert platen.positions.tolist() == [[1.0, -0.5, 0.0], [2.0, -0.5, 0.0], [3.5, -0.25, 0.0]]
    assert platen.lines.tolist() == [6, 7, 8]


def _lines(**changes):
    lines = GOOD.splitlines()
    for number, text in changes.items():
        lines[int(number[1:]) - 1] = text
    return "\n".join(lines) + "\n"


BAD = [
    # (file text, dim, line, field, words in the message)
    (_lines(l1="2"), 2, 1, "ipvers", "only version"),
    (_lines(l1="one"), 2, 1, "ipvers", "integer"),
    (_lines(l2="1 1 0 0 0"), 2, 2, "ithfix(3)", "expected 6 values"),
    (_lines(l2="1 2 0 0 0 1"), 2, 2, "ixfix(2)", "0 (free) or 1"),
    (_lines(l3="3"), 2, 3, "idirec", "1 to 2"),
    (_lines(l3="0"), 3, 3, "idirec", "1 to 3"),
    (_lines(l4="0"), 2, 4, "nplt", "at least 1"),
    (_lines(l4="4"), 2, 8, "nplt", "has 3 particle lines"),
    (_lines(l4="2"), 2, 8, "nplt", "more particle lines"),
    (_lines(l6="-0.5 1.0 -0.5"), 2, 6, "rad", "positive"),
    (_lines(l7="0.5 2.0"), 2, 7, "xp(2)", "expected 3 values"),
    (_lines(l8="0.25 3.5 -0.25"), 3, 8, "xp(3)", "expected 4 values"),
    (_lines(l8="0.25 3.5 x"), 2, 8, "xp(2)", "a number"),
    ("1\n1 1 0 0 0 1\n", 2, 2, "idirec", "ends before idirec"),
]


@pytest.mark.parametrize("text, dim, line, field, words", BAD)
def test_each_bad_platen_line_is_a_one_line_error(tmp_path, text, dim, line, field, words):
    path = tmp_path / "Pbad"
    path.write_text(text)
    with pytest.raises(InputError) as info:
        read_platen_file(path, dim)
    error = info.value
    assert (error.file, error.line, error.field) == (str(path), line, field)
    assert words in str(error) and "\n" not in str(error)


def test_a_missing_platen_file_is_named(tmp_path):
    with pytest.raises(InputError, match="platen file not found"):
        read_platen_file(tmp_path / "nothere", 2)


# ------------------------------------------------------------------ scenes
def platen_text(rows, idirec=2, ixfix=(1, 1, 0), ithfix=(0, 0, 1)) -> str:
    head = f"1\n{' '.join(map(str, (*ixfix, *ithfix)))}\n{idirec}\n{len(rows)}\n"
    return head + "".join(" ".join(repr(float(v)) for v in row) + "\n" for row in rows)


def column(tmp_path, segments, *, gap=0.999, count=3, pcrit=(0.3, 0.3, 0.0), **platen):
    """``count`` disks of radius 0.5 stacked at x1 = 2 in a cell 4 wide
    (periodic in x1), one platen disk below and one above, overlapping each
    neighbour by 1 − gap."""
    ys = [0.5 + gap * k for k in range(count)]
    pos = np.zeros((count, 3))
    pos[:, 0], pos[:, 1] = 2.0, ys
    xcell = np.diag([4.0, gap * count, 1.0])
    assembly = Assembly(kshape=1, dim=2, xcell=xcell, shape_params=np.full((count, 1), 0.5),
                        positions=pos, orientations=np.zeros((count, 0)),
                        source="<column>")  # fmt: skip
    bottom, top = tmp_path / "Pbottom", tmp_path / "Ptop"
    bottom.write_text(platen_text([(0.5, 2.0, ys[0] - gap)], **platen))
    top.write_text(platen_text([(0.5, 2.0, ys[-1] + gap)], **platen))
    params = RunParameters(algori=1, kn=1.0, kratio=1.0, frict=0.5, sep=0.4, pcrit=pcrit,
                           rho=1.0, dt=0.0, iupdtm=200, nplatn=2)  # fmt: skip
    return Scene(name="column", params=params, segments=segments, assembly=assembly,
                 plugins={"shape": "circle", "contact": "linear", "control": "servo",
                          "writers": []},
                 plugin_params={KEY: {"files": [str(bottom), str(top)]}})  # fmt: skip


def test_constrained_platens_follow_f_exactly(tmp_path):
    from oval_core.run import Run

    rate = (2.0e-5, -3.0e-5, 0, 0, 0, 0)
    sc = column(tmp_path, [Segment(icontr="000000", defrat=rate, igoal=70, finalv=300.0,
                                   ipts=300)])  # fmt: skip
    run = Run(sc)
    assert run.n == 5 and run.boundary.name == "external_particles"
    assert run.periodic.tolist() == [1, 0, 1]
    start = run.pos[3:].copy()
    # the cell spans the platens' centre planes: the bottom one at x2 = 0
    assert start[0, 1] == 0.0 and run.H0[1, 1] == pytest.approx(4 * 0.999)
    run.run()
    assert run.F[1, 1] < 1.0 - 1e-3
    expected = start @ run.F.T
    assert np.allclose(run.pos[3:], expected, rtol=0, atol=1e-12)
    assert np.all(run.vel[3:, :2] == 0.0)
    # the energy balance closes as in the periodic column of four disks it
    # stands for (whose residual, O(dt) from the x1 stretch, is the core's)
    residual = run.last_record["energy_residual"]
    assert residual < 1e-5
    assert residual == pytest.approx(periodic_column_residual(rate), rel=1e-6)


def periodic_column_residual(rate, gap=0.999, count=4):
    from oval_core.run import Run

    pos = np.zeros((count, 3))
    pos[:, 0], pos[:, 1] = 2.0, [0.5 + gap * k for k in range(count)]
    assembly = Assembly(kshape=1, dim=2, xcell=np.diag([4.0, gap * count, 1.0]),
                        shape_params=np.full((count, 1), 0.5), positions=pos,
                        orientations=np.zeros((count, 0)))  # fmt: skip
    params = RunParameters(algori=1, kn=1.0, kratio=1.0, frict=0.5, sep=0.4,
                           pcrit=(0.3, 0.3, 0.0), rho=1.0, iupdtm=200)  # fmt: skip
    sc = Scene(name="periodic", params=params, assembly=assembly,
               segments=[Segment(icontr="000000", defrat=rate, igoal=70, finalv=300.0, ipts=300)],
               plugins={"shape": "circle", "writers": []})  # fmt: skip
    run = Run(sc)
    run.run()
    return run.last_record["energy_residual"]


def test_3d_platens_of_spheres_follow_f_exactly(tmp_path):
    from oval_core.run import Run

    count, gap = 3, 0.999
    pos = np.zeros((count, 3))
    pos[:, :2], pos[:, 2] = 2.0, [0.5 + gap * k for k in range(count)]
    assembly = Assembly(kshape=4, dim=3, xcell=np.diag([4.0, 4.0, gap * count]),
                        shape_params=np.full((count, 1), 0.5), positions=pos,
                        orientations=np.zeros((count, 0)), source="<column>")  # fmt: skip
    bottom, top = tmp_path / "Pbottom", tmp_path / "Ptop"
    bottom.write_text(platen_text([(0.5, 2.0, 2.0, 0.5 - gap)], idirec=3, ixfix=(1, 1, 1),
                                  ithfix=(1, 1, 1)))  # fmt: skip
    top.write_text(platen_text([(0.5, 2.0, 2.0, 0.5 + gap * count)], idirec=3,
                               ixfix=(1, 1, 1), ithfix=(1, 1, 1)))  # fmt: skip
    params = RunParameters(algori=1, kn=1.0, kratio=1.0, frict=0.5, sep=0.4,
                           pcrit=(0.3, 0.3, 0.0), rho=1.0, iupdtm=200, nplatn=2)  # fmt: skip
    rate = (1.0e-5, 1.0e-5, -3.0e-5, 0, 0, 0)
    sc = Scene(name="column3", params=params, assembly=assembly,
               segments=[Segment(icontr="000000", defrat=rate, igoal=70, finalv=300.0, ipts=300)],
               plugins={"shape": "sphere", "contact": "linear", "control": "servo", "writers": []},
               plugin_params={KEY: {"files": [str(bottom), str(top)]}})  # fmt: skip
    run = Run(sc)
    assert run.periodic.tolist() == [1, 1, 0] and run.n == 5
    start = run.pos[3:].copy()
    run.run()
    assert run.F[2, 2] < 1.0 - 1e-3
    assert np.allclose(run.pos[3:], start @ run.F.T, rtol=0, atol=1e-12)
    assert np.all(run.omega[3:] == 0.0)  # no spin without shear
    columns = run.boundary.output_columns(run)
    assert columns["platen1_stress"] < 0.0 and columns["platen2_stress"] < 0.0
    assert run.last_record["energy_residual"] < 1e-5


def test_a_free_direction_is_integrated(tmp_path):
    """Platens free in x2 (ixfix(2) = 0) are pushed apart by the squeezed column."""
    from oval_core.run import Run

    sc = column(tmp_path, [Segment(igoal=70, finalv=200.0, ipts=200)], gap=0.99,
                ixfix=(1, 0, 0), pcrit=(0.0, 0.0, 0.0))  # fmt: skip
    run = Run(sc)
    bottom, top = run.pos[3, 1], run.pos[4, 1]
    run.run()
    assert run.pos[3, 1] < bottom and run.pos[4, 1] > top
    assert run.pos[3, 0] == 2.0 and run.pos[4, 0] == 2.0  # x1 held
    # the column is symmetric: the two platens move apart alike
    assert bottom - run.pos[3, 1] == pytest.approx(run.pos[4, 1] - top, rel=1e-9)
    assert run.vel[3, 1] < 0.0 < run.vel[4, 1]


def test_the_held_stress_is_each_platen_s_force_over_its_area(tmp_path):
    from oval_core.run import Run

    sc = column(
        tmp_path,
        [
            Segment(
                icontr="010000",
                defrat=(0, -2.0e-8, 0, 0, 0, 0),
                igoal=70,
                finalv=20000.0,
                ipts=20000,
            ),
            Segment(icontr="010000", igoal=70, finalv=40000.0, ipts=40000),
        ],
    )
    run = Run(sc)
    run.run()
    held = run.stress[1, 1]
    assert held < 0.0 and held == pytest.approx(run.target[1], rel=1e-4)
    columns = run.boundary.output_columns(run)
    assert columns["platen1_stress"] == pytest.approx(held, rel=1e-6)
    assert columns["platen2_stress"] == pytest.approx(held, rel=1e-6)
    area = run.cell_matrix()[0, 0]
    assert columns["platen1_force"] == pytest.approx(held * area, rel=1e-6)
    assert run.last_record["energy_residual"] < 1e-6


def test_an_ellipse_scene_takes_platen_circles_as_ellipses_of_ratio_one(tmp_path):
    from oval_core.run import Run

    count, half = 3, 0.4  # ellipses of major radius 0.5 and ratio 0.8, lying flat
    ys = [half + (2 * half - 0.001) * k for k in range(count)]
    pos = np.zeros((count, 3))
    pos[:, 0], pos[:, 1] = 2.0, ys
    assembly = Assembly(kshape=3, dim=2, xcell=np.diag([4.0, 2 * half * count, 1.0]),
                        shape_params=np.tile([0.5, 0.8], (count, 1)), positions=pos,
                        orientations=np.zeros((count, 1)), source="<ellipses>")  # fmt: skip
    bottom, top = tmp_path / "Pbottom", tmp_path / "Ptop"
    bottom.write_text(platen_text([(0.5, 2.0, ys[0] - half - 0.499)]))
    top.write_text(platen_text([(0.5, 2.0, ys[-1] + half + 0.499)]))
    params = RunParameters(algori=1, kn=1.0, kratio=1.0, frict=0.5, sep=0.4,
                           pcrit=(0.3, 0.3, 0.0), rho=1.0, iupdtm=200, nplatn=2)  # fmt: skip
    rate = (1.0e-5, -2.0e-5, 0, 0, 0, 0)
    sc = Scene(name="ellipses", params=params, assembly=assembly,
               segments=[Segment(icontr="000000", defrat=rate, igoal=70, finalv=300.0, ipts=300)],
               plugins={"shape": "ellipse", "contact": "linear", "control": "servo",
                        "writers": []},
               plugin_params={KEY: {"files": [str(bottom), str(top)]}})  # fmt: skip
    run = Run(sc)
    assert run.n == 5
    assert np.allclose(run.bound_r[3:], 0.5) and np.allclose(run.radius[3:], 0.5)
    start = run.pos[3:].copy()
    run.run()
    assert np.allclose(run.pos[3:], start @ run.F.T, rtol=0, atol=1e-12)
    columns = run.boundary.output_columns(run)
    assert columns["platen1_stress"] < 0.0 and columns["platen2_stress"] < 0.0
    assert run.last_record["energy_residual"] < 1e-5


def test_a_scene_of_ovals_is_refused(tmp_path):
    from oval_core.run import Run

    sc = column(tmp_path, [Segment(igoal=70, finalv=10.0)])
    a = sc.assembly
    sc.assembly = Assembly(kshape=2, dim=2, xcell=a.xcell, shape_params=np.tile([0.5, 0.8], (3, 1)),
                           positions=a.positions, orientations=np.zeros((3, 1)), beta=30.0,
                           source="Dovals")  # fmt: skip
    sc.plugins["shape"] = "oval"
    with pytest.raises(InputError, match="circles .2D. or spheres .3D.") as info:
        Run(sc)
    assert info.value.field == "kshape"


def test_a_particle_outside_the_platens_is_refused(tmp_path):
    from oval_core.run import Run

    sc = column(tmp_path, [Segment(igoal=70, finalv=10.0)])
    sc.assembly.positions[1, 1] = 9.0
    with pytest.raises(InputError, match="particle 2 has x2 = 9, outside the platens"):
        Run(sc)


def test_missing_names_say_how_to_give_them(tmp_path, monkeypatch):
    from oval_core.run import Run

    sc = column(tmp_path, [Segment(igoal=70, finalv=10.0)])
    sc.plugin_params = {}
    sc.runfile = "RunPlaten"
    monkeypatch.setattr(sys, "stdin", open(Path(__file__)))  # not a terminal
    with pytest.raises(InputError) as info:
        Run(sc)
    message = str(info.value)
    assert message.startswith("RunPlaten, field 'nplatn': nplatn = 2 asks for 2 platen")
    assert "--platen FILE" in message and "files = [...]" in message


def test_a_wrong_number_of_names_is_refused(tmp_path):
    from oval_core.run import Run

    sc = column(tmp_path, [Segment(igoal=70, finalv=10.0)])
    sc.plugin_params[KEY]["files"] = sc.plugin_params[KEY]["files"][:1]
    with pytest.raises(InputError, match="nplatn = 2 asks for 2 platen files, but 1 is given"):
        Run(sc)


def test_at_a_terminal_oval_asks_for_the_names(tmp_path, monkeypatch):
    from oval_core.run import Run

    sc = column(tmp_path, [Segment(igoal=70, finalv=10.0)])
    files = sc.plugin_params.pop(KEY)["files"]
    asked = []

    class Terminal:
        def isatty(self):
            return True

    monkeypatch.setattr(sys, "stdin", Terminal())

    def answer(prompt):
        asked.append(prompt)
        return files[len(asked) - 1]

    monkeypatch.setattr("builtins.input", answer)
    run = Run(sc)
    assert asked == ["Name of a platen file: "] * 2 and run.n == 5


def test_oval_run_takes_the_platen_files_from_the_command_line(tmp_path, monkeypatch):
    from oval_core.cli import main
    from oval_core.formats.dfile import write_dfile
    from oval_core.formats.runfile import write_runfile

    sc = column(tmp_path, [Segment(icontr="000000", defrat=(0, -1e-5, 0, 0, 0, 0), igoal=70,
                                   finalv=50.0, ipts=25)])  # fmt: skip
    write_runfile(tmp_path / "RunColumn", sc.params, sc.segments)
    write_dfile(tmp_path / "Dcolumn", sc.assembly)
    bottom, top = sc.plugin_params[KEY]["files"]
    monkeypatch.chdir(tmp_path)
    runner = CliRunner()
    result = runner.invoke(main, ["run", "RunColumn", "Dcolumn", "--out", "out"])
    assert result.exit_code == 2
    assert "--platen FILE" in result.output and len(result.output.strip().splitlines()) == 1
    result = runner.invoke(
        main,
        [
            "run",
            "RunColumn",
            "Dcolumn",
            "--out",
            "out",
            "--platen",
            Path(bottom).name,
            "--platen",
            Path(top).name,
        ],
    )
    assert result.exit_code == 0, result.output
    header = next(line for line in (tmp_path / "out" / "ARunColumn.txt").read_text().splitlines()
                  if line.startswith("timer"))  # fmt: skip
    assert "platen1_stress" in header and "platen2_pos" in header


def test_a_periodic_scene_does_not_import_the_plugin():
    code = (
        "import sys, numpy as np\n"
        "from oval_core.api import Assembly, RunParameters\n"
        "from oval_core.scene import Scene, Segment\n"
        "from oval_core.run import Run\n"
        "pos = np.array([[1.0, 1.0, 0.0], [2.0, 1.2, 0.0]])\n"
        "a = Assembly(kshape=1, dim=2, xcell=np.diag([4.0, 4.0, 1.0]),\n"
        "             shape_params=np.full((2, 1), 0.5), positions=pos,\n"
        "             orientations=np.zeros((2, 0)))\n"
        "p = RunParameters(algori=1, kn=1.0, kratio=1.0, frict=0.5, sep=0.4, rho=1.0)\n"
        "s = Scene(name='p', params=p, segments=[Segment(igoal=70, finalv=5.0)], assembly=a,\n"
        "          plugins={'shape': 'circle', 'writers': []})\n"
        "Run(s).run()\n"
        "print(sorted(m for m in sys.modules if 'external_particles' in m))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout  # fmt: skip
    assert out.strip().splitlines()[-1] == "[]"


def test_g_files_and_part_posn_mark_the_platen_particles(tmp_path, monkeypatch):
    from oval_core.cli import main
    from oval_core.plotting.data import load_state
    from oval_core.run import Run
    from oval_plugins.plot_types.part_posn import BOUNDARY_FILL

    sc = column(tmp_path, [Segment(icontr="000000", defrat=(0, -1e-5, 0, 0, 0, 0), igoal=70,
                                   finalv=20.0, ipts=10, iplot=1)])  # fmt: skip
    sc.plugins["writers"] = ["gfile"]
    Run(sc, out_dir=tmp_path).run()
    gfile = next(tmp_path.glob("G*column*"))
    state = load_state(gfile)
    assert state.boundary.tolist() == [False, False, False, True, True]
    assert state.closed == (1,)
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(main, ["plot", "--type", "part_posn", str(gfile), "-o", "pp"])
    assert result.exit_code == 0, result.output
    svg = (tmp_path / "pp_part_posn.svg").read_text()
    assert svg.count(BOUNDARY_FILL) == 2
    # periodic images along x1 only, none across the platens' direction x2
    shifts = re.findall(r'translate\(([-0-9.e]+),([-0-9.e]+)\)"[^>]*class="image"', svg)
    shifts += re.findall(r'class="image"[^>]*translate\(([-0-9.e]+),([-0-9.e]+)\)', svg)
    assert shifts and all(float(dy) == 0.0 for _, dy in shifts)


def test_the_f_files_and_g_files_mark_each_platen_particle_with_its_file(tmp_path):
    from oval_core.plotting.data import load_state
    from oval_core.run import Run
    from oval_plugins.writer_ffiles import read_fb

    sc = column(tmp_path, [Segment(icontr="000000", defrat=(0, -1e-5, 0, 0, 0, 0), igoal=70,
                                   finalv=20.0, ipts=10, imicro=1, iplot=1)])  # fmt: skip
    sc.plugins["writers"] = ["ffiles", "gfile"]
    Run(sc, out_dir=tmp_path).run()
    fb = read_fb(tmp_path / "Fb001column")
    # bset: 0 inside, k for the k-th platen file (bottom, then top)
    assert fb["bset"].tolist() == [0, 0, 0, 1, 2]
    assert fb["x"].shape == (5, 2)
    state = load_state(next(tmp_path.glob("G*column*")))
    assert np.asarray(state.raw["boundary"]["set"]).tolist() == [0, 0, 0, 1, 2]


REPO = Path(__file__).resolve().parents[3]


def test_the_sample_toml_scene_finds_its_platen_files_beside_it():
    from oval_core.cli import load_scene
    from oval_core.run import Run

    sc = load_scene(str(REPO / "samples" / "scenes" / "PlatenBiaxial.toml"), None)
    run = Run(sc)
    assert run.n == 1050 and run.periodic.tolist() == [1, 0, 1]
    assert [len(s.radius) for s in run.platen_sets] == [25, 25]
    # each platen particle was fitted to touch the sample without overlap
    width = run.H0[0, 0]
    inner, outer = run.pos[:1000], run.pos[1000:]
    d = outer[:, None, :2] - inner[None, :, :2]
    d[..., 0] -= width * np.round(d[..., 0] / width)
    gap = np.linalg.norm(d, axis=2) - run.radius[1000:, None] - run.radius[None, :1000]
    assert np.all(np.abs(gap.min(axis=1)) < 1e-9)


@pytest.mark.slow
def test_the_sample_biaxial_compression_between_platens(tmp_path):
    """samples/runfiles/PlatenBiaxial as docs/boundaries.md reports it."""
    from oval_core.formats.legacy import scene_from_legacy
    from oval_core.run import Run

    sc = scene_from_legacy(REPO / "samples" / "runfiles" / "PlatenBiaxial",
                           REPO / "samples" / "startfiles" / "Dcircles_1000")  # fmt: skip
    platens = REPO / "samples" / "platens"
    sc.plugin_params[KEY] = {"files": [str(platens / "Pcircles_1000_bottom"),
                                       str(platens / "Pcircles_1000_top")]}  # fmt: skip
    records = []
    run = Run(sc, out_dir=tmp_path)
    run.registry.manager.register(Recorder(records))
    run.run()
    loading = [r for r in records if r["timer"] >= 2000.0]
    p0 = -(loading[0]["stress"][0, 0] + loading[0]["stress"][1, 1]) / 2
    q = [(r["stress"][0, 0] - r["stress"][1, 1]) / 2 / p0 for r in loading]
    assert max(q) == pytest.approx(1.026, abs=0.01)
    assert q[-1] == pytest.approx(0.74, abs=0.01)
    assert records[-1]["energy_residual"] < 1e-3


class Recorder:
    def __init__(self, records):
        self.records = records

    @hookimpl
    def oval_output(self, run, record):
        self.records.append({"timer": record["timer"], "stress": record["stress"].copy(),
                             "energy_residual": record["energy_residual"]})  # fmt: skip


# ------------------------------------------------------------------ restarts
def restart_scene(scene, path, segments):
    """``scene`` continued from the C-file ``path`` (istart = 3) on ``segments``."""
    from oval_core.formats.restart import read_cfile

    restart = read_cfile(path)
    return Scene(name=scene.name + "Rest", params=scene.params, segments=segments,
                 assembly=restart["assembly"], plugins=dict(scene.plugins),
                 restart=restart)  # fmt: skip


def whole_state(run) -> dict:
    from oval_core.formats.restart import STATE_ARRAYS

    return {name: getattr(run, name).copy() for name in STATE_ARRAYS + ("bparams", "H0")}


def two_segments():
    return [Segment(icontr="000000", defrat=(1e-5, -2e-5, 0, 0, 0, 0), igoal=70, finalv=120.0,
                    ipts=40, idump=1),
            Segment(icontr="000000", defrat=(-1e-5, -1e-5, 0, 0, 0, 0), igoal=70,
                    finalv=120.0, ipts=40)]  # fmt: skip


@pytest.mark.parametrize("ixfix", [(1, 1, 0), (1, 0, 0)])
def test_a_c_file_restarts_a_platen_run_bit_for_bit(tmp_path, ixfix):
    """N steps, C-file, restart (the platen files not read again), N more
    steps == 2N steps in one run, every state array to the bit."""
    from oval_core.run import Run

    sc = column(tmp_path, two_segments(), ixfix=ixfix)
    whole = Run(sc, out_dir=tmp_path / "whole")
    whole.run()
    dumped = tmp_path / "whole" / "C001-column"
    for name in ("Pbottom", "Ptop"):
        (tmp_path / name).unlink()  # the C-file holds the sets
    rest = Run(restart_scene(sc, dumped, two_segments()[1:]), out_dir=tmp_path / "rest")
    assert [s.ixfix.tolist() for s in rest.platen_sets] == [list(ixfix)] * 2
    assert rest.periodic.tolist() == [1, 0, 1] and rest.platen_start == 3
    rest.run()
    a, b = whole_state(whole), whole_state(rest)
    for name in a:
        assert np.array_equal(a[name], b[name]), name
    assert rest.last_record["extra"] == whole.last_record["extra"]


def test_a_restart_keeps_the_c_file_s_platen_sets(tmp_path):
    from oval_core.run import Run

    sc = column(tmp_path, two_segments())
    Run(sc, out_dir=tmp_path / "whole").run()
    dumped = tmp_path / "whole" / "C001-column"
    sc.params.nplatn = 3
    with pytest.raises(InputError, match="had 2 platen set.*give nplatn = 2"):
        Run(restart_scene(sc, dumped, two_segments()[1:]))
    # a periodic run (nplatn = 0) cannot continue it: its particles would lose their platens
    sc.params.nplatn = 0
    with pytest.raises(InputError, match="boundary.external_particles") as info:
        Run(restart_scene(sc, dumped, two_segments()[1:]))
    assert info.value.file == str(dumped)


def test_a_c_file_without_platens_does_not_start_a_platen_run(tmp_path):
    from oval_core.formats.restart import write_cfile
    from oval_core.run import Run

    sc = column(tmp_path, two_segments())
    sc.params.nplatn, sc.plugin_params = 0, {}
    periodic = Run(sc, out_dir=tmp_path)
    path = write_cfile(tmp_path / "Cperiodic", periodic)
    sc.params.nplatn = 2
    with pytest.raises(InputError, match="holds none") as info:
        Run(restart_scene(sc, path, two_segments()[1:]))
    assert (info.value.file, info.value.field) == (str(path), "nplatn")


def _legacy_column(tmp_path, segments):
    from oval_core.formats.dfile import write_dfile
    from oval_core.formats.runfile import write_runfile

    sc = column(tmp_path, segments)
    write_runfile(tmp_path / "RunColumn", sc.params, sc.segments)
    write_dfile(tmp_path / "Dcolumn", sc.assembly)
    return ["run", "RunColumn", "Dcolumn", "--platen", "Pbottom", "--platen", "Ptop"]


class Stop:
    """Stops the run at output record ``at`` as Ctrl-C and SIGTERM do (a
    flag the loop sees after its batch: it writes C<name>.emergency)."""

    def __init__(self, at):
        self.at = at

    @hookimpl(trylast=True)  # after the writers have written the record
    def oval_output(self, run, record):
        if record["iout"] == self.at:
            run._interrupted = "SIGINT"


def test_a_platen_run_stopped_mid_segment_resumes_bit_for_bit(tmp_path, monkeypatch):
    """Stopped (as by Ctrl-C) inside the first segment: ``--resume`` ends in
    the state of the run that never stopped, with the same A- and B-files,
    and without the platen files (the restart file holds the sets)."""
    from oval_core.cli import apply_platens, load_scene, resume_scene
    from oval_core.run import Run

    monkeypatch.chdir(tmp_path)
    _legacy_column(tmp_path, two_segments())

    def scene():
        sc = load_scene("RunColumn", "Dcolumn")
        apply_platens(sc, ["Pbottom", "Ptop"])
        sc.plugins["writers"] = ["afile", "bfile"]
        return sc

    whole = Run(scene(), out_dir=tmp_path / "whole")
    whole.run()
    first = Run(scene(), out_dir=tmp_path / "stopped")
    first.registry.manager.register(Stop(at=10))
    assert first.run()["stopped"].startswith("interrupted")
    assert first.istep == 1 and (tmp_path / "stopped" / "CRunColumn.emergency").exists()
    for name in ("Pbottom", "Ptop"):
        (tmp_path / name).unlink()
    resumed, folder = resume_scene("stopped")
    again = Run(resumed, out_dir=folder)
    assert again.istep == 1 and again.step_count == first.step_count
    assert again.run()["stopped"] is None
    a, b = whole_state(whole), whole_state(again)
    for name in a:
        assert np.array_equal(a[name], b[name]), name
    for entry in ("ARunColumn.txt", "BRunColumn"):
        assert (tmp_path / "stopped" / entry).read_text() == (
            tmp_path / "whole" / entry).read_text(), entry  # fmt: skip


def test_ctrl_c_leaves_a_c_file_that_restarts_a_platen_run(tmp_path):
    from oval_core.run import Run

    long = [Segment(icontr="000000", igoal=70, finalv=1e8, ipts=100000)]
    args = _legacy_column(tmp_path, long)
    process = subprocess.Popen([sys.executable, "-m", "oval_core.cli", *args, "--out", "out"],
                               cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True)  # fmt: skip
    bfile = tmp_path / "out" / "BRunColumn"
    deadline = time.time() + 120
    while time.time() < deadline and process.poll() is None:
        if bfile.exists() and len(bfile.read_text().splitlines()) > 10:
            break
        time.sleep(0.2)
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=60)
    assert process.returncode == 130, out + err
    restart = tmp_path / "out" / "CRunColumn.emergency"
    sc = column(tmp_path, two_segments())
    run = Run(restart_scene(sc, restart, two_segments()[1:]), out_dir=tmp_path / "again")
    assert run.step_count > 0 and run.platen_start == 3
    run.run()
    assert np.all(run.vel[3:, :2] == 0.0)
    assert run.last_record["energy_residual"] < 1e-5


@pytest.mark.parametrize("ixfix, ithfix", [((1, 1, 0), (0, 0, 1)), ((1, 0, 0), (0, 0, 0))])
def test_random_start_velocities_leave_the_held_components_at_rest(tmp_path, monkeypatch,
                                                                   ixfix, ithfix):  # fmt: skip
    """rmsvel > 0: the components the platens hold start at zero, the free
    ones get their random share, and the energy balance sees the energy the
    run starts with. Had they started moving, the kernel would zero them at
    the first step, energy the balance never saw: 21 % and 6.5 % of it here
    (the disks touch without overlap, so E0 is the whole energy; a periodic
    column of four disks gives 5.7 %, the core's error of free collisions)."""
    from oval_core.run import Run

    def residual():
        sc = column(tmp_path, [Segment(icontr="000000", igoal=70, finalv=300.0, ipts=30)],
                    gap=1.0, pcrit=(0.0, 0.0, 0.0), ixfix=ixfix, ithfix=ithfix)  # fmt: skip
        sc.params.rmsvel = 1e-5
        run = Run(sc)
        rms = np.sqrt(np.mean(np.sum(run.vel**2, axis=1)))
        assert rms == pytest.approx(1e-5, rel=1e-12)
        start = run.vel.copy(), run.omega.copy()
        run.run()
        return run.last_record["energy_residual"], start

    closed, (vel, omega) = residual()
    held = np.array(ixfix[:2], dtype=bool)
    assert np.all(vel[3:, :2][:, held] == 0.0) and np.all(vel[3:, :2][:, ~held] != 0.0)
    assert np.all((omega[3:, 2] == 0.0) == bool(ithfix[2]))
    assert closed < 0.01
    nothing_held = (np.zeros((5, 3), dtype=bool), np.zeros((5, 3), dtype=bool))
    monkeypatch.setattr(type(plugin), "held_components", lambda self, run: nothing_held)
    assert residual()[0] > 0.05


@pytest.mark.parametrize("extra, words", [((2.0, 0.5), "same centre"),
                                          ((2.3, 0.45), "overlap by more")])  # fmt: skip
def test_the_core_s_checks_name_the_platen_file_of_a_platen_particle(tmp_path, extra, words):
    """A platen particle on a disk's centre, or too deep in it: the error
    names the platen file and the particle's line there, and the disk's."""
    from oval_core.run import Run

    sc = column(tmp_path, [Segment(igoal=70, finalv=10.0)])
    bottom = Path(sc.plugin_params[KEY]["files"][0])
    text = bottom.read_text().splitlines()
    text[3] = "2"
    bottom.write_text("\n".join(text + [f"0.5 {extra[0]} {extra[1]}"]) + "\n")
    sc.assembly.lines = np.array([7, 8, 9])
    sc.assembly.source = "Dcolumn"
    with pytest.raises(InputError, match=words) as info:
        Run(sc)
    error = info.value
    assert (error.file, error.line) == (str(bottom), 6)
    assert re.search(r"particles? 5 ", str(error)) and "1 (line 7 of Dcolumn)" in str(error)


# ------------------------------------------------------------------ oval convert
def test_oval_convert_carries_the_platen_files_both_ways(tmp_path, monkeypatch):
    """RunFile + D-file + --platen → a TOML scene naming the files relative to
    itself; the scene → a RunFile (nplatn = the count) and the oval run
    command with its --platen options; all three runs write the same B-file."""
    import shlex

    from oval_core.cli import main

    monkeypatch.chdir(tmp_path)
    _legacy_column(tmp_path, [Segment(icontr="000000", defrat=(0, -1e-5, 0, 0, 0, 0), igoal=70,
                                      finalv=50.0, ipts=10)])  # fmt: skip
    (tmp_path / "scenes").mkdir()
    runner = CliRunner()
    result = runner.invoke(main, ["convert", "RunColumn", "Dcolumn", "-o", "scenes/column.toml",
                                  "--platen", "Pbottom", "--platen", "Ptop"])  # fmt: skip
    assert result.exit_code == 0, result.output
    text = (tmp_path / "scenes" / "column.toml").read_text()
    assert f'[plugin_params."{KEY}"]\nfiles = ["../Pbottom", "../Ptop"]' in text
    result = runner.invoke(main, ["run", "scenes/column.toml", "--out", "toml"])
    assert result.exit_code == 0, result.output
    # and back, from another folder: the command's paths are relative to it
    (tmp_path / "back").mkdir()
    monkeypatch.chdir(tmp_path / "back")
    result = runner.invoke(main, ["convert", "../scenes/column.toml", "-o", "RunBack"])
    assert result.exit_code == 0, result.output
    from oval_core.formats.runfile import read_runfile

    assert read_runfile(tmp_path / "back" / "RunBack")[0].nplatn == 2
    command = shlex.split(result.output.splitlines()[-1])
    assert command == ["oval", "run", "RunBack", "../Dcolumn", "--platen", "../Pbottom",
                       "--platen", "../Ptop"]  # fmt: skip
    result = runner.invoke(main, [*command[1:], "--out", "legacy"])
    assert result.exit_code == 0, result.output
    written = (("toml", "BRunColumn"), ("back/legacy", "BRunBack"))
    records = [(tmp_path / folder / name).read_text().splitlines()[1:]
               for folder, name in written]  # fmt: skip
    monkeypatch.chdir(tmp_path)
    result = runner.invoke(main, ["run", "RunColumn", "Dcolumn", "--platen", "Pbottom",
                                  "--platen", "Ptop", "--out", "direct"])  # fmt: skip
    assert result.exit_code == 0, result.output
    direct = (tmp_path / "direct" / "BRunColumn").read_text().splitlines()[1:]
    assert records[0] == records[1] == direct and len(direct) > 3


def test_oval_convert_checks_the_platen_files(tmp_path, monkeypatch):
    from oval_core.cli import main

    monkeypatch.chdir(tmp_path)
    _legacy_column(tmp_path, [Segment(igoal=70, finalv=10.0)])
    runner = CliRunner()
    result = runner.invoke(main, ["convert", "RunColumn", "Dcolumn", "-o", "c.toml",
                                  "--platen", "Pbottom"])  # fmt: skip
    assert result.exit_code == 2 and "nplatn = 2 asks for 2 platen file(s)" in result.output
    result = runner.invoke(main, ["convert", "RunColumn", "Dcolumn", "-o", "c.toml",
                                  "--platen", "Pbottom", "--platen", "Pnone"])  # fmt: skip
    assert result.exit_code == 2 and "Pnone" in result.output and "not found" in result.output
    # none given: the scene is written without them, and the user is told
    result = runner.invoke(main, ["convert", "RunColumn", "Dcolumn", "-o", "c.toml"])
    assert result.exit_code == 0 and "no --platen FILE was given" in result.output
    assert KEY not in (tmp_path / "c.toml").read_text()


def test_a_toml_platen_scene_resumes_bit_for_bit(tmp_path, monkeypatch):
    from oval_core.cli import load_scene, main, resume_scene
    from oval_core.run import Run

    monkeypatch.chdir(tmp_path)
    _legacy_column(tmp_path, two_segments())
    result = CliRunner().invoke(main, ["convert", "RunColumn", "Dcolumn", "-o", "column.toml",
                                       "--platen", "Pbottom", "--platen", "Ptop"])  # fmt: skip
    assert result.exit_code == 0, result.output
    whole = Run(load_scene("column.toml", None), out_dir=tmp_path / "whole")
    whole.run()
    first = Run(load_scene("column.toml", None), out_dir=tmp_path / "stopped")
    first.registry.manager.register(Stop(at=16))
    assert first.run()["stopped"].startswith("interrupted") and first.istep == 2
    again = Run(*resume_scene("stopped"))
    assert again.run()["stopped"] is None
    a, b = whole_state(whole), whole_state(again)
    for name in a:
        assert np.array_equal(a[name], b[name]), name
