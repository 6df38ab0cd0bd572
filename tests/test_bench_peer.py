"""``oval bench throughput --peer lammps``: oval's figure, the peer's and their ratio."""

import importlib.util
import shutil

import pytest
from click.testing import CliRunner
from conftest import REPO

from oval_core.apps import peer_lammps
from oval_core.cli import main

DCIRCLES = REPO / "samples" / "startfiles" / "Dcircles_1000"

LOG = """LAMMPS (7 Jan 2022)
timestep 0.05
Loop time of 2.5 on 1 procs for 40 steps with 1000 atoms
Neighbor list builds = 3
"""


def bench(*args):
    return CliRunner().invoke(main, ["bench", "throughput", str(DCIRCLES), "--steps", "40",
                                     "--repeat", "1", *args])  # fmt: skip


def test_the_peer_s_figure_and_the_ratio_are_printed_beside_oval_s(monkeypatch):
    asked = {}

    def fake_peer(dfile, steps, mode, repeat, ranks):
        asked.update(dfile=dfile, steps=steps, mode=mode, ranks=ranks)
        return {"particle_steps_per_s": 1000 * steps / 2.5, "lammps_version": "7 Jan 2022"}

    monkeypatch.setattr(peer_lammps, "run_peer", fake_peer)
    result = bench("--peer", "lammps", "--peer-ranks", "2")
    assert result.exit_code == 0, result.output
    ours = float(result.output.split("particle-steps/s=")[1].split()[0])
    line = result.output.splitlines()[1]
    assert line.startswith("  lammps (2 ranks): particle-steps/s=1.600e+04")
    assert float(line.split("oval/lammps = ")[1]) == pytest.approx(ours / 1.6e4, rel=0.01)
    # the peer ran the same work: same file, same steps, the lateral sides fixed
    assert asked == {"dfile": str(DCIRCLES), "steps": 40, "mode": "oedo", "ranks": 2}


def test_each_thread_row_meets_the_peer_on_as_many_ranks(monkeypatch):
    """oval on N threads against LAMMPS on N MPI ranks: the same cores (issue 14:
    "ahead of LAMMPS with 2 MPI ranks")."""
    asked = []

    def fake_peer(dfile, steps, mode, repeat, ranks):
        asked.append(ranks)
        return {"particle_steps_per_s": 1000 * steps / 2.5, "lammps_version": "7 Jan 2022"}

    monkeypatch.setattr(peer_lammps, "run_peer", fake_peer)
    result = bench("--peer", "lammps", "--threads", "1,2")
    assert result.exit_code == 0, result.output
    assert asked == [1, 2]
    # (a cold kernel cache adds oval's one-line compile notice)
    lines = [line for line in result.output.splitlines() if not line.startswith("oval: ")]
    assert "threads=1 " in lines[0] and lines[1].startswith("  lammps (1 rank): ")
    assert "threads=2 " in lines[2] and lines[3].startswith("  lammps (2 ranks): ")


def test_a_missing_peer_is_said_and_oval_s_figure_still_printed(monkeypatch):
    monkeypatch.setattr(peer_lammps, "find_lmp", lambda: None)
    result = bench("--peer", "lammps")
    assert result.exit_code == 0, result.output
    assert "particle-steps/s=" in result.output.splitlines()[0]
    assert "lammps: no figure (LAMMPS binary 'lmp' not found" in result.output
    assert "oval/lammps" not in result.output


def test_the_peer_s_loop_time_is_read_from_its_log():
    figures = peer_lammps.parse_log(LOG)
    assert figures == {"loop_time_s": 2.5, "procs": 1, "steps": 40, "n": 1000,
                       "timestep": 0.05, "lammps_version": "7 Jan 2022",
                       "neighbor_list_builds": 3}  # fmt: skip
    with pytest.raises(RuntimeError, match="Loop time"):
        peer_lammps.parse_log("LAMMPS (7 Jan 2022)\nERROR: lost atoms\n")


@pytest.mark.skipif(shutil.which("lmp") is None or peer_lammps.peer_dir() is None
                    or importlib.util.find_spec("scipy") is None,
                    reason="LAMMPS (apt-get install lammps), ../shared/peers/lammps or scipy "
                    "(its packing.py converts the D-file) absent")  # fmt: skip
def test_lammps_runs_the_same_disks():
    row = peer_lammps.run_peer(DCIRCLES, steps=40, mode="oedo", repeat=1)
    assert "error" not in row, row.get("error")
    assert row["n"] == 1000 and row["steps"] == 40 and row["particle_steps_per_s"] > 0


def test_a_bare_name_is_one_of_oval_s_samples(monkeypatch):
    """The issue's own command names OVAL's samples bare: `oval bench throughput
    --peer lammps Dcircls_4008_2 Dsphere_1800`."""
    from conftest import reference_startfile

    reference_startfile("Dcircls_1002_2")  # skip (or fail in CI) without ../shared
    monkeypatch.setattr(peer_lammps, "find_lmp", lambda: None)
    result = CliRunner().invoke(main, ["bench", "throughput", "Dcircls_1002_2", "--steps", "20",
                                       "--repeat", "1", "--peer", "lammps"])  # fmt: skip
    assert result.exit_code == 0, result.output
    assert result.output.startswith("Dcircls_1002_2: n=1002 steps=20")
