"""The particle graph of a walled run (issue 12, docs/micro.md): the rigid
walls close the strip (walls on two faces) or the box (every face), the wall
contacts are edges to wall vertices, and the faces are the void cells
between the walls. The periodic graph is held by tests/test_micro.py."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import REPO

from oval_core.analysis.graph import IN_GRAPH, particle_graph
from oval_core.cli import main
from oval_core.formats.legacy import scene_from_legacy
from oval_core.formats.runfile import read_runfile, write_runfile
from oval_core.plotting.data import load_state
from oval_core.run import Run
from oval_plugins.writer_ffiles.ffiles import read_fb, read_fc, read_fd, read_fw, write_ffiles

WALLBIAXIAL = REPO / "samples" / "runfiles" / "WallBiaxial"
DCIRCLES = REPO / "samples" / "startfiles" / "Dcircles_1000"


def _run(folder, box: bool):
    """WallBiaxial on OVAL's 1000 disks, short. Strip (iflexc 90): the platens
    come in (segment 1 as in the sample), then hold the stresses for 1000
    steps. Box (iflexc 99): every wall comes in at a strain rate for 2000 steps.
    The last segment writes a G-file."""
    params, segments = read_runfile(WALLBIAXIAL)
    if box:
        first = segments[0]
        first.icontr, first.defrat = "000000", (-2e-6, -2e-6, 0.0, 0.0, 0.0, 0.0)
        first.igoal, first.finalv, first.iflexc, first.ipts = 70, 2000.0, 99, 50
        last = read_runfile(WALLBIAXIAL)[1][0]
        last.icontr, last.defrat = "000000", (0.0,) * 6
        last.igoal, last.finalv, last.iflexc, last.ipts = 70, 1.0, 99, 1
        chosen = [first, last]
    else:
        segments[1].finalv, segments[1].ipts = 1000.0, 20
        last = read_runfile(WALLBIAXIAL)[1][1]
        last.finalv, last.ipts = 1.0, 1
        chosen = [segments[0], segments[1], last]
    last.iplot = 1
    write_runfile(folder / "Walled", params, chosen)
    run = Run(scene_from_legacy(folder / "Walled", DCIRCLES), out_dir=folder / "out")
    run.run()
    return run


@pytest.fixture(scope="module")
def strip(tmp_path_factory):
    return _run(tmp_path_factory.mktemp("strip"), box=False)


@pytest.fixture(scope="module")
def platen(tmp_path_factory):
    """samples/runfiles/PlatenBiaxial (external-particle platens), short: the
    isotropic segment, then 500 steps of the hold; a G-file at the end."""
    folder = tmp_path_factory.mktemp("platen")
    params, segments = read_runfile(REPO / "samples" / "runfiles" / "PlatenBiaxial")
    segments[1].finalv = 500.0
    last = read_runfile(REPO / "samples" / "runfiles" / "PlatenBiaxial")[1][1]
    last.finalv, last.ipts, last.iplot = 1.0, 1, 1
    write_runfile(folder / "Platen", params, [segments[0], segments[1], last])
    scene = scene_from_legacy(folder / "Platen", DCIRCLES)
    platens = REPO / "samples" / "platens"
    scene.plugin_params["boundary.external_particles"] = {
        "files": [str(platens / "Pcircles_1000_bottom"), str(platens / "Pcircles_1000_top")]
    }
    run = Run(scene, out_dir=folder / "out")
    run.run()
    return run


@pytest.fixture(scope="module")
def box(tmp_path_factory):
    return _run(tmp_path_factory.mktemp("box"), box=True)


def _independent_faces(g):
    """Faces counted afresh from the edges alone: a rotation by angle at every
    vertex (Python's sort), the face permutation's cycles; the cycles made of
    edges along a wall only, and those that go around the cell, are the
    outside. Returns the cycle lengths of the void cells."""
    around: dict[int, list[tuple[float, int]]] = {}
    for e in range(g.n_edges):
        b = g.branch[e]
        around.setdefault(int(g.v1[e]), []).append((float(np.arctan2(b[1], b[0])), 2 * e))
        around.setdefault(int(g.v2[e]), []).append((float(np.arctan2(-b[1], -b[0])), 2 * e + 1))
    clockwise = {}
    for out in around.values():
        out.sort()
        for k, (_, h) in enumerate(out):
            clockwise[h] = out[k - 1][1]
    walls = np.zeros(0, dtype=np.int64) if g.wall_rows is None else g.wall_rows
    wall_only = set((np.flatnonzero(walls < 0) + g.rows.size).tolist())
    seen, lengths = set(), []
    for h0 in range(2 * g.n_edges):
        if h0 in seen:
            continue
        cycle, h = [], h0
        while h not in seen:
            seen.add(h)
            cycle.append(h)
            h = clockwise[h ^ 1]
        net = sum(g.branch[h // 2, :2] * (1 if h % 2 == 0 else -1) for h in cycle)
        if not all(h // 2 in wall_only for h in cycle) and np.hypot(*net) < 1e-6:
            lengths.append(len(cycle))
    return np.array(lengths)


@pytest.mark.parametrize("which, euler", [("strip", 0), ("box", 1)])
def test_the_walls_close_the_graph(which, euler, request):
    """V − E + F is 0 between two walls (an annulus), 1 in a box (a disk); the
    void cells tile the region between the walls; every face is one closed
    cycle of half-edges, counter-clockwise; only the walls' outer sides are
    left without a face."""
    run = request.getfixturevalue(which)
    g = particle_graph(run)
    kept = g.wall_rows[g.wall_rows >= 0]
    assert kept.size >= 8 and g.n_faces > 400
    assert set(g.wall_index[kept].tolist()) == set(range(run.walls.plane.shape[0]))
    assert g.euler_characteristic() == euler
    areas = g.face_areas()
    assert np.all(areas > 0)
    assert np.isclose(areas.sum(), abs(np.linalg.det(run.cell_matrix()[:2, :2])), rtol=1e-12)
    face, nxt = g.face_of(), g.next_half_edge()
    walks = g.faces()
    covered = np.concatenate(walks)
    assert np.array_equal(np.sort(covered), np.flatnonzero(face >= 0))  # each once
    for f, walk in enumerate(walks):
        assert np.all(face[walk] == f)
        assert int(nxt[walk[-1]]) == walk[0]  # closed
        assert np.all(np.asarray(g.origin(walk[:1])) < run.n)  # starts at a particle
    outside = np.flatnonzero(face < 0) // 2
    assert np.all(outside >= g.rows.size) and np.all(g.wall_rows[outside - g.rows.size] < 0)
    assert outside.size == np.count_nonzero(g.wall_rows < 0)  # one side of each


def test_platens_bound_the_graph(platen, tmp_path):
    """External-particle platens: the platen particles are ordinary vertices
    (here each touches the sample once, so all are pendants); the framework
    wraps the cell along the platens only, and the two walks going around
    the cell (the face beyond the outermost rows, an annulus on the torus)
    are dropped: V − E + F = 0, every void cell a closed counter-clockwise
    cycle; the F-files carry the graph."""
    g = particle_graph(platen)
    assert g.n_faces > 400 and g.n_wall_vertices == 0
    assert g.euler_characteristic() == 0
    assert np.all(g.face_areas() > 0)
    assert np.array_equal(g.hv >= 0, g.excluded == IN_GRAPH)
    face, nxt = g.face_of(), g.next_half_edge()
    walks = g.faces()
    assert np.array_equal(np.sort(np.concatenate(walks)), np.flatnonzero(face >= 0))
    for f, walk in enumerate(walks):
        assert np.all(face[walk] == f) and int(nxt[walk[-1]]) == walk[0]
    outside = set(np.flatnonzero(face < 0).tolist())
    loops = 0
    while outside:  # the outside half-edges form two walks, each around the cell once
        h0 = h = outside.pop()
        net = g.vector(h)[:2].copy()
        while int(nxt[h]) != h0:
            h = int(nxt[h])
            outside.remove(h)
            net += g.vector(h)[:2]
        assert np.isclose(abs(net[0]), platen.cell_matrix()[0, 0]) and abs(net[1]) < 1e-9
        loops += 1
    assert loops == 2
    paths = write_ffiles(platen, 9, tmp_path)
    fb, fc, fd = read_fb(paths["Fb"]), read_fc(paths["Fc"]), read_fd(paths["Fd"])
    assert fd.size == g.n_faces and np.array_equal(fb["hv"] > 0, g.hv >= 0)
    for f, row in enumerate(fd, start=1):
        assert f in (fc["F1"][row - 1], fc["F2"][row - 1])


@pytest.mark.parametrize("which", ["strip", "box", "platen"])
def test_void_cells_match_an_independent_count(which, request):
    """The count and mean valence (sides per cell) of the void cells, against
    the cycles of a rotation system built afresh from the edges."""
    g = particle_graph(request.getfixturevalue(which))
    lengths = _independent_faces(g)
    valence = np.array([len(walk) for walk in g.faces()])
    assert lengths.size == g.n_faces
    assert valence.mean() == pytest.approx(lengths.mean(), rel=1e-15)
    assert np.array_equal(np.sort(valence), np.sort(lengths))
    assert 3.0 < valence.mean() < 6.0


def test_every_framework_particle_has_hv_and_the_walls_are_reached(strip):
    g = particle_graph(strip)
    in_graph = g.excluded == IN_GRAPH
    assert np.array_equal(g.hv >= 0, in_graph)
    assert np.all(g.hv_rows()[in_graph] > 0) and np.all(g.hv_rows()[~in_graph] == 0)
    walls = strip.boundary.wall_snapshot(strip)["contacts"]
    kept = g.wall_rows[g.wall_rows >= 0]
    assert set(walls["wall"][kept].tolist()) == {0, 1}  # both walls in the framework
    assert np.all(in_graph[walls["particle"][kept]])


def test_ffiles_of_a_walled_run_carry_the_graph(strip, tmp_path):
    """Fc: the contacts, then a row per wall contact (V2 = −k for Fw's k-th
    wall); Fb's hv and Fd point to Fc rows; each Fd face is on a side of its
    row; P1 is a row at the same particle."""
    paths = write_ffiles(strip, 9, tmp_path)
    fb, fc, fd, fw = (read_fb(paths["Fb"]), read_fc(paths["Fc"]), read_fd(paths["Fd"]),
                      read_fw(paths["Fw"]))  # fmt: skip
    g = particle_graph(strip)
    m = g.n_rows
    assert fc["V1"].size == m + fw["V1"].size
    assert np.all(fc["V2"][:m] > 0)
    names = ["x2lo", "x2hi"]
    assert np.array_equal(fc["V1"][m:], fw["V1"])
    assert np.array_equal(-fc["V2"][m:], [names.index(w) + 1 for w in fw["wall"]])
    assert np.allclose(fc["branch"][m:], fw["arm"], atol=1e-8)
    assert np.allclose(fc["fn"][m:], fw["fn"], rtol=1e-4)
    assert fd.size == g.n_faces
    for f, row in enumerate(fd, start=1):
        assert f in (fc["F1"][row - 1], fc["F2"][row - 1])
    hv = fb["hv"]
    assert np.array_equal(hv > 0, g.excluded == IN_GRAPH)
    particle = np.arange(1, strip.n + 1)
    at = hv > 0
    assert np.all((fc["V1"][hv[at] - 1] == particle[at]) | (fc["V2"][hv[at] - 1] == particle[at]))
    p1 = fc["P1"]
    used = np.flatnonzero(p1 > 0)
    assert np.all((fc["V1"][p1[used] - 1] == fc["V1"][used])
                  | (fc["V2"][p1[used] - 1] == fc["V1"][used]))  # fmt: skip
    assert np.all(fc["F2"][m:][fc["F1"][m:] > 0] >= 0)
    assert np.count_nonzero(fc["F1"][m:] > 0) == np.count_nonzero(g.wall_rows >= 0)


def test_the_graph_plot_of_a_walled_g_file_draws_the_cells(strip, tmp_path):
    """``oval plot --type graph`` draws every edge, those to and along the walls too."""
    gfile = sorted((strip.out_dir).glob("G*.h5"))[-1]
    result = CliRunner().invoke(main, ["plot", "--type", "graph", "-o", str(tmp_path / "w"),
                                       str(gfile)])  # fmt: skip
    assert result.exit_code == 0, result.output
    svg = ET.parse(tmp_path / "w_graph.svg").getroot()
    ns = "{http://www.w3.org/2000/svg}"
    edges = [g for g in svg.iter(f"{ns}g") if g.get("id") == "layer-edges"]
    drawn = len(list(edges[0].iter(f"{ns}path")))
    g = load_state(gfile).graph
    assert g.n_wall_vertices > 0 and g.n_edges > g.rows.size
    assert drawn >= g.n_edges
