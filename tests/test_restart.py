"""Start and restart files: E- and C-files (HDF5), idump, iend, and a
restart that continues bit for bit; Ctrl-C leaves a usable restart file."""

import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from conftest import REPO, reference_startfile

from oval_core.formats.legacy import scene_from_legacy
from oval_core.formats.runfile import read_runfile, write_runfile
from oval_core.run import Run

LOADCOMP = REPO / "samples" / "runfiles" / "LoadComp"


def runfile(tmp_path, name, first=10.0, second=60.0, istart=1, iend=0, idump=(0, 0),
            ipts=(5, 20)):  # fmt: skip
    params, segments = read_runfile(LOADCOMP)
    params.istart, params.iend, params.nloop1 = istart, iend, 3
    segments[0].finalv, segments[1].finalv = first, second
    segments[0].idump, segments[1].idump = idump
    segments[0].ipts, segments[1].ipts = ipts
    write_runfile(tmp_path / name, params, segments)
    return tmp_path / name


@pytest.fixture
def startfile(tmp_path):
    """OVAL's 1002 disks with friction history to carry (a short run first)."""
    return reference_startfile("Dcircls_1002_2")


def final_state(run):
    return {name: getattr(run, name).copy() for name in ("pos", "vel", "omega", "orient", "F",
                                                         "stress", "acc")}  # fmt: skip


def test_restart_continues_bit_for_bit(tmp_path, startfile):
    """N steps, dump, restart, N more steps == 2N steps in one run, to the bit."""
    whole = Run(scene_from_legacy(runfile(tmp_path, "Whole", idump=(1, 0)), startfile),
                out_dir=tmp_path / "whole")  # fmt: skip
    whole.scene.plugins["writers"] = []
    whole.run()
    dumped = tmp_path / "whole" / "C001-Whole"
    assert dumped.exists()
    # a second RunFile whose only segment is the first's second segment
    params, segments = read_runfile(tmp_path / "Whole")
    params.istart = 3
    write_runfile(tmp_path / "Rest", params, segments[1:])
    rest = Run(scene_from_legacy(tmp_path / "Rest", dumped), out_dir=tmp_path / "rest")
    rest.run()
    a, b = final_state(whole), final_state(rest)
    for name in a:
        assert np.array_equal(a[name], b[name]), name
    assert rest.summary_start["contacts"] > 0


def test_iend_writes_d_e_and_c_files_that_start_new_runs(tmp_path, startfile):
    for iend, letter in ((1, "D"), (2, "E"), (3, "C")):
        name = f"End{iend}"
        run = Run(scene_from_legacy(runfile(tmp_path, name, iend=iend), startfile),
                  out_dir=tmp_path)  # fmt: skip
        run.run()
        written = tmp_path / f"{letter}{name}"
        assert written.exists()
        again = runfile(tmp_path, f"Again{iend}", istart=iend)
        second = Run(scene_from_legacy(again, written), out_dir=tmp_path / "again")
        assert np.allclose(second.pos[:, :2], run.pos[:, :2], rtol=0, atol=1e-12)
        assert np.allclose(second.cell_matrix(), run.cell_matrix())
        if iend == 3:
            assert np.array_equal(second.vel, run.vel)


def test_wrong_istart_for_the_file_is_refused(tmp_path, startfile):
    run = Run(scene_from_legacy(runfile(tmp_path, "E", iend=2), startfile), out_dir=tmp_path)
    run.run()
    from oval_core.errors import InputError

    with pytest.raises(InputError, match="istart = 2"):
        scene_from_legacy(runfile(tmp_path, "X", istart=1), tmp_path / "EE")
    with pytest.raises(InputError, match="istart = 1"):
        scene_from_legacy(runfile(tmp_path, "Y", istart=3), startfile)
    with pytest.raises(InputError, match="E-file holds no run state"):
        scene_from_legacy(runfile(tmp_path, "Z", istart=3), tmp_path / "EE")


def test_ctrl_c_leaves_a_restart_file_and_the_output_so_far(tmp_path, startfile):
    path = runfile(tmp_path, "Long", first=10.0, second=1e6, ipts=(5, 50))
    command = [sys.executable, "-m", "oval_core.cli", "run", str(path), str(startfile),
               "--out", str(tmp_path / "out")]  # fmt: skip
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    bfile = tmp_path / "out" / "BLong"
    deadline = time.time() + 120
    while time.time() < deadline:
        if bfile.exists() and len(bfile.read_text().splitlines()) > 20:
            break
        time.sleep(0.2)
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=60)
    assert process.returncode == 130
    assert "interrupted" in out
    restart = tmp_path / "out" / "CLong.emergency"
    assert restart.exists()
    # the B-file keeps every record written before the interruption
    lines = bfile.read_text().splitlines()
    assert len(lines) > 20 and (len(lines) - 1) % 3 == 0
    # and the restart file starts a run
    again = runfile(tmp_path, "Again", istart=3, first=4.0, second=4.0)
    run = Run(scene_from_legacy(again, restart), out_dir=tmp_path / "again")
    assert run.step_count > 0
    run.run()
