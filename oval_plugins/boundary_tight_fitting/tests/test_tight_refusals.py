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
