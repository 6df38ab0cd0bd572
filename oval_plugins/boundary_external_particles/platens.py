"""The platen files of external-particle boundaries (manual §7.4).

One file per set of boundary particles, ``nplatn`` of them (§8.1.12), read
in Fortran free format (list-directed: values separated by blanks or
commas, ``D`` exponents allowed, whatever follows the values a line needs
is ignored, as a list-directed read ignores the rest of a record):

=====  ================================================  ===============
line   values                                            §
=====  ================================================  ===============
1      ``ipvers`` = 1                                    7.4.1
2      ``ixfix(1) ixfix(2) ixfix(3) ithfix(1) ithfix(2)  7.4.2
       ithfix(3)``, each 0 (free) or 1 (constrained)
3      ``idirec``, the direction the set bounds (1..dim)  7.4.3
4      ``nplt``, the number of particles                 7.4.4
5…     ``rad xp(1) xp(2) xp(3)``, one particle a line    7.4.5
=====  ================================================  ===============

A 2D file may leave out ``xp(3)``. Blank lines are skipped; a file with
fewer or more particle lines than ``nplt`` is refused.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from oval_core.api import InputError


@dataclass
class PlatenSet:
    """One platen file: ``ixfix`` (3,) and ``ithfix`` (3,) int 0/1, ``idirec``
    0-based (0 x1, 1 x2, 2 x3), ``radius`` (m,), ``positions`` (m, 3) and
    the file's ``source`` and particle ``lines`` (1-based), for messages."""

    ixfix: np.ndarray
    ithfix: np.ndarray
    idirec: int
    radius: np.ndarray
    positions: np.ndarray
    source: str
    lines: np.ndarray


def _number(text: str, kind):
    """One list-directed value: an integer for ``int``, a real (with E or D
    exponent) for ``float``; None when it is not one."""
    text = text.strip()
    try:
        if kind is int:
            return int(text)
        value = float(text.replace("D", "E").replace("d", "e"))
    except ValueError:
        return None
    return value if math.isfinite(value) else None


def _values(line: str) -> list[str]:
    return line.replace(",", " ").split()


def read_platen_file(path: str | Path, dim: int) -> PlatenSet:
    """Read one platen file (manual §7.4) for an assembly of dimension
    ``dim``; every bad line raises InputError naming the file, the line,
    the field and what was expected."""
    path = Path(path)
    source = str(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise InputError("platen file not found", file=source, field="nplatn") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot be read as a text file ({exc})", file=source) from None
    records = [(number, line) for number, line in enumerate(text.splitlines(), start=1)
               if line.strip()]  # fmt: skip
    position = 0

    def record(fields: list[str], kind, what: str):
        nonlocal position
        if position >= len(records):
            last = records[-1][0] if records else None
            raise InputError(f"the file ends before {what}", file=source, line=last,
                             field=fields[0])  # fmt: skip
        number, line = records[position]
        position += 1
        tokens = _values(line)
        if len(tokens) < len(fields):
            raise InputError(f"expected {len(fields)} values ({' '.join(fields)}), found "
                             f"{len(tokens)}: {line.strip()!r}", file=source, line=number,
                             field=fields[len(tokens)])  # fmt: skip
        values = []
        for name, token in zip(fields, tokens, strict=False):
            value = _number(token, kind)
            if value is None:
                expected = "an integer" if kind is int else "a number"
                raise InputError(f"expected {expected}, got {token!r}", file=source,
                                 line=number, field=name)  # fmt: skip
            values.append(value)
        return number, values

    number, (ipvers,) = record(["ipvers"], int, "ipvers")
    if ipvers != 1:
        raise InputError(f"ipvers = {ipvers}: the only version of the platen file is 1 "
                         "(manual §7.4.1)", file=source, line=number, field="ipvers")  # fmt: skip
    flags = ["ixfix(1)", "ixfix(2)", "ixfix(3)", "ithfix(1)", "ithfix(2)", "ithfix(3)"]
    number, values = record(flags, int, "ixfix and ithfix")
    for name, value in zip(flags, values, strict=True):
        if value not in (0, 1):
            raise InputError(f"{name} = {value}: expected 0 (free) or 1 (constrained)",
                             file=source, line=number, field=name)  # fmt: skip
    ixfix = np.array(values[:3], dtype=np.int64)
    ithfix = np.array(values[3:], dtype=np.int64)
    number, (idirec,) = record(["idirec"], int, "idirec")
    if not 1 <= idirec <= dim:
        raise InputError(f"idirec = {idirec}: expected the direction the platen bounds, 1 to "
                         f"{dim} in a {dim}D assembly (manual §7.4.3)", file=source,
                         line=number, field="idirec")  # fmt: skip
    number, (nplt,) = record(["nplt"], int, "nplt")
    if nplt < 1:
        raise InputError(f"nplt = {nplt}: expected the number of particles, at least 1",
                         file=source, line=number, field="nplt")  # fmt: skip
    fields = ["rad", "xp(1)", "xp(2)"] + (["xp(3)"] if dim == 3 else [])
    radius = np.zeros(nplt)
    positions = np.zeros((nplt, 3))
    lines = np.zeros(nplt, dtype=np.int64)
    for k in range(nplt):
        if position >= len(records):
            last = records[-1][0]
            raise InputError(f"nplt = {nplt} but the file has {k} particle lines",
                             file=source, line=last, field="nplt")  # fmt: skip
        number, values = record(fields, float, "a particle line")
        if not values[0] > 0.0:
            raise InputError(f"rad = {values[0]:g}: a platen particle's radius must be positive",
                             file=source, line=number, field="rad")  # fmt: skip
        radius[k] = values[0]
        positions[k, : len(values) - 1] = values[1:]
        lines[k] = number
    if position < len(records):
        number, line = records[position]
        raise InputError(f"nplt = {nplt} but the file has more particle lines: "
                         f"{line.strip()!r}", file=source, line=number, field="nplt")  # fmt: skip
    return PlatenSet(ixfix=ixfix, ithfix=ithfix, idirec=idirec - 1, radius=radius,
                     positions=positions, source=source, lines=lines)  # fmt: skip


def write_platen_file(path: str | Path, platen: PlatenSet, dim: int) -> None:
    """Write ``platen`` in the layout :func:`read_platen_file` reads."""
    rows = [
        "1                 ipvers",
        " ".join(str(int(v)) for v in (*platen.ixfix, *platen.ithfix))
        + "       ixfix(1-3) ithfix(1-3)",
        f"{platen.idirec + 1}                 idirec",
        f"{platen.radius.size}                 nplt",
    ]
    for r, x in zip(platen.radius, platen.positions, strict=True):
        rows.append(" ".join(f"{v:.17g}" for v in (r, *x[:dim])))
    Path(path).write_text("\n".join(rows) + "\n")
