"""The legacy D-file StartFile (manual §9): the cell and the particles, as text.

Layout:

* line 1: ``kshape`` (i1): 1 circle, 2 oval, 3 ellipse, 4 sphere, 5 ovoid;
  for any other shape, oval's extension: ``shape.<name>`` alone on the line,
  the registered name of its plugin, whose declared layout
  (:meth:`~oval_core.contracts.ShapePlugin.dfile_layout`) gives the rest.
  A legacy line 1 starts with a digit, this one with a letter, so neither
  can be read as the other (and OVAL refuses such a file at line 1);
* line 2: ``np, xcell(1,1), xcell(2,2), xcell(3,3)`` (i6, 3(1pd25.17));
* line 3: ``xcell(1,2), xcell(1,3), xcell(2,3)`` (6x, 3(1pd25.17));
* line 4, ovals and ovoids only (and shapes declaring ``has_splice_angle``):
  the splice angle ``beta`` in degrees;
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

from oval_core.contracts import DFileLayout
from oval_core.errors import InputError, PluginError
from oval_core.formats.runfile import fortran_int, fortran_real
from oval_core.scene import KSHAPE_PLUGINS, LEGACY_KSHAPES, Assembly

__all__ = ["read_dfile", "write_dfile", "format_dfile", "PARTICLE_FIELDS", "check_dfile_shape",
           "shape_layout", "require_shape_plugin", "check_shape_matches",
           "SHAPE_NAME"]  # fmt: skip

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

#: line 1 of a D-file of a shape that is not OVAL's (oval's extension)
SHAPE_NAME = re.compile(r"shape\.([A-Za-z][A-Za-z0-9_-]*)")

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


# --------------------------------------------------------------------------- layouts


def _legacy_layout(kshape: int) -> DFileLayout:
    """OVAL's own layout of kshape 1–5 (Table 5 of the manual), without importing a plugin."""
    fields = PARTICLE_FIELDS[kshape]
    dim = _DIM[kshape]
    return DFileLayout(shape=KSHAPE_PLUGINS[kshape], kshape=kshape, dim=dim,
                       shape_columns=_SHAPE_COLUMNS[kshape],
                       orientation_columns=len(fields) - _SHAPE_COLUMNS[kshape] - dim,
                       fields=fields, splice_angle=kshape in _HAS_BETA, legacy=True)  # fmt: skip


def _missing_plugin(name: str) -> str:
    return (f"the particles are of shape.{name}, which no installed plugin provides: install "
            f"the package that publishes shape.{name} (an entry point of group 'oval') or put "
            f"it in a plugins.d folder; 'oval plugins' lists the shapes installed")  # fmt: skip


def require_shape_plugin(name: str, *, file: str | None = None, line: int | None = None,
                         field: str = "shape") -> None:  # fmt: skip
    """Raise InputError naming the plugin to install when no plugin
    ``shape.<name>`` is found (metadata only, nothing imported); OVAL's five
    shapes always pass."""
    if name in LEGACY_KSHAPES:
        return
    from oval_core.registry import find_plugins

    if f"shape.{name}" not in find_plugins():
        raise InputError(_missing_plugin(name), file=file, line=line, field=field)


def shape_layout(shape, *, file: str | None = None, line: int | None = None) -> DFileLayout:
    """The D-file layout of a shape: a plugin object, or a registered name
    (``"capsule"`` or ``"shape.capsule"``). OVAL's shapes by name use Table 5
    without importing anything; another name imports its plugin.

    Raises InputError naming ``file``/``line`` and the plugin to install when
    it is not installed; PluginError when it cannot be loaded or declares no
    usable layout."""
    if isinstance(shape, str):
        name = shape.removeprefix("shape.")
        if name in LEGACY_KSHAPES:
            return _legacy_layout(LEGACY_KSHAPES[name])
        require_shape_plugin(name, file=file, line=line)
        from oval_core.registry import Registry

        shape = Registry().load("shape", name)
    layout = shape.dfile_layout()
    if not layout.legacy:
        return layout
    # OVAL's own shape: the file layout is Table 5's, whatever names the plugin gives
    legacy = _legacy_layout(layout.kshape)
    if (legacy.columns, legacy.dim) != (layout.columns, layout.dim):
        raise PluginError(
            f"shape.{layout.shape} declares kshape {layout.kshape} with {layout.columns} "
            f"D-file columns in {layout.dim}D; kshape {layout.kshape} has {legacy.columns} "
            f"({', '.join(legacy.fields)}) in {legacy.dim}D"
        )
    return legacy


def check_dfile_shape(shape) -> DFileLayout:
    """Whether assemblies of ``shape`` (a shape plugin, or its registered
    name) can be written to a D-file, and read back: returns the layout, or
    raises PluginError (InputError when no such plugin is installed) saying
    why not, in one line naming the plugin.

    OVAL's five shapes are written with their kshape; any other shape with
    ``shape.<name>`` on line 1, which needs a name that is one word
    (letters, digits, ``_``, ``-``, a letter first) and a layout
    (``dfile_columns``, ``orientation_columns``, ``dim``) that leaves at least
    one shape number before the centre. ``oval pack`` calls this before
    compacting, so a shape it cannot write is refused at once.
    """
    if not isinstance(shape, str):
        name = str(getattr(shape, "name", "") or "")
        if not SHAPE_NAME.fullmatch(f"shape.{name}"):
            raise PluginError(f"shape plugin {name!r}: D-files record a shape by its name, "
                              "which must be one word (letters, digits, _ or -, a letter "
                              "first)")  # fmt: skip
    elif not SHAPE_NAME.fullmatch("shape." + shape.removeprefix("shape.")):
        raise PluginError(f"shape {shape!r}: not a name a D-file can record (one word: "
                          "letters, digits, _ or -, a letter first)")  # fmt: skip
    return shape_layout(shape)


def check_shape_matches(assembly: Assembly, shape) -> None:
    """Refuse to run ``assembly`` with the shape plugin ``shape`` when its
    file says otherwise: an assembly of OVAL's kshape needs a plugin of that
    kshape (a plugin may read OVAL's columns, as before names existed); one
    whose file names its shape (``shape.<name>``) needs that very plugin.
    Raises InputError naming the file, line 1 and what it holds."""
    name, kshape = str(getattr(shape, "name", "")), int(getattr(shape, "kshape", 0) or 0)
    where = {"file": assembly.source or None, "line": 1}
    if assembly.legacy:
        if kshape != assembly.kshape:
            raise InputError(f"kshape {assembly.kshape} ({assembly.shape}) does not match shape "
                             f"plugin 'shape.{name}' (kshape {kshape})", field="kshape",
                             **where)  # fmt: skip
    elif name != assembly.shape:
        raise InputError(f"the particles are of shape.{assembly.shape}; this run selects "
                         f"shape.{name}, which cannot read them (select shape.{assembly.shape}, "
                         "or leave the shape to the file)", field="shape", **where)  # fmt: skip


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
    """Lines 1–4 of a D-file: the shape, the cell and β, with their text."""

    layout: DFileLayout
    n: int
    diagonal: list[float]
    offsets: list[float]
    beta: float | None
    spellings: list[str]
    body: int  # the line the particles start on

    @property
    def kshape(self) -> int:
        return self.layout.kshape

    @property
    def dim(self) -> int:
        return self.layout.dim


_EXPECTED_LINE1 = ("kshape 1 (circle), 2 (oval), 3 (ellipse), 4 (sphere) or 5 (ovoid), or "
                   "shape.<name> for a shape of a plugin")  # fmt: skip


def _read_shape(source: str, lines: list[str]) -> DFileLayout:
    """Line 1: OVAL's kshape, or oval's extension ``shape.<name>``."""
    first = lines[0].split() if lines else []
    if not first:
        got = "the file is empty" if not lines else "got a blank line"
        raise _error(source, f"expected {_EXPECTED_LINE1}, {got}", 1, "kshape")
    if first[0][:1].isalpha():
        match = SHAPE_NAME.fullmatch(first[0])
        if match is None:
            raise _error(source, f"expected {_EXPECTED_LINE1}, got {first[0]!r}", 1, "kshape")
        if len(first) > 1:
            raise _error(source, f"expected {first[0]} alone on line 1, got also "
                                 f"{' '.join(first[1:])!r}", 1, "shape")  # fmt: skip
        try:
            return shape_layout(match.group(1), file=source, line=1)
        except PluginError as exc:
            raise _error(source, str(exc), 1, "shape") from None
    kshape = fortran_int(first[0])
    if kshape not in PARTICLE_FIELDS:
        raise _error(source, f"expected {_EXPECTED_LINE1}, got {first[0]!r}", 1, "kshape")
    return _legacy_layout(kshape)


def _read_header(source: str, lines: list[str]) -> _Header:
    """Lines 1–4: the shape, np and the cell spacings, the shear offsets, β."""
    layout = _read_shape(source, lines)
    dim = layout.dim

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

    # line 4: beta, ovals and ovoids only (and shapes that declare a splice angle)
    beta = None
    body = 4
    if layout.splice_angle:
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
    return _Header(layout, n, diagonal, offsets, beta, spellings, body)


def _read_particles(source: str, lines: list[str], head: _Header):
    """The particle fields, read as a stream of numbers from line ``head.body``.

    Returns (values (n·P,), their tokens, the line of each token)."""
    names = head.layout.fields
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
def _plugin_column_checks(shape: str) -> dict:
    """The checks of D-file shape columns that the plugin ``shape.<shape>``
    declares (its ``dfile_column_checks``: column → (what is expected, test
    of the column's values)); none where that plugin is not installed."""
    from oval_core.registry import Registry

    try:
        plugin = Registry().load("shape", shape)
    except PluginError:
        return {}
    return dict(getattr(plugin, "dfile_column_checks", None) or {})


def _check_columns(source: str, layout: DFileLayout, table, stream, token_lines) -> None:
    """Positive first shape field (and, for OVAL's elongated shapes, ratio),
    and the shape plugin's own checks, naming the particle's line and field."""
    names = layout.fields
    width = len(names)
    checks = {0: (f"a {names[0]} > 0", _positive)}
    if layout.legacy and layout.shape_columns == 2:
        checks[1] = ("a ratio > 0", _positive)
    checks.update(_plugin_column_checks(layout.shape))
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
    ``0.``) are accepted. Checked here: ``kshape`` 1–5, or ``shape.<name>``
    of an installed shape plugin (whose declared layout is then read), ``np >= 1``,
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
        particle 17) and what was expected; for a ``shape.<name>`` no plugin
        provides, the plugin to install.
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
    layout, dim, n = head.layout, head.dim, head.n
    values, stream, stream_lines = _read_particles(source, lines, head)
    width = layout.columns
    table = values.reshape(n, width)
    token_lines = np.asarray(stream_lines, dtype=np.int64).reshape(n, width)
    _check_columns(source, layout, table, stream, token_lines)

    shape_columns = layout.shape_columns
    positions = np.zeros((n, 3))
    positions[:, :dim] = table[:, shape_columns : shape_columns + dim]
    xcell = np.zeros((3, 3))
    xcell[0, 0], xcell[1, 1], xcell[2, 2] = head.diagonal
    xcell[0, 1], xcell[0, 2], xcell[1, 2] = head.offsets
    assembly = Assembly(
        kshape=layout.kshape,
        shape=layout.shape,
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


def _particle_table(assembly: Assembly, layout: DFileLayout | None) -> np.ndarray:
    """(n, P) particle numbers in file order: shape columns, centre, orientation."""
    if layout is None:  # not OVAL's shape: the assembly's own columns
        if not assembly.shape:
            raise ValueError(f"the assembly names no shape (kshape {assembly.kshape!r} is not "
                             "1-5 and Assembly.shape is empty); a D-file records one")  # fmt: skip
        if not SHAPE_NAME.fullmatch(f"shape.{assembly.shape}"):
            raise ValueError(f"shape {assembly.shape!r}: not a name a D-file can record (one "
                             "word: letters, digits, _ or -, a letter first)")  # fmt: skip
        dim = int(assembly.dim)
    else:
        dim = layout.dim
    n = assembly.n
    shape = np.asarray(assembly.shape_params, dtype=float).reshape(n, -1)
    orient = np.asarray(assembly.orientations, dtype=float).reshape(n, -1)
    table = np.hstack([shape, np.asarray(assembly.positions, dtype=float)[:, :dim], orient])
    if layout is not None and table.shape[1] != layout.columns:
        raise ValueError(
            f"kshape {layout.kshape} needs {layout.columns} numbers per particle "
            f"({', '.join(layout.fields)}), the assembly gives {table.shape[1]}"
        )
    if layout is None and shape.shape[1] < 1:
        raise ValueError(f"shape.{assembly.shape}: the assembly has no shape column")
    return table


def format_dfile(assembly: Assembly) -> str:
    """The text of a D-file for ``assembly``, in the exact layout of manual §9.

    Numbers are written as 1pe25.17 (25 columns, 'E' exponents, as in the
    sample files); an assembly read by :func:`read_dfile` keeps the text of
    every number that has not changed, so a file read and written again is
    reproduced byte for byte. OVAL's shapes (``assembly.legacy``) get their
    kshape on line 1; any other shape ``shape.<name>`` (its registered name,
    ``assembly.shape``), β on line 4 when the assembly has one, and one
    particle per line.
    """
    legacy = assembly.legacy
    layout = _legacy_layout(assembly.kshape) if legacy else None
    table = _particle_table(assembly, layout)
    xcell = np.asarray(assembly.xcell, dtype=float)
    header = [xcell[0, 0], xcell[1, 1], xcell[2, 2], xcell[0, 1], xcell[0, 2], xcell[1, 2]]
    splice = layout.splice_angle if legacy else assembly.beta is not None
    if splice:
        if assembly.beta is None:
            raise ValueError(f"kshape {assembly.kshape} needs the splice angle beta")
        header.append(float(assembly.beta))
    values = np.concatenate([np.asarray(header, dtype=float), table.ravel()])
    texts = _texts(assembly, values)

    first = f"{assembly.kshape:1d}" if legacy else f"shape.{assembly.shape}"
    out = [first, f"{assembly.n:6d}" + "".join(texts[0:3]), " " * 6 + "".join(texts[3:6])]
    start = 6
    if splice:
        out.append(texts[6])
        start = 7
    width = table.shape[1]
    per_line = _PER_LINE[assembly.kshape] if legacy else width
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
