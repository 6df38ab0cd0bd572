"""Rigid walls in the restart and output files (issue 12's outputs): a walled
run restarted from its C-file (istart = 3, ``oval run --resume``) continues
bit for bit; F-files mark the particles touching walls and list the wall
contacts (Fw); G-files and the HDF5 archive carry the walls, and
``oval plot`` draws them and their forces. Periodic runs' files are
unchanged (tests/test_legacy_layouts.py, tests/test_micro.py hold them)."""

from __future__ import annotations

import re

import numpy as np
import pytest
from conftest import REPO, disks, fixed, scene

from oval_core.api import hookimpl
from oval_core.cli import load_scene, resume_scene
from oval_core.errors import InputError
from oval_core.formats.legacy import scene_from_legacy
from oval_core.formats.runfile import read_runfile, write_runfile
from oval_core.run import Run

WALLBIAXIAL = REPO / "samples" / "runfiles" / "WallBiaxial"
DCIRCLES = REPO / "samples" / "startfiles" / "Dcircles_1000"
STATE = ("pos", "vel", "omega", "orient", "F", "Fdot", "stress", "target", "acc", "hist", "H0")
WALL_STATE = ("plane", "hist", "flag", "force", "work_stress")


def platens(tmp_path, name="Platens", *, idump=(1, 0), iend=0, iplot=0, imicro=0,
            writers=None):  # fmt: skip
    """WallBiaxial on OVAL's 1000 disks, short: the platens come in for 400
    steps (dumping a C-file at the end), then hold both stresses 400 more."""
    params, segments = read_runfile(WALLBIAXIAL)
    params.iend = iend
    first, second = segments[0], segments[1]
    first.igoal, first.finalv, first.ipts, first.idump = 70, 400.0, 40, idump[0]
    second.finalv, second.ipts, second.idump = 400.0, 40, idump[1]
    second.iplot, second.imicro = iplot, imicro
    write_runfile(tmp_path / name, params, [first, second])
    return tmp_path / name


def assert_same_state(a, b):
    for name in STATE:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    for name in WALL_STATE:
        assert np.array_equal(getattr(a.walls, name), getattr(b.walls, name)), f"walls.{name}"


class Stop:
    """Stops the run at output record ``at``, as SIGTERM does."""

    def __init__(self, at):
        self.at = at

    @hookimpl(trylast=True)
    def oval_output(self, run, record):
        if record["iout"] == self.at:
            run._interrupted = "SIGTERM"


# ------------------------------------------------------------------ restarts
def test_a_walled_run_restarted_from_its_c_file_continues_bit_for_bit(tmp_path):
    """istart = 3: the second segment run from the first's C-file ends in the
    state of the uninterrupted run, to the bit, walls' contact history and
    forces included (before, the C-file lost the wall contacts' tangential
    springs and the run drifted by 5e-4 in the positions)."""
    whole = Run(scene_from_legacy(platens(tmp_path), DCIRCLES), out_dir=tmp_path / "whole")
    whole.run()
    assert np.count_nonzero(whole.walls.flag) > 0
    assert np.any(whole.walls.hist[:, 0] != 0.0)  # tangential history to carry
    params, segments = read_runfile(tmp_path / "Platens")
    params.istart = 3
    write_runfile(tmp_path / "Rest", params, segments[1:])
    rest = Run(scene_from_legacy(tmp_path / "Rest", tmp_path / "whole" / "C001-Platens"),
               out_dir=tmp_path / "rest")  # fmt: skip
    rest.run()
    assert_same_state(whole, rest)


def test_a_walled_run_resumes_bit_for_bit(tmp_path):
    """``oval run --resume`` of a walled run stopped inside the held segment:
    the same end state and the same A- and B-files as the run never stopped."""
    runfile = platens(tmp_path, idump=(0, 0))
    whole = Run(load_scene(str(runfile), str(DCIRCLES)), out_dir=tmp_path / "whole")
    whole.run()
    out = tmp_path / "stopped"
    first = Run(load_scene(str(runfile), str(DCIRCLES)), out_dir=out)
    first.registry.manager.register(Stop(at=14))
    assert first.run()["stopped"].startswith("terminated (SIGTERM)")
    assert first.istep == 2
    again_scene, folder = resume_scene(str(out))
    again = Run(again_scene, out_dir=folder)
    assert again.run()["stopped"] is None
    assert_same_state(whole, again)
    for name in ("APlatens.txt", "BPlatens"):
        assert (out / name).read_text() == (tmp_path / "whole" / name).read_text(), name


def test_a_c_file_without_the_runs_walls_is_refused(tmp_path):
    """Walls are made when a run starts: a periodic run's C-file does not
    continue a walled path (the message says to start from an E-file)."""
    params, segments = read_runfile(REPO / "samples" / "runfiles" / "LoadComp")
    params.iend = 3
    segments[0].finalv = 4.0
    write_runfile(tmp_path / "Periodic", params, segments[:1])
    Run(scene_from_legacy(tmp_path / "Periodic", DCIRCLES), out_dir=tmp_path / "p").run()
    walled, wsegments = read_runfile(platens(tmp_path))
    walled.istart = 3
    write_runfile(tmp_path / "Walled", walled, wsegments)
    with pytest.raises(InputError, match="0 rigid wall.*this run has 2.*istart = 2"):
        Run(scene_from_legacy(tmp_path / "Walled", tmp_path / "p" / "CPeriodic"),
            out_dir=tmp_path / "w")  # fmt: skip


# ------------------------------------------------------------------ F-files
def tilted_column(tmp_path, writers=()):
    """Four disks side by side and two on top, on a frictional floor under
    tilted gravity: wall contacts that carry tangential force."""
    positions = [[0.6, 0.5], [1.7, 0.5], [2.8, 0.5], [3.9, 0.5], [1.15, 1.45], [2.25, 1.45]]
    sc = scene(disks([0.5] * 6, positions, [[5.0, 0.0], [0.0, 4.0]]),
               [fixed(2000, 1.0, ipts=1000, iflexc=90, imicro=1, iplot=1),
                fixed(20_000, 1.0, ipts=10_000, iflexc=90, imicro=1, iplot=1)],
               writers=list(writers), pcrit=(0.3, 0.3, 0.0), frictw=0.4)  # fmt: skip
    sc.plugins["body"] = "gravity"
    sc.plugin_params["body.gravity"] = {"g": [2.0e-4, -1.0e-3]}
    return Run(sc, out_dir=tmp_path)


@pytest.fixture(scope="module")
def column_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("column")
    run = tilted_column(folder, writers=("ffiles", "gfile", "hdf5"))
    run.run()
    return run, folder


def test_f_files_mark_the_wall_particles_and_list_the_wall_contacts(column_run):
    from oval_plugins.writer_ffiles import read_fb, read_fw
    from oval_plugins.writer_gfile import read_gfile

    _, folder = column_run
    fw = read_fw(folder / "Fw002test")
    fb = read_fb(folder / "Fb002test")
    same_moment = read_gfile(folder / "G002test.h5")  # written with the F-files
    # the four bottom disks touch the floor, nothing the ceiling
    assert sorted(fw["V1"].tolist()) == [1, 2, 3, 4]
    assert set(fw["wall"].tolist()) == {"x2lo"}
    assert fb["nwall"].tolist() == [1, 1, 1, 1, 0, 0]
    assert fb["x"] == pytest.approx(same_moment["particles"]["pos"][:, :2], rel=1e-8)
    # the floor's contacts carry the weight and the tilt: their forces, as
    # written (fn along -c_eta, ft on V1), sum to the floor's force on the particles
    force = -fw["fn"][:, None] * fw["c_eta"] + fw["ft"]
    assert force.sum(axis=0) == pytest.approx(same_moment["walls"]["force"][0, :2], rel=1e-5)
    assert np.all(fw["fn"] > 0) and np.all(np.abs(fw["ft"][:, 0]) > 0)
    assert fw["c_eta"] == pytest.approx(np.tile([0.0, -1.0], (4, 1)))
    assert np.all(fw["arm"][:, 1] < 0) and np.allclose(fw["arm"][:, 0], 0.0)


def test_fw_lines_follow_their_layout(column_run):
    from oval_plugins.writer_ffiles import FW_2D, field_columns, line_width

    _, folder = column_run
    lines = (folder / "Fw002test").read_text().splitlines()
    assert lines and all(len(line) == line_width(FW_2D) for line in lines)
    spans = {name: (start, end) for name, start, end in field_columns(FW_2D)}
    start, end = spans["wall"]
    assert all(line[start:end] == " x2lo" for line in lines)
    assert all(re.fullmatch(r" *\d+", line[: spans["V1"][1]]) for line in lines)


def test_a_periodic_run_writes_no_fw_file_and_oval_s_fb_lines(tmp_path):
    from oval_plugins.writer_ffiles import FB_2D, line_width

    sc = scene(disks([0.5, 0.5], [[1.0, 1.0], [1.95, 1.0]], [[3.0, 0.0], [0.0, 3.0]]),
               [fixed(10, 1.0, ipts=10, imicro=1)], writers=["ffiles"])  # fmt: skip
    Run(sc, out_dir=tmp_path).run()
    assert not list(tmp_path.glob("Fw*"))
    lines = (tmp_path / "Fb001test").read_text().splitlines()
    assert all(len(line) == line_width(FB_2D) for line in lines)


# ------------------------------------------------------------------ G-files, archive
def test_g_files_and_the_archive_carry_the_walls(column_run):
    from oval_plugins.writer_gfile import read_gfile
    from oval_plugins.writer_hdf5.archive import read_archive

    _, folder = column_run
    g = read_gfile(folder / "G002test.h5")
    walls = g["walls"]
    assert walls["attrs"]["names"] == "x2lo,x2hi"
    assert walls["plane"][0] == pytest.approx([0, 0, 0, 0, 1, 0])
    assert walls["plane"][1, 1] == pytest.approx(g["cell"]["H"][1, 1])
    assert walls["plane"][1, 4] == pytest.approx(-1.0)
    contacts = walls["contacts"]
    assert sorted(contacts["particle"].tolist()) == [0, 1, 2, 3]
    total = contacts["fn"][:, None] * walls["plane"][contacts["wall"], 3:] + contacts["ft"]
    assert total.sum(axis=0) == pytest.approx(walls["force"][0], rel=1e-5)
    archive = read_archive(folder / "test.h5")
    snaps = list(archive["snapshots"].values())
    assert snaps and all("walls" in snap for snap in snaps)


def test_a_periodic_g_file_has_no_walls(tmp_path):
    from oval_plugins.writer_gfile import read_gfile

    sc = scene(disks([0.5, 0.5], [[1.0, 1.0], [1.95, 1.0]], [[3.0, 0.0], [0.0, 3.0]]),
               [fixed(10, 1.0, ipts=10, iplot=1)], writers=["gfile"])  # fmt: skip
    Run(sc, out_dir=tmp_path).run()
    assert "walls" not in read_gfile(tmp_path / "G001test.h5")


def test_wall_forces_do_not_change_the_run(tmp_path):
    """Writing the walls' contacts evaluates the state on copies: a run with
    F- and G-files ends where a run without them does, to the bit."""
    a = tilted_column(tmp_path / "a", writers=("ffiles", "gfile"))
    a.run()
    b = tilted_column(tmp_path / "b")
    for segment in b.scene.segments:
        segment.imicro = segment.iplot = 0
    b.run()
    assert_same_state(a, b)


# ------------------------------------------------------------------ plots
def _svg(gfile, kind, tmp_path, *extra):
    from click.testing import CliRunner

    from oval_core.cli import main

    result = CliRunner().invoke(main, ["plot", "--type", kind, str(gfile), "-o",
                                       str(tmp_path / "p"), *extra])  # fmt: skip
    assert result.exit_code == 0, result.output
    return (tmp_path / f"p_{kind}.svg").read_text()


def _layer(svg, name):
    match = re.search(rf'<g [^>]*id="layer-{name}"[^>]*>(.*?)</g>', svg, re.S)
    return match.group(1) if match else None


def test_part_posn_draws_the_walls_and_fills_the_wall_particles(column_run, tmp_path):
    from oval_plugins.plot_types.part_posn import BOUNDARY_FILL

    _, folder = column_run
    svg = _svg(folder / "G002test.h5", "part_posn", tmp_path)
    walls = _layer(svg, "walls")
    assert walls is not None and walls.count("<path") == 2
    particles = _layer(svg, "particles")
    assert particles.count(f'fill="{BOUNDARY_FILL}"') == 4
    # no periodic images across the walls: only the x1 images of each layer
    assert "translate(0," not in svg.replace("translate(0,0)", "")


def test_contact_forc_draws_the_wall_contacts_at_the_scale_of_the_pairs(column_run, tmp_path):
    from oval_plugins.writer_gfile import read_gfile

    _, folder = column_run
    g = read_gfile(folder / "G002test.h5")
    pairs, walls = g["contacts"]["fn"].size, g["walls"]["contacts"]["fn"].size
    for inorm in ("0", "1", "2"):
        svg = _svg(folder / "G002test.h5", "contact_forc", tmp_path, "--inorm", inorm)
        assert _layer(svg, "forces").count("<path") == pairs + walls
        assert _layer(svg, "walls") is not None


def test_periodic_plots_draw_no_walls(tmp_path):
    sc = scene(disks([0.5, 0.5], [[1.0, 1.0], [1.95, 1.0]], [[3.0, 0.0], [0.0, 3.0]]),
               [fixed(10, 1.0, ipts=10, iplot=1)], writers=["gfile"])  # fmt: skip
    Run(sc, out_dir=tmp_path).run()
    gfile = tmp_path / "G001test.h5"
    for kind in ("part_posn", "contact_forc"):
        svg = _svg(gfile, kind, tmp_path)
        assert _layer(svg, "walls") is None


def test_a_closed_3d_box_lists_its_wall_contacts(tmp_path):
    """Spheres in a closed 3D box (iflexc = 99): one sphere in a corner
    touches three walls; Fw's 3D lines name each, Fb ends with nwall."""
    from conftest import spheres

    from oval_plugins.writer_ffiles import FW_3D, line_width, read_fb, read_fw

    sc = scene(spheres([0.5, 0.5], [[0.6, 0.6, 0.6], [1.5, 1.5, 1.5]], np.diag([3.0, 3.0, 3.0])),
               [fixed(3000, 1.0, ipts=3000, iflexc=99), fixed(1, 1.0, ipts=1, imicro=1)],
               writers=["ffiles"], pcrit=(0.3, 0.3, 0.0))  # fmt: skip
    # gravity into the corner at the origin: the first sphere settles there, the
    # second on it along the diagonal, clear of every wall
    sc.plugins["body"] = "gravity"
    sc.plugin_params["body.gravity"] = {"g": [-1.0e-3, -1.0e-3, -1.0e-3]}
    Run(sc, out_dir=tmp_path).run()
    lines = (tmp_path / "Fw002test").read_text().splitlines()
    assert len(lines) == 3 and all(len(line) == line_width(FW_3D) for line in lines)
    fw = read_fw(tmp_path / "Fw002test")
    assert fw["V1"].tolist() == [1, 1, 1]
    assert sorted(fw["wall"].tolist()) == ["x1lo", "x2lo", "x3lo"]
    assert np.abs(fw["c_eta"]).sum(axis=0) == pytest.approx([1.0, 1.0, 1.0])
    assert read_fb(tmp_path / "Fb002test")["nwall"].tolist() == [3, 0]
