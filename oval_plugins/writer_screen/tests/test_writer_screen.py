"""Screen output: start summary, diagnostic table, run end, progress bar on a terminal."""

from __future__ import annotations

import io
import sys
from types import SimpleNamespace

import pytest

import oval_core
from oval_core.api import RunParameters
from oval_core.testing import WriterSpec, parametrize_with_checks
from oval_plugins.writer_screen import ScreenWriter, table_header, table_row
from oval_plugins.writer_screen import plugin as screen_plugin

# The manual's example (§11), less the interactive prompts.
SUMMARY_START = {
    "shape_label": "Spherical, 3D particles",
    "n": 1800,
    "void_ratio": 0.535828,
    "solids_fraction": 0.651115,
    "porosity": 0.348885,
    "volume": 2248.245,
    "contacts": 5130,
    "overlap_ratio": 3.186e-4,
    "dt": 1.0,
    "dt_max": 1.25,
    "mass": 9.76563,
    "warnings": [
        "The input value of rho was 0.\nA mass will be automatically assigned.",
        "The input value of dt was 0.\nA time step will be automatically assigned.",
    ],
}

EXPECTED_START = f"""\
Program oval: version oval-{oval_core.__version__}
RunFile: LoadComp
StartFile: Dsphere_1800

**** Warning ****.
* The input value of rho was 0.
* A mass will be automatically assigned.

**** Warning ****.
* The input value of dt was 0.
* A time step will be automatically assigned.

Your time step is: 1.00000E+00
The maximum advised time step is: 1.25000E+00

The assigned particle mass is: 9.76563E+00

Spherical, 3D particles

Number of particles = 1800
Initial void ratio = 0.535828
Initial solids fraction = 0.651115
Initial porosity = 0.348885
Volume of the cell = 2.248245E+03

Initial number of contacts = 5130
Average ratio of overlap/diameter = 3.186E-04

Some diagnostic information during this run:

 iout      timer istep  nupd    ipt2 xloops      chi1      chi2       psi sweep
"""

# Three rows of the manual's example table (its row 6 has xloops 2.9).
RECORDS = [
    dict(iout=0, timer=0.0, istep=1, nupd=1, ipt2=18108, xloops=1.0, chi1=0.0, chi2=0.0,
         psi=0.0, sweep=0.0, step_count=0),
    dict(iout=1, timer=2.0, istep=1, nupd=1, ipt2=18108, xloops=21.5, chi1=1.10e-2,
         chi2=7.73e-3, psi=0.0, sweep=0.0, step_count=2),
    dict(iout=6, timer=58.0, istep=2, nupd=2, ipt2=18109, xloops=2.94, chi1=2.42e-3,
         chi2=1.77e-3, psi=-3.68e-6, sweep=0.0, step_count=58),
]  # fmt: skip
EXPECTED_ROWS = [
    "    0 0.0000E+00     1     1   18108    1.0  0.00E+00  0.00E+00  0.00E+00  0.00",
    "    1 2.0000E+00     1     1   18108   21.5  1.10E-02  7.73E-03  0.00E+00  0.00",
    "    6 5.8000E+01     2     2   18109    2.9  2.42E-03  1.77E-03 -3.68E-06  0.00",
]

SUMMARY_END = {
    "wall_time": 12.3456,
    "steps": 1000,
    "particle_steps_per_s": 1.5e5,
    "chi1": 1.0e-3,
    "chi2": 2.0e-3,
    "psi": 3.0e-6,
    "energy_residual": 1.2e-3,
    "stopped": None,
}
EXPECTED_END = """
Run finished
Wall time (s)                      = 12.346
Time steps                         = 1000
Particle-steps per second          = 1.5000E+05
chi1                               = 1.000E-03
chi2                               = 2.000E-03
psi (stress-control error)         = 3.000E-06
Energy balance residual (relative) = 1.200E-03
"""


def fake_run(tmp_path, summary_start=None, progress_total=None) -> SimpleNamespace:
    scene = SimpleNamespace(
        name="LoadComp", runfile="LoadComp", startfile="Dsphere_1800", params=RunParameters()
    )
    return SimpleNamespace(
        out_dir=tmp_path, dim=3, scene=scene, n=1800, dt=1.0,
        summary_start=SUMMARY_START if summary_start is None else summary_start,
        progress_total=progress_total,
    )  # fmt: skip


def run_all(writer, run, summary=SUMMARY_END):
    writer.oval_run_start(run=run)
    for record in RECORDS:
        writer.oval_output(run=run, record=record)
    writer.oval_run_end(run=run, summary=summary)


def test_whole_screen_output(tmp_path, capsys):
    run_all(ScreenWriter(), fake_run(tmp_path))
    out, err = capsys.readouterr()
    assert out == EXPECTED_START + "\n".join(EXPECTED_ROWS) + "\n" + EXPECTED_END
    assert err == ""  # not a terminal: no progress bar
    assert "\x1b" not in out


def test_table_columns_line_up():
    header = table_header()
    for record, expected in zip(RECORDS, EXPECTED_ROWS, strict=True):
        row = table_row(record)
        assert row == expected
        assert len(row) == len(header) == 79  # fits an 80-column terminal
        # every value ends in the column where its label ends
        ends_header = [
            i for i, c in enumerate(header) if c != " " and header[i + 1 : i + 2] in ("", " ")
        ]
        ends_row = [i for i, c in enumerate(row) if c != " " and row[i + 1 : i + 2] in ("", " ")]
        assert ends_row == ends_header


def test_run_stopped_and_missing_items(tmp_path, capsys):
    summary = dict(SUMMARY_END, stopped="kinetic energy ran away at step 812", energy_residual=None)
    run = fake_run(tmp_path, summary_start={"n": 12, "dt": 0.5, "mass": None, "warnings": []})
    writer = ScreenWriter()
    writer.oval_run_start(run=run)
    writer.oval_run_end(run=run, summary=summary)
    out = capsys.readouterr().out
    assert "Number of particles = 12\n" in out
    assert "Your time step is: 5.00000E-01\n" in out
    assert "assigned particle mass" not in out
    assert "maximum advised" not in out
    assert "\nRun stopped: kinetic energy ran away at step 812\n" in out
    assert "Run finished" not in out
    assert "Energy balance residual (relative) = n/a\n" in out


class FakeTerminal(io.StringIO):
    def isatty(self) -> bool:
        return True


@pytest.mark.parametrize("total", [None, 100.0])
def test_progress_bar_on_a_terminal_stderr(tmp_path, capsys, monkeypatch, total):
    terminal = FakeTerminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    writer = ScreenWriter()
    run = fake_run(tmp_path, progress_total=total)
    writer.oval_run_start(run=run)
    progress, task = writer._progress[id(run)]
    for record in RECORDS:
        writer.oval_output(run=run, record=record)
    state = progress.tasks[0]
    assert state.description == "segment 2"
    assert state.completed == 58
    assert state.total == total
    writer.oval_run_end(run=run, summary=SUMMARY_END)
    assert writer._progress == {}
    assert progress.live.is_started is False
    out = capsys.readouterr().out  # stdout is not a terminal: the table is untouched
    assert out == EXPECTED_START + "\n".join(EXPECTED_ROWS) + "\n" + EXPECTED_END
    assert "segment" in terminal.getvalue()


def test_plugin_object_is_what_the_registry_loads_and_its_hooks_match_the_specs():
    """The registry's ``writer.screen`` is this object, and pluggy accepts its
    hook implementations against oval_core/hookspecs.py (a misspelt hook or
    argument name is refused)."""
    import pluggy

    from oval_core import hookspecs
    from oval_core.registry import Registry
    from oval_plugins.writer_screen import plugin

    assert Registry().load("writer", "screen") is plugin
    manager = pluggy.PluginManager("oval")
    manager.add_hookspecs(hookspecs)
    manager.register(plugin, name="writer.screen")
    manager.check_pending()
    assert manager.get_hookcallers(plugin)


# ------------------------------------------------------------ conformance
@parametrize_with_checks([WriterSpec(screen_plugin, stdout=True)])
def test_conformance(spec, check):
    """The kit's writer checks: the table reaches standard output, and a run
    stopped by an error still ends cleanly."""
    check(spec)


def test_a_warning_given_mid_run_is_printed_above_the_next_row(tmp_path, capsys):
    """A run's warnings after its start (tight-fitting boundaries made at a
    segment's start, with what the cut left outside the strings) reach the
    screen once, above the next table row; a run without any prints none."""
    writer = ScreenWriter()
    run = fake_run(tmp_path)
    run.warnings = []
    writer.oval_run_start(run=run)
    writer.oval_output(run=run, record=RECORDS[0])
    run.warnings.append("Tight-fitting boundaries on the x1 faces: 3 particles left outside")
    writer.oval_output(run=run, record=RECORDS[1])
    writer.oval_output(run=run, record=RECORDS[2])
    writer.oval_run_end(run=run, summary=SUMMARY_END)
    out = capsys.readouterr().out
    assert out.count("3 particles left outside") == 1
    assert out.index("3 particles left outside") < out.index(EXPECTED_ROWS[1])
    assert out.index(EXPECTED_ROWS[0]) < out.index("3 particles left outside")
