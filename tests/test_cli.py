"""``oval run`` and friends as a user meets them: files in, files out, one-line errors."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO, disks

from oval_core.formats.dfile import write_dfile
from oval_core.formats.runfile import read_runfile, write_runfile

LOADCOMP = REPO / "samples" / "runfiles" / "LoadComp"


def oval(*args, cwd, stdin=None):
    return subprocess.run([sys.executable, "-m", "oval_core.cli", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, input=stdin)  # fmt: skip


@pytest.fixture
def small_case(tmp_path):
    """A 36-disk square lattice and a two-segment RunFile in OVAL's format."""
    d = 0.995
    pos = [[(a + 0.5) * d, (b + 0.5) * d] for a in range(6) for b in range(6)]
    write_dfile(tmp_path / "Dlattice", disks([0.5] * 36, pos, [[6 * d, 0], [0, 6 * d]]))
    params, segments = read_runfile(LOADCOMP)
    segments[0].finalv = 6.0
    segments[0].ipts = 2
    segments[1].finalv = 20.0
    segments[1].ipts = 5
    write_runfile(tmp_path / "Small", params, segments)
    return tmp_path


def test_run_writes_a_and_b_files(small_case):
    result = oval("run", "Small", "Dlattice", "--out", "out", cwd=small_case)
    assert result.returncode == 0, result.stderr
    out = small_case / "out"
    assert (out / "BSmall").exists() and (out / "ASmall.txt").exists()
    from oval_plugins.writer_bfile import read_bfile

    b = read_bfile(out / "BSmall")
    # one record at the start, every ipts steps, and none lost
    assert len(b["timer"]) == 1 + 3 + 4
    assert np.all(b["stress"][:, 0, 0] < 0)
    assert "Initial number of contacts = 72" in result.stdout
    assert "Particle-steps per second" in result.stdout


def test_run_asks_for_the_file_names_like_oval(small_case):
    result = oval("run", "--out", "asked", cwd=small_case, stdin="Small\nDlattice\n")
    assert result.returncode == 0, result.stderr
    assert "Name of the RunFile:" in result.stdout
    assert "Name of the StartFile:" in result.stdout
    assert (small_case / "asked" / "BSmall").exists()


def test_convert_then_run_the_toml_scene(small_case):
    result = oval("convert", "Small", "Dlattice", "-o", "small.toml", cwd=small_case)
    assert result.returncode == 0, result.stderr
    text = (small_case / "small.toml").read_text()
    assert 'shape = "circle"' in text and "[[segment]]" in text
    result = oval("run", "small.toml", "--out", "t", cwd=small_case)
    assert result.returncode == 0, result.stderr
    legacy = oval("run", "Small", "Dlattice", "--out", "l", cwd=small_case)
    # the same scene from either front end gives the same B-file records
    b_toml = (small_case / "t" / "BSmall").read_text().splitlines()[1:]
    b_legacy = (small_case / "l" / "BSmall").read_text().splitlines()[1:]
    assert legacy.returncode == 0
    assert b_toml == b_legacy


@pytest.mark.parametrize(
    ("edit", "expected"),
    [
        (lambda lines: lines.__setitem__(1, "  x      : algori"), r"line 2.*'algori'"),
        (lambda lines: lines.__setitem__(9, "  0      : iupdtm"), r"line 10.*'iupdtm'"),
        (lambda lines: lines.__delitem__(slice(20, None)), r"line 21"),
        (lambda lines: lines.__setitem__(-1, lines[-1].replace("100000", "120000")),
         r"'icontr'"),
    ],
)  # fmt: skip
def test_bad_runfile_is_one_line_exit_2_and_writes_nothing(small_case, edit, expected):
    lines = (small_case / "Small").read_text().splitlines()
    edit(lines)
    (small_case / "Bad").write_text("\n".join(lines) + "\n")
    result = oval("run", "Bad", "Dlattice", "--out", "bad", cwd=small_case)
    assert result.returncode == 2
    message = result.stderr.strip().splitlines()
    assert len(message) == 1
    assert message[0].startswith("oval: error: Bad")
    import re

    assert re.search(expected, message[0]), message[0]
    assert not (small_case / "bad").exists() or not any((small_case / "bad").iterdir())


def test_missing_startfile_and_unknown_plugin(small_case):
    result = oval("run", "Small", "Dnothing", cwd=small_case)
    assert result.returncode == 2
    assert "Dnothing" in result.stderr and "not found" in result.stderr
    result = oval("run", "Small", "Dlattice", "--with", "contact.nonsense", cwd=small_case)
    assert result.returncode == 2
    assert "unknown plugin 'contact.nonsense'" in result.stderr
    assert "linear" in result.stderr


def test_wrong_kshape_for_the_selected_shape(small_case):
    result = oval("run", "Small", "Dlattice", "--with", "shape.sphere", cwd=small_case)
    assert result.returncode == 2
    assert "kshape 1" in result.stderr and "shape.sphere" in result.stderr


def test_time_step_above_the_advised_maximum_is_refused(small_case):
    params, segments = read_runfile(small_case / "Small")
    params.rho = 1.0
    params.dt = 10.0
    write_runfile(small_case / "Fast", params, segments)
    result = oval("run", "Fast", "Dlattice", cwd=small_case)
    assert result.returncode == 2
    assert "exceeds the maximum advised time step" in result.stderr
    assert "'dt'" in result.stderr


def test_gaseous_assembly_cannot_hold_a_stress(tmp_path):
    rng = np.random.default_rng(0)
    write_dfile(tmp_path / "Dgas", disks([0.1] * 20, rng.uniform(0, 10, (20, 2)),
                                         [[10, 0], [0, 10]]))  # fmt: skip
    params, segments = read_runfile(LOADCOMP)
    segments[0].finalv = 4.0
    write_runfile(tmp_path / "Gas", params, segments)
    result = oval("run", "Gas", "Dgas", cwd=tmp_path)
    assert result.returncode == 3
    assert "no contacts" in result.stderr and "§14.8" in result.stderr


def test_bench_throughput_reports_particle_steps(tmp_path):
    path = Path(tmp_path / "Dlattice")
    d = 0.995
    pos = [[(a + 0.5) * d, (b + 0.5) * d] for a in range(6) for b in range(6)]
    write_dfile(path, disks([0.5] * 36, pos, [[6 * d, 0], [0, 6 * d]]))
    result = oval("bench", "throughput", path, "--steps", "50", "--repeat", "1", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "particle-steps/s=" in result.stdout


def test_imicro_and_iplot_write_f_and_g_files_without_extra_options(small_case):
    """As in OVAL: a segment with imicro = 1 writes F-files, iplot = 1 G-files."""
    params, segments = read_runfile(small_case / "Small")
    segments[1].imicro = 1
    segments[1].iplot = 1
    write_runfile(small_case / "Micro", params, segments)
    result = oval("run", "Micro", "Dlattice", "--out", "m", cwd=small_case)
    assert result.returncode == 0, result.stderr
    names = {p.name for p in (small_case / "m").iterdir()}
    assert {"Fa002Micro", "Fb002Micro", "Fc002Micro", "Fd002Micro", "G002Micro.h5"} <= names
    assert "Fa001Micro" not in names


def test_the_readme_s_first_run_ends_with_its_accuracy_below_the_documented_level(tmp_path):
    """The shipped LoadComp on the shipped 1000 circles, as the README runs it:
    the end block gives wall time, throughput and the accuracy indicators, and
    the energy balance closes below 1e-3 (issue 18 item 14's goal; it was
    2.3e-3 before the slider's dissipation was counted by return mapping)."""
    done = oval("run", LOADCOMP, REPO / "samples" / "startfiles" / "Dcircles_1000",
                "--out", tmp_path / "out", cwd=tmp_path)  # fmt: skip
    assert done.returncode == 0, done.stderr
    end = dict(line.split(" = ") for line in done.stdout.split("Run finished")[-1].splitlines()
               if " = " in line)  # fmt: skip
    end = {key.strip(): float(value) for key, value in end.items()}
    assert end["Wall time (s)"] > 0 and end["Particle-steps per second"] > 0
    assert end["Time steps"] == 80080
    assert end["Energy balance residual (relative)"] < 1e-3
    assert end["chi1"] < 1e-3 and end["psi (stress-control error)"] < 1e-4
    assert (tmp_path / "out" / "BLoadComp").is_file()
    assert (tmp_path / "out" / "ALoadComp.txt").is_file()
