"""Ovoids downstream of the contact kernel: a restart continues bit for bit,
the F-files are §10.7's, the sweep column is filled, and the Hertz–Mindlin
model gets the local curvature; on OVAL's DOblate_1800 sample."""

import numpy as np
import pytest
from conftest import REPO, reference_startfile

from oval_core.formats.legacy import scene_from_legacy
from oval_core.formats.runfile import read_runfile, write_runfile
from oval_core.run import Run
from oval_plugins.writer_ffiles.ffiles import read_fb, read_fc, write_ffiles

LOADCOMP = REPO / "samples" / "runfiles" / "LoadComp"


def runfile(tmp_path, name, first=10.0, second=40.0, istart=1, idump=(0, 0)):
    params, segments = read_runfile(LOADCOMP)
    params.istart, params.nloop1 = istart, 3
    segments[0].finalv, segments[1].finalv = first, second
    segments[0].idump, segments[1].idump = idump
    segments[0].ipts, segments[1].ipts = 5, 10
    write_runfile(tmp_path / name, params, segments)
    return tmp_path / name


def final_state(run):
    return {name: getattr(run, name).copy() for name in ("pos", "vel", "omega", "orient", "F",
                                                         "stress", "acc")}  # fmt: skip


def test_ovoid_restart_continues_bit_for_bit(tmp_path):
    startfile = reference_startfile("DOblate_1800")
    whole = Run(scene_from_legacy(runfile(tmp_path, "Whole", idump=(1, 0)), startfile),
                out_dir=tmp_path / "whole")  # fmt: skip
    whole.scene.plugins["writers"] = []
    whole.run()
    assert np.abs(whole.omega).max() > 0  # the bodies turned
    params, segments = read_runfile(tmp_path / "Whole")
    params.istart = 3
    write_runfile(tmp_path / "Rest", params, segments[1:])
    rest = Run(scene_from_legacy(tmp_path / "Rest", tmp_path / "whole" / "C001-Whole"),
               out_dir=tmp_path / "rest")  # fmt: skip
    rest.run()
    a, b = final_state(whole), final_state(rest)
    for name in a:
        assert np.array_equal(a[name], b[name]), name


def test_ovoid_cfile_without_geometry_history_still_restarts(tmp_path):
    """A C-file written before shape.ovoid kept each contact's last normal (its
    history one model column block plus the core's last column) is read with
    those columns empty, a cold start, and the dissipation column in place."""
    import h5py

    startfile = reference_startfile("DOblate_1800")
    whole = Run(scene_from_legacy(runfile(tmp_path, "Whole", first=4.0, second=4.0,
                                          idump=(1, 0)), startfile),
                out_dir=tmp_path / "whole")  # fmt: skip
    whole.scene.plugins["writers"] = []
    whole.run()
    cfile = tmp_path / "whole" / "C001-Whole"
    with h5py.File(cfile, "r+") as h5:
        hist = h5["state"]["hist"][()]
        column, width = whole.geometry_column, whole.geometry_history
        assert column >= 0 and np.any(hist[:, column : column + width] != 0.0)
        old = np.delete(hist, np.s_[column : column + width], axis=1)
        del h5["state"]["hist"]
        h5["state"]["hist"] = old
    params, segments = read_runfile(tmp_path / "Whole")
    params.istart = 3
    write_runfile(tmp_path / "Rest", params, segments[1:])
    rest = Run(scene_from_legacy(tmp_path / "Rest", cfile), out_dir=tmp_path / "rest")
    assert rest.hist.shape == hist.shape
    assert np.all(rest.hist[:, column : column + width] == 0.0)
    assert np.array_equal(rest.hist[:, -1], hist[:, -1])
    assert np.array_equal(rest.hist[:, :column], hist[:, :column])
    rest.run()
    assert rest.n_contacts > 0


def test_ovoid_ffiles_follow_section_10_7(tmp_path):
    """Fb: w, ratio, x, γ1 γ2 in degrees (as the D-file), θ; Fc: the arm r_i
    to the contact point and the unit normal c_eta of every contact."""
    startfile = reference_startfile("DOblate_1800")
    run = Run(scene_from_legacy(runfile(tmp_path, "F"), startfile), out_dir=tmp_path)
    paths = write_ffiles(run, 1, tmp_path)
    fb = read_fb(paths["Fb"])
    rows = run.shape.dfile_rows(run.shape_data, run.pos, run.orient)
    assert fb["half_width"] == pytest.approx(rows[:, 0], rel=1e-8)
    assert fb["ratio"] == pytest.approx(rows[:, 1], rel=1e-8)
    gamma = fb["gamma"]
    assert gamma == pytest.approx(run.scene.assembly.orientations, rel=1e-8, abs=1e-7)
    lines = paths["Fb"].read_text().splitlines()
    assert len(lines) == 1800 and {len(line) for line in lines} == {7 * 17 + 3 * 18}
    fc = read_fc(paths["Fc"])
    assert len(fc["V1"]) == run.summary_start["contacts"]
    normal = fc["c_eta"]
    assert np.linalg.norm(normal, axis=1) == pytest.approx(1.0, abs=1e-4)
    arm = fc["rx"]
    # the contact point lies on the ovoid's surface: within w·ratio's bound
    bound = run.shape_data.bound_radius[fc["V1"] - 1]
    assert np.all(np.linalg.norm(arm, axis=1) <= bound * (1 + 1e-4))
    assert np.all(np.einsum("ij,ij->i", arm, normal) > 0)


def test_sweep_column_is_the_mean_newton_sweeps_per_torus_contact(tmp_path):
    from oval_core.api import hookimpl

    class Recorder:
        records = []

        @hookimpl
        def oval_output(self, run, record):
            self.records.append(record)

    startfile = reference_startfile("DProlate_1800")
    run = Run(scene_from_legacy(runfile(tmp_path, "S", first=5.0, second=5.0), startfile),
              out_dir=tmp_path)  # fmt: skip
    run.scene.plugins["writers"] = []
    recorder = Recorder()
    run.registry.manager.register(recorder, name="recorder")
    run.run()
    first = recorder.records[0]
    assert 1.0 <= first["sweep"] < 6.0
    assert first["extra"]["torus_contacts"] > 100
    assert first["extra"]["sweep_capped"] == 0
    assert first["extra"]["sweep"] == first["sweep"]  # an A-file column


def test_hertz_radius_is_the_local_curvature():
    """The Hertz–Mindlin model reads ``rcurv``; for ovoids it is the local
    equivalent radius 1/√det K at the contact, not a sphere's r_i r_j/(r_i + r_j)
    of the mean radii (on the prolate sample they differ by far more than 5 %)."""
    from oval_core.api import contact_table
    from oval_plugins.shape_ovoid.kernels import pair_contact

    startfile = reference_startfile("DProlate_1800")
    run = Run(scene_from_legacy(LOADCOMP, startfile))
    table = contact_table(run)
    mean = run.shape_data.mean_radius
    radii, spheres = [], []
    for k in range(300):
        i, j = table["i"][k], table["j"][k]
        result = pair_contact(run.params_block, run.orient, i, j, *table["branch"][k])
        assert result[0]
        radii.append(result[11])
        spheres.append(mean[i] * mean[j] / (mean[i] + mean[j]))
    relative = np.abs(np.array(radii) / np.array(spheres) - 1.0)
    assert relative.mean() > 0.05
    assert np.all(np.array(radii) > 0.0)


def test_ovoid_gfile_and_archive_keep_orientation_and_sweep(tmp_path):
    """The G-file and the HDF5 archive of an ovoid run hold the quaternions,
    the Fb columns (w, ratio) and, in the archive's macro series, sweep."""
    from oval_core.api import Segment
    from oval_plugins.writer_gfile.gfile import gfile_name, read_gfile
    from oval_plugins.writer_hdf5 import archive_path, read_archive

    startfile = reference_startfile("DProlate_1800")
    scene = scene_from_legacy(runfile(tmp_path, "G", first=4.0, second=4.0), startfile)
    scene.segments = [Segment(igoal=70, finalv=4.0, ipts=2, iplot=1)]
    scene.plugins["writers"] = ["gfile", "hdf5"]
    run = Run(scene, out_dir=tmp_path)
    start = run.orient.copy()
    run.run()
    gfile = read_gfile(tmp_path / gfile_name(1, scene.name))
    assert np.array_equal(gfile["particles"]["orient"], start)
    columns = gfile["particles"]["fb_columns"]
    assert np.array_equal(columns[:, 1], run.shape_data.params[:, 1])  # the ratio
    archive = read_archive(archive_path(run))
    assert np.all(archive["macro"]["sweep"] >= 1.0)  # warm starts: often one sweep each
