"""Legacy text files read by the manual's column tables, not by oval's own
readers: the writers and readers share one layout, so a round trip cannot
see two columns swapped. The column positions below are worked out here
from the manual's format statements (§10.3 for the 2D B-file, §10.6.2–3
for the Fb- and Fc-files) and the values checked against the run."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import REPO, disks, scene

from oval_core.run import Run
from oval_core.scene import Segment

#: §10.3: 1pe14.7,1x,4(1pe14.6),i9 / 2x,1pe9.2,4x,4(1pe14.6),1pe9.2 /
#: 2x,3(1pe9.2),3(1pe14.6),0pf9.2 — (name, first column, last column + 1)
BFILE_2D = (
    (("timer", 0, 14), ("defout11", 15, 29), ("defout22", 29, 43), ("defout12", 43, 57),
     ("knrgy", 57, 71), ("ntacts", 71, 80)),
    (("chi1", 2, 11), ("stress11", 15, 29), ("stress22", 29, 43), ("stress12", 43, 57),
     ("pnrgy", 57, 71), ("psi", 71, 80)),
    (("chi2", 2, 11), ("chi3", 11, 20), ("chi4", 20, 29), ("viscbt", 29, 43),
     ("slidet", 43, 57), ("work1t", 57, 71), ("xloops", 71, 80)),
)  # fmt: skip
#: §10.6.3: 4(i7),2(i8),2(1pe17.9),5(1pe13.5)
FC_2D = (("V1", 0, 7), ("V2", 7, 14), ("F1", 14, 21), ("F2", 21, 28), ("P1", 28, 36),
         ("P2", 36, 44), ("branch1", 44, 61), ("branch2", 61, 78), ("c_eta1", 78, 91),
         ("c_eta2", 91, 104), ("fn", 104, 117), ("ft1", 117, 130), ("ft2", 130, 143))  # fmt: skip
#: §10.6.2: i7,4(1pe17.9),1(1pe18.9)
FB_2D = (("hv", 0, 7), ("half_width", 7, 24), ("ratio", 24, 41), ("x1", 41, 58),
         ("x2", 58, 75), ("theta", 75, 93))  # fmt: skip


def columns(line: str, fields) -> dict[str, float]:
    return {name: float(line[a:b].replace("D", "E")) for name, a, b in fields}


def test_bfile_2d_columns_hold_what_the_manual_says(tmp_path):
    """A lattice with different spacings along x1 and x2 (so σ11 ≠ σ22),
    stretched along x1 and squeezed along x2 at different rates: every
    field of the last record, read at the manual's columns, is the run's."""
    dx, dy = 0.99, 0.994
    pos = [[0.5 * dx, 0.5 * dy], [1.5 * dx, 0.5 * dy], [0.5 * dx, 1.5 * dy], [1.5 * dx, 1.5 * dy]]
    rates = (1e-5, -3e-5, 0.0, 2e-5, 0.0, 0.0)
    segment = Segment(icontr="000000", defrat=rates, igoal=70, finalv=10.0, ipts=5)
    run = Run(scene(disks([0.5] * 4, pos, [[2 * dx, 0], [0, 2 * dy]]), [segment],
                    writers=["bfile"], dt=1.0, rho=100.0, frict=0.0),
              out_dir=tmp_path)  # fmt: skip
    run.run()
    lines = (tmp_path / "Btest").read_text().splitlines()
    assert len(lines) >= 4 and (len(lines) - 1) % 3 == 0
    record = {}
    for line, fields in zip(lines[-3:], BFILE_2D, strict=True):
        record.update(columns(line, fields))
    macro = run.macro(extra=False)
    assert record["timer"] == pytest.approx(10.0)
    F = run.F
    assert record["defout11"] == pytest.approx(F[0, 0] - 1, rel=1e-6)
    assert record["defout22"] == pytest.approx(F[1, 1] - 1, rel=1e-6)
    assert record["defout12"] == pytest.approx(F[0, 1], rel=1e-6)
    assert record["defout11"] > 0 > record["defout22"]
    stress = macro["stress"]
    assert stress[0, 0] != pytest.approx(stress[1, 1], rel=0.1)
    for name, (a, b) in (("stress11", (0, 0)), ("stress22", (1, 1)), ("stress12", (0, 1))):
        assert record[name] == pytest.approx(stress[a, b], rel=1e-6, abs=1e-12), name
    assert record["ntacts"] == macro["ntacts"] == 8
    for name in ("knrgy", "pnrgy", "slidet", "work1t"):
        assert record[name] == pytest.approx(macro[name], rel=1e-5, abs=1e-14), name


@pytest.fixture(scope="module")
def ffiles(tmp_path_factory):
    """F-files of the 1000-circle sample as it starts (samples/startfiles)."""
    from oval_core.formats.legacy import scene_from_legacy
    from oval_plugins.writer_ffiles.ffiles import write_ffiles

    folder = tmp_path_factory.mktemp("ffiles")
    sc = scene_from_legacy(str(REPO / "samples" / "runfiles" / "LoadComp"),
                           str(REPO / "samples" / "startfiles" / "Dcircles_1000"))  # fmt: skip
    run = Run(sc, out_dir=folder)
    paths = write_ffiles(run, 1, folder)
    return run, {kind: Path(p).read_text().splitlines() for kind, p in paths.items()}


def test_fc_rows_follow_the_manual_against_the_run(ffiles):
    """Each Fc row: the branch from V1 to V2, the normal outward from V1,
    fn > 0 in compression and ftold the tangential force *on V1*."""
    run, text = ffiles
    rows = [columns(line, FC_2D) for line in text["Fc"]]
    table = {name: np.array([r[name] for r in rows]) for name, _, _ in FC_2D}
    v1, v2 = table["V1"].astype(int) - 1, table["V2"].astype(int) - 1
    branch = np.column_stack([table["branch1"], table["branch2"]])
    normal = np.column_stack([table["c_eta1"], table["c_eta2"]])
    ft = np.column_stack([table["ft1"], table["ft2"]])
    assert len(rows) == run.n_contacts
    np.testing.assert_allclose(np.linalg.norm(normal, axis=1), 1.0, atol=1e-4)
    assert np.all(np.sum(branch * normal, axis=1) > 0)
    assert np.all(table["fn"] > 0)
    # the branch joins the centres of V1 and V2 (up to a whole cell when across the boundary)
    H = run.cell_matrix()[:2, :2]
    offset = np.linalg.solve(H, (branch - (run.pos[v2, :2] - run.pos[v1, :2])).T).T
    np.testing.assert_allclose(offset, np.round(offset), atol=1e-6)
    # ftold acts on V1, the run's i: minus the force on j
    c = run.contacts()
    i, j = run.contact_pairs()
    by_pair = {(int(i[e]), int(j[e]), round(float(run.cnorm[e, 0]), 6)): e for e in c}
    for row in range(0, len(rows), 37):
        e = by_pair[(v1[row], v2[row], round(float(normal[row, 0]), 6))]
        np.testing.assert_allclose(ft[row], -run.cft[e, :2], rtol=1e-4, atol=1e-12)


def test_fc_face_f1_lies_on_the_left_of_v1_to_v2(ffiles):
    """F1 is the void cell on the left of the edge V1→V2, F2 the one on its
    right (the DCEL of Preparata and Shamos that §10.6.3 follows). Checked
    by geometry alone: a void cell's centre is the mean of the midpoints of
    the edges that name it (F1 or F2, either side), and for the cells away
    from the periodic boundary it lies on the left of each edge naming it F1
    and on the right of each edge naming it F2 (nearly all: a concave cell
    can put its centre beyond one edge)."""
    run, text = ffiles
    rows = [columns(line, FC_2D) for line in text["Fc"]]
    fb = [columns(line, FB_2D) for line in text["Fb"]]
    pos = np.array([[r["x1"], r["x2"]] for r in fb])
    v1 = np.array([r["V1"] for r in rows], dtype=int) - 1
    f1 = np.array([r["F1"] for r in rows], dtype=int)
    f2 = np.array([r["F2"] for r in rows], dtype=int)
    branch = np.array([[r["branch1"], r["branch2"]] for r in rows])
    v2 = np.array([r["V2"] for r in rows], dtype=int) - 1
    edge = f1 > 0
    inside = edge & np.all(np.abs(pos[v2] - pos[v1] - branch) < 1e-6, axis=1)
    mid = pos[v1] + 0.5 * branch
    faces = {}
    for k in np.flatnonzero(edge):
        for f in (f1[k], f2[k]):
            faces.setdefault(f, []).append(k)
    centre = {f: mid[ks].mean(axis=0) for f, ks in faces.items() if inside[ks].all()}
    left = right = total = 0
    for k in np.flatnonzero(inside):
        for f, side in ((f1[k], 1.0), (f2[k], -1.0)):
            if f in centre:
                d = centre[f] - mid[k]
                cross = branch[k, 0] * d[1] - branch[k, 1] * d[0]
                total += 1
                left += side * cross > 0
                right += side * cross < 0
    assert total > 1000
    assert left > 0.97 * total, f"{right} of {total} edges have F1 on the right"
