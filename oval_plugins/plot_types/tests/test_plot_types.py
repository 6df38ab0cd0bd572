"""Every built-in plot type renders from real G-files, with counts, values and scaling
that follow the data (manual §20, eqs. 15–29; docs/plots.md)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from oval_core.plotting import data as pd
from oval_core.plotting.framework import BUILTIN_TYPES, build_options, make_plot, resolve_type
from oval_core.testing import PlotSpec, parametrize_with_checks

SVG = "{http://www.w3.org/2000/svg}"
STATUS = {"part_posn", "graph", "contact_forc", "contact_stress"}


@pytest.fixture(scope="session")
def gfiles(tmp_path_factory):
    """G-files by role (start, A, B, C) of a short biaxial run (made once per session;
    tests/test_plot.py finds the same files)."""
    from oval_plugins.plot_types.sample import sample_gfiles

    return sample_gfiles(tmp_path_factory.getbasetemp() / "plot-gfiles")


def files_for(name, gfiles, three=False):
    if name in STATUS:
        return [gfiles["A"]]
    return [gfiles["A"], gfiles["B"], gfiles["C"]] if three else [gfiles["A"], gfiles["B"]]


def render(name, gfiles, folder, three=False, prefix="p", **flags):
    opts = build_options(istran=2, **flags)
    out = make_plot(name, [str(p) for p in files_for(name, gfiles, three)], opts,
                    prefix=str(Path(folder) / prefix))  # fmt: skip
    return out, ET.parse(out).getroot()


@pytest.fixture(scope="module")
def plots(gfiles, tmp_path_factory):
    """Each type drawn once with its defaults: {name: (path, root)}."""
    folder = tmp_path_factory.mktemp("plots")
    return {name: render(name, gfiles, folder) for name in BUILTIN_TYPES.values()}


@pytest.fixture(scope="module")
def states(gfiles):
    return [pd.load_state(gfiles[k]) for k in ("A", "B", "C")]


def layer(root, name):
    for element in root.iter(f"{SVG}g"):
        if element.get("id") == f"layer-{name}":
            return element
    raise AssertionError(f"no layer {name}")


def children(root, name):
    return list(layer(root, name))


def plot_group(root):
    return next(g for g in root.iter(f"{SVG}g") if g.get("id") == "plot")


def segment(path):
    """The two ends of a line drawn as a path "Mx1,y1Lx2,y2"."""
    start, end = path.get("d")[1:].split("L")[:2]
    return [tuple(map(float, p.split(","))) for p in (start, end)]


def values(root, name):
    return np.array([float(e.get("data-v")) for e in children(root, name)])


def test_every_type_is_registered_and_declares_itself():
    for ktype, name in BUILTIN_TYPES.items():
        plugin = resolve_type(name)
        assert (plugin.kind, plugin.name, plugin.ktype) == ("plot", name, ktype)
        assert plugin.n_gfiles == (1 if name in STATUS else 2)
        assert resolve_type(str(ktype)) is plugin


@pytest.mark.parametrize("name", list(BUILTIN_TYPES.values()))
def test_renders_valid_svg(plots, name):
    path, root = plots[name]
    assert path.name == f"p_{name}.svg"
    assert root.tag == f"{SVG}svg"
    width, height = (float(root.get(k).removesuffix("pt")) for k in ("width", "height"))
    box = [float(v) for v in root.get("viewBox").replace(",", " ").split()]
    assert box == [0.0, 0.0, width, height]
    assert 400 < width < 500 and height > width  # 6.5 inch wide by default
    assert plot_group(root).get("clip-path") == "url(#cell-clip)"
    assert path.stat().st_size < 500_000


def test_status_counts(plots, states):
    a = states[0]
    edges, vertices = a.graph.n_edges, int(a.in_graph.sum())
    assert len(children(plots["part_posn"][1], "particles")) == a.n
    assert len(children(plots["graph"][1], "edges")) == edges
    assert len(children(plots["graph"][1], "vertices")) == vertices
    assert len(children(plots["contact_forc"][1], "forces")) == edges
    assert len(children(plots["contact_stress"][1], "contributions")) == edges


def test_rate_counts(plots, states):
    a, b = states[:2]
    edges, vertices, faces = a.graph.n_edges, int(a.in_graph.sum()), a.graph.n_faces
    assert len(children(plots["part_move"][1], "arrows")) == vertices
    assert len(children(plots["part_rotat"][1], "particles")) == vertices
    root = plots["move_rotat"][1]
    assert len(children(root, "initial")) == len(children(root, "final")) == vertices
    assert len(children(root, "initial-arms")) == len(children(root, "final-arms")) == 2 * edges
    assert len(children(plots["cell_def"][1], "cells")) == faces
    assert len(children(plots["cell_rotat"][1], "cells")) == faces
    assert len(children(plots["cell_rotgrad"][1], "arrows")) == faces
    assert len(children(plots["contact_move"][1], "movements")) == edges
    assert len(children(plots["contact_def"][1], "contributions")) == edges
    union = pd.force_changes(a, b).count
    assert union == a.contacts.m + int((pd.match_contacts(a.contacts, b.contacts)[1] < 0).sum())
    assert len(children(plots["contact_dforc"][1], "force-rates")) == union
    assert len(children(plots["contact_dstres"][1], "contributions")) == union
    slid = pd.sliding_changes(a, b)
    assert slid.rows.size > 10
    assert len(children(plots["contact_slip"][1], "sliding")) == slid.rows.size
    assert len(children(plots["contact_dis"][1], "dissipation")) == slid.rows.size


def test_particle_coordinates_follow_the_scale(plots, states):
    """X = x0 + s (x − e1), Y = y0 + s (e2 − y) for every particle, wrapped into the cell."""
    a = states[0]
    root = plots["part_posn"][1]
    g = plot_group(root)
    s = float(g.get("data-scale"))
    x0, y0 = (float(v) for v in g.get("data-origin").split())
    e1, e2 = (float(v) for v in g.get("data-extent").split())
    frac = a.pos @ np.linalg.inv(a.H).T
    wrapped = (frac - np.floor(frac)) @ a.H.T
    expected = np.column_stack([x0 + s * (wrapped[:, 0] - e1), y0 + s * (e2 - wrapped[:, 1])])
    circles = children(root, "particles")
    got = np.array([[float(c.get("cx")), float(c.get("cy"))] for c in circles])
    radii = np.array([float(c.get("r")) for c in circles])
    np.testing.assert_allclose(got, expected, atol=0.006)
    np.testing.assert_allclose(radii, s * a.radius, atol=0.006)
    assert float(g.get("data-d50-pt")) == pytest.approx(s * a.d50, rel=1e-8)


def test_force_widths_follow_eq18(plots, states):
    a = states[0]
    rows = a.graph.rows
    expected = np.linalg.norm(a.contacts.force_on_j()[rows], axis=1) / (a.mean_stress * a.d50)
    root = plots["contact_forc"][1]
    group = layer(root, "forces")
    got = values(root, "forces")
    np.testing.assert_allclose(np.sort(got), np.sort(expected), rtol=6e-4)
    ref, unit = float(group.get("data-value-ref")), float(group.get("data-width-ref"))
    assert ref == pytest.approx(np.sqrt(np.mean(expected**2)), rel=1e-5)
    d50_pt = float(plot_group(root).get("data-d50-pt"))
    assert unit == pytest.approx(0.12 * d50_pt, rel=1e-5)
    widths = np.array([float(e.get("stroke-width")) for e in group])
    np.testing.assert_allclose(widths, np.minimum(0.8 * d50_pt, unit * got / ref), rtol=5e-3)
    # lines run from the (wrapped) centre of i along the branch vector
    s = float(plot_group(root).get("data-scale"))
    (x1, y1), (x2, y2) = segment(group[0])
    length = np.hypot(x2 - x1, y2 - y1)
    lengths = s * np.linalg.norm(a.contacts.branch[rows], axis=1)
    assert np.min(np.abs(lengths - length)) < 0.02


def test_tangential_forces_are_coloured_by_sign(gfiles, tmp_path, states):
    _, root = render("contact_forc", gfiles, tmp_path, inorm="tangential")
    lines = children(root, "forces")
    signs = {(float(e.get("data-v")) >= 0, e.get("stroke")) for e in lines}
    assert signs == {(True, "#003cff"), (False, "#e60000")}
    expected = pd.tangential_force(states[0].contacts)[states[0].graph.rows]
    np.testing.assert_allclose(np.sort([float(e.get("data-v")) for e in lines]),
                               np.sort(expected / (states[0].mean_stress * states[0].d50)),
                               rtol=6e-4, atol=1e-12)  # fmt: skip


def test_arrows_follow_eq21(plots, states):
    a, b = states[:2]
    root = plots["part_move"][1]
    group = layer(root, "arrows")
    factor = float(group.get("data-arrow-factor"))
    s = float(plot_group(root).get("data-scale"))
    motion = pd.total_motion(a, b)
    index = np.flatnonzero(a.in_graph)
    expected = np.linalg.norm(motion.du[index], axis=1) / (a.d50 * motion.Dnorm)
    np.testing.assert_allclose(values(root, "arrows"), expected, rtol=6e-4)
    assert factor == pytest.approx(0.6 / np.sqrt(np.mean(expected**2)), rel=1e-5)
    for path, v in zip(group, expected, strict=True):
        start, end = path.get("d").split("M")[1].split("L")[:2]
        (x1, y1), (x2, y2) = (map(float, p.split(",")) for p in (start, end))
        assert np.hypot(x2 - x1, y2 - y1) == pytest.approx(factor * v * a.d50 * s, abs=0.02)


def test_cell_gradients_average_to_the_mean_field(states):
    """Green's theorem per void cell, two ways; the area-weighted mean is L̄ (eq. 16)."""
    a, b = states[:2]
    motion = pd.total_motion(a, b)
    cells = pd.void_cells(a)
    edge = pd.cell_gradients(cells, motion.branch_change(a.contacts))
    vertex = pd.cell_gradients_vertex(cells, motion)
    np.testing.assert_allclose(edge, vertex, atol=1e-14)
    assert cells.area.sum() == pytest.approx(a.area, rel=1e-12)
    mean = np.einsum("f,fab->ab", cells.area, edge) / cells.area.sum()
    np.testing.assert_allclose(mean, motion.Lbar, atol=1e-12 * pd.norm(motion.Lbar) + 1e-18)
    relative = pd.cell_gradients(cells, motion.relative().branch_change(a.contacts))
    np.testing.assert_allclose(relative, edge - motion.Lbar, atol=1e-15)
    normal = pd.cell_gradients(cells, pd.split_normal_tangential(
        motion.branch_change(a.contacts), a.contacts.normal, 1))  # fmt: skip
    tangential = pd.cell_gradients(cells, pd.split_normal_tangential(
        motion.branch_change(a.contacts), a.contacts.normal, 2))  # fmt: skip
    np.testing.assert_allclose(normal + tangential, edge, atol=1e-15)


def test_cell_def_values_follow_eq24(plots, states):
    a, b = states[:2]
    motion = pd.total_motion(a, b)
    cells = pd.void_cells(a)
    got = values(plots["cell_def"][1], "cells")
    # filter 1 (the mean field): Σ A L:L̄ / (|D| |L̄|) / ΣA = |L̄| / |D|
    mean = float(np.sum(cells.area * got) / cells.area.sum())
    assert mean == pytest.approx(pd.norm(motion.Lbar) / motion.Dnorm, rel=2e-3)


def test_contact_contributions_add_up_to_the_deformation(plots, states):
    """ktype 16: Σ_contacts T = A L̄ (Bagi's dual vectors)."""
    a, b = states[:2]
    motion = pd.total_motion(a, b)
    got = values(plots["contact_def"][1], "contributions")
    phi = motion.Lbar
    total = got.sum() * a.d50**2 * motion.Dnorm * pd.norm(phi)
    assert total == pytest.approx(a.area * pd.norm(phi) ** 2, rel=2e-3)


def test_contact_stress_follows_eq19(plots, states):
    a = states[0]
    rows = a.graph.rows
    tensors = pd.contact_stress_tensors(a.contacts)
    # all contacts together give the average stress, compression negative
    np.testing.assert_allclose(tensors.sum(axis=0) / a.area, a.stress, rtol=1e-9, atol=1e-15)
    expected = pd.contract(tensors[rows], a.stress) / (a.d50**2 * pd.norm(a.stress))
    got = values(plots["contact_stress"][1], "contributions")
    np.testing.assert_allclose(np.sort(got), np.sort(expected), rtol=6e-4)


def test_rotations_follow_eq22(plots, states):
    a, b = states[:2]
    motion = pd.total_motion(a, b)
    index = np.flatnonzero(a.in_graph)
    got = values(plots["part_rotat"][1], "particles")
    np.testing.assert_allclose(got, motion.dtheta[index] / motion.Dnorm, rtol=6e-4, atol=1e-9)
    fills = {
        (v < 0, e.get("fill")[1:3] > e.get("fill")[5:7])
        for v, e in zip(got, children(plots["part_rotat"][1], "particles"), strict=True)
        if abs(v) > 1
    }
    assert fills == {(True, True), (False, False)}  # clockwise red, counter-clockwise blue


def test_sliding_follows_the_dissipation(plots, states):
    a, b = states[:2]
    motion = pd.total_motion(a, b)
    slid = pd.sliding_changes(a, b)
    got = values(plots["contact_dis"][1], "dissipation")
    np.testing.assert_allclose(got, slid.dissipated / (a.mean_stress * a.d50**2 * motion.Dnorm),
                               rtol=6e-4)  # fmt: skip
    # the dissipation of the contacts adds up to the run's (slidet is per V0)
    total = float(b.raw["energy"]["slidet"] - a.raw["energy"]["slidet"]) * b.raw["cell"][
        "attrs"]["V0"]  # fmt: skip
    assert slid.dissipated.sum() == pytest.approx(total, rel=0.05)
    # each slip goes the way the contact's material points moved tangentially
    tangential = pd.fig14_tangential(b.contacts, motion.contact_sliding(b.contacts))[slid.rows]
    big = np.abs(slid.slip) > 0.1 * np.abs(slid.slip).max()
    assert np.mean(np.sign(slid.slip[big]) == np.sign(tangential[big])) > 0.9
    assert np.all(np.abs(slid.slip[big]) <= 1.5 * np.abs(tangential[big]))


def test_elastic_split_adds_up(states):
    a, b, c = states
    total = pd.elastic_split(a, b, c, 2, 3)
    elastic = pd.elastic_split(a, b, c, 2, 1)
    inelastic = pd.elastic_split(a, b, c, 2, 2)
    np.testing.assert_allclose(elastic.du + inelastic.du, total.du, atol=1e-15)
    np.testing.assert_allclose(elastic.dtheta + inelastic.dtheta, total.dtheta, atol=1e-15)
    r = pd.elastic_ratio(a, b, c, 2)
    assert r == pytest.approx((b.stress[1, 1] - a.stress[1, 1]) / (b.stress[1, 1] - c.stress[1, 1]))
    np.testing.assert_allclose(elastic.du, -r * (c.pos - b.pos))


@pytest.mark.parametrize("name", ["part_move", "part_rotat", "move_rotat", "cell_def",
                                  "contact_move", "cell_rotat", "cell_rotgrad",
                                  "contact_disloc"])  # fmt: skip
def test_elastic_and_inelastic_parts_render(gfiles, tmp_path, name):
    for ielast in ("elastic", "inelastic"):
        path, root = render(name, gfiles, tmp_path, three=True, prefix=ielast, ielast=ielast)
        assert ielast in "".join(root.itertext())


@pytest.mark.parametrize("flags", [
    {"idef": "relative"}, {"inorm": "normal"}, {"inorm": "tangential", "idef": "1"},
    {"ifiltr": "right-slip", "beta": 60.0}, {"ifiltr": "5", "beta": 30.0, "ialin": "alignment"},
    {"ifiltr": "user", "phi": (1.0, 0.5, -0.5, 0.0)}, {"ifiltr": "8"}, {"ifiltr": "9"},
    {"ifiltr": "2"}, {"ifiltr": "3"}, {"ifiltr": "6"}, {"sign": "positive"}, {"sign": "negative"},
])  # fmt: skip
def test_cell_def_options(gfiles, tmp_path, flags):
    _, root = render("cell_def", gfiles, tmp_path, **flags)
    got = values(root, "cells")
    assert np.all(np.isfinite(got))
    if flags.get("ialin") == "alignment":
        assert np.all(np.abs(got) <= 1 + 1e-9)
    fills = [e.get("fill") for e in children(root, "cells")]
    if flags.get("sign") == "positive":
        assert all(f == "#ffffff" for f, v in zip(fills, got, strict=True) if v < 0)
    if flags.get("sign") == "negative":
        assert all(f == "#ffffff" for f, v in zip(fills, got, strict=True) if v > 0)


def test_slip_filters_are_the_conjugate_modes_of_vertical_compression():
    """Fig. 15 as docs/plots.md defines it: unit simple shears along ±β bands; right slip
    turns clockwise, left slip counter-clockwise; both shorten x2 for 0 < β < 90°."""
    for beta in (30.0, 45.0, 60.0):
        right, left = pd.slip_tensor(beta, True), pd.slip_tensor(beta, False)
        assert pd.norm(right) == pytest.approx(1.0) and pd.norm(left) == pytest.approx(1.0)
        assert pd.spin(right) == pytest.approx(-0.5) and pd.spin(left) == pytest.approx(0.5)
        assert right[1, 1] < 0 < right[0, 0] and left[1, 1] < 0 < left[0, 0]
        np.testing.assert_allclose(np.trace(right), 0.0, atol=1e-15)


@pytest.mark.parametrize("name,flags", [
    ("contact_stress", {"inorm": "normal", "ifiltr": "4", "beta": 30.0}),
    ("contact_stress", {"ialin": "alignment", "ifiltr": "2"}),
    ("contact_dstres", {"ifiltr": "7", "phi": (1.0, 0.0, 0.0, -1.0)}),
    ("contact_dstres", {"ialin": "1", "inorm": "tangential"}),
    ("contact_def", {"ialin": "1", "idef": "1", "inorm": "2", "ifiltr": "4", "beta": 60.0}),
    ("contact_dforc", {"idef": "relative", "inorm": "normal"}),
    ("contact_dforc", {"inorm": "tangential"}),
    ("contact_move", {"motion": "sliding", "inorm": "tangential"}),
    ("contact_move", {"motion": "rolling"}),
    ("contact_move", {"motion": "rolling", "inorm": "2", "idef": "1"}),
    ("contact_slip", {"inorm": "normal"}),
    ("contact_dis", {"inorm": "tangential"}),
    ("part_move", {"idef": "relative", "icircl": True, "iarrow": False}),
    ("move_rotat", {"idef": "1", "subset": (0.2, 0.5, 0.2, 0.5)}),
    ("part_rotat", {"sign": "negative", "ilabel": True}),
    ("graph", {"ilabel": True}),
    ("cell_rotat", {"ilabel": True, "sign": "positive"}),
    ("contact_disloc", {"idef": "1", "threshold": 1.0}),
])  # fmt: skip
def test_options_render(gfiles, tmp_path, name, flags):
    path, root = render(name, gfiles, tmp_path, **flags)
    assert path.exists() and root.tag == f"{SVG}svg"


def test_origin_circles_and_labels_count(gfiles, tmp_path, states):
    a = states[0]
    _, root = render("part_move", gfiles, tmp_path, icircl=True)
    assert len(children(root, "origins")) == len(children(root, "arrows"))
    _, root = render("graph", gfiles, tmp_path, ilabel=True)
    assert len(children(root, "particle-labels")) == int(a.in_graph.sum())
    assert len(children(root, "cell-labels")) == a.graph.n_faces


def test_rolling_has_no_normal_part_and_vanishes_for_a_rigid_pair(states):
    a, b = states[:2]
    motion = pd.total_motion(a, b)
    c = a.contacts
    roll = motion.contact_rolling(c)
    np.testing.assert_allclose(np.sum(roll * c.normal, axis=1), 0.0, atol=1e-18)
    # a rigid rotation of the whole assembly: no rolling, no sliding at contacts
    w = 1e-4
    R = np.array([[0.0, -w], [w, 0.0]])
    rigid = pd.Motion(a, a.pos @ R.T, np.full(a.n, w), R @ a.H, 1.0, 1.0)
    np.testing.assert_allclose(rigid.contact_rolling(c), 0.0, atol=1e-16)
    np.testing.assert_allclose(rigid.contact_sliding(c), 0.0, atol=1e-12)


def test_tiling_and_subset(gfiles, tmp_path, states):
    a = states[0]
    _, root = render("part_posn", gfiles, tmp_path, ncopy=(2, 3))
    uses = [u for u in plot_group(root) if u.tag == f"{SVG}use"]
    assert len(uses) == (2 + 2) * (3 + 2) - 1  # one layer, its images and tiles
    assert len(children(root, "particles")) == a.n
    _, root = render("part_posn", gfiles, tmp_path, subset=(0.25, 0.5, 0.0, 0.5))
    frac = a.pos @ np.linalg.inv(a.H).T
    frac -= np.floor(frac)
    inside = (frac[:, 0] >= 0.25) & (frac[:, 0] <= 0.5) & (frac[:, 1] <= 0.5)
    assert len(children(root, "particles")) == int(inside.sum())
    assert not [u for u in plot_group(root) if u.tag == f"{SVG}use"]


def test_paper_sizes(gfiles, tmp_path):
    for paper, size in (("letter", ("612.0pt", "792.0pt")), ("a4", ("595.28pt", "841.89pt"))):
        _, root = render("graph", gfiles, tmp_path, paper=paper)
        assert (root.get("width"), root.get("height")) == size
    _, root = render("graph", gfiles, tmp_path, paper="special", mwidth=3.0, mheight=10.0)
    assert root.get("width") == "216.0pt"
    _, root = render("graph", gfiles, tmp_path, iheadr=False, iscal1=False)
    ids = {e.get("id") for e in root.iter()}
    assert "header-left" not in ids and "length-scale" not in ids


def _edit_shape(source: Path, target: Path, shape: str, ratio: float, beta: float) -> Path:
    import shutil

    import h5py

    shutil.copy(source, target)
    with h5py.File(target, "r+") as handle:
        handle.attrs["shape"] = shape
        handle.attrs["beta"] = beta
        fb = handle["particles/fb_columns"][()]
        fb[:, 1] = ratio
        handle["particles/fb_columns"][...] = fb
        orient = handle["particles/orient"][()]
        orient[:, 0] = np.linspace(0, np.pi, orient.shape[0])
        handle["particles/orient"][...] = orient
    return target


def test_ovals_and_ellipses_are_drawn_with_their_outlines(gfiles, tmp_path):
    """§3.3.2: true outlines — four tangent arcs per oval, an <ellipse> per ellipse."""
    oval = _edit_shape(gfiles["A"], tmp_path / "Goval.h5", "oval", 0.7, 30.0)
    opts = build_options()
    out = make_plot("part_posn", [str(oval)], opts, prefix=str(tmp_path / "o"))
    paths = list(layer(ET.parse(out).getroot(), "particles"))
    assert all(p.tag == f"{SVG}path" and p.get("d").count("A") == 4 for p in paths)
    state = pd.load_state(oval)
    # the end arcs and side arcs meet tangentially: each splice point lies on both
    # circles, and the two centres lie on one line with it
    a, h, beta = 1.0, 0.7, np.radians(30.0)
    d = (a - h) / (np.sin(beta) + np.cos(beta) - 1)
    r_end, r_side = a - d * np.sin(beta), h + d * np.cos(beta)
    p1 = np.array([(a - r_end) + r_end * np.sin(beta), r_end * np.cos(beta)])
    assert np.hypot(*(p1 - [a - r_end, 0.0])) == pytest.approx(r_end)
    assert np.hypot(*(p1 - [0.0, h - r_side])) == pytest.approx(r_side)
    assert pd.cross(p1 - [a - r_end, 0.0], p1 - [0.0, h - r_side]) == pytest.approx(0.0, abs=1e-12)
    assert state.shape == "oval"
    ellipse = _edit_shape(gfiles["A"], tmp_path / "Gellipse.h5", "ellipse", 0.6, 0.0)
    for name in ("part_posn", "contact_forc"):
        out = make_plot(name, [str(ellipse)], opts, prefix=str(tmp_path / "e"))
        root = ET.parse(out).getroot()
        drawn = layer(root, "particles" if name == "part_posn" else "outlines")
        assert all(e.tag == f"{SVG}ellipse" for e in drawn)
        assert len(drawn) == state.n


def test_dislocations_count(gfiles, tmp_path, states):
    plugin = resolve_type("contact_disloc")
    from oval_core.plotting.framework import PlotContext

    ctx = PlotContext(plugin=plugin, states=states[:2], opts=build_options(istran=2))
    b, threshold, hot, (e1, e2, starts, vectors) = plugin.lines(ctx)
    assert threshold == pytest.approx(np.sqrt(np.mean(b**2)))
    _, root = render("contact_disloc", gfiles, tmp_path)
    assert len(children(root, "dislocated")) == int(hot.sum())
    assert len(children(root, "dislocation-lines")) == e1.size
    assert np.all(b[e1] * b[e2] > 0)  # a line slips one way
    # each link runs within 45° of both contacts' tangents
    t = states[0].contacts.tangent[states[0].graph.rows]
    length = np.linalg.norm(vectors, axis=1)
    for tangents in (t[e1], t[e2]):
        assert np.all(np.abs(np.sum(vectors * tangents, axis=1)) >= np.cos(np.pi / 4) * length
                      - 1e-12)  # fmt: skip


# ------------------------------------------------------------ conformance
def _edges(states):
    return states[0].graph.n_edges


def _vertices(states):
    return int(states[0].in_graph.sum())


def _faces(states):
    return states[0].graph.n_faces


#: layers whose elements are one per data item (per edge, vertex, cell …)
COUNTS = {
    "part_posn": {"particles": lambda states: states[0].n},
    "graph": {"edges": _edges, "vertices": _vertices},
    "contact_forc": {"forces": _edges},
    "contact_stress": {"contributions": _edges},
    "part_move": {"arrows": _vertices},
    "part_rotat": {"particles": _vertices},
    "move_rotat": {"initial": _vertices, "final": _vertices},
    "cell_def": {"cells": _faces},
    "cell_rotat": {"cells": _faces},
    "cell_rotgrad": {"arrows": _faces},
    "contact_move": {"movements": _edges},
}


def _refused(plugin):
    """Combinations §21 refuses, for the types that take the options."""
    refused = []
    if "ielast" in plugin.options:
        refused.append({"ielast": "inelastic", "istran": 0})
    if "ifiltr" in plugin.options:
        refused += [{"ifiltr": 4}, {"ifiltr": 7}, {"ifiltr": 3, "beta": 30.0}]
    return refused


def _spec(name):
    plugin = resolve_type(name)
    return PlotSpec(plugin, counts=COUNTS.get(name, {}), refused=_refused(plugin))


SPECS = [_spec(name) for name in BUILTIN_TYPES.values()]


@parametrize_with_checks(SPECS)
def test_conformance(spec, check):
    """The kit's plot checks on G-files of its own tiny run: well-formed SVG
    with an element per data item, refusals as InputError."""
    check(spec)
