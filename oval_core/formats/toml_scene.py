"""The TOML scene front end: one file naming the StartFile, the plugins and the path.

A scene file::

    name = "LoadComp"                     # core name of the output files
    startfile = "../startfiles/Dcircls_1002_2"   # a D-file, relative to this file

    [plugins]                             # every key optional
    shape = "circle"                      # default: the StartFile's shape (kshape or name)
    contact = "linear"                    # default: from params.imodel
    boundary = "periodic"
    control = "servo"
    # body = "..."                        # a body-force plugin; none by default
    writers = ["afile", "bfile", "screen"]

    [params]                              # RunParameters fields; defaults for the rest
    algori = 2
    pcrit = [0.05, 0.05, 0.0]

    [[segment]]                           # one table per segment; Segment fields
    icontr = "100000"
    defrat = [0.0, -5e-7, 0.0, 0.0, 0.0, 0.0]
    igoal = 70
    finalv = 10000.0
    ipts = 50

    [plugin_params."contact.linear"]      # free tables handed to each plugin

Values are checked exactly as in a RunFile (:mod:`oval_core.formats.runfile`);
errors name the TOML file, the line of the key where it can be found, and
the key.
"""

from __future__ import annotations

import datetime
import math
import os
import re
import tomllib
from dataclasses import fields
from pathlib import Path

from oval_core.errors import InputError
from oval_core.formats.legacy import check_istart, default_plugins, read_startfile
from oval_core.formats.runfile import (
    GENERAL_FIELDS,
    SEGMENT_FIELDS,
    check_general,
    check_segment,
    normalize_icontr,
)
from oval_core.scene import RunParameters, Scene, Segment

__all__ = ["read_scene_toml", "write_scene_toml", "format_scene_toml"]

_TOP_KEYS = ("name", "startfile", "plugins", "params", "segment", "plugin_params")
_PLUGIN_KEYS = ("shape", "contact", "boundary", "control", "body", "writers")

# [params] keys: RunParameters attribute → (kind, length of a list or None, manual names).
_PARAMS: dict[str, tuple[type, int | None, tuple[str, ...]]] = {"title": (str, None, ())}
for _spec in GENERAL_FIELDS:
    _kind, _count, _names = _PARAMS.get(_spec.attr, (_spec.kind, None, ()))
    if _spec.index is not None:
        _count = _spec.index + 1
    _PARAMS[_spec.attr] = (_kind, _count, (*_names, _spec.name))
_PARAMS["extra_ints"] = (int, -1, ())  # ivers=3/4: 5 integers
_PARAMS["extra_reals"] = (float, -1, ())  # ivers=4: 8 reals

_SEGMENT: dict[str, tuple[type, int | None, tuple[str, ...]]] = {}
for _spec in SEGMENT_FIELDS:
    _kind, _count, _names = _SEGMENT.get(_spec.attr, (_spec.kind, None, ()))
    if _spec.index is not None:
        _count = _spec.index + 1
    _SEGMENT[_spec.attr] = (_kind, _count, (*_names, _spec.name))

_PARAM_ORDER = [f.name for f in fields(RunParameters)]


# --------------------------------------------------------------------------- locating keys

_HEADER_RE = re.compile(r"\s*(\[\[?)\s*([^\]]*?)\s*\]\]?\s*(?:#.*)?$")
_KEY_RE = re.compile(r"""\s*("[^"]*"|'[^']*'|[A-Za-z0-9_-]+)\s*[=.]""")


class _KeyLines:
    """Where keys sit in a TOML text, for messages: table → key → 1-based line.

    Tables are named as written (``params``, ``plugins``); the k-th
    ``[[segment]]`` is ``segment#k``. A rough scan, good for ordinary files.
    """

    def __init__(self, text: str) -> None:
        self.keys: dict[str, dict[str, int]] = {"": {}}
        self.segments: list[int] = []
        table = ""
        for number, line in enumerate(text.splitlines(), start=1):
            header = _HEADER_RE.match(line)
            if header:
                name = header.group(2).replace(" ", "")
                if header.group(1) == "[[" and name == "segment":
                    self.segments.append(number)
                    name = f"segment#{len(self.segments) - 1}"
                table = name
                self.keys.setdefault(table, {})
                continue
            key = _KEY_RE.match(line)
            if key:
                self.keys.setdefault(table, {}).setdefault(key.group(1).strip("\"'"), number)

    def line(self, table: str, key: str | None = None) -> int | None:
        if key is None:
            if table.startswith("segment#"):
                k = int(table.split("#")[1])
                return self.segments[k] if k < len(self.segments) else None
            return None
        found = self.keys.get(table, {}).get(key)
        if found is None and table.startswith("segment#"):
            return self.line(table)
        return found


# --------------------------------------------------------------------------- reading


class _Reader:
    def __init__(self, path: Path, text: str) -> None:
        self.path = str(path)
        self.where = _KeyLines(text)

    def error(self, message: str, table: str, key: str | None, field: str | None = None):
        return InputError(
            message,
            file=self.path,
            line=self.where.line(table, key),
            field=field if field is not None else key,
        )

    def unknown(self, table: str, data: dict, allowed, what: str) -> None:
        for key in data:
            if key not in allowed:
                raise self.error(
                    f"unknown key {key!r} in {what}; allowed keys: {', '.join(allowed)}", table, key
                )

    def number(self, value, kind: type, table: str, key: str, label: str):
        """``value`` as ``kind`` (int or float), or an error naming ``label``."""
        if isinstance(value, bool) or not isinstance(value, int | float):
            value_ok = False
        elif kind is int:
            value_ok = isinstance(value, int)
        else:
            value_ok = math.isfinite(value)
        if not value_ok:
            expected = "an integer" if kind is int else "a finite real number"
            raise self.error(f"expected {expected} for {label}, got {value!r}", table, key)
        return kind(value)

    def typed(self, data: dict, spec: dict, table: str) -> dict:
        """Typed, checked values of the keys of a [params] or [[segment]] table."""
        out = {}
        for key, value in data.items():
            kind, count, names = spec[key]
            if kind is str:
                if not isinstance(value, str):
                    raise self.error(f"expected a string, got {value!r}", table, key)
                out[key] = value
                values = [value]
            elif count is None:
                out[key] = self.number(value, kind, table, key, key)
                values = [out[key]]
            else:
                if not isinstance(value, list) or (count > 0 and len(value) != count):
                    size = f"{count} " if count > 0 else ""
                    raise self.error(f"expected a list of {size}numbers, got {value!r}", table, key)
                values = [
                    self.number(v, kind, table, key, f"{key}[{i}]") for i, v in enumerate(value)
                ]
                out[key] = tuple(values)
            check = check_general if spec is _PARAMS else check_segment
            for name, v in zip(names, values, strict=False):
                problem = check(name, v)
                if problem:
                    prefix = f"{name}: " if count is not None else ""
                    raise self.error(prefix + problem, table, key)
        return out


def read_scene_toml(path: str | Path) -> Scene:
    """Read a TOML scene file into a :class:`Scene`.

    ``startfile`` (required) is a D-file, relative to the TOML file's folder;
    ``Scene.startfile`` is its resolved path and ``Scene.assembly`` what
    :func:`~oval_core.formats.dfile.read_dfile` makes of it. Missing
    ``[params]`` keys take the :class:`~oval_core.scene.RunParameters`
    defaults, missing segment keys the :class:`~oval_core.scene.Segment`
    defaults; at least one ``[[segment]]`` is required. ``name`` defaults
    to the TOML file's stem.

    Raises
    ------
    InputError
        For a missing or malformed file, an unknown key (listing the allowed
        ones), a value of the wrong type or out of range, a missing
        startfile, or a startfile of another kind than ``istart`` says (1 a
        D-file, 2 an E-file, 3 a C-file).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError("file not found", file=str(path)) from None
    except UnicodeDecodeError as error:
        raise InputError(f"expected UTF-8 text: {error}", file=str(path)) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        at = re.search(r"at line (\d+)", str(error))
        raise InputError(
            f"not valid TOML: {error}", file=str(path), line=int(at.group(1)) if at else None
        ) from None
    reader = _Reader(path, text)
    reader.unknown("", data, _TOP_KEYS, "the scene")

    name = data.get("name", path.stem)
    if not isinstance(name, str) or not name:
        raise reader.error(f"expected a non-empty string, got {name!r}", "", "name")
    startfile = data.get("startfile")
    if startfile is None:
        raise reader.error('expected the key startfile = "<D-file>"', "", None, "startfile")
    if not isinstance(startfile, str):
        raise reader.error(f"expected a string (a D-file path), got {startfile!r}", "", "startfile")

    # params
    params_data = _table(reader, data, "params")
    reader.unknown("params", params_data, list(_PARAMS), "[params]")
    values = reader.typed(params_data, _PARAMS, "params")
    params = RunParameters(**values)
    if params.nloop1 == 0:
        params.nloop1 = 3  # §8.1.13, as in a RunFile
    _check_extras(reader, params)
    check_istart(params.istart, str(path), reader.where.line("params", "istart"))

    # segments
    segment_data = data.get("segment", [])
    if not isinstance(segment_data, list) or not all(isinstance(s, dict) for s in segment_data):
        raise reader.error("expected [[segment]] tables", "", "segment")
    if not segment_data:
        raise reader.error(
            "expected at least one [[segment]] table, found none", "", None, "segment"
        )
    segments = []
    allowed_segment = list(_SEGMENT)
    for k, table in enumerate(segment_data):
        where = f"segment#{k}"
        reader.unknown(where, table, allowed_segment, f"[[segment]] number {k + 1}")
        table = dict(table)
        if "icontr" in table:
            raw = table["icontr"]
            icontr = normalize_icontr(raw) if isinstance(raw, str) else None
            if icontr is None:
                raise reader.error(
                    f'expected a string of six digits 0/1, e.g. "100000", got {raw!r}',
                    where,
                    "icontr",
                )
            table["icontr"] = icontr
        segments.append(
            Segment(**reader.typed(table, _SEGMENT, where), line=reader.where.line(where))
        )

    # the startfile and the plugins
    resolved = (path.parent / startfile).resolve()
    if not resolved.is_file():
        raise reader.error(f"StartFile not found: {resolved}", "", "startfile")
    assembly, restart = read_startfile(resolved, params.istart, str(path),
                                       reader.where.line("params", "istart"))  # fmt: skip
    plugins = default_plugins(assembly, params.imodel)
    plugin_data = _table(reader, data, "plugins")
    reader.unknown("plugins", plugin_data, _PLUGIN_KEYS, "[plugins]")
    for key, value in plugin_data.items():
        if key == "writers":
            if not isinstance(value, list) or not all(isinstance(v, str) and v for v in value):
                raise reader.error(
                    f"expected a list of writer names, got {value!r}", "plugins", key
                )
            plugins[key] = list(value)
        elif not isinstance(value, str) or not value:
            raise reader.error(f"expected a plugin name, got {value!r}", "plugins", key)
        else:
            plugins[key] = value

    plugin_params = _table(reader, data, "plugin_params")
    for key, value in plugin_params.items():
        if not isinstance(value, dict):
            raise reader.error(
                f'expected a table [plugin_params."{key}"], got {value!r}', "plugin_params", key
            )

    return Scene(
        name=name,
        params=params,
        segments=segments,
        assembly=assembly,
        plugins=plugins,
        plugin_params=plugin_params,
        runfile=str(path),
        startfile=str(resolved),
        restart=restart,
    )


def _table(reader: _Reader, data: dict, key: str) -> dict:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise reader.error(f"expected a table [{key}], got {value!r}", "", key)
    return value


def _check_extras(reader: _Reader, params) -> None:
    """The extra lines of ivers=3/4 (§8.1.3): 5 integers, and for ivers=4 8 reals."""
    want_ints = 5 if params.ivers in (3, 4) else 0
    want_reals = 8 if params.ivers == 4 else 0
    for key, want in (("extra_ints", want_ints), ("extra_reals", want_reals)):
        have = len(getattr(params, key))
        if have != want:
            raise reader.error(
                f"ivers={params.ivers} needs {want} values in {key}, got {have}",
                "params",
                key if key in reader.where.keys.get("params", {}) else "ivers",
            )


# --------------------------------------------------------------------------- writing

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")
_ESCAPES = {
    '"': '\\"',
    "\\": "\\\\",
    "\b": "\\b",
    "\t": "\\t",
    "\n": "\\n",
    "\f": "\\f",
    "\r": "\\r",
}


def _toml_string(text: str) -> str:
    out = []
    for char in text:
        if char in _ESCAPES:
            out.append(_ESCAPES[char])
        elif ord(char) < 0x20 or ord(char) == 0x7F:
            out.append(f"\\u{ord(char):04x}")
        else:
            out.append(char)
    return '"' + "".join(out) + '"'


def _toml_key(key: str) -> str:
    return key if _BARE_KEY.fullmatch(key) else _toml_string(key)


def _toml_value(value) -> str:
    """A TOML value; floats with repr so they read back bit for bit."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, datetime.date | datetime.time):
        return value.isoformat()
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        items = ", ".join(f"{_toml_key(str(k))} = {_toml_value(v)}" for k, v in value.items())
        return "{" + items + "}" if items else "{}"
    if hasattr(value, "tolist"):  # numpy scalars and arrays
        return _toml_value(value.tolist())
    raise TypeError(f"cannot write {type(value).__name__} {value!r} to TOML")


def _relative_startfile(startfile: str, toml_path: Path) -> str:
    folder = toml_path.resolve().parent
    target = Path(startfile).resolve()
    try:
        return Path(os.path.relpath(target, folder)).as_posix()
    except ValueError:  # another drive (Windows)
        return str(target)


def format_scene_toml(scene: Scene, path: str | Path) -> str:
    """The text :func:`write_scene_toml` writes for ``scene`` at ``path``."""
    if not scene.startfile:
        raise ValueError("the scene has no startfile; write its assembly with write_dfile first")
    out = [
        "# oval scene (TOML). Keys: see docs/formats.md, section 'TOML scene'.",
        f"name = {_toml_string(scene.name)}",
        f"startfile = {_toml_string(_relative_startfile(scene.startfile, Path(path)))}",
        "",
        "[plugins]",
    ]
    unknown = [k for k in scene.plugins if k not in _PLUGIN_KEYS]
    if unknown:
        raise ValueError(f"plugin kinds {unknown} have no [plugins] key; allowed: {_PLUGIN_KEYS}")
    order = [k for k in _PLUGIN_KEYS if k in scene.plugins]
    out += [f"{_toml_key(k)} = {_toml_value(scene.plugins[k])}" for k in order]
    out += ["", "[params]"]
    out += [f"{k} = {_toml_value(getattr(scene.params, k))}" for k in _PARAM_ORDER]
    for segment in scene.segments:
        out += ["", "[[segment]]"]
        out += [f"{k} = {_toml_value(getattr(segment, k))}" for k in _SEGMENT]
    for name, table in scene.plugin_params.items():
        out += ["", f"[plugin_params.{_toml_key(str(name))}]"]
        out += [f"{_toml_key(str(k))} = {_toml_value(v)}" for k, v in table.items()]
    return "\n".join(out) + "\n"


def write_scene_toml(scene: Scene, path: str | Path) -> None:
    """Write ``scene`` as a TOML scene that :func:`read_scene_toml` reads back the same.

    Every parameter and every segment field is written (floats with
    ``repr``); ``startfile`` is written relative to the TOML file's folder
    (absolute when no relative path exists). The assembly itself is not
    written: it stays in its D-file.
    """
    path = Path(path)
    path.write_text(format_scene_toml(scene, path), encoding="utf-8")
