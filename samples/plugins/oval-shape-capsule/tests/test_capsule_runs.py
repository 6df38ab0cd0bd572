"""shape.capsule in runs of oval: two capsules resting side by side (two
contact points, each its own contact, and no torque flip), a dense pack that
settles (chi1 < 1e-3 under the protocol ovals are packed with, where one
point per pair never settles), a short biaxial test, plots with the true
outlines, and the D-, C- and G-files.

oval finds the plugin by its entry point once the distribution is installed;
from a plain checkout these tests point ``$OVAL_PLUGINS_PATH`` at a manifest
naming the same object instead.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

DISTRIBUTION = Path(__file__).resolve().parents[1]
if importlib.util.find_spec("oval_shape_capsule") is None:
    sys.path.insert(0, str(DISTRIBUTION))

import oval_core.api as oval  # noqa: E402
from oval_core.api import Assembly, Scene, Segment  # noqa: E402

from oval_shape_capsule import plugin  # noqa: E402

KEY = "shape.capsule"


@pytest.fixture(scope="module")
def found(tmp_path_factory):
    """Make sure oval finds shape.capsule: by its entry point, or by a manifest."""
    if KEY in oval.find_plugins():
        yield
        return
    folder = tmp_path_factory.mktemp("plugins.d")
    (folder / "capsule.toml").write_text(f'[plugin]\nname = "{KEY}"\n'
                                         'target = "oval_shape_capsule:plugin"\n')  # fmt: skip
    patch = pytest.MonkeyPatch()
    patch.setenv("OVAL_PLUGINS_PATH", str(folder))
    yield
    patch.undo()


@pytest.fixture(scope="module")
def packed(found):
    """A dense pack of 60 capsules, as ``oval pack --shape capsule`` makes it
    (the ovals' protocol and aspect ratios 1.05-1.40: frictionless isotropic
    compression to a mean overlap of 3e-4 D50, then held until chi1 < 1e-3)."""
    return oval.pack("capsule", 60, seed=3)


# ------------------------------------------------------------- side by side


def stack(tilt: float) -> Assembly:
    """Four capsules (r 0.5, h 1) lying flat on each other in a periodic column
    of height 4 − 4e-3, each pressed on by the next above and below (the top
    one through the boundary), every other one shifted by 0.2 along x and
    the second turned by ``tilt`` degrees."""
    return Assembly(kshape=0, shape=KEY[6:], dim=2, xcell=np.diag([6.0, 4.0 - 4e-3, 1.0]),
                    shape_params=np.tile([0.5, 1.0], (4, 1)),
                    positions=np.array([[3.0 + 0.2 * (k % 2), 0.5 + k * (1.0 - 1e-3), 0.0]
                                        for k in range(4)]),
                    orientations=np.array([[0.0], [tilt], [0.0], [0.0]]))  # fmt: skip


def settle(assembly, steps_time=300.0, out=None):
    segment = Segment(icontr="000000", igoal=70, finalv=steps_time, ipts=10)
    scene = Scene.new(assembly, [segment], name="stack", kn=1.0, kratio=1.0, frict=0.5, rho=1.0,
                      dt=0.05, pcrit=(0.05, 0.05, 0.0))  # fmt: skip
    scene.use(KEY)
    scene.plugins["writers"] = []
    run = oval.Run(scene, out_dir=out)
    run.run()
    return run


def test_flat_sides_carry_two_contact_points_each_its_own_contact(found, tmp_path):
    run = settle(stack(0.0), out=tmp_path)
    entries = run.contacts()
    i, j = run.contact_pairs()
    # four flat contacts (the last across the column's boundary), two points each
    assert entries.size == 8
    pairs = list(zip(i[entries].tolist(), j[entries].tolist(), strict=True))
    assert sorted(set(pairs)) == [(0, 1), (0, 3), (1, 2), (2, 3)]
    assert all(pairs.count(p) == 2 for p in set(pairs))
    # the two points of a contact: one at each end of the stretch the sides
    # share, which the shift of every other capsule makes 1.8 long
    for pair in set(pairs):
        rows = entries[[k for k, p in enumerate(pairs) if p == pair]]
        assert abs(run.carm[rows[1], 0] - run.carm[rows[0], 0]) == pytest.approx(1.8, abs=1e-3)
    assert np.all(run.cfn[entries] > 0.0)
    table = oval.contact_table(run)
    assert len(table["i"]) == 8  # an F-file row each (the pair repeated, in point order)
    # the coordination number counts neighbours: four pairs among four capsules
    assert run.touching_pairs() == 4
    assert run.summary_start["contacts"] == 8 and run.summary_start["contact_pairs"] == 4
    assert run.summary_start["coordination"] == pytest.approx(2.0)


def rock(points: int, tmp_path):
    """The stack, frictionless, with the second capsule turned by 0.05°:
    (relative angle of the second to the first, chi1) at every output."""
    segment = Segment(icontr="000000", igoal=70, finalv=600.0, ipts=10)
    scene = Scene.new(stack(0.05), [segment], name="stack", kn=1.0, kratio=1.0, frict=0.0,
                      rho=1.0, dt=0.05, pcrit=(0.05, 0.05, 0.0))  # fmt: skip
    scene.use(KEY)
    scene.plugins["writers"] = []
    seen = []

    class Watch:
        @oval.hookimpl
        def oval_output(self, run, record):
            seen.append((float(run.orient[1, 0] - run.orient[0, 0]), float(record["chi1"])))

    saved = plugin.contact_points
    plugin.contact_points = points
    try:
        run = oval.Run(scene, out_dir=tmp_path / f"k{points}")
        run.registry.manager.register(Watch(), name="test.watch")
        run.run()
    finally:
        plugin.contact_points = saved
    return np.array(seen)


def test_a_tilted_capsule_is_pressed_flat_and_the_stack_comes_to_rest(found, tmp_path):
    """Two points per flat contact press the turned capsule flat and the
    stack settles (chi1 falls below 1e-5); with one point per pair (the
    shape's second point switched off) the point jumps end to end as the
    capsule rocks, and chi1 stays about 1e-2 (issue 17's torque flip)."""
    two = rock(2, tmp_path)
    assert abs(two[-1, 0]) < 1e-6 and two[-1, 1] < 1e-5
    one = rock(1, tmp_path)
    late = one[len(one) // 2 :]
    assert np.median(late[:, 1]) > 1e-2
    assert np.abs(late[:, 0]).max() > 1e-5  # still rocking


def test_two_threads_agree_with_one_to_round_off(packed, tmp_path):
    """The threaded kernel keeps each pair's points on the thread of its i:
    two threads give one thread's state but for the order of the force sums."""
    segment = Segment(icontr="000000", defrat=(0.0, -1e-5, 0.0, 0.0, 0.0, 0.0), igoal=70,
                      finalv=100.0, ipts=10)  # fmt: skip
    states = []
    for threads in (1, 2):
        scene = Scene.new(packed.assembly, [segment], name="load", kn=1.0, kratio=1.0,
                          frict=0.5, rho=1.0, dt=0.0, pcrit=(0.05, 0.05, 0.0))  # fmt: skip
        scene.use(KEY)
        scene.plugins["writers"] = []
        run = oval.Run(scene, out_dir=tmp_path / f"t{threads}", threads=threads)
        run.run()
        assert run.threads == threads
        states.append((run.pos.copy(), run.stress.copy(), int(run.n_contacts)))
    (pos1, stress1, n1), (pos2, stress2, n2) = states
    assert n1 == n2
    assert np.abs(pos1 - pos2).max() <= 1e-11 * np.abs(pos1).max()
    assert np.abs(stress1 - stress2).max() <= 1e-9 * np.abs(stress1).max()


# --------------------------------------------------------------- dense pack


def test_a_dense_pack_settles(packed):
    """The issue's check: a flat-sided shape packs to chi1 < 1e-3 as ovals do."""
    report = packed.report
    assert report["shape"] == "capsule" and report["converged"]
    assert report["chi1"] < 1e-3
    assert report["overlap_d50"] == pytest.approx(3e-4, rel=0.05)


@pytest.mark.slow
def test_one_point_per_pair_does_not_settle(found, monkeypatch):
    """The same protocol with the shape's second point switched off: parallel
    sides flip their torque end to end and chi1 stays far above 1e-3."""
    monkeypatch.setattr(plugin, "contact_points", 1)
    one = oval.pack("capsule", 60, seed=3)
    assert one.report["chi1"] > 1e-2


# --------------------------------------------- biaxial test, files and plots


def test_biaxial_run_plots_and_round_trips_d_c_and_g_files(packed, tmp_path):
    """A short biaxial compression (σ11 held, ε22 driven) from the pack; its
    G-file keeps both points of each flat contact and plots the true outlines,
    its end D-file reads back as capsules, and a restart from its C-file
    continues to the bit."""
    start = tmp_path / "Dcaps"
    oval.write_dfile(start, packed.assembly)
    assert start.read_text().splitlines()[0].strip() == KEY
    again = oval.read_dfile(start)
    assert again.shape == "capsule" and again.shape_params.shape == (60, 2)
    assert np.allclose(again.shape_params, packed.assembly.shape_params, rtol=1e-15)

    segments = [Segment(igoal=70, finalv=20.0, ipts=2, iplot=1),
                Segment(icontr="100000", defrat=(0.0, -2e-5, 0.0, 0.0, 0.0, 0.0), igoal=70,
                        finalv=200.0, ipts=20, idump=1, iplot=1),
                Segment(icontr="100000", defrat=(0.0, -2e-5, 0.0, 0.0, 0.0, 0.0), igoal=70,
                        finalv=100.0, ipts=20)]  # fmt: skip
    params = oval.RunParameters(kn=1.0, kratio=1.0, frict=0.5, pcrit=(0.05, 0.05, 0.0), iend=1,
                                algori=1)  # fmt: skip
    runfile = tmp_path / "Biax"
    oval.write_runfile(runfile, params, segments)
    scene = oval.scene_from_legacy(runfile, start)
    whole = oval.Run(scene, out_dir=tmp_path / "whole")
    whole.run()
    stress = whole.stress
    assert stress[1, 1] < stress[0, 0] < 0.0  # loaded along 2, held along 1

    # G-files: the contact table with its two points per flat contact, and a plot
    result = oval.read(tmp_path / "whole")
    gfile = result.gfiles[-1]
    snap = result.snapshot(-1)
    contacts = snap.contacts
    keys = np.column_stack([contacts["i"], contacts["j"], contacts["shift"]])
    pairs = np.unique(keys, axis=0)
    assert pairs.shape[0] < keys.shape[0]  # some pairs touch at two points
    # the particle graph has one edge per pair, and divides the torus into void cells
    graph = snap.graph
    edges = keys[graph.rows]
    assert np.unique(edges, axis=0).shape[0] == edges.shape[0]
    assert snap.data["graph"]["attrs"]["euler_characteristic"] == 0
    assert snap.particles["pos"].shape[0] == 60
    svg = oval.plot(gfile, "part_posn", out=tmp_path / "posn")
    text = Path(svg).read_text()
    assert text.count(" L") > 60 * 40  # every particle a polygon of its sampled outline

    # the end D-file reads back as capsules
    end = next((tmp_path / "whole").glob("D*Biax*"))
    back = oval.read_dfile(end)
    assert back.shape == "capsule"
    assert np.allclose(back.positions[:, :2], whole.pos[:, :2], rtol=1e-12, atol=1e-12)

    # a restart from the C-file of segment 2 ends in the very state of the whole run
    dumped = tmp_path / "whole" / "C002-Biax"
    assert dumped.is_file()
    rest = tmp_path / "Rest"
    params.istart = 3
    oval.write_runfile(rest, params, segments[2:])
    again = oval.Run(oval.scene_from_legacy(rest, dumped), out_dir=tmp_path / "rest")
    again.run()
    assert np.array_equal(again.pos, whole.pos)
    assert np.array_equal(again.hist[: again.n_candidates], whole.hist[: whole.n_candidates])
