"""The legacy D-file StartFile (manual §9): the cell and the particles, as text.

Layout:

* line 1: ``kshape`` (i1): 1 circle, 2 oval, 3 ellipse, 4 sphere, 5 ovoid;
* line 2: ``np, xcell(1,1), xcell(2,2), xcell(3,3)`` (i6, 3(1pd25.17));
* line 3: ``xcell(1,2), xcell(1,3), xcell(2,3)`` (6x, 3(1pd25.17));
* line 4, ovals and ovoids only: the splice angle ``beta`` in degrees;
* then the particles, P numbers each, as a stream of numbers: a particle
  may run over several lines (the ovoid samples put 4 numbers on a line
  and 3 on the next) and the columns need not line up (§9.2.1).

=========  ===  ====================================================
kshape     P    fields
=========  ===  ====================================================
1 circle   3    radius, x1, x2
2 oval     5    half-width, ratio (height/width), x1, x2, theta (deg)
3 ellipse  5    major radius, ratio (minor/major), x1, x2, theta (deg)
4 sphere   4    radius, x1, x2, x3
5 ovoid    7    half-width, ratio (axial/transverse), x1, x2, x3,
                gamma1, gamma2
=========  ===  ====================================================
"""

from __future__ import annotations

import functools
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from oval_core.errors import InputError, PluginError
from oval_core.formats.runfile import fortran_int, fortran_real
from oval_core.scene import KSHAPE_PLUGINS, Assembly

__all__ = ["read_dfile", "write_dfile", "format_dfile", "PARTICLE_FIELDS"]

#: The fields of one particle, per kshape, in file order.
PARTICLE_FIELDS: dict[int, tuple[str, ...]] = {
    1: ("radius", "x1", "x2"),
    2: ("half-width", "ratio", "x1", "x2", "theta"),
    3: ("major radius", "ratio", "x1", "x2", "theta"),
    4: ("radius", "x1", "x2", "x3"),
    5: ("half-width", "ratio", "x1", "x2", "x3", "gamma1", "gamma2"),
}
_SHAPE_COLUMNS = {1: 1, 2: 2, 3: 2, 4: 1, 5: 2}
_DIM = {1: 2, 2: 2, 3: 2, 4: 3, 5: 3}
_HAS_BETA = (2, 5)
# Numbers per line when writing, as in the sample files (ovoids wrap 4 + 3).
_PER_LINE = {1: 3, 2: 5, 3: 5, 4: 4, 5: 4}

_CELL_DIAGONAL = ("xcell(1,1)", "xcell(2,2)", "xcell(3,3)")
_CELL_OFFSETS = ("xcell(1,2)", "xcell(1,3)", "xcell(2,3)")

# The spelling 1pe25.17 gives a number, e.g. ``-9.69281521787920890E+01``,
# or with a three-digit exponent ``1.00000000000000000-120``.
_E25_17 = re.compile(r"-?\d\.\d{17}(?:E[+-]\d\d|[+-]\d{3})")

_SPELLING = "_dfile_spelling"


@dataclass
class _Spelling:
    """The numbers of a D-file as read (header reals, then particle fields) and their text.

    The sample D-files were written by a Fortran runtime whose 17 digits are
    not always the correctly rounded ones (about a quarter of the numbers
    differ in the last digit from the nearest 17-digit decimal of the same
    double), so their text cannot be regenerated from the doubles. Keeping
    the text of each number that has not changed since it was read lets
    :func:`format_dfile` reproduce a file byte for byte.
    """

    values: np.ndarray
    tokens: list[str]


# --------------------------------------------------------------------------- reading


def _error(path: str, message: str, line: int | None, field: str | None) -> InputError:
    return InputError(message, file=path, line=line, field=field)


def _header_line(path: str, lines: list[str], number: int, names: tuple[str, ...]) -> list[str]:
    listing = ", ".join(names)
    if number > len(lines):
        raise _error(
            path,
            f"expected a line with {listing}, the file ends at line {len(lines)}",
            number,
            names[0],
        )
    tokens = lines[number - 1].split()
    if len(tokens) != len(names):
        raise _error(
            path,
            f"expected {len(names)} field{'s' if len(names) > 1 else ''} ({listing}), "
            f"got {len(tokens)}",
            number,
            names[min(len(tokens), len(names) - 1)],
        )
    return tokens


#: the message for a binary file given where a text D-file belongs
BINARY_STARTFILE = (
    "is a binary file, not a text D-file: an OVAL (Fortran unformatted) E- or C-file, which "
    "oval cannot read, as its layout depends on OVAL's compiler and machine; have OVAL write a "
    "D-file of the assembly (iend = 1) and start from that"
)


def _header_real(path: str, token: str, number: int, name: str) -> float:
    value = fortran_real(token)
    if value is None:
        raise _error(path, f"expected a real number, got {token!r}", number, name)
    return value


@dataclass
class _Header:
    """Lines 1–4 of a D-file: the shape number, the cell and β, with their text."""

    kshape: int
    dim: int
    n: int
    diagonal: list[float]
    offsets: list[float]
    beta: float | None
    spellings: list[str]
    body: int  # the line the particles start on


def _read_header(source: str, lines: list[str]) -> _Header:
    """Lines 1–4: kshape, np and the cell spacings, the shear offsets, β."""
    first = lines[0].split() if lines else []
    if not first:
        got = "the file is empty" if not lines else "got a blank line"
        raise _error(source, f"expected kshape (1, 2, 3, 4 or 5), {got}", 1, "kshape")
    kshape = fortran_int(first[0])
    if kshape not in PARTICLE_FIELDS:
        raise _error(
            source,
            f"expected kshape 1 (circle), 2 (oval), 3 (ellipse), 4 (sphere) "
            f"or 5 (ovoid), got {first[0]!r}",
            1,
            "kshape",
        )
    dim = _DIM[kshape]

    # line 2: np and the cell spacings
    tokens = _header_line(source, lines, 2, ("np", *_CELL_DIAGONAL))
    n = fortran_int(tokens[0])
    if n is None or n < 1:
        raise _error(
            source,
            f"expected the number of particles (an integer >= 1), got {tokens[0]!r}",
            2,
            "np",
        )
    spellings = list(tokens[1:])
    diagonal = [
        _header_real(source, t, 2, name) for t, name in zip(tokens[1:], _CELL_DIAGONAL, strict=True)
    ]
    for axis in range(dim):
        if not diagonal[axis] > 0:
            raise _error(
                source,
                f"expected a cell spacing > 0, got {tokens[axis + 1]!r}",
                2,
                _CELL_DIAGONAL[axis],
            )

    # line 3: the shear offsets
    tokens = _header_line(source, lines, 3, _CELL_OFFSETS)
    spellings += tokens
    offsets = [
        _header_real(source, t, 3, name) for t, name in zip(tokens, _CELL_OFFSETS, strict=True)
    ]

    # line 4: beta, ovals and ovoids only
    beta = None
    body = 4
    if kshape in _HAS_BETA:
        (token,) = _header_line(source, lines, 4, ("beta",))
        beta = _header_real(source, token, 4, "beta")
        if not 0 < beta <= 90:
            raise _error(
                source,
                f"expected the splice angle in degrees, 0 < beta <= 90, got {token!r}",
                4,
                "beta",
            )
        spellings.append(token)
        body = 5
    return _Header(kshape, dim, n, diagonal, offsets, beta, spellings, body)


def _read_particles(source: str, lines: list[str], head: _Header):
    """The particle fields, read as a stream of numbers from line ``head.body``.

    Returns (values (n·P,), their tokens, the line of each token)."""
    names = PARTICLE_FIELDS[head.kshape]
    n, width = head.n, len(names)
    stream: list[str] = []
    stream_lines: list[int] = []
    for number in range(head.body, len(lines) + 1):
        parts = lines[number - 1].split()
        stream += parts
        stream_lines += [number] * len(parts)
    wanted = n * width
    if len(stream) < wanted:
        complete, partial = divmod(len(stream), width)
        detail = f" (particle {complete + 1} has {partial} of its {width})" if partial else ""
        raise _error(
            source,
            f"expected {n} particles of {width} fields, the file ends after particle "
            f"{complete}{detail}",
            len(lines),
            names[partial],
        )
    if len(stream) > wanted:
        extra = len(stream) - wanted
        raise _error(
            source,
            f"expected {n} particles of {width} fields, found {extra} more "
            f"field{'s' if extra > 1 else ''} ({stream[wanted]!r}…) after particle {n}",
            stream_lines[wanted],
            "np",
        )
    values = np.empty(wanted)
    for k, token in enumerate(stream):
        value = fortran_real(token)
        if value is None:
            particle, column = divmod(k, width)
            raise _error(
                source,
                f"expected a real number for particle {particle + 1}, got {token!r}",
                stream_lines[k],
                names[column],
            )
        values[k] = value
    return values, stream, stream_lines


def _positive(values: np.ndarray) -> np.ndarray:
    return values > 0


@functools.cache
def _plugin_column_checks(kshape: int) -> dict:
    """The checks of D-file shape columns that the shape plugin of ``kshape``
    declares (its ``dfile_column_checks``: column → (what is expected, test
    of the column's values)); none where that plugin is not installed."""
    from oval_core.registry import Registry

    try:
        shape = Registry().load("shape", KSHAPE_PLUGINS[kshape])
    except PluginError:
        return {}
    return dict(getattr(shape, "dfile_column_checks", None) or {})


def _check_columns(source: str, kshape: int, table, stream, token_lines) -> None:
    """Positive first shape field and ratio, and the shape plugin's own checks,
    naming the particle's line and field."""
    names = PARTICLE_FIELDS[kshape]
    width = len(names)
    checks = {0: (f"a {names[0]} > 0", _positive)}
    if _SHAPE_COLUMNS[kshape] == 2:
        checks[1] = ("a ratio > 0", _positive)
    checks.update(_plugin_column_checks(kshape))
    for column, (expected, test) in sorted(checks.items()):
        bad = np.flatnonzero(~np.asarray(test(table[:, column]), dtype=bool))
        if bad.size:
            i = int(bad[0])
            raise _error(
                source,
                f"expected {expected} for particle {i + 1}, got {stream[i * width + column]!r}",
                int(token_lines[i, column]),
                names[column],
            )


def read_dfile(path: str | Path) -> Assembly:
    """Read a D-file StartFile (manual §9) into an :class:`Assembly`.

    The particle numbers are read as a stream, so a particle may span lines
    and columns need not be aligned. Fortran spellings (``1.0D+01``,
    ``0.``) are accepted. Checked here: ``kshape`` 1–5, ``np >= 1``,
    positive cell spacings (``xcell(3,3)`` only in 3D: 2D ignores it),
    ``0 < beta <= 90`` for ovals and ovoids, a positive first shape field
    (radius / half-width), a positive ratio, what the shape plugin adds
    (``dfile_column_checks``: ellipses' ratio at most 1), and exactly ``np``
    particles. The oval ratio bounds of eq. (2) are left to the oval shape
    plugin's ``validate``.

    Raises
    ------
    InputError
        Naming the file, the line and the field (e.g. ``'radius'`` of
        particle 17) and what was expected.
    """
    path = Path(path)
    source = str(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise InputError("file not found", file=source) from None
    except IsADirectoryError:
        raise InputError("expected a D-file, got a directory", file=source) from None
    if b"\0" in raw[:4096]:
        raise InputError(BINARY_STARTFILE, file=source)
    # utf-8-sig: an editor's byte-order mark is not part of kshape
    text = raw.decode("utf-8-sig", errors="replace")
    lines = [line.rstrip("\r") for line in text.split("\n")]
    if lines and lines[-1] == "":
        lines.pop()

    head = _read_header(source, lines)
    kshape, dim, n = head.kshape, head.dim, head.n
    values, stream, stream_lines = _read_particles(source, lines, head)
    width = len(PARTICLE_FIELDS[kshape])
    table = values.reshape(n, width)
    token_lines = np.asarray(stream_lines, dtype=np.int64).reshape(n, width)
    _check_columns(source, kshape, table, stream, token_lines)

    shape_columns = _SHAPE_COLUMNS[kshape]
    positions = np.zeros((n, 3))
    positions[:, :dim] = table[:, shape_columns : shape_columns + dim]
    xcell = np.zeros((3, 3))
    xcell[0, 0], xcell[1, 1], xcell[2, 2] = head.diagonal
    xcell[0, 1], xcell[0, 2], xcell[1, 2] = head.offsets
    assembly = Assembly(
        kshape=kshape,
        dim=dim,
        xcell=xcell,
        shape_params=table[:, :shape_columns].copy(),
        positions=positions,
        orientations=table[:, shape_columns + dim :].copy(),
        beta=head.beta,
        source=source,
        lines=token_lines[:, 0].copy(),
    )
    header_values = head.diagonal + head.offsets + ([head.beta] if head.beta is not None else [])
    setattr(
        assembly,
        _SPELLING,
        _Spelling(np.concatenate([np.asarray(header_values), values]), head.spellings + stream),
    )
    return assembly


# --------------------------------------------------------------------------- writing


def _e25_17(value: float) -> str:
    """``value`` as Fortran's 1pe25.17 writes it: 18 significant digits, right-justified.

    Written by hand, not with fortranformat: fortranformat prints the exact
    decimal expansion (``2.97703143874021734E+01``) while the sample files
    carry 17 significant digits and a trailing 0 (``2.97703143874021730E+01``).
    17 digits identify a double, so this reads back bit for bit.
    """
    if not math.isfinite(value):
        raise ValueError(f"cannot write {value!r} to a D-file")
    mantissa, exponent = f"{value:.16E}".split("E")
    power = int(exponent)
    # Fortran drops the letter when the exponent needs three digits.
    tail = f"E{power:+03d}" if abs(power) < 100 else f"{power:+04d}"
    return f"{mantissa}0{tail}".rjust(25)


def _particle_table(assembly: Assembly) -> np.ndarray:
    kshape = assembly.kshape
    if kshape not in PARTICLE_FIELDS:
        raise ValueError(f"kshape must be 1-5, got {kshape!r}")
    n, dim = assembly.n, _DIM[kshape]
    shape = np.asarray(assembly.shape_params, dtype=float).reshape(n, -1)
    orient = np.asarray(assembly.orientations, dtype=float).reshape(n, -1)
    table = np.hstack([shape, np.asarray(assembly.positions, dtype=float)[:, :dim], orient])
    if table.shape[1] != len(PARTICLE_FIELDS[kshape]):
        raise ValueError(
            f"kshape {kshape} needs {len(PARTICLE_FIELDS[kshape])} numbers per particle "
            f"({', '.join(PARTICLE_FIELDS[kshape])}), the assembly gives {table.shape[1]}"
        )
    return table


def format_dfile(assembly: Assembly) -> str:
    """The text of a D-file for ``assembly``, in the exact layout of manual §9.

    Numbers are written as 1pe25.17 (25 columns, 'E' exponents, as in the
    sample files); an assembly read by :func:`read_dfile` keeps the text of
    every number that has not changed, so a file read and written again is
    reproduced byte for byte.
    """
    kshape = assembly.kshape
    table = _particle_table(assembly)
    xcell = np.asarray(assembly.xcell, dtype=float)
    header = [xcell[0, 0], xcell[1, 1], xcell[2, 2], xcell[0, 1], xcell[0, 2], xcell[1, 2]]
    if kshape in _HAS_BETA:
        if assembly.beta is None:
            raise ValueError(f"kshape {kshape} needs the splice angle beta")
        header.append(float(assembly.beta))
    values = np.concatenate([np.asarray(header, dtype=float), table.ravel()])
    texts = _texts(assembly, values)

    out = [f"{kshape:1d}", f"{assembly.n:6d}" + "".join(texts[0:3]), " " * 6 + "".join(texts[3:6])]
    start = 6
    if kshape in _HAS_BETA:
        out.append(texts[6])
        start = 7
    width, per_line = table.shape[1], _PER_LINE[kshape]
    for i in range(assembly.n):
        row = texts[start + i * width : start + (i + 1) * width]
        for k in range(0, width, per_line):
            out.append("".join(row[k : k + per_line]))
    return "\n".join(out) + "\n"


def _texts(assembly: Assembly, values: np.ndarray) -> list[str]:
    """Each number of ``values`` as 1pe25.17, reusing its text as read where unchanged."""
    spelling = getattr(assembly, _SPELLING, None)
    if spelling is None or spelling.values.shape != values.shape:
        return [_e25_17(v) for v in values.tolist()]
    unchanged = (spelling.values.view(np.int64) == values.view(np.int64)).tolist()
    texts = []
    for value, same, token in zip(values.tolist(), unchanged, spelling.tokens, strict=True):
        if same and _E25_17.fullmatch(token):
            texts.append(token.rjust(25))
        else:
            texts.append(_e25_17(value))
    return texts


def write_dfile(path: str | Path, assembly: Assembly) -> None:
    """Write ``assembly`` as a D-file StartFile (see :func:`format_dfile`)."""
    Path(path).write_text(format_dfile(assembly), encoding="ascii")
