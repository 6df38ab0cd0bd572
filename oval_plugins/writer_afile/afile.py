"""The A-file ``A<name>.txt``: macro-data for spreadsheets (manual §10.1).

A tab-separated text file:

1. a header block of ``key<TAB>value`` lines (:data:`HEADER_KEYS`);
2. one line of column labels, starting with ``timer``;
3. one row per output record (every ``ipts`` steps).

Columns: ``timer``, ``istep`` (segment number), the strains F − I
(``F11-1`` …, shears as ``F12`` …), the stresses (``S11`` …, compression
negative), ``ntacts``, the B-file quantities (:data:`BFILE_COLUMNS`) and then
any extra scalars that other plugins put in ``record["extra"]`` of the first
record (fabric and the like), in their insertion order. Floats are written
with ``repr`` (the shortest text that reads back to the same float).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from oval_core.api import WriterPlugin, hookimpl, whole_rows
from oval_core.api import __version__ as oval_version

#: The keys of the header block, in order.
HEADER_KEYS = (
    "title",
    "RunFile",
    "StartFile",
    "particles",
    "dim",
    "kn",
    "kratio",
    "frict",
    "dt",
    "version",
)
_TEXT_KEYS = {"title", "RunFile", "StartFile", "version"}

#: (label, row, column) of the strain and stress components written.
STRAIN_2D = (("F11-1", 0, 0), ("F22-1", 1, 1), ("F12", 0, 1))
STRAIN_3D = (
    ("F11-1", 0, 0),
    ("F22-1", 1, 1),
    ("F33-1", 2, 2),
    ("F12", 0, 1),
    ("F13", 0, 2),
    ("F23", 1, 2),
)
STRESS_2D = (("S11", 0, 0), ("S22", 1, 1), ("S12", 0, 1))
STRESS_3D = (
    ("S11", 0, 0),
    ("S22", 1, 1),
    ("S33", 2, 2),
    ("S12", 0, 1),
    ("S13", 0, 2),
    ("S23", 1, 2),
)
#: The B-file quantities (manual §10.3), after ``ntacts``.
BFILE_COLUMNS = (
    "knrgy",
    "pnrgy",
    "chi1",
    "chi2",
    "chi3",
    "chi4",
    "psi",
    "viscbt",
    "viscct",
    "slidet",
    "work1t",
    "xloops",
)
_INT_COLUMNS = {"istep", "ntacts"}


def standard_columns(dim: int) -> list[str]:
    """The column labels of an A-file before any extra columns."""
    if dim not in (2, 3):
        raise ValueError(f"an A-file is 2D or 3D, not dim={dim!r}")
    strain = STRAIN_2D if dim == 2 else STRAIN_3D
    stress = STRESS_2D if dim == 2 else STRESS_3D
    return [
        "timer",
        "istep",
        *(label for label, _, _ in strain),
        *(label for label, _, _ in stress),
        "ntacts",
        *BFILE_COLUMNS,
    ]


def _clean(text) -> str:
    """A cell's text without the tabs and line breaks that would break the table."""
    return str(text).replace("\t", " ").replace("\r", " ").replace("\n", " ")


def _number(value) -> str:
    if value is None:
        return ""
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        return str(int(value))
    return repr(float(value))


def header_lines(run) -> list[str]:
    """The ``key<TAB>value`` lines of the header block."""
    params = run.scene.params
    values = {
        "title": params.title,
        "RunFile": Path(str(getattr(run.scene, "runfile", "") or run.scene.name)).name,
        "StartFile": Path(str(getattr(run.scene, "startfile", "") or "")).name,
        "particles": int(run.n),
        "dim": int(run.dim),
        "kn": float(params.kn),
        "kratio": float(params.kratio),
        "frict": float(params.frict),
        "dt": float(run.dt),
        "version": f"oval-{oval_version}",
    }
    lines = []
    for key in HEADER_KEYS:
        value = values[key]
        text = _clean(value) if key in _TEXT_KEYS else _number(value)
        lines.append(f"{key}\t{text}")
    return lines


def record_row(dim: int, record: dict, extra_labels: list[str]) -> list[str]:
    """The cells of one data row, in the order of the column labels."""
    defout = np.asarray(record["defout"], dtype=float)
    stress = np.asarray(record["stress"], dtype=float)
    strain = STRAIN_2D if dim == 2 else STRAIN_3D
    stress_parts = STRESS_2D if dim == 2 else STRESS_3D
    cells = [_number(float(record["timer"])), _number(int(record["istep"]))]
    cells += [_number(defout[i, j]) for _, i, j in strain]
    cells += [_number(stress[i, j]) for _, i, j in stress_parts]
    cells.append(_number(int(record["ntacts"])))
    cells += [_number(float(record[key])) for key in BFILE_COLUMNS]
    extra = record.get("extra", {}) or {}
    # a value missing from a later record is an empty cell
    cells += [
        _number(None if extra.get(label) is None else float(extra[label])) for label in extra_labels
    ]
    return cells


class AFileWriter(WriterPlugin):
    """Writes ``A<name>.txt`` in ``run.out_dir``."""

    name = "afile"

    def __init__(self) -> None:
        # per run: [file, dim, extra labels or None before the label line is written]
        self._open: dict[int, list] = {}

    @staticmethod
    def path_for(run) -> Path:
        return Path(run.out_dir) / f"A{run.scene.name}.txt"

    def _write_labels(self, entry: list, record: dict | None) -> None:
        handle, dim, _ = entry
        extra = list((record or {}).get("extra", {}) or {})
        standard = standard_columns(dim)
        clash = [label for label in extra if label in standard]
        if clash:
            raise ValueError(
                f"writer.afile: extra column(s) {', '.join(clash)} have the name of a "
                "standard A-file column; give them another label"
            )
        entry[2] = extra
        handle.write("\t".join(standard + [_clean(label) for label in extra]) + "\n")

    @hookimpl
    def oval_run_start(self, run) -> None:
        path = self.path_for(run)
        path.parent.mkdir(parents=True, exist_ok=True)
        records = getattr(run, "resume_records", None)
        if records is not None and path.exists():
            # a resumed run: keep the head and the records written up to the
            # restart state, drop any written after it, and go on appending
            lines = keep_lines(path, len(HEADER_KEYS) + (1 + records if records else 0))
            handle = open(path, "a", encoding="utf-8", newline="\n")
            labels = None
            if records and len(lines) > len(HEADER_KEYS):
                labels = lines[len(HEADER_KEYS)].rstrip("\n").split("\t")
                labels = labels[len(standard_columns(int(run.dim))) :]
            self._open[id(run)] = [handle, int(run.dim), labels]
            return
        handle = open(path, "w", encoding="utf-8", newline="\n")
        handle.write("\n".join(header_lines(run)) + "\n")
        handle.flush()
        # the label line waits for the first record, which says the extra columns
        self._open[id(run)] = [handle, int(run.dim), None]

    @hookimpl
    def oval_output(self, run, record: dict) -> None:
        entry = self._open.get(id(run))
        if entry is None:
            raise RuntimeError("writer.afile: oval_output called before oval_run_start")
        if entry[2] is None:
            self._write_labels(entry, record)
        handle, dim, extra_labels = entry
        whole_rows(handle, "\t".join(record_row(dim, record, extra_labels)) + "\n", record)

    @hookimpl
    def oval_run_end(self, run, summary: dict) -> None:
        entry = self._open.pop(id(run), None)
        if entry is None:
            return
        if entry[2] is None:  # no record came: still leave a complete table head
            self._write_labels(entry, None)
        entry[0].close()


def keep_lines(path: Path, count: int) -> list[str]:
    """Cut the file at ``path`` after its first ``count`` lines (a resumed run
    drops what the stopped one wrote after its restart state); return them."""
    import os

    with open(path, "rb") as handle:
        lines = handle.readlines()[:count]
    os.truncate(path, sum(len(line) for line in lines))
    return [line.decode("utf-8") for line in lines]


def _parse_header_value(key: str, text: str):
    if key in _TEXT_KEYS:
        return text
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def read_afile(path: str | Path) -> tuple[dict, dict[str, np.ndarray]]:
    """Read an A-file: ``(header, columns)``.

    ``header`` maps each header key to its value (numbers parsed, names and
    title kept as text); ``columns`` maps each column label to an array, one
    entry per row: ``istep`` and ``ntacts`` as int64, the rest float64 (an
    empty cell reads as NaN).
    """
    path = Path(path)
    header: dict = {}
    labels: list[str] | None = None
    rows: list[list[str]] = []
    with open(path, encoding="utf-8") as handle:
        for number, line in enumerate(handle, start=1):
            cells = line.rstrip("\n").split("\t")
            if labels is None:
                if cells[0] == "timer":
                    labels = cells
                elif len(cells) >= 2:
                    header[cells[0]] = _parse_header_value(cells[0], "\t".join(cells[1:]))
                elif cells[0].strip():
                    raise ValueError(f"{path}: line {number}: expected 'key<TAB>value'")
                continue
            if not line.strip():
                continue
            if len(cells) != len(labels):
                raise ValueError(
                    f"{path}: line {number}: {len(cells)} cells, expected {len(labels)}"
                )
            rows.append(cells)
    if labels is None:
        raise ValueError(f"{path}: no line of column labels (one starting with 'timer')")

    columns: dict[str, np.ndarray] = {}
    for k, label in enumerate(labels):
        texts = [row[k] for row in rows]
        try:
            if label in _INT_COLUMNS:
                columns[label] = np.array([int(t) for t in texts], dtype=np.int64)
            else:
                columns[label] = np.array([float(t) if t else np.nan for t in texts])
        except ValueError as exc:
            raise ValueError(f"{path}: column '{label}' holds a cell that is not a number") from exc
    return header, columns
