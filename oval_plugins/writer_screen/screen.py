"""Screen output (manual §11): the start-of-run summary, the diagnostic table
printed every ``ipts`` steps, and a run-end block.

Everything is plain text on ``sys.stdout``. When ``sys.stderr`` is a
terminal, a ``rich`` progress bar (segment number, fraction of the run done)
runs on stderr; otherwise there is none, so redirected output stays clean.
"""

from __future__ import annotations

import re
import sys

import fortranformat as ff
from rich.console import Console
from rich.progress import (
    BarColumn,
    Progress,
    TaskProgressColumn,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

from oval_core.api import WriterPlugin, hookimpl
from oval_core.api import __version__ as oval_version

#: The diagnostic table (manual §11): (record key, column label, width, format).
TABLE_COLUMNS = (
    ("iout", "iout", 5, "d"),
    ("timer", "timer", 11, ".4E"),
    ("istep", "istep", 6, "d"),
    ("nupd", "nupd", 6, "d"),
    ("ipt2", "ipt2", 8, "d"),
    ("xloops", "xloops", 7, ".1f"),
    ("chi1", "chi1", 10, ".2E"),
    ("chi2", "chi2", 10, ".2E"),
    ("psi", "psi", 10, ".2E"),
    ("sweep", "sweep", 6, ".2f"),
)
#: 79 characters: a row fits an 80-column terminal without wrapping.
TABLE_WIDTH = sum(width for _, _, width, _ in TABLE_COLUMNS)
_INTEGER_KEYS = {key for key, _, _, fmt in TABLE_COLUMNS if fmt == "d"}


def _echo(text: str = "") -> None:
    # sys.stdout looked up at each call: rich may stand in for it while a bar runs
    print(text, file=sys.stdout, flush=True)


def _is_terminal(stream) -> bool:
    isatty = getattr(stream, "isatty", None)
    try:
        return bool(isatty and isatty())
    except (ValueError, OSError):  # a closed stream
        return False


def fortran_style(template: str, value) -> str:
    """Format like OVAL's Fortran: E descriptors round halves away from zero
    (Python rounds them to even: 9.765625 gives 9.76562E+00, OVAL 9.76563E+00)."""
    match = re.search(r"\{:\.(\d+)E\}", template)
    if match is None:
        return template.format(value)
    digits = int(match.group(1))
    text = ff.FortranRecordWriter(f"(1pe{digits + 8}.{digits})").write([float(value)]).strip()
    return template[: match.start()] + text + template[match.end() :]


def warning_block(message: str) -> list[str]:
    """A warning as OVAL prints it: a banner and one ``* `` line per line of text."""
    return ["**** Warning ****."] + [f"* {line}" for line in str(message).splitlines()]


def start_lines(run) -> list[str]:
    """The start-of-run summary, from ``run.summary_start``; missing items are skipped."""
    info = dict(getattr(run, "summary_start", None) or {})
    scene = run.scene
    lines = [f"Program oval: version oval-{oval_version}"]
    runfile = getattr(scene, "runfile", "") or scene.name
    startfile = getattr(scene, "startfile", "")
    lines.append(f"RunFile: {runfile}")
    if startfile:
        lines.append(f"StartFile: {startfile}")
    lines.append("")
    for message in info.get("warnings") or []:
        lines += warning_block(message) + [""]

    def add(template: str, key: str) -> bool:
        value = info.get(key)
        if value is None:
            return False
        lines.append(fortran_style(template, value))
        return True

    group = [
        add("Your time step is: {:.5E}", "dt"),
        add("The maximum advised time step is: {:.5E}", "dt_max"),
    ]
    if any(group):
        lines.append("")
    if add("The assigned particle mass is: {:.5E}", "mass"):
        lines.append("")
    if add("{}", "shape_label"):
        lines.append("")
    group = [
        add("Number of particles = {:d}", "n"),
        add("Initial void ratio = {:.6f}", "void_ratio"),
        add("Initial solids fraction = {:.6f}", "solids_fraction"),
        add("Initial porosity = {:.6f}", "porosity"),
        add("Volume of the cell = {:.6E}", "volume"),
    ]
    if any(group):
        lines.append("")
    group = [
        add("Initial number of contacts = {:d}", "contacts"),
        add("Average ratio of overlap/diameter = {:.3E}", "overlap_ratio"),
    ]
    if any(group):
        lines.append("")
    return lines


def table_header() -> str:
    return "".join(f"{label:>{width}}" for _, label, width, _ in TABLE_COLUMNS)


def table_row(record: dict) -> str:
    """One row of the diagnostic table; a missing item prints as 0."""
    cells = []
    for key, _, width, fmt in TABLE_COLUMNS:
        value = record.get(key, 0)
        value = int(value) if key in _INTEGER_KEYS else float(value)
        cells.append(f"{value:>{width}{fmt}}")
    return "".join(cells)


def _number(value, fmt: str) -> str:
    if value is None:
        return "n/a"
    return format(value, fmt)


def end_lines(summary: dict) -> list[str]:
    """The run-end block."""
    stopped = summary.get("stopped")
    lines = ["", f"Run stopped: {stopped}" if stopped else "Run finished"]
    items = (
        ("Wall time (s)", summary.get("wall_time"), ".3f"),
        ("Time steps", summary.get("steps"), "d"),
        ("Particle-steps per second", summary.get("particle_steps_per_s"), ".4E"),
        ("chi1", summary.get("chi1"), ".3E"),
        ("chi2", summary.get("chi2"), ".3E"),
        ("psi (stress-control error)", summary.get("psi"), ".3E"),
        ("Energy balance residual (relative)", summary.get("energy_residual"), ".3E"),
    )
    width = max(len(label) for label, _, _ in items)
    for label, value, fmt in items:
        if fmt == "d" and value is not None:
            value = int(value)
        lines.append(f"{label:<{width}} = {_number(value, fmt)}")
    return lines


class ScreenWriter(WriterPlugin):
    """Prints the §11 screen output to stdout; a progress bar on a terminal's stderr."""

    name = "screen"

    def __init__(self) -> None:
        self._progress: dict[int, tuple[Progress, int]] = {}
        self._warned: dict[int, int] = {}  # per run: how many of its warnings are shown

    def _new_warnings(self, run) -> None:
        """Warnings a run gave after its start (a boundary made mid-run, say),
        printed where they arose, above the next table row."""
        warnings = getattr(run, "warnings", None) or []
        shown = self._warned.get(id(run), 0)
        for message in warnings[shown:]:
            for line in warning_block(message):
                _echo(line)
        self._warned[id(run)] = len(warnings)

    @hookimpl
    def oval_run_start(self, run) -> None:
        for line in start_lines(run):
            _echo(line)
        self._warned[id(run)] = len(getattr(run, "warnings", None) or [])
        _echo("Some diagnostic information during this run:")
        _echo()
        _echo(table_header())
        if _is_terminal(sys.stderr):
            self._start_progress(run)

    def _start_progress(self, run) -> None:
        progress = Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            TaskProgressColumn(),
            TimeElapsedColumn(),
            TimeRemainingColumn(),
            console=Console(file=sys.stderr),
            transient=True,
            # table rows printed while the bar runs go above it, on the same
            # screen; stdout sent to a file is left alone
            redirect_stdout=_is_terminal(sys.stdout),
            redirect_stderr=False,
        )
        progress.start()
        total = getattr(run, "progress_total", None)
        task = progress.add_task("segment 1", total=float(total) if total else None)
        self._progress[id(run)] = (progress, task)

    @hookimpl
    def oval_output(self, run, record: dict) -> None:
        self._new_warnings(run)
        _echo(table_row(record))
        entry = self._progress.get(id(run))
        if entry is not None:
            progress, task = entry
            update = {"description": f"segment {int(record.get('istep', 1))}"}
            if record.get("step_count") is not None:
                update["completed"] = float(record["step_count"])
            progress.update(task, **update)

    @hookimpl
    def oval_run_end(self, run, summary: dict) -> None:
        entry = self._progress.pop(id(run), None)
        if entry is not None:
            entry[0].stop()
        self._new_warnings(run)
        self._warned.pop(id(run), None)
        for line in end_lines(summary):
            _echo(line)
