"""The B-file ``B<name>``: macro-data in OVAL's fixed Fortran layout (manual §10.2–10.4).

The file starts with one header line in ``format(i4,2x,a50,2x,a20)``:

* the B-file format integer, :data:`FORMAT_2D` (= 2) for 2D runs and
  :data:`FORMAT_3D` (= 3) for 3D runs (the manual does not give OVAL's
  values; these say the dimension, which is what a reader needs to know);
* the StartFile name (basename), blank-padded to 50 characters;
* the source version, ``oval-<version>``, blank-padded to 20 characters.

Both strings are left-justified and padded, as a Fortran ``character*50`` /
``character*20`` variable written with ``a50`` / ``a20`` would be.

Then every output record (every ``ipts`` steps) takes 3 lines in 2D and 5
lines in 3D, written with the edit descriptors of the manual through the
``fortranformat`` package. :data:`LAYOUT_2D` and :data:`LAYOUT_3D` list, line
by line, each field's name and edit descriptor; the writer and the reader
(:func:`read_bfile`) both work from them.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import IO

import fortranformat as ff
import numpy as np

from oval_core.api import WriterPlugin, hookimpl, whole_rows
from oval_core.api import __version__ as oval_version

FORMAT_2D = 2
FORMAT_3D = 3
HEADER_FORMAT = "(i4,2x,a50,2x,a20)"
VERSION = f"oval-{oval_version}"

# A field is (name, edit descriptor); name None is pure spacing (nX).
# Names "defout12" / "stress23" are the (1-based) components of the 3×3
# record arrays; the rest are record keys of hookspecs.oval_output.

#: Manual §10.3: three lines per record in 2D.
LAYOUT_2D: tuple[tuple[tuple[str | None, str], ...], ...] = (
    (
        ("timer", "1pe14.7"),
        (None, "1x"),
        ("defout11", "1pe14.6"),
        ("defout22", "1pe14.6"),
        ("defout12", "1pe14.6"),
        ("knrgy", "1pe14.6"),
        ("ntacts", "i9"),
    ),
    (
        (None, "2x"),
        ("chi1", "1pe9.2"),
        (None, "4x"),
        ("stress11", "1pe14.6"),
        ("stress22", "1pe14.6"),
        ("stress12", "1pe14.6"),
        ("pnrgy", "1pe14.6"),
        ("psi", "1pe9.2"),
    ),
    (
        (None, "2x"),
        ("chi2", "1pe9.2"),
        ("chi3", "1pe9.2"),
        ("chi4", "1pe9.2"),
        ("viscbt", "1pe14.6"),
        ("slidet", "1pe14.6"),
        ("work1t", "1pe14.6"),
        ("xloops", "0pf9.2"),
    ),
)

#: Manual §10.4: five lines per record in 3D.
#:
#: The manual's format statement lists six descriptors on each of lines 2–5,
#: but its table of variables and its example record have five values on
#: each of those lines, and the example writes xloops as "30.00" (an F
#: field, the last descriptor of line 5). Six descriptors would put the first
#: value of the next line at the end of each line and xloops into an E
#: field. The layout below follows the variables and the example: one
#: ``1pe14.6`` fewer on each of lines 2–5.
LAYOUT_3D: tuple[tuple[tuple[str | None, str], ...], ...] = (
    (
        ("timer", "1pe14.7"),
        (None, "1x"),
        ("defout11", "1pe14.6"),
        ("defout22", "1pe14.6"),
        ("defout33", "1pe14.6"),
        ("knrgy", "1pe14.6"),
        ("ntacts", "i7"),
    ),
    (
        ("chi1", "1pe15.2"),
        ("defout12", "1pe14.6"),
        ("defout13", "1pe14.6"),
        ("defout23", "1pe14.6"),
        ("pnrgy", "1pe14.6"),
    ),
    (
        ("chi2", "1pe15.2"),
        ("stress11", "1pe14.6"),
        ("stress22", "1pe14.6"),
        ("stress33", "1pe14.6"),
        ("slidet", "1pe14.6"),
    ),
    (
        ("chi3", "1pe15.2"),
        ("stress12", "1pe14.6"),
        ("stress13", "1pe14.6"),
        ("stress23", "1pe14.6"),
        ("work1t", "1pe14.6"),
    ),
    (
        ("chi4", "1pe15.2"),
        ("psi", "1pe14.2"),
        ("viscbt", "1pe14.6"),
        ("viscct", "1pe14.6"),
        ("xloops", "0pf14.2"),
    ),
)

_TENSOR_FIELD = re.compile(r"^(defout|stress)([123])([123])$")
_WIDTH = re.compile(r"^(?:\d+p)?(?:[a-z]+)?(\d+)")


def layout(dim: int):
    """The line layout of a B-file record for ``dim`` = 2 or 3."""
    if dim == 2:
        return LAYOUT_2D
    if dim == 3:
        return LAYOUT_3D
    raise ValueError(f"a B-file is 2D or 3D, not dim={dim!r}")


def field_width(descriptor: str) -> int:
    """Width in characters of an edit descriptor: ``1pe14.7`` → 14, ``4x`` → 4."""
    descriptor = descriptor.lower()
    if descriptor.endswith("x"):
        return int(descriptor[:-1] or 1)
    match = _WIDTH.match(descriptor)
    if match is None:
        raise ValueError(f"cannot tell the width of edit descriptor {descriptor!r}")
    return int(match.group(1))


def _spans(dim: int) -> list[list[tuple[str, str, int, int]]]:
    """Per line of a record, ``(name, descriptor, start, end)`` of each named field."""
    spans = []
    for line in layout(dim):
        start, row = 0, []
        for name, descriptor in line:
            end = start + field_width(descriptor)
            if name is not None:
                row.append((name, descriptor, start, end))
            start = end
        spans.append(row)
    return spans


def field_columns(dim: int) -> list[list[tuple[str, int, int]]]:
    """Per line of a record, ``(name, start, end)`` character spans (0-based, end
    exclusive) of each named field."""
    return [[(name, start, end) for name, _, start, end in row] for row in _spans(dim)]


_WRITERS: dict[str, ff.FortranRecordWriter] = {}


def _line_writer(line) -> ff.FortranRecordWriter:
    fmt = "(" + ",".join(descriptor for _, descriptor in line) + ")"
    writer = _WRITERS.get(fmt)
    if writer is None:
        writer = _WRITERS[fmt] = ff.FortranRecordWriter(fmt)
    return writer


def _record_value(record: dict, name: str):
    match = _TENSOR_FIELD.match(name)
    if match:
        tensor = np.asarray(record[match.group(1)], dtype=float)
        return float(tensor[int(match.group(2)) - 1, int(match.group(3)) - 1])
    if name == "ntacts":
        return int(record[name])
    return float(record[name])


def format_header(dim: int, startfile: str, version: str = VERSION) -> str:
    """The first line of a B-file (no newline)."""
    code = FORMAT_2D if dim == 2 else FORMAT_3D
    writer = ff.FortranRecordWriter(HEADER_FORMAT)
    # ljust/slice: a Fortran character*50 variable is blank-padded or cut to 50.
    return writer.write([code, startfile[:50].ljust(50), version[:20].ljust(20)])


def format_record(dim: int, record: dict) -> str:
    """The 3 (2D) or 5 (3D) lines of one output record, newline-terminated."""
    lines = []
    for line in layout(dim):
        values = [_record_value(record, name) for name, _ in line if name is not None]
        lines.append(_line_writer(line).write(values))
    return "\n".join(lines) + "\n"


class BFileWriter(WriterPlugin):
    """Writes ``B<name>`` in ``run.out_dir``: header at run start, one record per output."""

    name = "bfile"

    def __init__(self) -> None:
        self._files: dict[int, tuple[IO[str], int]] = {}

    @staticmethod
    def path_for(run) -> Path:
        return Path(run.out_dir) / f"B{run.scene.name}"

    @hookimpl
    def oval_run_start(self, run) -> None:
        path = self.path_for(run)
        path.parent.mkdir(parents=True, exist_ok=True)
        records = getattr(run, "resume_records", None)
        if records is not None and path.exists():
            # a resumed run keeps the header and the records up to its restart
            # state, drops any written after it, and appends
            import os

            keep = 1 + records * len(layout(run.dim))
            with open(path, "rb") as old:
                size = sum(len(line) for line in old.readlines()[:keep])
            os.truncate(path, size)
            self._files[id(run)] = (open(path, "a", encoding="utf-8", newline="\n"), run.dim)
            return
        handle = open(path, "w", encoding="utf-8", newline="\n")
        startfile = Path(str(getattr(run.scene, "startfile", "") or "")).name
        handle.write(format_header(run.dim, startfile) + "\n")
        handle.flush()
        self._files[id(run)] = (handle, run.dim)

    @hookimpl
    def oval_output(self, run, record: dict) -> None:
        entry = self._files.get(id(run))
        if entry is None:
            raise RuntimeError("writer.bfile: oval_output called before oval_run_start")
        handle, dim = entry
        whole_rows(handle, format_record(dim, record), record)

    @hookimpl
    def oval_run_end(self, run, summary: dict) -> None:
        entry = self._files.pop(id(run), None)
        if entry is not None:
            entry[0].close()


# ---------------------------------------------------------------- reading

_READERS: dict[str, ff.FortranRecordReader] = {}


def _read_field(text: str, descriptor: str) -> float:
    """One fixed-width field; blanks or an overflow (``****``) read as NaN."""
    stripped = text.strip()
    if not stripped or set(stripped) == {"*"}:
        return float("nan")
    reader = _READERS.get(descriptor)
    if reader is None:
        reader = _READERS[descriptor] = ff.FortranRecordReader(f"({descriptor})")
    return reader.read(text)[0]


def read_bfile_header(path: str | Path) -> dict:
    """The header line of a B-file: ``{"format": int, "startfile": str, "version": str}``."""
    with open(path, encoding="utf-8") as handle:
        line = handle.readline().rstrip("\n")
    return {
        "format": int(line[0:4]),
        "startfile": line[6:56].strip(),
        "version": line[58:78].strip(),
    }


def read_bfile(path: str | Path, dim: int | None = None) -> dict[str, np.ndarray]:
    """Read a B-file into arrays, one entry per output record.

    Keys are the record names: ``timer``, ``defout`` and ``stress`` ((N, 3, 3);
    the components a B-file does not hold are 0, and ``stress`` is filled in
    symmetrically), ``knrgy``, ``ntacts`` (int), ``chi1``–``chi4``,
    ``pnrgy``, ``psi``, ``viscbt``, ``slidet``, ``work1t``, ``xloops`` and, in
    3D, ``viscct``. ``dim`` is taken from the format integer of the header
    (2 or 3) unless given. An incomplete last record (a run killed while
    writing) is left out.
    """
    path = Path(path)
    with open(path, encoding="utf-8") as handle:
        lines = handle.read().split("\n")
    header = read_bfile_header(path)
    if dim is None:
        if header["format"] not in (FORMAT_2D, FORMAT_3D):
            raise ValueError(
                f"{path}: B-file format integer {header['format']} is not "
                f"{FORMAT_2D} (2D) or {FORMAT_3D} (3D); pass dim=2 or dim=3"
            )
        dim = 2 if header["format"] == FORMAT_2D else 3
    per_record = len(layout(dim))
    body = lines[1:]
    while body and not body[-1].strip():
        body.pop()
    count = len(body) // per_record

    spans = _spans(dim)
    columns: dict[str, list[float]] = {name: [] for row in spans for name, *_ in row}
    for k in range(count):
        for offset, row in enumerate(spans):
            line_number = 2 + k * per_record + offset
            text = body[line_number - 2]
            for name, descriptor, start, end in row:
                try:
                    value = _read_field(text[start:end].ljust(end - start), descriptor)
                except ValueError as exc:
                    raise ValueError(
                        f"{path}: line {line_number}: field '{name}' (columns "
                        f"{start + 1}-{end}, {descriptor}) is not a number: {text[start:end]!r}"
                    ) from exc
                columns[name].append(value)

    result: dict[str, np.ndarray] = {}
    defout = np.zeros((count, 3, 3))
    stress = np.zeros((count, 3, 3))
    for name, values in columns.items():
        match = _TENSOR_FIELD.match(name)
        if match:
            i, j = int(match.group(2)) - 1, int(match.group(3)) - 1
            target = defout if match.group(1) == "defout" else stress
            target[:, i, j] = values
            if match.group(1) == "stress":
                target[:, j, i] = values
        elif name == "ntacts":
            # an unreadable count (overflowed field) reads as -1
            result[name] = np.array(np.nan_to_num(values, nan=-1), dtype=np.int64)
        else:
            result[name] = np.array(values, dtype=float)
    result["defout"] = defout
    result["stress"] = stress
    return result
