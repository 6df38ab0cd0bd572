"""Plot values against numbers computed here from the raw G-file arrays (h5py)
and the manual's equations, never through ``oval_core.plotting.data``: the
mean stress p = −(σ11 + σ22)/2 of eq. (18) on a lattice whose forces are
known in closed form, and the sign of Fig. 14 (positive: the tangential
force spins both particles counter-clockwise) from the torque it puts on
each particle."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import numpy as np
import pytest
from conftest import disks, scene

from oval_core.plotting.framework import build_options, make_plot
from oval_core.run import Run
from oval_core.scene import Segment

SVG = "{http://www.w3.org/2000/svg}"


def drawn_values(svg: Path, layer: str) -> np.ndarray:
    """The ``data-v`` of every element of one layer of a plot."""
    root = ET.parse(svg).getroot()
    group = next(g for g in root.iter(f"{SVG}g") if g.get("id") == f"layer-{layer}")
    return np.array([float(e.get("data-v")) for e in group])


def raw(path: Path) -> dict:
    """The arrays and attributes of a G-file the checks below need, read with h5py."""
    with h5py.File(path, "r") as h5:
        c = h5["contacts"]
        return {
            "fn": c["fn"][()],
            "ft": c["ft"][()][:, :2],
            "arm_i": c["arm_i"][()][:, :2],
            "normal": c["normal"][()][:, :2],
            "branch": c["branch"][()][:, :2],
            "stress": h5["cell"]["stress"][()],
            "rows": h5["graph"]["rows"][()],
            "d50": float(h5.attrs["d50"]),
        }


@pytest.fixture(scope="module")
def lattice_gfile(tmp_path_factory):
    """Four disks of diameter 1 on a square lattice of spacing d = 0.99 in a
    2×2 cell: eight contacts (two per neighbour pair, one across the cell's
    boundary), each with fn = kn/2 · (1 − d); a G-file of it."""
    folder = tmp_path_factory.mktemp("lattice")
    d = 0.99
    pos = [[0.5 * d, 0.5 * d], [1.5 * d, 0.5 * d], [0.5 * d, 1.5 * d], [1.5 * d, 1.5 * d]]
    segment = Segment(igoal=70, finalv=1.0, ipts=1, iplot=1)
    sc = scene(disks([0.5] * 4, pos, np.eye(2) * 2 * d), [segment], writers=["gfile"], dt=0.1,
               kn=2.0, frict=0.0)  # fmt: skip
    Run(sc, out_dir=folder).run()
    (path,) = sorted(folder.glob("G*.h5"))
    return path, d


def test_force_widths_on_a_lattice_follow_eq18_with_the_2d_mean_stress(lattice_gfile, tmp_path):
    """By hand: every contact carries f = kn/2 (1 − d); σ11 = σ22 = −4 f d / V
    with V = (2d)², so p = f / d and each line of ``contact_forc`` with
    inorm 1 is f / (p D50) = d / D50 = d (D50 = 1)."""
    path, d = lattice_gfile
    data = raw(path)
    f = 2.0 / 2.0 * (1.0 - d)
    np.testing.assert_allclose(data["fn"], f, rtol=1e-9)
    assert data["d50"] == pytest.approx(1.0)
    np.testing.assert_allclose(np.diag(data["stress"])[:2], -4 * f * d / (2 * d) ** 2, rtol=1e-9)
    svg = make_plot("contact_forc", [str(path)], build_options(inorm="normal"),
                    prefix=str(tmp_path / "lattice"))  # fmt: skip
    values = drawn_values(Path(svg), "forces")
    assert values.size == 8
    np.testing.assert_allclose(values, d, rtol=1e-5)


@pytest.fixture(scope="module")
def sample_gfile(tmp_path_factory):
    from oval_plugins.plot_types.sample import sample_gfiles

    return sample_gfiles(tmp_path_factory.getbasetemp() / "plot-gfiles")["A"]


def test_tangential_force_values_follow_fig14_from_the_raw_arrays(sample_gfile, tmp_path):
    """For each edge of the particle graph: |ft| / (p D50), p = −(σ11 + σ22)/2
    from the G-file's stress, with the sign of the torque the tangential
    force puts on particle i (its force on i is −ft, at the arm a_i; the
    torque on j has the same sign), counter-clockwise positive (Fig. 14)."""
    data = raw(sample_gfile)
    rows = data["rows"]
    p = -0.5 * (data["stress"][0, 0] + data["stress"][1, 1])
    assert p > 0
    ft, arm = data["ft"][rows], data["arm_i"][rows]
    torque_i = arm[:, 0] * -ft[:, 1] - arm[:, 1] * -ft[:, 0]
    expected = np.sign(torque_i) * np.linalg.norm(ft, axis=1) / (p * data["d50"])
    assert (expected > 0).any() and (expected < 0).any()
    svg = make_plot("contact_forc", [str(sample_gfile)], build_options(inorm="tangential"),
                    prefix=str(tmp_path / "sample"))  # fmt: skip
    got = drawn_values(Path(svg), "forces")
    np.testing.assert_allclose(np.sort(got), np.sort(expected), rtol=6e-4, atol=1e-9)
    # the magnitudes of inorm 0 too: |fn n + ft| / (p D50)
    svg = make_plot("contact_forc", [str(sample_gfile)], build_options(),
                    prefix=str(tmp_path / "total"))  # fmt: skip
    force = data["fn"][rows, None] * data["normal"][rows] + ft
    np.testing.assert_allclose(np.sort(drawn_values(Path(svg), "forces")),
                               np.sort(np.linalg.norm(force, axis=1) / (p * data["d50"])),
                               rtol=6e-4)  # fmt: skip


def test_tangential_force_signs_of_a_sheared_lattice_follow_fig14(tmp_path):
    """The frozen lattice of tests/test_physics_closed_forms.py sheared at γ'
    (F12, krotat 3: the particles spin at −γ'/2): a vertical contact slides
    at γ' d/2 along +x, so the force on the upper particle is along −x and
    turns it clockwise (negative in Fig. 14); a horizontal one slides along
    +y, the force on the right particle is along −y and turns it
    counter-clockwise (positive). So ``contact_forc`` with inorm 2 draws
    four negative and four positive values, |ft| / (p D50) each."""
    d = 0.99
    pos = [[0.5 * d, 0.5 * d], [1.5 * d, 0.5 * d], [0.5 * d, 1.5 * d], [1.5 * d, 1.5 * d]]
    shear = Segment(icontr="000000", defrat=(0, 0, 0, 1e-4, 0, 0), igoal=70, finalv=20.0,
                    ipts=20, krotat=3)  # fmt: skip
    then = Segment(icontr="000000", igoal=70, finalv=1.0, ipts=1, iplot=1, krotat=3)
    sc = scene(disks([0.5] * 4, pos, np.eye(2) * 2 * d), [shear, then], writers=["gfile"],
               dt=1.0, rho=100.0, frict=2.0, kn=2.0)  # fmt: skip
    Run(sc, out_dir=tmp_path).run()
    (path,) = sorted(tmp_path.glob("G002*.h5"))
    data = raw(path)
    rows = data["rows"]
    assert rows.size == 8
    p = -0.5 * (data["stress"][0, 0] + data["stress"][1, 1])
    vertical = np.abs(data["normal"][rows, 1]) > 0.9
    size = np.linalg.norm(data["ft"][rows], axis=1) / (p * data["d50"])
    assert size.min() > 0
    expected = np.where(vertical, -size, size)
    svg = make_plot("contact_forc", [str(path)], build_options(inorm="tangential"),
                    prefix=str(tmp_path / "sheared"))  # fmt: skip
    got = drawn_values(Path(svg), "forces")
    np.testing.assert_allclose(np.sort(got), np.sort(expected), rtol=1e-4)
    # each drawn line by its direction on the page: the vertical ones negative
    root = ET.parse(svg).getroot()
    group = next(g for g in root.iter(f"{SVG}g") if g.get("id") == "layer-forces")
    for line in group:
        start, end = line.get("d")[1:].split("L")[:2]
        (x1, y1), (x2, y2) = (map(float, point.split(",")) for point in (start, end))
        upright = abs(y2 - y1) > abs(x2 - x1)
        value = float(line.get("data-v"))
        assert (value < 0) == upright, f"a {'vertical' if upright else 'horizontal'} line {value}"
