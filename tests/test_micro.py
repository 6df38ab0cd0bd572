"""oval_core.analysis: contact table, fabric (manual §10.1) and the 2D particle graph
on the torus with its DCEL (§10.6.3, §20.2), on OVAL's 1002-circle sample and
on small graphs built by hand."""

from __future__ import annotations

import dataclasses
import math

import h5py
import numpy as np
import pytest
from conftest import disks, reference_startfile, scene

from oval_core import analysis
from oval_core.formats.dfile import read_dfile
from oval_core.hookspecs import hookimpl
from oval_core.run import Run
from oval_core.scene import Segment


class Capture:
    """Keeps the micro-state at every segment start."""

    def __init__(self) -> None:
        self.states = []

    @hookimpl
    def oval_segment_start(self, run, segment, index):
        table = analysis.contact_table(run)
        self.states.append({
            "index": index,
            "table": table,
            "graph": analysis.particle_graph(run),
            "fabric": analysis.fabric(table, run.n, run.dim),
            "cell": run.cell_matrix(),
            "volume": run.shape_data.volume.copy(),
            "n": run.n,
            "candidates": {
                "cflag": run.cflag[: run.n_candidates].copy(),
                "pairs": run.contact_pairs(),
                "nb_k": run.nb_k[: run.n_candidates].copy(),
                "pos": run.pos.copy(),
                "cfn": run.cfn[: run.n_candidates].copy(),
                "cft": run.cft[: run.n_candidates].copy(),
                "cnorm": run.cnorm[: run.n_candidates].copy(),
            },
            "extra": analysis.afile_extra(run),
        })  # fmt: skip


def short_run_segments():
    """5 steps with imicro=1, iplot=1; 20 steps of vertical compression with imicro=1;
    2 more steps, whose start sees the compressed state."""
    return [
        Segment(igoal=70, finalv=5.0, ipts=5, imicro=1, iplot=1),
        Segment(icontr="000000", defrat=(0.0, -1e-4, 0.0, 0.0, 0.0, 0.0), igoal=70,
                finalv=20.0, ipts=10, imicro=1),
        Segment(igoal=70, finalv=2.0, ipts=2),  # its start sees the compressed state
    ]  # fmt: skip


@pytest.fixture(scope="module")
def circles_1002(tmp_path_factory):
    assembly = read_dfile(reference_startfile("Dcircls_1002_2"))
    run = Run(scene(assembly, segments=short_run_segments(), dt=0.0, rho=0.0),
              out_dir=tmp_path_factory.mktemp("micro"))  # fmt: skip
    capture = Capture()
    run.registry.manager.register(capture, name="test.capture")
    run.run()
    assert [s["index"] for s in capture.states] == [1, 2, 3]
    return capture.states


# ----------------------------------------------------------------- the table
def test_contact_table_is_the_touching_candidates(circles_1002):
    for state in circles_1002:
        table, cand = state["table"], state["candidates"]
        touching = np.flatnonzero(cand["cflag"] != 0)
        np.testing.assert_array_equal(table["entry"], touching)
        i_all, j_all = cand["pairs"]
        np.testing.assert_array_equal(table["i"], i_all[touching])
        assert np.all(table["i"] < table["j"])
        H = state["cell"]
        branch = cand["pos"][table["j"]] - cand["pos"][table["i"]] + cand["nb_k"][touching] @ H.T
        np.testing.assert_allclose(table["branch"][:, :2], branch[:, :2], rtol=0, atol=1e-12)
        # circles: the normal lies along the branch, the arm is r_i along the normal
        unit = table["branch"] / np.linalg.norm(table["branch"], axis=1)[:, None]
        np.testing.assert_allclose(table["normal"], unit, atol=1e-12)
        assert np.all(table["fn"] > 0)
        np.testing.assert_array_equal(table["sliding"], cand["cflag"][touching] == 2)
        np.testing.assert_allclose(table["point"], cand["pos"][table["i"]] + table["arm_i"])


# ----------------------------------------------------------------- fabric
def test_fabric_trace_and_symmetry(circles_1002):
    for state in circles_1002:
        fab = state["fabric"]
        assert np.trace(fab["A"]) == pytest.approx(1.0, abs=1e-12)
        np.testing.assert_allclose(fab["A"], fab["A"].T, atol=1e-15)
        # eq. (5) divides by all N counted contacts: trace(A^s) is the proportion
        assert np.trace(fab["A_s"]) == pytest.approx(fab["strong_proportion"], abs=1e-12)
        assert 0.0 < fab["strong_proportion"] < 1.0
        assert np.all(fab["A"][2, :] == 0) and np.all(fab["A"][:, 2] == 0)
        # an isotropic sample (Table 5): A close to I/2
        assert abs(fab["A"][0, 0] - 0.5) < 0.02 and abs(fab["A"][0, 1]) < 0.02


def test_fabric_by_hand_from_the_candidate_list(circles_1002):
    """Eqs. (4)–(7) computed here from the raw candidate arrays, loop by loop."""
    state = circles_1002[-1]
    cand, n, H = state["candidates"], state["n"], state["cell"]
    i_all, j_all = cand["pairs"]
    rows = [e for e in range(cand["cflag"].size) if cand["cflag"][e] != 0]
    count = [0] * n
    for e in rows:
        count[i_all[e]] += 1
        count[j_all[e]] += 1
    counted = [e for e in rows if count[i_all[e]] >= 2 and count[j_all[e]] >= 2]
    A = np.zeros((2, 2))
    forces = []
    directions = []
    for e in counted:
        b = cand["pos"][j_all[e]] - cand["pos"][i_all[e]] + H @ cand["nb_k"][e]
        d = b[:2] / math.hypot(b[0], b[1])
        A += np.outer(d, d)
        f = cand["cfn"][e] * cand["cnorm"][e] + cand["cft"][e]
        forces.append(math.sqrt(f @ f))
        directions.append(d)
    N = len(counted)
    A /= N
    fbar = math.sqrt(sum(f * f for f in forces) / N)
    A_s = sum(np.outer(d, d) for d, f in zip(directions, forces, strict=True) if f > fbar) / N
    fab = state["fabric"]
    assert fab["n_counted"] == N
    np.testing.assert_allclose(fab["A"][:2, :2], A, atol=1e-13)
    np.testing.assert_allclose(fab["A_s"][:2, :2], A_s, atol=1e-13)
    assert fab["f_bar"] == pytest.approx(fbar, rel=1e-13)
    assert fab["strong_proportion"] == pytest.approx(sum(f > fbar for f in forces) / N)


def test_fabric_3d_counts_particles_with_three_contacts():
    # a cubic lattice of 27 spheres: 6 contacts each; all counted, A = I/3
    spacing, r = 2.0, 1.001
    positions = [(spacing * (a + 0.5), spacing * (b + 0.5), spacing * (c + 0.5))
                 for a in range(3) for b in range(3) for c in range(3)]  # fmt: skip
    from conftest import spheres

    run = Run(scene(spheres([r] * 27, positions, np.eye(3) * 3 * spacing), dt=0.0, rho=0.0))
    fab = analysis.fabric(analysis.contact_table(run), run.n, 3)
    assert fab["n_counted"] == fab["n_contacts"] == 81
    np.testing.assert_allclose(fab["A"], np.eye(3) / 3, atol=1e-12)


# ----------------------------------------------------------- particle graph
def test_euler_relation_on_the_torus(circles_1002):
    for state in circles_1002:
        g = state["graph"]
        assert g.n_vertices > 900 and g.n_edges > 1800
        assert g.n_vertices - g.n_edges + g.n_faces == 0
        assert g.euler_characteristic() == 0


def test_every_edge_side_is_walked_exactly_once(circles_1002):
    for state in circles_1002:
        g = state["graph"]
        walked = np.concatenate([np.array(w) for w in g.faces()])
        assert walked.size == 2 * g.n_edges
        np.testing.assert_array_equal(np.sort(walked), np.arange(2 * g.n_edges))


def test_dcel_pointers_round_trip(circles_1002):
    """P1/P2 chains around each vertex, F1/F2 against face walks made here from the
    file-form columns alone, hv and hf."""
    for state in circles_1002:
        g, table = state["graph"], state["table"]
        dcel = g.dcel(table["i"], table["j"])  # 1-based rows, as the Fc-file prints
        V1, V2, F1, F2, P1, P2 = dcel.T
        in_graph = F1 > 0
        np.testing.assert_array_equal(np.flatnonzero(in_graph), g.rows)
        assert np.all(F2[in_graph] > 0) and np.all(P1[in_graph] > 0) and np.all(P2[in_graph] > 0)
        assert np.all(F1[~in_graph] == 0) and np.all(P1[~in_graph] == 0)
        hv = g.hv_rows()
        # around each vertex: follow P1 (row's V1 is v) or P2 (row's V2 is v)
        for v in g.vertices().tolist():
            incident = set(np.flatnonzero(in_graph & ((V1 == v + 1) | (V2 == v + 1))) + 1)
            start = int(hv[v])
            assert start in incident
            row, seen = start, []
            while True:
                seen.append(row)
                row = int(P1[row - 1] if V1[row - 1] == v + 1 else P2[row - 1])
                if row == start or len(seen) > len(incident):
                    break
            assert row == start
            assert sorted(seen) == sorted(incident)
            # clockwise: the branch angles seen from v decrease, with one wrap
            angles = []
            for r in seen:
                b = table["branch"][r - 1] * (1.0 if V1[r - 1] == v + 1 else -1.0)
                angles.append(math.atan2(b[1], b[0]))
            drops = sum(angles[k] < angles[k - 1] for k in range(len(angles)))
            assert drops == len(angles) - 1
        # faces walked from the file columns: after the side of row r that has
        # face f on its left, go to its head and take the next row clockwise there
        face_of_side = {}
        for r in np.flatnonzero(in_graph) + 1:
            face_of_side[(int(r), 0)] = int(F1[r - 1])  # V1 -> V2, F1 on the left
            face_of_side[(int(r), 1)] = int(F2[r - 1])  # V2 -> V1, F2 on the left
        visited = set()
        hf = g.hf_rows()
        for f, head in enumerate(hf.tolist(), start=1):
            assert f in (F1[head - 1], F2[head - 1])
            side = (head, 0 if F1[head - 1] == f else 1)
            start = side
            while True:
                assert face_of_side[side] == f
                assert side not in visited
                visited.add(side)
                r, s = side
                tip = int(V2[r - 1] if s == 0 else V1[r - 1])
                nxt = int(P2[r - 1] if s == 0 else P1[r - 1])
                side = (nxt, 0 if V1[nxt - 1] == tip else 1)
                if side == start:
                    break
        assert visited == set(face_of_side)


def test_graph_faces_agree_with_f1_f2(circles_1002):
    g = circles_1002[0]["graph"]
    face = g.face_of()
    for f, walk in enumerate(g.faces()):
        assert np.all(face[walk] == f)
        assert g.hf[f] in {h // 2 for h in walk}


def test_pendants_and_rattlers_are_gone(circles_1002):
    for state in circles_1002:
        g = state["graph"]
        degree = g.degree()
        vertices = g.vertices()
        assert degree[vertices].min() >= 2
        assert np.all(degree[g.excluded != analysis.IN_GRAPH] == 0)
        assert np.all((g.hv >= 0) == (g.excluded == analysis.IN_GRAPH))
        # the sample has rattlers (no contact) and a few pendants
        assert np.count_nonzero(g.excluded == analysis.ISLAND) > 10
        table = state["table"]
        contacts = np.bincount(table["i"], minlength=g.n) + np.bincount(table["j"], minlength=g.n)
        assert np.all(contacts[g.excluded == analysis.PENDANT] >= 1)


def test_void_cells_tile_the_cell(circles_1002):
    for state in circles_1002:
        g = state["graph"]
        areas = g.face_areas()
        assert np.all(areas > 0)
        H = state["cell"]
        assert areas.sum() == pytest.approx(abs(np.linalg.det(H[:2, :2])), rel=1e-12)
        for f in range(0, g.n_faces, 50):  # each polygon closes
            steps = g.vector(np.array(g.face_walk(f)))
            np.testing.assert_allclose(steps.sum(axis=0), 0.0, atol=1e-10)


def test_effective_void_ratio(circles_1002):
    state = circles_1002[0]
    g = state["graph"]
    solid = state["volume"][g.vertices()].sum()
    cell = abs(np.linalg.det(state["cell"][:2, :2]))
    assert g.effective_void_ratio() == pytest.approx((cell - solid) / solid, rel=1e-12)
    plain = (cell - state["volume"].sum()) / state["volume"].sum()
    assert g.effective_void_ratio() > plain


def test_graph_arrays_round_trip(circles_1002):
    g = circles_1002[0]["graph"]
    again = analysis.Graph.from_arrays(g.to_arrays())
    assert again.euler_characteristic() == 0
    np.testing.assert_array_equal(again.cw, g.cw)
    np.testing.assert_allclose(again.face_areas(), g.face_areas())


def test_afile_extra_columns(circles_1002):
    state = circles_1002[0]
    extra = state["extra"]
    assert list(extra) == analysis.fabric_labels(2)
    assert extra["F(1,1)"] + extra["F(2,2)"] == pytest.approx(1.0)
    assert extra["Fs(1,1)"] + extra["Fs(2,2)"] == pytest.approx(extra["v_strong"])
    g = state["graph"]
    assert (extra["vertices"], extra["edges"], extra["faces"]) == (
        g.n_vertices, g.n_edges, g.n_faces)  # fmt: skip
    assert analysis.fabric_labels(3)[:6] == ["F(1,1)", "F(2,2)", "F(3,3)", "F(1,2)", "F(1,3)",
                                          "F(2,3)"]  # fmt: skip


def test_four_particle_cell_has_two_contacts_per_pair():
    """Manual §14.7: four equal circles in a square cell; each touches its
    neighbours once inside the cell and once across the boundary."""
    radius = 1.001
    run = Run(scene(disks([radius] * 4, [(1, 1), (3, 1), (1, 3), (3, 3)], [[4, 0], [0, 4]]),
                    dt=0.0, rho=0.0))  # fmt: skip
    table = analysis.contact_table(run)
    pairs = list(zip(table["i"].tolist(), table["j"].tolist(), strict=True))
    assert sorted(pairs) == sorted([(0, 1), (0, 1), (0, 2), (0, 2), (1, 3), (1, 3),
                                    (2, 3), (2, 3)])  # fmt: skip
    g = analysis.particle_graph(run)
    assert (g.n_vertices, g.n_edges, g.n_faces) == (4, 8, 4)
    assert g.euler_characteristic() == 0
    np.testing.assert_allclose(g.face_areas(), 4.0)
    for walk in g.faces():
        assert len(walk) == 4
    assert np.all(g.degree() == 4)
    fab = analysis.fabric(table, 4, 2)
    np.testing.assert_allclose(fab["A"][:2, :2], np.eye(2) / 2, atol=1e-12)


# ------------------------------------------------- pruning, on hand-made graphs
def lattice_table(m=6, spacing=1.0):
    """A square lattice of m×m vertices on an (m·spacing)² torus, as a contact table."""
    L = m * spacing
    pos = np.array([(spacing * (x + 0.5), spacing * (y + 0.5)) for y in range(m)
                    for x in range(m)])  # fmt: skip
    rows = []
    for y in range(m):
        for x in range(m):
            v = y * m + x
            right = y * m + (x + 1) % m
            up = ((y + 1) % m) * m + x
            rows.append((v, right, (1 if x == m - 1 else 0, 0)))
            rows.append((v, up, (0, 1 if y == m - 1 else 0)))
    return pos, rows, L


def make_table(pos, rows, L):
    """Contact-table arrays from (i, j, (kx, ky)) rows, with i < j made so."""
    i, j, shift, branch = [], [], [], []
    for a, b, k in rows:
        k = np.array([k[0], k[1], 0])
        if a > b:
            a, b, k = b, a, -k
        i.append(a)
        j.append(b)
        shift.append(k)
        d = np.zeros(3)
        d[:2] = pos[b] - pos[a] + L * k[:2]
        branch.append(d)
    return {"i": np.array(i), "j": np.array(j), "shift": np.array(shift),
            "branch": np.array(branch)}  # fmt: skip


def test_islands_pendants_and_peninsulas_by_hand():
    pos, rows, L = lattice_table()
    extra = []
    base = len(pos)
    # a pendant chain hanging into the face above-right of vertex 0
    extra += [(0.8, 0.8), (0.95, 0.7)]
    rows += [(0, base, (0, 0)), (base, base + 1, (0, 0))]
    # a peninsula: a triangle attached at vertex 14 only (in the face to its upper right)
    v = 14
    p = pos[v]
    extra += [tuple(p + (0.3, 0.1)), tuple(p + (0.1, 0.3))]
    rows += [(v, base + 2, (0, 0)), (base + 2, base + 3, (0, 0)), (base + 3, v, (0, 0))]
    # a peninsula through a bridge: vertex 21 - d - triangle (d, e, f)
    v = 21
    p = pos[v]
    extra += [tuple(p + (0.2, 0.2)), tuple(p + (0.45, 0.3)), tuple(p + (0.3, 0.45))]
    d, e, f = base + 4, base + 5, base + 6
    rows += [(v, d, (0, 0)), (d, e, (0, 0)), (e, f, (0, 0)), (f, d, (0, 0))]
    # an island: a triangle touching nothing else, and a lone particle
    extra += [(2.6, 4.6), (2.8, 4.6), (2.7, 4.8), (4.4, 1.6)]
    g0 = base + 7
    rows += [(g0, g0 + 1, (0, 0)), (g0 + 1, g0 + 2, (0, 0)), (g0 + 2, g0, (0, 0))]
    pos = np.vstack([pos, np.array(extra)])
    n = len(pos)
    table = make_table(pos, rows, L)
    g = analysis.particle_graph(table, n)
    assert (g.n_vertices, g.n_edges, g.n_faces) == (36, 72, 36)
    assert g.euler_characteristic() == 0
    expected = np.zeros(n, dtype=np.int8)
    expected[[base, base + 1]] = analysis.PENDANT
    expected[[base + 2, base + 3, d, e, f]] = analysis.PENINSULA
    expected[[g0, g0 + 1, g0 + 2, g0 + 3]] = analysis.ISLAND
    np.testing.assert_array_equal(g.excluded, expected)
    np.testing.assert_allclose(g.face_areas(), 1.0)
    # the rows of the excluded contacts are not edges
    assert set(g.rows.tolist()) == set(range(72))


def test_band_that_wraps_one_way_only_gives_no_graph():
    # horizontal rings only: every cluster wraps in x, none in y
    pos, rows, L = lattice_table(m=4)
    rows = [r for r in rows if r[2][1] == 0 and (r[1] - r[0]) % 4 in (1, 3)]
    table = make_table(pos, rows, L)
    g = analysis.particle_graph(table, len(pos))
    assert g.n_vertices == g.n_edges == g.n_faces == 0
    assert np.all(g.excluded == analysis.ISLAND)


def test_two_rings_through_one_particle_are_kept():
    # a horizontal and a vertical ring sharing particle 0: two blocks, each
    # wrapping one way, together both ways: one void cell, V - E + F = 0
    m, L = 4, 4.0
    pos = (
        [(0.5, 0.5)] + [(0.5 + k, 0.5) for k in range(1, m)] + [(0.5, 0.5 + k) for k in range(1, m)]
    )
    pos = np.array(pos)
    ring_x = [0, 1, 2, 3]
    ring_y = [0, 4, 5, 6]
    rows = []
    for ring, axis in ((ring_x, 0), (ring_y, 1)):
        for k in range(m):
            a, b = ring[k], ring[(k + 1) % m]
            shift = [0, 0]
            if k == m - 1:
                shift[axis] = 1
            rows.append((a, b, tuple(shift)))
    g = analysis.particle_graph(make_table(pos, rows, L), len(pos))
    assert (g.n_vertices, g.n_edges, g.n_faces) == (7, 8, 1)
    assert g.euler_characteristic() == 0
    assert g.face_areas()[0] == pytest.approx(L * L)


def test_graph_needs_2d():
    from conftest import spheres

    run = Run(scene(spheres([1.001] * 27, [(2 * a + 1, 2 * b + 1, 2 * c + 1) for a in range(3)
                                           for b in range(3) for c in range(3)],
                            np.eye(3) * 6.0), dt=0.0, rho=0.0))  # fmt: skip
    with pytest.raises(ValueError, match="2D"):
        analysis.particle_graph(run)


# ------------------------------------------------------------ snapshots
def test_snapshot_round_trip_through_hdf5(tmp_path):
    assembly = read_dfile(reference_startfile("Dcircls_1002_2"))
    run = Run(scene(assembly, dt=0.0, rho=0.0))
    snap = analysis.snapshot(run)
    with h5py.File(tmp_path / "s.h5", "w") as handle:
        analysis.write_snapshot(handle, snap)
    with h5py.File(tmp_path / "s.h5", "r") as handle:
        back = analysis.read_snapshot(handle)
    np.testing.assert_array_equal(back["particles"]["pos"], run.pos)
    np.testing.assert_array_equal(back["contacts"]["sliding"], snap["contacts"]["sliding"])
    assert back["contacts"]["sliding"].dtype == bool
    assert back["attrs"]["d50"] == run.d50()
    g = analysis.Graph.from_arrays(back["graph"])
    assert g.euler_characteristic() == 0
    assert back["graph"]["attrs"]["n_faces"] == g.n_faces


def test_rotation_vector_of_quaternions():
    angle = 0.7
    axis = np.array([1.0, 2.0, 2.0]) / 3.0
    q = np.array([[math.cos(angle / 2), *(math.sin(angle / 2) * axis)], [1.0, 0, 0, 0],
                  [-math.cos(angle / 2), *(-math.sin(angle / 2) * axis)]])  # fmt: skip
    theta = analysis.quaternion_rotation_vector(q)
    np.testing.assert_allclose(theta[0], angle * axis, atol=1e-15)
    np.testing.assert_allclose(theta[1], 0.0)
    np.testing.assert_allclose(theta[2], angle * axis, atol=1e-15)


def test_graph_of_an_oval_assembly():
    """Any 2D shape: the contacts give the edges (OVAL's 1002-oval sample)."""
    pytest.importorskip("oval_plugins.shape_oval")
    assembly = read_dfile(reference_startfile("Dovals_1002_2d"))
    circle_like = dataclasses.replace(assembly, kshape=1)  # conftest.scene knows kshape 1, 4
    sc = dataclasses.replace(scene(circle_like, dt=0.0, rho=0.0), assembly=assembly)
    sc.plugins["shape"] = "oval"
    run = Run(sc)
    g = analysis.particle_graph(run)
    assert g.n_vertices > 900
    assert g.euler_characteristic() == 0
    assert np.all(g.face_areas() > 0)
    assert g.face_areas().sum() == pytest.approx(run.cell_volume(), rel=1e-12)
    assert g.effective_void_ratio() > run.summary_start["void_ratio"]
