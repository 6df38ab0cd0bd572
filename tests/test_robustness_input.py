"""Issue 18, items 4, 7, 10-13: bad input is refused before the first step,
in one line that names the file, the line and the field; nothing reaches
the kernels that would overflow, hang or pass through itself."""

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import REPO

from oval_core.cli import main
from oval_core.formats.dfile import read_dfile, write_dfile
from oval_core.formats.runfile import read_runfile, write_runfile
from oval_core.scene import Assembly

LOADCOMP = REPO / "samples" / "runfiles" / "LoadComp"
SIDE = 4


@pytest.fixture
def pair(tmp_path):
    """A RunFile (LoadComp, two short segments) and a D-file of 16 disks on a
    square lattice in light contact; a test edits either before running."""
    positions = np.array([[0.5 + 0.999 * i, 0.5 + 0.999 * j, 0.0]
                          for i in range(SIDE) for j in range(SIDE)])  # fmt: skip
    n = SIDE * SIDE
    assembly = Assembly(kshape=1, dim=2, xcell=np.diag([0.999 * SIDE, 0.999 * SIDE, 1.0]),
                        shape_params=np.full((n, 1), 0.5), positions=positions,
                        orientations=np.zeros((n, 0)), source="lattice")  # fmt: skip
    write_dfile(tmp_path / "Dlattice", assembly)
    params, segments = read_runfile(LOADCOMP)
    segments[0].finalv, segments[1].finalv = 2.0, 5.0
    write_runfile(tmp_path / "Run", params, segments)
    return tmp_path / "Run", tmp_path / "Dlattice"


def edit_run(path, general=None, segment=None, **fields):
    params, segments = read_runfile(path)
    for key, value in (general or {}).items():
        setattr(params, key, value)
    for key, value in fields.items():
        setattr(segments[-1 if segment is None else segment], key, value)
    write_runfile(path, params, segments)


def edit_line(path, number, text):
    lines = path.read_text().splitlines()
    lines[number - 1] = text
    path.write_text("\n".join(lines) + "\n")


def run(runfile, startfile, out):
    result = CliRunner().invoke(main, ["run", str(runfile), str(startfile), "--out", str(out)])
    # an error is a message and an exit code, never an exception out of the command
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    return result


def refused(result, *words):
    assert result.exit_code == 2, result.output
    message = result.output.strip().splitlines()[-1]
    assert message.startswith("oval: error: ")
    for word in words:
        assert word in message, message
    return message


GENERAL_CASES = [
    ({"kn": 5e-324}, ("field 'kn'", "under- or overflow")),
    ({"dt": 1e-200}, ("field 'dt'", "under- or overflow")),
    ({"dt": 1e308}, ("field 'dt'", "under- or overflow")),
    ({"sep": 1e4}, ("field 'sep'", "half the cell width")),
    ({"iupdtm": 2**63}, ("line 10", "field 'iupdtm'", "at most 15 digits")),
]


@pytest.mark.parametrize("general, words", GENERAL_CASES)
def test_extreme_general_values_are_one_line_errors(tmp_path, pair, general, words):
    """Each of these was a traceback, a hang or a nonsense message
    ("exceeds the maximum advised time step 0.00000E+00")."""
    runfile, startfile = pair
    edit_run(runfile, general)
    message = refused(run(runfile, startfile, tmp_path / "out"), str(runfile), *words)
    assert "0.00000E+00" not in message


SEGMENT_CASES = [
    ({"finalv": 1e20}, ("line 36", "field 'finalv'", "more than a run can take")),
    ({"icontr": "000000", "defrat": (0.0, -1.0, 0.0, 0.0, 0.0, 0.0)},
     ("line 36", "field 'rate_22'", "shrink the cell to nothing")),
    ({"igoal": 21, "defrat": (0.0,) * 6, "icontr": "010000", "finalv": -1.0},
     ("line 36", "field 'igoal'", "never end")),
    ({"igoal": 30}, ("line 36", "field 'igoal'", "component 33")),
]  # fmt: skip


@pytest.mark.parametrize("fields, words", SEGMENT_CASES)
def test_every_segment_is_checked_before_the_first_step(tmp_path, pair, fields, words):
    """The error is in the last segment: it is reported before the first
    step, so no output file is begun (item 12)."""
    runfile, startfile = pair
    edit_run(runfile, **fields)
    refused(run(runfile, startfile, tmp_path / "out"), *words)
    assert not (tmp_path / "out" / "ARun.txt").exists()


def test_particles_the_kernels_cannot_take_are_refused_naming_their_line(tmp_path, pair):
    runfile, startfile = pair
    original = startfile.read_text()
    cases = [
        ("  5.0E-01  1.0E+20  1.0E+00", ("line 5", "field 'x'", "cell widths from the cell")),
        ("  1.0E-300  0.5E+00  0.5E+00", ("line 5", "field 'radius'", "below 10^-6")),
        ("  1.0E-120  0.5E+00  0.5E+00", ("line 5", "field 'radius'", "below 10^-6")),
        ("  1.0E+06  0.5E+00  0.5E+00", ("line 5", "field 'radius'", "typing error")),
    ]
    for text, words in cases:
        startfile.write_text(original)
        edit_line(startfile, 5, text)
        refused(run(runfile, startfile, tmp_path / "out"), str(startfile), *words)


def test_a_cell_of_no_size_is_refused_naming_line_2(tmp_path, pair):
    """A spacing of 5e-324 divided by zero in the neighbour search (found by
    the fuzz harness)."""
    runfile, startfile = pair
    lines = startfile.read_text().splitlines()
    tokens = lines[1].split()
    tokens[1] = "5e-324"
    lines[1] = "  ".join(tokens)
    startfile.write_text("\n".join(lines) + "\n")
    refused(run(runfile, startfile, tmp_path / "out"), "line 2", "field 'xcell'", "ordinary size")


def test_a_particle_written_twice_is_refused_naming_both_lines(tmp_path, pair):
    """Coincident centres have no contact normal: the twins passed through
    each other and the void ratio fell (item 4)."""
    runfile, startfile = pair
    lines = startfile.read_text().splitlines()
    lines.insert(6, lines[5])
    lines[1] = lines[1].replace(f"{SIDE * SIDE:6d}", f"{SIDE * SIDE + 1:6d}", 1)
    startfile.write_text("\n".join(lines) + "\n")
    assert read_dfile(startfile).n == SIDE * SIDE + 1
    refused(run(runfile, startfile, tmp_path / "out"), "particle 3", "line 6", "line 7",
            "same centre")  # fmt: skip


def test_start_files_with_a_byte_order_mark_or_in_oval_binary(tmp_path, pair):
    runfile, startfile = pair
    bom = tmp_path / "Dbom"
    bom.write_bytes(b"\xef\xbb\xbf" + startfile.read_bytes())
    assert read_dfile(bom).n == SIDE * SIDE  # was: kshape '\ufeff1'
    binary = tmp_path / "Dbinary"
    binary.write_bytes(b"\x0c\x00\x00\x00" + bytes(12) + b"\x0c\x00\x00\x00")
    refused(run(runfile, binary, tmp_path / "o1"), "OVAL (Fortran unformatted)", "iend = 1")
    edit_run(runfile, {"istart": 3})
    refused(run(runfile, binary, tmp_path / "o2"), "OVAL (Fortran unformatted)", "iend = 1")


@pytest.mark.parametrize("line, text, field", [
    (2, " ２      : algori", "algori"),
    (17, " ०.३    : frict", "frict"),
])  # fmt: skip
def test_non_ascii_digits_are_not_numbers(tmp_path, pair, line, text, field):
    runfile, startfile = pair
    edit_line(runfile, line, text)
    refused(run(runfile, startfile, tmp_path / "out"), f"line {line}", f"field '{field}'")


def test_oval_segment_lines_that_end_at_iflexc_read_as_zeros(tmp_path, pair):
    runfile, startfile = pair
    lines = runfile.read_text().splitlines()
    short = lines[-1].split()[:13]
    lines[-1] = " ".join(short)
    runfile.write_text("\n".join(lines) + "\n")
    params, segments = read_runfile(runfile)
    assert (segments[-1].imicro, segments[-1].defdot, segments[-1].iplot) == (0, 0.0, 0)
    result = run(runfile, startfile, tmp_path / "out")
    assert result.exit_code == 0, result.output


@pytest.fixture
def toml_scene(tmp_path, pair):
    runfile, startfile = pair
    result = CliRunner().invoke(main, ["convert", str(runfile), str(startfile), "-o",
                                       str(tmp_path / "scene.toml")])  # fmt: skip
    assert result.exit_code == 0, result.output
    return tmp_path / "scene.toml"


@pytest.mark.parametrize("table, words", [
    ('[plugin_params."control.servo"]\ngain = 1e300', ("gain", "in (0, 1]", "1e+300")),
    ('[plugin_params."control.servo"]\ngain = -1', ("gain", "in (0, 1]", "-1")),
    ('[plugin_params."control.servo"]\ngain = "0.5"', ("gain", "got '0.5'")),
    ('[plugin_params."control.servo"]\ngian = 0.5', ("no parameter 'gian'", "did you mean gain?")),
    ('[plugin_params."contact.linaer"]\nkn = 2.0',
     ("contact.linaer", "did you mean contact.linear?")),
])  # fmt: skip
def test_plugin_params_are_checked_and_typos_named(tmp_path, toml_scene, table, words):
    """gain = 1e300 ran to exit 0 with an energy residual of 0.59, gain = -1
    with psi 1.33, and typos were ignored (item 7)."""
    toml_scene.write_text(toml_scene.read_text() + "\n" + table + "\n")
    result = CliRunner().invoke(main, ["run", str(toml_scene), "--out", str(tmp_path / "out")])
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    refused(result, str(toml_scene), "plugin_params", *words)


def run_with_file_limit(tmp_path, runfile, startfile, limit, *extra):
    """``oval run`` where no file may grow beyond ``limit`` bytes: what a full
    disk does to a run's writes (RLIMIT_FSIZE, with SIGXFSZ ignored, makes
    each write past it fail as ENOSPC does)."""
    import resource
    import signal
    import subprocess
    import sys

    def limited():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    command = [sys.executable, "-m", "oval_core.cli", "run", str(runfile), str(startfile),
               "--out", str(tmp_path / "out"), *extra]  # fmt: skip
    return subprocess.run(command, capture_output=True, text=True, preexec_fn=limited,
                          timeout=300)  # fmt: skip


@pytest.mark.parametrize("limit, long", [(3000, False), (6000, True)])
def test_a_full_disk_stops_the_run_with_whole_files(tmp_path, pair, limit, long):
    """A full disk left an A-file ending in half a row, a segfault while an
    HDF5 or C-file write was pending, and a .tmp behind (item 5). Now: one
    line, exit 3, every file ends at a whole record, no temporary file."""
    from oval_plugins.writer_afile.afile import read_afile
    from oval_plugins.writer_bfile.bfile import read_bfile

    runfile, startfile = pair
    edit_run(runfile, {"iend": 3}, segment=0, ipts=1)
    if long:  # the A-file fills up in the middle of the run, not the end file
        edit_run(runfile, ipts=1, finalv=50.0)
    # the compiled kernel in numba's cache first: its files would not fit either
    warm = CliRunner().invoke(main, ["run", str(runfile), str(startfile), "--out",
                                     str(tmp_path / "warm")])  # fmt: skip
    assert warm.exit_code == 0, warm.output
    result = run_with_file_limit(tmp_path, runfile, startfile, limit)
    assert result.returncode == 3, result.stderr
    assert "Traceback" not in result.stderr
    assert result.stderr.strip().count("\n") == 0 and "oval: error:" in result.stderr
    out = tmp_path / "out"
    header, columns = read_afile(out / "ARun.txt")
    assert (out / "ARun.txt").read_bytes().endswith(b"\n")
    assert len(read_bfile(out / "BRun")["timer"]) >= len(columns["timer"]) - 1
    assert not [p.name for p in out.iterdir() if p.name.endswith(".tmp")]


def test_a_full_disk_under_an_hdf5_archive_is_one_line_not_a_crash(tmp_path, pair):
    """The HDF5 library failing a write crashed the process (segfault) as it
    shut down."""
    runfile, startfile = pair
    warm = CliRunner().invoke(main, ["run", str(runfile), str(startfile), "--out",
                                     str(tmp_path / "warm"), "--with", "writer.hdf5"])  # fmt: skip
    assert warm.exit_code == 0, warm.output
    result = run_with_file_limit(tmp_path, runfile, startfile, 12000, "--with", "writer.hdf5")
    assert result.returncode == 3, result.stderr
    assert result.stderr.strip().count("\n") == 0, result.stderr
    assert "Run.h5: the archive could not be written" in result.stderr


def test_fields_oval_reads_but_does_not_act_on_are_named(tmp_path, pair):
    """iout(2) = 1 made no layer files and said nothing (item 8)."""
    runfile, startfile = pair
    edit_run(runfile, {"iout2": 1, "idef": 1}, ipts2=3)
    result = run(runfile, startfile, tmp_path / "out")
    assert result.exit_code == 0, result.output
    assert "iout(2) = 1 asks for files of the deformation in layers" in result.output
    assert "idef = 1" in result.output and "segment 2 (line 36): ipts2 = 3" in result.output
    assert result.output.count("does not act on") == 3
    edit_run(runfile, {"iout2": 0, "idef": 0}, ipts2=0)
    assert "does not act on" not in run(runfile, startfile, tmp_path / "clean").output


def test_a_start_with_a_deep_overlap_is_warned_of(tmp_path, pair):
    """One pair 30 % into each other ran to exit 0 without a word (item 8)."""
    runfile, startfile = pair
    lines = startfile.read_text().splitlines()
    first = read_dfile(startfile)
    x, y = first.positions[1, :2]
    lines[4] = f"  5.0E-01  {x:.17E}  {y - 0.15:.17E}"  # particle 2, line 5
    startfile.write_text("\n".join(lines) + "\n")
    result = run(runfile, startfile, tmp_path / "out")
    assert "start 30% of the smaller radius into each other" in result.output, result.output


@pytest.mark.parametrize("old, new, words", [
    ('contact = "linear"', 'contact = "."', ("scene.toml", "unknown plugin 'contact..'")),
    ('name = "Run"', 'name = "../../elsewhere/Run"', ("scene.toml", "field 'name'", "plain file")),
])  # fmt: skip
def test_toml_scene_names_are_checked_naming_the_file(tmp_path, toml_scene, old, new, words):
    """contact = "." named no file; a name with / wrote outside --out (item 13)."""
    toml_scene.write_text(toml_scene.read_text().replace(old, new, 1))
    result = CliRunner().invoke(main, ["run", str(toml_scene), "--out", str(tmp_path / "out")])
    refused(result, *words)
    assert not (tmp_path.parent / "elsewhere").exists()


def test_a_goal_behind_its_rate_is_refused_when_its_segment_starts(tmp_path, pair):
    """F22 shrinks at rate_22 < 0; a goal of F22 = 1.1 would never be met
    and the run went on without limit (item 11)."""
    runfile, startfile = pair
    edit_run(runfile, igoal=20, finalv=1.1)
    refused(run(runfile, startfile, tmp_path / "out"), "line 36", "field 'finalv'",
            "rate_22 = -5e-07 moves it away")  # fmt: skip
    edit_run(runfile, igoal=20, finalv=0.99999)  # reached after 20 time units
    assert run(runfile, startfile, tmp_path / "ok").exit_code == 0


def test_a_stress_goal_the_assembly_cannot_reach_stops_the_run(tmp_path, pair):
    """A tensile sigma_11 goal on cohesionless disks: the servo pulls the
    cell apart for ever; the run stopped only when killed (item 11)."""
    runfile, startfile = pair
    edit_run(runfile, icontr="100000", defrat=(1e-4, 0.0, 0.0, 0.0, 0.0, 0.0), igoal=11,
             finalv=1e-3, ipts=20)  # fmt: skip
    result = run(runfile, startfile, tmp_path / "out")
    assert result.exit_code == 3, result.output
    message = result.output.strip().splitlines()[-1]
    assert "segment 2 (line 36) has taken" in message and "cannot follow" in message
