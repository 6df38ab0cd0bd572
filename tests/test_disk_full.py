"""A full disk (issue 18 item 5): an HDF5 archive whose write fails ends the
run in one line and is set aside, so the folder still reads; numba's cache
failing to save does not stop a run. A full disk is simulated as in
tests/test_robustness_input.py: RLIMIT_FSIZE with SIGXFSZ ignored makes
every write past the limit fail (EFBIG, as ENOSPC would)."""

from __future__ import annotations

import errno
import os
import resource
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import REPO
from numba.core.caching import NullCache

from oval_core.cli import main
from oval_core.formats.dfile import write_dfile
from oval_core.formats.runfile import read_runfile, write_runfile
from oval_core.scene import Assembly


def limited_to(limit: int):
    def limit_files() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    return limit_files


def run_limited(command, limit: int, env=None, timeout=300):
    return subprocess.run([sys.executable, *command], capture_output=True, text=True,
                          preexec_fn=limited_to(limit), env=env, timeout=timeout)  # fmt: skip


@pytest.fixture
def pair(tmp_path):
    """LoadComp cut to two short segments on 16 disks of a square lattice."""
    side = 4
    positions = np.array([[0.5 + 0.999 * i, 0.5 + 0.999 * j, 0.0]
                          for i in range(side) for j in range(side)])  # fmt: skip
    n = side * side
    assembly = Assembly(kshape=1, dim=2, xcell=np.diag([0.999 * side, 0.999 * side, 1.0]),
                        shape_params=np.full((n, 1), 0.5), positions=positions,
                        orientations=np.zeros((n, 0)), source="lattice")  # fmt: skip
    write_dfile(tmp_path / "Dlattice", assembly)
    params, segments = read_runfile(REPO / "samples" / "runfiles" / "LoadComp")
    segments[0].finalv, segments[1].finalv = 2.0, 5.0
    write_runfile(tmp_path / "Run", params, segments)
    return tmp_path / "Run", tmp_path / "Dlattice"


# ------------------------------------------------------------------ HDF5 archive
@pytest.mark.parametrize("limit", [5000, 20000])  # at the archive's start; in the middle
def test_a_full_disk_under_an_hdf5_archive_sets_it_aside_in_one_line(tmp_path, pair, limit):
    """Two tracebacks per h5py object ("Exception ignored in ...
    ObjectID.__dealloc__") came before the run's one line, and the broken
    Run.h5 stayed, so reading the folder failed inside HDF5 (addr overflow)."""
    import oval
    from oval_plugins.writer_bfile.bfile import read_bfile

    runfile, startfile = pair
    warm = CliRunner().invoke(main, ["run", str(runfile), str(startfile), "--out",
                                     str(tmp_path / "warm"), "--with", "writer.hdf5"])  # fmt: skip
    assert warm.exit_code == 0, warm.output
    out = tmp_path / "out"
    command = ["-m", "oval_core.cli", "run", str(runfile), str(startfile), "--out", str(out),
               "--with", "writer.hdf5"]  # fmt: skip
    result = run_limited(command, limit)
    assert result.returncode == 3, result.stderr  # not a segfault (-11)
    assert result.stderr.strip().count("\n") == 0, result.stderr
    assert "Run.h5: the archive could not be written" in result.stderr
    assert "kept as Run.h5.incomplete" in result.stderr
    assert not (out / "Run.h5").exists() and (out / "Run.h5.incomplete").exists()
    if (out / "BRun").exists():  # the folder reads, from its B-file
        rows = len(read_bfile(out / "BRun")["timer"])
        assert oval.read(out).macro.sizes["record"] == rows


# ------------------------------------------------------------------ numba's cache
JITTED = """
import oval_core.compose  # guards numba's cache saves
from numba import njit

@njit(cache=True)
def twice(x):
    return 2.0 * x

print(twice(1.5))
"""


def test_numba_failing_to_save_its_cache_does_not_stop_the_compile(tmp_path):
    """numba saves a cache=True function in the middle of compiling it; on
    a full disk its OSError ran out of the compile and crashed the run."""
    (tmp_path / "jitted.py").write_text(textwrap.dedent(JITTED))
    path = os.pathsep.join([str(tmp_path), *sys.path])
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"), PYTHONPATH=path)
    result = run_limited(["-c", "import jitted"], 200, env=env)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "3.0"
    assert result.stderr.count("numba's cache could not be saved") == 1, result.stderr
    assert "Traceback" not in result.stderr
    leftovers = [p.name for p in (tmp_path / "numba").rglob("*") if ".tmp." in p.name]
    assert not leftovers


def test_a_kernel_the_cache_folder_cannot_take_is_made_in_memory(tmp_path, monkeypatch, capsys):
    """The composed kernel's source is written to the cache folder first; on a
    full disk that write ran out of compose() (and left its .tmp)."""
    from oval_core import compose as composing
    from oval_core.compose import KernelPlan, compose

    package = tmp_path / "fullpkg"
    package.mkdir()
    (package / "__init__.py").write_text("")
    # a shape module of its own gives a kernel no earlier test has imported
    (package / "shape.py").write_text(
        f"TAG = {tmp_path.name!r}\nfrom oval_plugins.shape_circle.kernels import pair_contact\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("OVAL_CACHE_DIR", str(tmp_path / "cache"))
    write_text = Path.write_text

    def full_disk(self, *args, **kwargs):
        if self.name.endswith(".tmp"):
            write_text(self, "half a kernel")  # what a full disk leaves
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(self))
        return write_text(self, *args, **kwargs)

    monkeypatch.setattr(Path, "write_text", full_disk)
    plan = KernelPlan(shape="fullpkg.shape", contact="oval_plugins.contact_linear.kernels",
                      boundary="oval_plugins.boundary_periodic.kernels",
                      control="oval_plugins.control_servo.kernels", rotation="planar",
                      dim=2)  # fmt: skip
    try:
        kernel = compose(plan)
        steps = kernel._module.run_steps
        assert isinstance(steps._cache, NullCache)  # numba cannot cache without a file
        assert not list(composing.cache_dir().glob("*.py*"))  # no kernel, no .tmp
        assert "could not be written" in capsys.readouterr().err
    finally:
        for name in [m for m in sys.modules if m.startswith("fullpkg")]:
            del sys.modules[name]


@pytest.mark.slow
def test_a_run_with_a_cold_cache_on_a_full_disk_goes_on(tmp_path, pair):
    """The whole run, compiling from a cold cache that cannot take numba's
    files (half a megabyte each): exit 0, one warning."""
    runfile, startfile = pair
    env = dict(os.environ, OVAL_CACHE_DIR=str(tmp_path / "cold"))
    command = ["-m", "oval_core.cli", "run", str(runfile), str(startfile), "--out",
               str(tmp_path / "out")]  # fmt: skip
    result = run_limited(command, 100_000, env=env, timeout=900)
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
    assert "numba's cache could not be saved" in result.stderr
    assert "Run finished" in result.stdout
