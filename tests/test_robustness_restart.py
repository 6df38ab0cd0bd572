"""Issue 18, items 1, 2 and 6: a stopped run resumes the path it came from
(``oval run --resume``), bit for bit, with its output files whole; periodic
checkpoints and SIGTERM leave a restart file; two runs cannot share an
output folder, and a run never replaces an earlier one or its own input."""

import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from conftest import REPO, reference_startfile

from oval_core.api import hookimpl
from oval_core.cli import load_scene, resume_scene
from oval_core.errors import InputError
from oval_core.formats.restart import read_cfile
from oval_core.formats.runfile import read_runfile, write_runfile
from oval_core.run import Run, lock_out_dir

LOADCOMP = REPO / "samples" / "runfiles" / "LoadComp"
STATE = ("pos", "vel", "omega", "orient", "F", "Fdot", "stress", "target", "acc", "hist")


def path_file(tmp_path, name="Path", first=4.0, second=100.0, ipts=(5, 10), iend=3):
    """LoadComp with short segments: the second holds sigma_11 with the servo."""
    params, segments = read_runfile(LOADCOMP)
    params.iend = iend
    segments[0].finalv, segments[1].finalv = first, second
    segments[0].ipts, segments[1].ipts = ipts
    write_runfile(tmp_path / name, params, segments)
    return tmp_path / name


class Stop:
    """Stops the run at output record ``at``: as Ctrl-C/SIGTERM do (a flag
    the loop sees after its batch), or as kill -9 does (``hard``: out at once,
    no restart file written, files as they are)."""

    def __init__(self, at, hard=False):
        self.at, self.hard = at, hard

    @hookimpl(trylast=True)  # after the writers have written the record
    def oval_output(self, run, record):
        if record["iout"] == self.at:
            if self.hard:
                raise SystemExit("killed")
            run._interrupted = "SIGTERM"


def with_archive(runfile, startfile):
    scene = load_scene(str(runfile), str(startfile))
    scene.plugins["writers"] = [*scene.plugins["writers"], "hdf5"]
    return scene


def whole_run(tmp_path, runfile, startfile):
    run = Run(with_archive(runfile, startfile), out_dir=tmp_path / "whole")
    summary = run.run()
    assert summary["stopped"] is None
    return run


def rows(path):
    return path.read_text().splitlines()


@pytest.fixture(scope="module")
def startfile():
    return reference_startfile("Dcircls_1002_2")


def test_resume_after_sigterm_mid_segment_continues_bit_for_bit(tmp_path, startfile):
    """Stopped inside the servo-held segment: the resumed run ends in the same
    state, to the bit, as the run that was never stopped, and its A- and
    B-files are the same files (the old restart reset the servo target and
    its integral and started again at segment 1)."""
    runfile = path_file(tmp_path)
    whole = whole_run(tmp_path, runfile, startfile)
    out = tmp_path / "stopped"
    first = Run(with_archive(runfile, startfile), out_dir=out)
    first.registry.manager.register(Stop(at=4))
    summary = first.run()
    assert summary["stopped"].startswith("terminated (SIGTERM)")
    assert first.istep == 2 and (out / "CPath.emergency").exists()
    scene, folder = resume_scene(str(out))
    again = Run(scene, out_dir=folder)
    assert again.istep == 2 and again.step_count == first.step_count
    assert again.run()["stopped"] is None
    for name in STATE:
        assert np.array_equal(getattr(again, name), getattr(whole, name)), name
    for letter in ("APath.txt", "BPath"):
        assert rows(out / letter) == rows(tmp_path / "whole" / letter), letter
    from oval_plugins.writer_hdf5.archive import read_archive

    resumed, reference = read_archive(out / "Path.h5"), read_archive(tmp_path / "whole" / "Path.h5")
    assert resumed["attrs"]["status"] == "finished"
    for key, series in reference["macro"].items():
        if key not in ("extra",):
            assert np.array_equal(resumed["macro"][key], series), key


def test_resume_after_kill_from_a_checkpoint_drops_the_records_after_it(tmp_path, startfile):
    """kill -9 after a checkpoint that fell between two outputs: the resumed
    run cuts the records written after the checkpoint and writes them again."""
    runfile = path_file(tmp_path)
    whole = whole_run(tmp_path, runfile, startfile)
    out = tmp_path / "killed"
    first = Run(load_scene(str(runfile), str(startfile)), out_dir=out)
    first.checkpoint_every = 7  # not a multiple of ipts: a checkpoint mid-interval
    first.registry.manager.register(Stop(at=7, hard=True))
    with pytest.raises(SystemExit):
        first.run()
    checkpoint = read_cfile(out / "CPath.checkpoint")
    assert checkpoint["scalars"]["since_output"] != 0
    assert len(rows(out / "APath.txt")) > checkpoint["scalars"]["iout"] + 11
    scene, folder = resume_scene(str(out))
    again = Run(scene, out_dir=folder)
    again.run()
    for name in STATE:
        assert np.array_equal(getattr(again, name), getattr(whole, name)), name
    assert rows(out / "APath.txt") == rows(tmp_path / "whole" / "APath.txt")
    assert rows(out / "BPath") == rows(tmp_path / "whole" / "BPath")


def test_istart_3_still_runs_the_runfile_as_a_new_path(tmp_path, startfile):
    """OVAL's meaning stays the default: a C-file given with istart = 3 starts
    the RunFile's first segment, its targets set afresh."""
    runfile = path_file(tmp_path)
    out = tmp_path / "stopped"
    first = Run(load_scene(str(runfile), str(startfile)), out_dir=out)
    first.registry.manager.register(Stop(at=4))
    first.run()
    params, segments = read_runfile(runfile)
    params.istart = 3
    write_runfile(tmp_path / "Next", params, segments)
    run = Run(load_scene(str(tmp_path / "Next"), str(out / "CPath.emergency")), out_dir=tmp_path)
    assert run.resume_point is None
    run.run()
    assert run.istep == 2 and run.step_count > first.step_count


def test_resume_refuses_a_changed_runfile_and_a_blown_up_state(tmp_path, startfile):
    runfile = path_file(tmp_path)
    out = tmp_path / "stopped"
    first = Run(load_scene(str(runfile), str(startfile)), out_dir=out)
    first.registry.manager.register(Stop(at=2))
    first.run()
    path_file(tmp_path, second=200.0)  # the same RunFile, a longer second segment
    with pytest.raises(InputError, match="changed since the restart file"):
        resume_scene(str(out))
    with pytest.raises(InputError, match="no restart file a run can resume"):
        resume_scene(str(tmp_path))
    from oval_core.formats.restart import write_cfile

    (tmp_path / "bad").mkdir()
    write_cfile(tmp_path / "bad" / "CPath.emergency", first, first._good)
    with pytest.raises(InputError, match="numbers went bad"):
        resume_scene(str(tmp_path / "bad"))


def cli(*args, timeout=300):
    command = [sys.executable, "-m", "oval_core.cli", *map(str, args)]
    return subprocess.run(command, capture_output=True, text=True, timeout=timeout)


def test_sigterm_leaves_a_restart_file_and_a_stopped_archive(tmp_path, startfile):
    """What a batch scheduler sends: the run stops at the end of its batch,
    writes C<name>.emergency, marks the HDF5 archive stopped and exits 143."""
    runfile = path_file(tmp_path, name="Long", second=1e6, ipts=(5, 50), iend=0)
    command = [sys.executable, "-m", "oval_core.cli", "run", str(runfile), str(startfile),
               "--out", str(tmp_path / "out"), "--with", "writer.hdf5"]  # fmt: skip
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    bfile = tmp_path / "out" / "BLong"
    deadline = time.time() + 120
    while time.time() < deadline:
        if bfile.exists() and len(bfile.read_text().splitlines()) > 20:
            break
        time.sleep(0.2)
    process.send_signal(signal.SIGTERM)
    out, err = process.communicate(timeout=60)
    assert process.returncode == 143, err
    assert "terminated (SIGTERM)" in out and "--resume" in out
    restart = read_cfile(tmp_path / "out" / "CLong.emergency")
    assert restart["scalars"]["resumable"] == 1 and restart["scalars"]["istep"] == 2
    import h5py

    with h5py.File(tmp_path / "out" / "Long.h5") as archive:
        assert archive.attrs["status"].startswith("stopped: terminated")


def test_two_runs_cannot_share_an_output_folder(tmp_path):
    with lock_out_dir(tmp_path):
        pass  # a lock taken and given back leaves the folder free
    held = lock_out_dir(tmp_path)
    try:
        with pytest.raises(InputError, match="another oval run"):
            lock_out_dir(tmp_path)
        probe = "import sys; from oval_core.run import lock_out_dir; lock_out_dir(sys.argv[1])"
        other = subprocess.run([sys.executable, "-c", probe, str(tmp_path)],
                               capture_output=True, text=True)  # fmt: skip
        assert other.returncode != 0 and "another oval run" in other.stderr
    finally:
        held.close()
    lock_out_dir(tmp_path).close()


def test_a_run_does_not_replace_an_earlier_run_or_its_own_startfile(tmp_path, startfile):
    runfile = path_file(tmp_path, first=2.0, second=2.0, iend=3)
    out = tmp_path / "out"
    assert cli("run", runfile, startfile, "--out", out).returncode == 0
    before = (out / "APath.txt").read_bytes()
    again = cli("run", runfile, startfile, "--out", out)
    assert again.returncode == 2
    assert "earlier run named 'Path'" in again.stderr and "--overwrite" in again.stderr
    assert (out / "APath.txt").read_bytes() == before
    # the C-file it ends with is the StartFile it would start from: never replaced
    params, segments = read_runfile(runfile)
    params.istart = 3
    write_runfile(out / "Path", params, segments)
    own = cli("run", out / "Path", out / "CPath", "--out", out, "--overwrite")
    assert own.returncode == 2 and "overwrite its own input" in own.stderr
    assert cli("run", runfile, startfile, "--out", out, "--overwrite").returncode == 0
    below = cli("run", runfile, startfile, "--out", out / "APath.txt" / "x")
    assert below.returncode == 2 and "Traceback" not in below.stderr


def test_checkpoint_every_reads_steps_and_wall_clock_times():
    from oval_core.cli import checkpoint_interval

    assert checkpoint_interval("500") == 500
    assert checkpoint_interval("90s") == 90.0
    assert checkpoint_interval("10min") == 600.0
    assert checkpoint_interval("2h") == 7200.0
    assert checkpoint_interval(None) is None
    for bad in ("0", "-5", "1.5", "ten", "５", "3d"):
        with pytest.raises(InputError, match="--checkpoint-every"):
            checkpoint_interval(bad)


def test_a_toml_scene_resumes_with_its_plugin_params(tmp_path, startfile):
    """A TOML scene (its own plugin_params for the servo) resumes as it was."""
    from oval_core.formats.toml_scene import write_scene_toml

    runfile = path_file(tmp_path)
    scene = load_scene(str(runfile), str(startfile))
    scene.plugin_params = {"control.servo": {"gain": 0.3}}
    write_scene_toml(scene, tmp_path / "path.toml")
    whole = Run(load_scene(str(tmp_path / "path.toml"), None), out_dir=tmp_path / "whole")
    whole.run()
    out = tmp_path / "stopped"
    first = Run(load_scene(str(tmp_path / "path.toml"), None), out_dir=out)
    first.checkpoint_every = 1e-9  # seconds: a checkpoint after every batch
    first.registry.manager.register(Stop(at=5, hard=True))
    with pytest.raises(SystemExit):
        first.run()
    scene, folder = resume_scene(str(out))
    assert scene.plugin_params == {"control.servo": {"gain": 0.3}}
    again = Run(scene, out_dir=folder)
    again.run()
    for name in STATE:
        assert np.array_equal(getattr(again, name), getattr(whole, name)), name
