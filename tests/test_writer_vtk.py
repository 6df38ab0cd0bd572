"""writer.vtk on a real run: every .vtu holds the state the run had at that output
(particles, contacts, periodic images, the cell), and the .pvd lists them in time."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from oval_core.api import PluginError, Run, contact_table, hookimpl
from oval_core.testing.writers import tiny_scene

meshio = pytest.importorskip("meshio", reason="writer.vtk needs the extra oval[vtk]")

from oval_plugins.writer_vtk import (  # noqa: E402
    KIND_CELL,
    KIND_CONTACT,
    KIND_OUTLINE,
    KIND_PARTICLE,
    outline_points,
    read_pvd,
    read_vtk,
)
from oval_plugins.writer_vtk.vtk import body_axes  # noqa: E402


class Capture:
    """The run's own state at every output, to compare the files with."""

    def __init__(self) -> None:
        self.states = []

    @hookimpl
    def oval_output(self, run, record):
        self.states.append({
            "timer": float(record["timer"]), "iout": int(record["iout"]),
            "pos": run.pos.copy(), "vel": run.vel.copy(), "omega": run.omega.copy(),
            "orient": run.orient.copy(), "radius": run.radius.copy(),
            "table": contact_table(run), "H": run.cell_matrix().copy(),
        })  # fmt: skip


def run_scene(tmp_path, **vtk_params):
    scene = tiny_scene(name="Vt", segments=2, steps=20, writers=["vtk"])
    if vtk_params:
        scene.plugin_params["writer.vtk"] = vtk_params
    run = Run(scene, out_dir=tmp_path)
    capture = Capture()
    run.registry.manager.register(capture, name="test.capture")
    run.run()
    return run, capture.states


def test_every_output_is_a_vtu_listed_in_the_pvd_with_its_time(tmp_path):
    run, states = run_scene(tmp_path)
    series = read_pvd(tmp_path / "Vt.pvd")
    assert len(series["files"]) == len(states) > 3
    assert np.array_equal(series["timer"], [s["timer"] for s in states])
    assert [f.name for f in series["files"]] == [f"Vt_{s['iout']:06d}.vtu" for s in states]
    assert all(f.is_file() for f in series["files"])


def test_a_vtu_holds_the_particles_contacts_images_and_cell_of_its_output(tmp_path):
    run, states = run_scene(tmp_path)
    series = read_pvd(tmp_path / "Vt.pvd")
    for state, path in zip(states, series["files"], strict=True):
        data = read_vtk(path)
        n, table = run.n, state["table"]
        m = len(table["i"])
        kind = data["cell_kind"]
        assert (kind == KIND_PARTICLE).sum() == n and (kind == KIND_CONTACT).sum() == m > 0
        assert (kind == KIND_CELL).sum() == 1
        assert len(data["cells"]["vertex"]) == n and len(data["cells"]["line"]) == m
        points = data["points"]
        assert np.allclose(points[:n, :2], state["pos"][:, :2], rtol=0, atol=1e-12)
        assert np.allclose(data["radius"][:n], state["radius"])
        assert np.all(data["radius"][n:] == 0.0)  # images and corners draw no glyph
        assert np.allclose(data["velocity"][:n], state["vel"])
        assert np.allclose(data["spin"][:n], state["omega"])
        assert np.allclose(data["orientation"][:n], state["orient"][:, 0])
        coordination = np.bincount(table["i"], minlength=n) + np.bincount(table["j"], minlength=n)
        assert np.array_equal(data["coordination"][:n], coordination)
        assert coordination.sum() == 2 * m
        # each contact line runs from i to j's image: its length is the branch vector's
        lines = data["cells"]["line"]
        assert np.array_equal(lines[:, 0], table["i"])
        assert np.allclose(points[lines[:, 1]] - points[lines[:, 0]], table["branch"], atol=1e-12)
        across = np.any(table["shift"] != 0, axis=1)
        assert across.any() and not across.all()  # the tiny cell has both kinds
        assert np.all(lines[across, 1] >= n) and np.array_equal(lines[~across, 1],
                                                                table["j"][~across])  # fmt: skip
        assert np.array_equal(data["particle"][lines[across, 1]], table["j"][across])
        contact = kind == KIND_CONTACT
        assert np.allclose(data["cell_fn"][contact], table["fn"])
        assert np.allclose(data["cell_ft"][contact], table["ft"])
        assert np.array_equal(data["cell_sliding"][contact], table["sliding"].astype(float))
        assert np.all(data["cell_fn"][~contact] == 0.0)
        box = points[data["cells"]["quad"][0]]
        H = state["H"]
        assert np.allclose(box[2, :2], (H[:, 0] + H[:, 1])[:2])  # the far corner


def _polygons(data):
    """Each particle's outline polygon (k, 2), by particle index."""
    points = data["points"]
    out = {}
    for row in data["cells"]["polygon"]:
        (owner,) = set(data["particle"][row].tolist())
        out[owner] = points[row, :2]
    return out


def _area(poly):
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def test_a_2d_vtu_outlines_every_circle_on_its_surface(tmp_path):
    run, states = run_scene(tmp_path)
    series = read_pvd(tmp_path / "Vt.pvd")
    data = read_vtk(series["files"][-1])
    state = states[-1]
    assert (data["cell_kind"] == KIND_OUTLINE).sum() == run.n
    polygons = _polygons(data)
    assert sorted(polygons) == list(range(run.n))
    for p, poly in polygons.items():
        distance = np.hypot(*(poly - state["pos"][p, :2]).T)
        assert len(poly) == 48 and np.allclose(distance, state["radius"][p], rtol=1e-12)
        assert _area(poly) > 0  # counter-clockwise
    first = run.n + int(np.any(state["table"]["shift"] != 0, axis=1).sum()) + 4
    assert np.all(data["radius"][first:] == 0.0)  # outline points draw no glyph


def test_oval_outlines_are_the_four_arcs_at_each_pose(tmp_path):
    """OVAL's ovals: each polygon has the oval's area, its half-width and
    half-height along the body axes turned by θ, centred on the particle."""
    from conftest import fixed, reference_startfile, scene

    from oval_core.formats.dfile import read_dfile
    from oval_plugins.shape_oval import area_and_polar_moment

    assembly = read_dfile(reference_startfile("Dovals_1002_2d"))
    run = Run(scene(assembly, segments=[fixed(2)], writers=["vtk"]), out_dir=tmp_path)
    run.run()
    data = read_vtk(read_pvd(tmp_path / "test.pvd")["files"][-1])
    polygons = _polygons(data)
    assert len(polygons) == run.n == 1002
    a, ratio = assembly.shape_params[:, 0], assembly.shape_params[:, 1]
    area, _ = area_and_polar_moment(a, ratio, assembly.beta)
    for p, poly in polygons.items():
        # 12 points an arc: the inscribed polygon lacks well under 0.5 % of the area
        assert 0.995 * area[p] < _area(poly) < area[p]
        theta = float(run.orient[p, 0])
        c, s = np.cos(theta), np.sin(theta)
        d = poly - run.pos[p, :2]
        body = np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]])
        assert np.isclose(np.abs(body[:, 0]).max(), a[p], rtol=1e-12)  # the arcs' tips
        assert np.isclose(np.abs(body[:, 1]).max(), ratio[p] * a[p], rtol=1e-12)


def test_outline_points_of_each_kind():
    circle = outline_points(("circle", 2.0))
    assert np.allclose(np.hypot(*circle.T), 2.0)
    ellipse = outline_points(("ellipse", 2.0, 1.0))
    assert np.allclose((ellipse[:, 0] / 2.0) ** 2 + ellipse[:, 1] ** 2, 1.0)
    square = outline_points(("polygon", [(1, -1), (1, 1), (-1, 1), (-1, -1)]))
    assert np.array_equal(square, [[1, -1], [1, 1], [-1, 1], [-1, -1]])
    with pytest.raises(PluginError, match="unknown kind 'blob'"):
        outline_points(("blob", 1.0))


def test_outlines_false_leaves_the_block_out(tmp_path):
    run, _ = run_scene(tmp_path, outlines=False)
    data = read_vtk(read_pvd(tmp_path / "Vt.pvd")["files"][-1])
    assert "polygon" not in data["cells"] and not (data["cell_kind"] == KIND_OUTLINE).any()
    with pytest.raises(PluginError, match=r'writer.vtk"\] outlines: expected true or false'):
        run_scene(tmp_path / "bad", outlines="yes")


def test_every_k_th_record_only(tmp_path):
    run, states = run_scene(tmp_path, every=2)
    series = read_pvd(tmp_path / "Vt.pvd")
    assert [f.name for f in series["files"]] == [
        f"Vt_{s['iout']:06d}.vtu" for s in states if s["iout"] % 2 == 0
    ]
    assert len(list((tmp_path / "Vt_vtk").glob("*.vtu"))) == len(series["files"])


@pytest.mark.parametrize("every", [0, 1.5, "2"])
def test_a_bad_every_is_one_line_naming_the_setting(tmp_path, every):
    with pytest.raises(PluginError, match=r'writer.vtk"\] every: expected an integer >= 1'):
        run_scene(tmp_path, every=every)


def test_without_meshio_the_run_stops_before_it_starts_naming_the_extra(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "meshio", None)
    with pytest.raises(PluginError, match=r"pip install 'oval\[vtk\]'"):
        run_scene(tmp_path)
    assert not (tmp_path / "Vt.pvd").exists()


def test_a_3d_run_has_quaternions_three_axes_and_a_hexahedron_cell(tmp_path):
    from oval_core.api import Assembly

    side, rng = 3, np.random.default_rng(1)
    n = side**3
    grid = np.stack(np.meshgrid(*[np.arange(side)] * 3), axis=-1).reshape(n, 3)
    spheres = Assembly(kshape=4, dim=3, xcell=np.diag([float(side)] * 3),
                       shape_params=rng.uniform(0.51, 0.53, (n, 1)),
                       positions=grid + 0.5 + rng.uniform(-0.01, 0.01, (n, 3)),
                       orientations=np.zeros((n, 0)), source="<test>")  # fmt: skip
    scene = tiny_scene(name="Vt", segments=1, steps=10, writers=["vtk"])
    scene.assembly = spheres
    scene.plugins["shape"] = "sphere"
    scene.segments[0].defrat = (0.0, 0.0, -1e-4, 0.0, 0.0, 0.0)
    run = Run(scene, out_dir=tmp_path)
    capture = Capture()
    run.registry.manager.register(capture, name="test.capture")
    run.run()
    state = capture.states[-1]
    data = read_vtk(read_pvd(tmp_path / "Vt.pvd")["files"][-1])
    m = len(state["table"]["i"])
    assert len(data["cells"]["vertex"]) == n and len(data["cells"]["line"]) == m > 0
    assert np.allclose(data["orientation"][:n], state["orient"])  # w, x, y, z
    assert np.allclose(np.linalg.norm(data["axis3"][:n], axis=1), 1.0)
    corners = data["points"][data["cells"]["hexahedron"][0]]
    H = state["H"]
    assert np.allclose(corners[6], H.sum(axis=1)) and np.allclose(corners[4], H[:, 2])


def test_body_axes_follow_the_angle_in_2d_and_the_quaternion_in_3d():
    theta = np.array([[0.0], [np.pi / 2], [np.pi / 6]])
    first, second = body_axes(theta, 2)
    assert np.allclose(first[1], [0, 1, 0]) and np.allclose(second[1], [-1, 0, 0])
    assert np.allclose(first[2], [np.cos(np.pi / 6), np.sin(np.pi / 6), 0])
    # 90° about z, then 90° about x: quaternions (w, x, y, z)
    half = np.sqrt(0.5)
    q = np.array([[half, 0.0, 0.0, half], [half, half, 0.0, 0.0]])
    a1, a2, a3 = body_axes(q, 3)
    assert np.allclose(a1[0], [0, 1, 0]) and np.allclose(a2[0], [-1, 0, 0])
    assert np.allclose(a3[0], [0, 0, 1])
    assert np.allclose(a2[1], [0, 0, 1]) and np.allclose(a3[1], [0, -1, 0])


PVPYTHON_SCRIPT = """
import sys
from paraview.simple import *
reader = PVDReader(FileName=sys.argv[1])
times = reader.TimestepValues
reader.UpdatePipeline(times[-1])
info = reader.GetDataInformation()
print("COUNTS", len(times), info.GetNumberOfPoints(), info.GetNumberOfCells())
view = CreateView("RenderView")
glyph = Glyph(Input=reader, GlyphType="Sphere")
glyph.ScaleArray = ["POINTS", "radius"]
glyph.ScaleFactor = 2.0
glyph.GlyphMode = "All Points"
ColorBy(Show(glyph, view), ("POINTS", "coordination"))
view.ViewTime = times[-1]
ResetCamera(view)
SaveScreenshot(sys.argv[2], view, ImageResolution=[400, 400])
"""


def test_paraview_opens_the_series_and_draws_it(tmp_path):
    """Where ParaView is installed (Debian's paraview, with xvfb): pvpython reads the
    .pvd, finds every point and cell of the last output and renders the particles."""
    import shutil
    import subprocess

    if not (shutil.which("pvpython") and shutil.which("xvfb-run")):
        pytest.skip("pvpython or xvfb-run not installed (apt-get install paraview xvfb)")
    run, states = run_scene(tmp_path)
    script = tmp_path / "draw.py"
    script.write_text(PVPYTHON_SCRIPT)
    png = tmp_path / "particles.png"
    done = subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 1024x768x24", "pvpython",
                           str(script), str(tmp_path / "Vt.pvd"), str(png)],
                          capture_output=True, text=True, timeout=300)  # fmt: skip
    line = next((t for t in done.stdout.splitlines() if t.startswith("COUNTS")), None)
    assert line is not None, done.stdout[-2000:] + done.stderr[-2000:]
    table = states[-1]["table"]
    images = int(np.any(table["shift"] != 0, axis=1).sum())
    m = len(table["i"])
    outline_points_ = 48 * run.n  # the tiny scene's circles: 48 outline points each
    assert line.split()[1:] == [str(len(states)), str(run.n + images + 4 + outline_points_),
                                str(run.n + m + 1 + run.n)]  # fmt: skip
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5_000
