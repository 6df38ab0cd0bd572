"""boundary.tight_fitting refuses an assembly it cannot bound: a gas of
disks (no contacts, so no load-bearing framework and no string of
contacting particles around it) is a one-line error naming the RunFile,
the segment's line and ``iflexc`` (issue 12's bad-input check), and the
run writes no end files from a half-made boundary."""

from __future__ import annotations

from pathlib import Path

from click.testing import CliRunner

from oval_core.cli import main
from oval_core.formats.dfile import read_dfile, write_dfile

REPO = Path(__file__).resolve().parents[3]


def test_a_gas_has_no_framework_to_bound(tmp_path):
    dense = read_dfile(REPO / "samples/startfiles/Dcircles_1000")
    gas = dense
    gas.xcell = dense.xcell * 2.0  # the cell twice as wide and high: no disk touches another
    gas.positions = dense.positions * 2.0
    start = tmp_path / "Dgas_1000"
    write_dfile(start, gas)
    runfile = REPO / "samples/runfiles/TightBiaxial"
    result = CliRunner().invoke(main, ["run", str(runfile), str(start), "--out",
                                       str(tmp_path / "out")])  # fmt: skip
    assert result.exit_code == 2, result.output
    message = result.output.strip().splitlines()[-1]
    assert str(runfile) in message and "line 36" in message and "iflexc" in message
    assert "no load-bearing framework" in message
    assert not (tmp_path / "out" / "ETightBiaxial").exists()


def test_the_platen_sample_breaks_the_cell_into_one_ring(tmp_path):
    """samples/runfiles/TightPlatenBiaxial (the issue's biaxial test: rough
    platens top and bottom, membranes at the sides, iflexc = 21 on line 36)
    reads as the manual lays a RunFile out and, once its break segment
    starts, bounds the sample by one ring; the screen says so."""
    from oval_core.api import read_runfile
    from oval_core.formats.runfile import write_runfile

    runfile = REPO / "samples/runfiles/TightPlatenBiaxial"
    params, segments = read_runfile(runfile)[:2]
    assert [s.iflexc for s in segments] == [0, 21, 0, 0]
    segments[1].finalv, segments[1].ipts = 20.0, 10
    write_runfile(tmp_path / "Short", params, segments[:2])
    result = CliRunner().invoke(main, ["run", str(tmp_path / "Short"),
                                       str(REPO / "samples/startfiles/Dcircles_1000"),
                                       "--out", str(tmp_path / "out")])  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "on the four sides (segment 2): a ring of" in result.output
