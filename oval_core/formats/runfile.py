"""The legacy RunFile (manual §8): general information and the deformation-stress path.

Layout, one value per line, each value the *first* whitespace-separated token
of its line (the rest of the line is a comment):

* line 1: ``title`` (a80);
* lines 2–14: 13 integers (``algori`` … ``nloop1``);
* lines 15–29: 15 reals (``kn`` … ``dt``);
* ``ivers=3``: 5 more integer lines; ``ivers=4``: 5 integer lines, then 8
  real lines (§8.1.3). ``ivers`` 0, 1 and 2 add nothing;
* five comment lines, ignored. The manual's Fig. 1 shows one blank line
  between ``dt`` and the comment lines; one such blank line is tolerated;
* one segment line per segment of the path, 18 fields each (§8.2), until the
  end of the file; blank lines are skipped.

Numbers are read in Fortran's spellings (``0.``, ``.5``, ``1.0D-03``,
``5e-7``); the manual's fixed columns (i16, f16.7, the i6/f9.6 … of §8.2)
are not enforced. Every error is an :class:`~oval_core.errors.InputError`
naming the file, the line and the field by the manual's name.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from oval_core.errors import InputError
from oval_core.scene import RunParameters, Segment

__all__ = [
    "read_runfile",
    "write_runfile",
    "format_runfile",
    "fortran_int",
    "normalize_icontr",
    "fortran_real",
    "check_general",
    "check_segment",
    "GENERAL_FIELDS",
    "SEGMENT_FIELDS",
    "GENERAL_LINES",
    "FieldSpec",
]

# --------------------------------------------------------------------------- numbers

# ASCII digits only: Python's \d and int() also take ２ and ०, which Fortran
# (and a user's eye) do not read as numbers
_INT_RE = re.compile(r"[+-]?[0-9]+")
# Fortran reals: a mantissa with an optional point, then an optional exponent
# with a letter (E, D, Q, either case) or, as Fortran writes three-digit
# exponents, a bare sign (``1.0-120``).
_REAL_RE = re.compile(r"([+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+))(?:[eEdDqQ]([+-]?[0-9]+)|([+-][0-9]+))?")


def fortran_int(token: str) -> int | None:
    """The integer a Fortran ``i`` edit descriptor reads from ``token``, or None."""
    if _INT_RE.fullmatch(token) is None:
        return None
    return int(token)


def fortran_real(token: str) -> float | None:
    """The float a Fortran ``f``/``e``/``d`` edit descriptor reads from ``token``, or None.

    Accepts ``2``, ``0.``, ``.5``, ``-5.0e-7``, ``1.0D-03``, ``1.0d-3`` and
    ``1.0-120``; rejects anything else, including ``nan`` and ``inf``.
    """
    match = _REAL_RE.fullmatch(token)
    if match is None:
        return None
    mantissa, exponent, bare_exponent = match.groups()
    exponent = exponent if exponent is not None else bare_exponent
    value = float(mantissa if exponent is None else f"{mantissa}e{exponent}")
    if value != value or value in (float("inf"), float("-inf")):  # overflow: 1D+999
        return None
    return value


# --------------------------------------------------------------------------- field table


@dataclass(frozen=True)
class FieldSpec:
    """One input field: the manual's name, where it goes, and what is allowed.

    ``attr`` is the :class:`RunParameters`/:class:`Segment` attribute and
    ``index`` the position inside a tuple attribute (``pcrit``, ``defrat``)
    or None. ``check`` returns True for an allowed value; ``allowed`` says
    in words what is allowed, for messages. ``description`` is the comment
    :func:`write_runfile` puts beside the value.
    """

    name: str
    attr: str
    kind: type
    index: int | None = None
    check: Callable[[float], bool] | None = None
    allowed: str = ""
    description: str = ""


def _f(name, attr, kind, description, check=None, allowed="", index=None) -> FieldSpec:
    return FieldSpec(name, attr, kind, index, check, allowed, description)


def _nonneg(v: float) -> bool:
    return v >= 0


def _positive(v: float) -> bool:
    return v > 0


#: The 28 numeric lines of the general section (lines 2–29), in file order.
GENERAL_FIELDS: tuple[FieldSpec, ...] = (
    _f("algori", "algori", int, "the algorithm for advancing the particle positions (1 or 2)",
       lambda v: v in (1, 2), "1 or 2"),
    _f("ivers", "ivers", int, "whether to include additional lines in this RunFile",
       lambda v: v in (0, 1, 2, 3, 4), "0, 1, 2, 3 or 4"),
    _f("ncownt", "ncownt", int, "frequency for updating non-periodic boundaries (0)"),
    _f("iout(2)", "iout2", int, "output files with avg. def. and gradients in layers (0 or 1)"),
    _f("iout(3)", "iout3", int, "output files with avg. stresses within layers (0 or 1)"),
    _f("istart", "istart", int, "type of file defining the initial configuration (1, 2, or 3)",
       lambda v: v in (1, 2, 3), "1, 2 or 3"),
    _f("iend", "iend", int, "type of file to be created at end of the run (0, 1, 2, or 3)",
       lambda v: v in (0, 1, 2, 3), "0, 1, 2 or 3"),
    _f("idef", "idef", int, "reference configuration for reporting deformations (0)"),
    _f("iupdtm", "iupdtm", int, "max. no. of time steps between linked-list updates",
       lambda v: v >= 1, "an integer >= 1"),
    _f("icirct", "icirct", int, "compute and regularly update the particle graph (0 or 1)"),
    _f("imodel", "imodel", int, "model for contact force (0/1 linear, 5 Hertz-Mindlin)",
       lambda v: v in (0, 1, 5), "0, 1 (linear) or 5 (Hertz-Mindlin)"),
    _f("nplatn", "nplatn", int, "number of additional files with boundary particles",
       _nonneg, "an integer >= 0"),
    _f("nloop1", "nloop1", int, "minimum number of iteration loops when algori=2",
       _nonneg, "an integer >= 0"),
    _f("kn", "kn", float, "normal contact stiffness (force/indentation), or G",
       _positive, "a real number > 0"),
    _f("kratio", "kratio", float, "ratio of tangential/normal contact stiffnesses, or nu",
       _nonneg, "a real number >= 0"),
    _f("frict", "frict", float, "coefficient of friction at particle contacts",
       _nonneg, "a real number >= 0"),
    _f("frictw", "frictw", float, "coefficient of friction between particles and wall",
       _nonneg, "a real number >= 0"),
    _f("rho", "rho", float, "the mass density of the particle material",
       _nonneg, "a real number >= 0"),
    _f("sep", "sep", float, "threshold separation during the near-neighbor searches",
       _positive, "a real number > 0"),
    _f("pcrit(1)", "pcrit", float, "viscosity coefficient for translational body damping",
       _nonneg, "a real number >= 0", 0),
    _f("pcrit(2)", "pcrit", float, "viscosity coefficient for rotational body damping",
       _nonneg, "a real number >= 0", 1),
    _f("pcrit(3)", "pcrit", float, "viscosity coefficient for contact damping",
       _nonneg, "a real number >= 0", 2),
    _f("xseed", "xseed", float, "seed for assigning random initial velocities"),
    _f("rmsvel", "rmsvel", float, "rms initial velocity",
       _nonneg, "a real number >= 0"),
    _f("rfree1", "rfree", float, "unused input value (0)", index=0),
    _f("rfree2", "rfree", float, "unused input value (0)", index=1),
    _f("rfree3", "rfree", float, "unused input value (0)", index=2),
    _f("dt", "dt", float, "time increment (0: chosen by the program)",
       _nonneg, "a real number >= 0"),
)  # fmt: skip

_GENERAL_BY_NAME = {spec.name: spec for spec in GENERAL_FIELDS}

#: The 1-based line of each general field (title on line 1); ``istart`` is on line 7.
GENERAL_LINES = {"title": 1} | {spec.name: i + 2 for i, spec in enumerate(GENERAL_FIELDS)}

_EXTRA_INTS = 5  # ivers=3 and 4
_EXTRA_REALS = 8  # ivers=4
_COMMENT_LINES = 5


def _icontr_ok(value: str) -> bool:
    return len(value) == 6 and set(value) <= {"0", "1"}


def _igoal_ok(value: int) -> bool:
    # §8.2.3: two digits, first 1-7 (component, or 7 = fixed duration),
    # second 0 (deformation) or 1 (stress); 70-79 all mean a fixed duration.
    if not 10 <= value <= 79:
        return False
    first, second = divmod(value, 10)
    return first == 7 or second in (0, 1)


def _iflexc_ok(value: int) -> bool:
    # §8.2.8: two digits (left/right, top/bottom), each 0-5 or 9; 9 means 09.
    if not 0 <= value <= 99:
        return False
    return all(digit in (0, 1, 2, 3, 4, 5, 9) for digit in divmod(value, 10))


_DEFRAT = tuple(_f(f"defrat({i + 1})", "defrat", float, "", index=i) for i in range(6))

#: The 18 fields of a segment line (§8.2), in file order. ``icontr`` is text.
SEGMENT_FIELDS: tuple[FieldSpec, ...] = (
    _f("icontr", "icontr", str, "", _icontr_ok,
       "six digits 0 (deformation rate) or 1 (stress rate), e.g. 100000"),
    *_DEFRAT,
    _f("igoal", "igoal", int, "", _igoal_ok,
       "a two-digit integer: first digit 1-7 (component; 7 = fixed duration), "
       "second digit 0 (deformation) or 1 (stress), e.g. 70 or 21"),
    _f("krotat", "krotat", int, "", lambda v: v in (0, 1, 2, 3), "0, 1, 2 or 3"),
    _f("finalv", "finalv", float, ""),
    _f("ipts", "ipts", int, "", lambda v: v >= 1, "an integer >= 1"),
    _f("idump", "idump", int, "", lambda v: v in (0, 1), "0 or 1"),
    _f("iflexc", "iflexc", int, "", _iflexc_ok,
       "two digits (left/right, top/bottom), each 0-5 or 9, e.g. 0, 10, 9, 90, 99"),
    _f("imicro", "imicro", int, "", lambda v: v in (0, 1), "0 or 1"),
    _f("ibodyf", "ibodyf", int, ""),
    _f("defdot", "defdot", float, ""),
    _f("ipts2", "ipts2", int, ""),
    _f("iplot", "iplot", int, ""),
)  # fmt: skip

_SEGMENT_BY_NAME = {spec.name: spec for spec in SEGMENT_FIELDS}
_SEGMENT_FIELD_LIST = (
    "icontr, 6 defrat, igoal, krotat, finalv, ipts, idump, iflexc, imicro, ibodyf, "
    "defdot, ipts2, iplot"
)

_KIND_TEXT = {int: "an integer (i16)", float: "a real number (f16.7)"}
_SEGMENT_KIND_TEXT = {int: "an integer", float: "a real number"}


def _problem(spec: FieldSpec, value) -> str | None:
    if spec.kind is int and not -(10**15) < value < 10**15:
        # what an i16 field holds; larger would overflow the kernel's counters
        return f"expected an integer of at most 15 digits (an i16 field), got {value!r}"
    if spec.check is None or spec.check(value):
        return None
    return f"expected {spec.allowed}, got {value!r}"


def check_general(name: str, value) -> str | None:
    """Why ``value`` is not allowed for general field ``name`` (manual name), or None."""
    return _problem(_GENERAL_BY_NAME[name], value)


def check_segment(name: str, value) -> str | None:
    """Why ``value`` is not allowed for segment field ``name`` (manual name), or None."""
    return _problem(_SEGMENT_BY_NAME[name], value)


def normalize_icontr(token: str) -> str | None:
    """``icontr`` as six digits: ``"100"`` → ``"000100"``; None if it is not digits."""
    if not token.isdigit() or not token.isascii() or len(token) > 6:
        return None
    return token.zfill(6)


# --------------------------------------------------------------------------- reading


class _Lines:
    """The lines of a RunFile, 1-based, with the file name for messages."""

    def __init__(self, path: Path) -> None:
        self.path = str(path)
        try:
            text = path.read_text(encoding="utf-8", errors="replace")
        except FileNotFoundError:
            raise InputError("file not found", file=self.path) from None
        except IsADirectoryError:
            raise InputError("expected a RunFile, got a directory", file=self.path) from None
        lines = text.split("\n")
        if lines and lines[-1] == "":
            lines.pop()
        self.lines = [line.rstrip("\r") for line in lines]

    def __len__(self) -> int:
        return len(self.lines)

    def get(self, number: int, field: str | None, expected: str) -> str:
        """Line ``number``; an error naming ``field`` if the file is shorter."""
        if number > len(self.lines):
            ends = f"the file ends at line {len(self.lines)}" if self.lines else "the file is empty"
            raise InputError(
                f"expected {expected}, {ends}", file=self.path, line=number, field=field
            )
        return self.lines[number - 1]

    def error(self, message: str, number: int, field: str | None) -> InputError:
        return InputError(message, file=self.path, line=number, field=field)


def _first_token(lines: _Lines, number: int, name: str, kind: type) -> int | float:
    expected = _KIND_TEXT[kind]
    text = lines.get(number, name, expected)
    tokens = text.split()
    if not tokens:
        raise lines.error(f"expected {expected}, got a blank line", number, name)
    value = fortran_int(tokens[0]) if kind is int else fortran_real(tokens[0])
    if value is None:
        raise lines.error(f"expected {expected}, got {tokens[0]!r}", number, name)
    return value


#: the fields a segment line must have: Fortran's fixed-column read takes the
#: blank columns of a shorter line as zeros, so the lines of OVAL's versions
#: before imicro, ibodyf, defdot, ipts2 and iplot (ending at iflexc) read as
#: those fields 0
_SEGMENT_REQUIRED = 13


def _parse_segment(lines: _Lines, number: int, text: str) -> Segment:
    tokens = text.split()
    if _SEGMENT_REQUIRED <= len(tokens) < len(SEGMENT_FIELDS):
        tokens += ["0"] * (len(SEGMENT_FIELDS) - len(tokens))
    if len(tokens) != len(SEGMENT_FIELDS):
        raise lines.error(
            f"expected {len(SEGMENT_FIELDS)} fields on a segment line ({_SEGMENT_FIELD_LIST}), "
            f"got {len(tokens)}",
            number,
            # the first missing field, if fields are missing
            SEGMENT_FIELDS[len(tokens)].name if len(tokens) < len(SEGMENT_FIELDS) else None,
        )
    values: dict = {"defrat": [0.0] * 6}
    for spec, token in zip(SEGMENT_FIELDS, tokens, strict=True):
        if spec.kind is str:
            value = normalize_icontr(token)
            if value is None:
                raise lines.error(f"expected {spec.allowed}, got {token!r}", number, spec.name)
        else:
            value = fortran_int(token) if spec.kind is int else fortran_real(token)
            if value is None:
                expected = _SEGMENT_KIND_TEXT[spec.kind]
                raise lines.error(f"expected {expected}, got {token!r}", number, spec.name)
        problem = _problem(spec, value)
        if problem:
            raise lines.error(problem, number, spec.name)
        if spec.index is None:
            values[spec.attr] = value
        else:
            values[spec.attr][spec.index] = value
    values["defrat"] = tuple(values["defrat"])
    return Segment(**values, line=number)


def _is_segment_line(lines: _Lines, number: int, text: str) -> bool:
    try:
        _parse_segment(lines, number, text)
    except InputError:
        return False
    return True


def read_runfile(path: str | Path) -> tuple[RunParameters, list[Segment]]:
    """Read a RunFile (manual §8) into its parameters and its segments.

    ``nloop1 = 0`` is stored as 3, the value OVAL assigns (§8.1.13).
    ``ivers`` is kept as written; 0 and 2 behave as 1 (no extra lines).
    Segment ``icontr`` values shorter than six digits are padded with
    leading zeros (``100`` → ``"000100"``); ``Segment.line`` is the 1-based
    line of each segment.

    Raises
    ------
    InputError
        For a missing file, a missing line, a value that is not a number
        of the right kind or out of range, a segment line without 18
        fields, or a file without segments; the message names the file,
        the line and the field.
    """
    path = Path(path)
    lines = _Lines(path)
    title = lines.get(1, "title", "a title line (a80)").rstrip()
    fields: dict = {"title": title, "pcrit": [0.0] * 3, "rfree": [0.0] * 3}
    number = 1
    for spec in GENERAL_FIELDS:
        number += 1
        value = _first_token(lines, number, spec.name, spec.kind)
        if spec.kind is float:
            value = float(value)
        problem = _problem(spec, value)
        if problem:
            raise lines.error(problem, number, spec.name)
        if spec.index is None:
            fields[spec.attr] = value
        else:
            fields[spec.attr][spec.index] = value
    if fields["nloop1"] == 0:
        fields["nloop1"] = 3  # §8.1.13: OVAL replaces 0 by 3
    fields["pcrit"] = tuple(fields["pcrit"])
    fields["rfree"] = tuple(fields["rfree"])

    extra_ints: list[int] = []
    extra_reals: list[float] = []
    if fields["ivers"] in (3, 4):
        for i in range(_EXTRA_INTS):
            number += 1
            extra_ints.append(_first_token(lines, number, f"extra_ints({i + 1})", int))
    if fields["ivers"] == 4:
        for i in range(_EXTRA_REALS):
            number += 1
            extra_reals.append(float(_first_token(lines, number, f"extra_reals({i + 1})", float)))
    params = RunParameters(**fields, extra_ints=tuple(extra_ints), extra_reals=tuple(extra_reals))

    # One blank line may separate the parameters from the comment lines (as
    # printed in Fig. 1). It is skipped unless it is itself the first comment
    # line, which shows when the fifth line after it is a valid segment line.
    first_comment = number + 1
    if first_comment <= len(lines) and not lines.lines[first_comment - 1].strip():
        fifth = first_comment + _COMMENT_LINES
        if not (fifth <= len(lines) and _is_segment_line(lines, fifth, lines.lines[fifth - 1])):
            first_comment += 1
    last_comment = first_comment + _COMMENT_LINES - 1
    lines.get(last_comment, None, f"{_COMMENT_LINES} comment lines before the segment lines")

    segments = []
    for number in range(last_comment + 1, len(lines) + 1):
        text = lines.lines[number - 1]
        if text.strip():
            segments.append(_parse_segment(lines, number, text))
    if not segments:
        raise lines.error(
            "expected at least one segment line after the 5 comment lines, found none",
            len(lines) + 1,
            "icontr",
        )
    return params, segments


# --------------------------------------------------------------------------- writing

_HEADER = (
    "                                     imicro",
    "***** Deformation-Stress Path Segments ***** krotat          iflexc |          iplot",
    "      (100000) (10000) (1000) (100) (10) (1)          |          idump | |ibodyf  |ipts2 |",
    "icontr| rate_11 | rate_22 | rate_33 | rate_12 | rate_13 | rate_23 |igoal  finalv |pts | | "
    "| defdot | | |",
    "-----|-----|-----|-----|-----|-----|-----|---|-----|-----|---|---|---|-----|-----|---|",
)

# Column widths of a written segment line, close to Fig. 1 so it stays readable.
_SEGMENT_WIDTHS = (6, 9, 9, 9, 9, 9, 9, 3, 2, 10, 5, 2, 3, 2, 3, 7, 3, 3)


def _format_value(value, kind: type) -> str:
    if kind is int:
        return str(int(value))
    if kind is str:
        return str(value)
    # repr is the shortest text that reads back to the same double.
    return repr(float(value))


def _value_of(obj, spec: FieldSpec):
    value = getattr(obj, spec.attr)
    return value if spec.index is None else value[spec.index]


def _parameter_line(value: str, name: str, description: str) -> str:
    return f" {value:<7} : {name:<7} | {description}".rstrip()


def format_runfile(params: RunParameters, segments: list[Segment]) -> str:
    """The text of a RunFile for ``params`` and ``segments`` (see :func:`write_runfile`)."""
    if "\n" in params.title or "\r" in params.title:
        raise ValueError("a RunFile title must be a single line")
    out = [params.title]
    for spec in GENERAL_FIELDS:
        value = _format_value(_value_of(params, spec), spec.kind)
        out.append(_parameter_line(value, spec.name, spec.description))
    if params.ivers in (3, 4):
        if len(params.extra_ints) != _EXTRA_INTS:
            raise ValueError(f"ivers={params.ivers} needs {_EXTRA_INTS} extra_ints")
        for i, value in enumerate(params.extra_ints):
            out.append(_parameter_line(str(int(value)), f"extra({i + 1})", "ivers=3/4 integer"))
    if params.ivers == 4:
        if len(params.extra_reals) != _EXTRA_REALS:
            raise ValueError(f"ivers=4 needs {_EXTRA_REALS} extra_reals")
        for i, value in enumerate(params.extra_reals):
            out.append(_parameter_line(repr(float(value)), f"extra({i + 1})", "ivers=4 real"))
    out.extend(_HEADER)
    if not segments:
        raise ValueError("a RunFile needs at least one segment")
    for segment in segments:
        tokens = [_format_value(_value_of(segment, spec), spec.kind) for spec in SEGMENT_FIELDS]
        out.append(" ".join(t.rjust(w) for t, w in zip(tokens, _SEGMENT_WIDTHS, strict=True)))
    return "\n".join(out) + "\n"


def write_runfile(path: str | Path, params: RunParameters, segments: list[Segment]) -> None:
    """Write a RunFile that :func:`read_runfile` reads back to the same values.

    Values come first on their lines, followed by ``: name | description``
    as in the manual's Fig. 1; reals are written with ``repr`` so that the
    round trip is bit-exact (a long value may then run past the 16 columns
    OVAL itself reads). ``icontr`` is written as six digits.
    """
    Path(path).write_text(format_runfile(params, segments), encoding="utf-8")
