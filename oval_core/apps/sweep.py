"""``oval sweep``: ensembles and parameter studies of oval runs, on Dask.

A sweep file (TOML, see ``docs/sweep.md``) names a base — a legacy RunFile
or a TOML scene —, a set of StartFiles (paths, globs, or the members of an
``oval pack --series``) and parameter overrides: ``[set]`` for every task,
``[grid]`` (every combination, one dimension per key) and ``[[case]]`` (a
list, the dimension ``case``). :func:`expand` turns it into :class:`Task`\\ s
— one StartFile with one set of overrides each, its RunFile written and
read back by oval's own RunFile reader, so that a bad override is refused
before anything runs, naming the sweep file, the line and the key.

Each task is one oval run (:func:`run_task`, the function a Dask worker
calls): the scene is built as ``oval run RUNFILE STARTFILE --with …``
builds it, run in a private folder ``tasks/<id>.partial-…`` and renamed
to ``tasks/<id>`` when its outputs and its ``result.json`` (the macro
curves at full precision, peak and final values, wall time, accuracy
indicators) are complete. The rename is the commit: a worker killed
mid-task leaves only a partial folder, and Dask runs the task again
elsewhere. Bad input (an :class:`~oval_core.api.OvalError`) is a result
too: the task is recorded failed with its one-line message and the sweep
goes on. A task whose committed result has the digest of its present
inputs (RunFile text, StartFile bytes, plugins) is not run again, so a
sweep stopped by Ctrl-C or a lost cluster continues where it stopped.

The scheduling, the retries (``retries``) and the re-running of the tasks
of a lost worker are Dask's (``dask.distributed``; an embedded
:class:`~distributed.LocalCluster` by default, one kernel thread per
worker, or any cluster a :class:`~distributed.Client` reaches); the
result is one :mod:`xarray` dataset, ``sweep.h5`` (HDF5 through
h5netcdf), and a tidy CSV of the per-task summaries. ``oval sweep report``
prints the ensemble statistics and draws the curves with their spread.

Dask and xarray (the ``sweep`` extra) are imported when a sweep runs, not
with this module.
"""

from __future__ import annotations

import csv
import hashlib
import itertools
import json
import math
import os
import re
import shutil
import socket
import tempfile
import threading
import time
import tomllib
import uuid
from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

import click
import numpy as np

from oval_core.api import (
    COMPONENTS,
    InputError,
    OvalError,
    RunParameters,
    Segment,
    WriterPlugin,
    hookimpl,
    user_errors,
)
from oval_core.api import __version__ as OVAL_VERSION

__all__ = [
    "run",
    "run_task",
    "load_spec",
    "expand",
    "build_dataset",
    "open_dataset",
    "ensemble_stats",
    "format_report",
    "write_report_svg",
    "SweepSpec",
    "Task",
    "sweep_command",
]

#: the environment of a worker process: one kernel thread each, so that
#: workers × threads never oversubscribes the cores
THREAD_ENV = {
    "OVAL_THREADS": "1",
    "NUMBA_NUM_THREADS": "1",
    "OMP_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
}
TASKS_DIR = "tasks"
RESULT_FILE = "result.json"
DATASET_FILE = "sweep.h5"
CSV_FILE = "summary.csv"
#: the dimension the ensemble statistics are taken over
ENSEMBLE_DIM = "startfile"
#: writers of a task unless the sweep's [plugins] says (no screen table from workers)
DEFAULT_WRITERS = ["afile", "bfile"]
PLUGIN_KINDS = ("shape", "contact", "boundary", "control", "body")
COMPONENT_NAMES = ("11", "22", "33", "12", "13", "23")
#: ``segment.K.rate_22`` is the 22 component of that segment's defrat
RATE_KEYS = {f"rate_{name}": k for k, name in enumerate(COMPONENT_NAMES)}
SPEC_KEYS = ("name", "runfile", "scene", "startfiles", "series", "count", "out", "retries",
             "workers", "threads", "plugins", "set", "grid", "case")  # fmt: skip
PARAM_FIELDS = {f.name for f in fields(RunParameters)}
SEGMENT_FIELDS = {f.name for f in fields(Segment)} - {"line"}

#: the macro quantities of every output record (B-file names, manual §10.3–10.4)
SCALAR_CURVES = ("timer", "istep", "knrgy", "pnrgy", "ntacts", "chi1", "chi2", "chi3", "chi4",
                 "psi", "viscbt", "viscct", "slidet", "work1t", "xloops")  # fmt: skip
#: quantities derived from the stress and F of each record (compression positive)
DERIVED_CURVES = {
    "stress_ratio": "(s1 - s3)/(s1 + s3) of the principal stresses, compression positive "
    "(the mobilised sin(phi))",
    "deviator": "s1 - s3, compression positive",
    "strain": "largest principal compressive strain of F - I (compression positive)",
    "volumetric_strain": "det F - 1 (negative: compaction)",
}
#: per-task summary values (the dataset's variables without the record dimension)
SUMMARY_FIELDS = {
    "peak_stress_ratio": "largest stress_ratio of the run",
    "peak_deviator": "largest deviator of the run",
    "strain_at_peak": "strain at the peak stress ratio",
    "timer_at_peak": "time at the peak stress ratio",
    "final_stress_ratio": "stress_ratio of the last record",
    "final_strain": "strain of the last record",
    "final_volumetric_strain": "volumetric_strain of the last record",
    "final_coordination": "2 ntacts / n of the last record",
    "final_chi1": "chi1 at the end (force imbalance, manual §10.3)",
    "final_chi2": "chi2 at the end (moment imbalance)",
    "final_psi": "psi at the end (stress-control error)",
    "energy_residual": "relative residual of the energy balance at the end",
    "wall_time": "seconds of the run on its worker",
    "steps": "time steps of the run",
    "n_particles": "particles of the assembly",
    "n_records": "output records of the run",
}
#: what ``oval sweep report`` shows, in this order
REPORT_QUANTITIES = ("peak_stress_ratio", "strain_at_peak", "peak_deviator",
                     "final_volumetric_strain", "final_coordination", "wall_time")  # fmt: skip


def _require_extra(*modules: str) -> None:
    """Import the sweep extra's packages (default: all), or say how to install them."""
    import importlib

    try:
        for module in modules or ("distributed", "xarray", "h5netcdf"):
            importlib.import_module(module)
    except ModuleNotFoundError as exc:
        raise OvalError(f"oval sweep needs the 'sweep' extra ({exc.name} is missing): "
                        "pip install 'oval[sweep]'") from None  # fmt: skip


# --------------------------------------------------------------------------- the sweep file


class _SpecLines:
    """Where keys sit in a sweep file, for messages: dotted path → 1-based line.

    ``[[case]]`` tables are ``case#0``, ``case#1`` …; a key's path is its
    table and its (dotted) name, quotes removed. A rough scan, good for
    ordinary files."""

    _ARRAY = re.compile(r"^\[\[\s*(.+?)\s*\]\]$")
    _TABLE = re.compile(r"^\[\s*(.+?)\s*\]$")
    _KEY = re.compile(r"^([^=\[]+?)\s*=")

    def __init__(self, text: str) -> None:
        self.lines: dict[str, int] = {}
        table, arrays = "", {}
        for number, raw in enumerate(text.splitlines(), start=1):
            line = raw.strip()
            if line.startswith("#") or not line:
                continue
            if match := self._ARRAY.match(line):
                name = self._norm(match.group(1))
                k = arrays[name] = arrays.get(name, -1) + 1
                table = f"{name}#{k}"
            elif match := self._TABLE.match(line):
                table = self._norm(match.group(1))
            elif match := self._KEY.match(line):
                key = self._norm(match.group(1))
                self.lines.setdefault(f"{table}.{key}" if table else key, number)
                continue
            else:
                continue
            self.lines.setdefault(table, number)

    @staticmethod
    def _norm(text: str) -> str:
        return re.sub(r"\s*\.\s*", ".", text.strip()).replace('"', "").replace("'", "")

    def line(self, path: str) -> int | None:
        """The line of ``path``, or of the nearest table above it."""
        while path:
            if path in self.lines:
                return self.lines[path]
            path = path.rpartition(".")[0]
        return None


@dataclass(frozen=True)
class Override:
    """One parameter a sweep sets: its canonical key and where it goes.

    ``section`` is ``params`` (a RunFile field), ``segment`` (a field of
    segment ``segment``, 1-based; 0 = every segment), ``plugins`` (the
    plugin of kind ``name``) or ``plugin_params`` (key ``name`` of the
    table of plugin ``plugin``). ``index`` is the 0-based element of a
    list field (``pcrit.2``, ``segment.2.rate_22``)."""

    key: str
    section: str
    name: str
    segment: int | None = None
    index: int | None = None
    plugin: str = ""
    path: str = ""  # where it is written in the sweep file (for messages)


@dataclass
class SweepSpec:
    """A sweep file, read and checked (:func:`load_spec`).

    ``dims`` lists the dataset's task dimensions in order — ``startfile``,
    the ``[grid]`` keys, ``case`` when there are cases — with their
    coordinate values."""

    name: str
    source: str
    text: str
    folder: Path
    out: Path
    base_name: str
    params: RunParameters
    segments: list[Segment]
    plugins: dict
    plugin_params: dict
    startfiles: list[Path]
    fixed: list[tuple[Override, object]] = field(default_factory=list)
    grid: list[tuple[Override, list]] = field(default_factory=list)
    cases: list[list[tuple[Override, object]]] = field(default_factory=list)
    retries: int = 2
    workers: int = 0
    threads: int = 1
    where: _SpecLines | None = None

    def error(self, message: str, path: str | None = None, key: str | None = None) -> InputError:
        """An InputError naming this sweep file, the line of ``path`` and the ``key``."""
        line = self.where.line(path) if (self.where and path) else None
        return InputError(message, file=self.source, line=line, field=key or path)

    @property
    def dims(self) -> list[tuple[str, list]]:
        out = [(ENSEMBLE_DIM, startfile_labels(self.startfiles, self.folder))]
        out += [(o.key, [_coordinate(v) for v in values]) for o, values in self.grid]
        if self.cases:
            out.append(("case", list(range(len(self.cases)))))
        return out


def startfile_labels(paths: list[Path], folder: Path) -> list[str]:
    """The ``startfile`` coordinate: file names, or paths where two names are equal."""
    names = [p.name for p in paths]
    if len(set(names)) == len(names):
        return names
    return [os.path.relpath(p, folder) for p in paths]


def _coordinate(value):
    """A coordinate value: numbers and strings as they are, lists as JSON text."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, int | float | str):
        return value
    return json.dumps(value)


def load_spec(spec, out: str | Path | None = None) -> SweepSpec:
    """Read a sweep: a SWEEP.toml path, a dict of the same keys (paths
    relative to the working folder), or a :class:`SweepSpec`. ``out``
    replaces the sweep's output folder.

    Raises
    ------
    InputError
        Naming the sweep file, the line and the key, for an unknown key, a
        value of the wrong type, an override the RunFile reader refuses, an
        unknown plugin, a glob that matches nothing; the base's own errors
        name the base file.
    """
    if isinstance(spec, SweepSpec):
        return replace(spec, out=Path(os.path.abspath(out))) if out is not None else spec
    if isinstance(spec, dict):
        data, text, source, folder = spec, json.dumps(spec, default=str), "sweep spec", Path.cwd()
        where = None
    else:
        path = Path(spec)
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise InputError("file not found", file=str(path)) from None
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as error:
            at = re.search(r"at line (\d+)", str(error))
            raise InputError(f"not valid TOML: {error}", file=str(path),
                             line=int(at.group(1)) if at else None) from None  # fmt: skip
        source, folder, where = str(path), path.resolve().parent, _SpecLines(text)
    name_default = Path(source).stem if source != "sweep spec" else "sweep"
    skeleton = SweepSpec(name="", source=source, text=text, folder=folder, out=folder,
                         base_name="", params=RunParameters(), segments=[], plugins={},
                         plugin_params={}, startfiles=[], where=where)  # fmt: skip
    for key in data:
        if key not in SPEC_KEYS:
            raise skeleton.error(f"unknown key {key!r}; allowed keys: {', '.join(SPEC_KEYS)}",
                                 key)  # fmt: skip
    name = data.get("name", name_default)
    if not isinstance(name, str) or not name:
        raise skeleton.error(f"expected a non-empty string, got {name!r}", "name")
    spec_ = replace(skeleton, name=name)
    # absolute: a worker elsewhere has another working folder
    spec_.out = Path(os.path.abspath(out if out is not None else folder / _string(
        spec_, data, "out", f"{name}.sweep")))  # fmt: skip
    for key, low in (("retries", 0), ("workers", 0), ("threads", 1)):
        if key in data:
            value = data[key]
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise spec_.error(f"expected an integer >= {low}, got {value!r}", key)
            setattr(spec_, key, value)
    _read_base(spec_, data)
    _read_startfiles(spec_, data)
    _read_plugins(spec_, data.get("plugins", {}))
    spec_.fixed = [(o, v) for o, v in _overrides(spec_, data.get("set", {}), "set")]
    spec_.grid = _read_grid(spec_, data.get("grid", {}))
    cases = data.get("case", [])
    if not isinstance(cases, list) or not all(isinstance(c, dict) for c in cases):
        raise spec_.error("expected [[case]] tables", "case")
    spec_.cases = [list(_overrides(spec_, c, f"case#{k}")) for k, c in enumerate(cases)]
    return spec_


def _string(spec: SweepSpec, data: dict, key: str, default: str | None = None) -> str | None:
    value = data.get(key, default)
    if value is not None and (not isinstance(value, str) or not value):
        raise spec.error(f"expected a non-empty string (a path), got {value!r}", key)
    return value


def _read_base(spec: SweepSpec, data: dict) -> None:
    """The base the overrides apply to: a RunFile, or a TOML scene."""
    from oval_core.api import read_runfile, read_scene_toml

    runfile, scene = _string(spec, data, "runfile"), _string(spec, data, "scene")
    if (runfile is None) == (scene is None):
        raise spec.error('expected one base: runfile = "<RunFile>" or scene = "<scene.toml>"',
                         "runfile" if runfile else None, "runfile")  # fmt: skip
    if runfile is not None:
        path = spec.folder / runfile
        spec.params, spec.segments = read_runfile(path)
        spec.base_name = path.name
        return
    path = spec.folder / scene
    base = read_scene_toml(path)
    spec.params, spec.segments, spec.base_name = base.params, list(base.segments), base.name
    spec.plugin_params = {k: dict(v) for k, v in base.plugin_params.items()}
    # only the plugins the scene names itself: the others follow each StartFile
    explicit = tomllib.loads(path.read_text(encoding="utf-8")).get("plugins", {})
    spec.plugins = {k: v for k, v in explicit.items() if k in (*PLUGIN_KINDS, "writers")}
    spec.startfiles = [Path(base.startfile)]


def _read_startfiles(spec: SweepSpec, data: dict) -> None:
    """``startfiles`` (paths or globs) and ``series`` + ``count`` (oval pack --series)."""
    from oval_core.apps.pack import series_paths

    found: list[Path] = []
    given = data.get("startfiles", [])
    if isinstance(given, str):
        given = [given]
    if not isinstance(given, list) or not all(isinstance(g, str) and g for g in given):
        raise spec.error(f"expected a list of paths or globs, got {given!r}", "startfiles")
    for pattern in given:
        if any(c in pattern for c in "*?["):
            matches = sorted(p for p in spec.folder.glob(pattern) if p.is_file())
            if not matches:
                raise spec.error(f"no file matches {pattern!r} (in {spec.folder})", "startfiles")
            found += matches
        else:
            found.append(spec.folder / pattern)
    if "series" in data or "count" in data:
        stem, count = _string(spec, data, "series"), data.get("count")
        if stem is None or isinstance(count, bool) or not isinstance(count, int) or count < 1:
            raise spec.error("a series needs series = \"<OUTPUT of oval pack --series>\" and "
                             f"count = <members >= 1>, got count = {count!r}",
                             "count" if stem else "series")  # fmt: skip
        found += series_paths(spec.folder / stem, count)
    if found:
        spec.startfiles = [Path(os.path.abspath(p)) for p in found]
    elif not spec.startfiles:
        raise spec.error('expected startfiles = ["<D-file or glob>", …] or series = "…" with '
                         "count = K", "startfiles")  # fmt: skip
    if len(set(spec.startfiles)) != len(spec.startfiles):
        raise spec.error("a StartFile is named twice", "startfiles")


def _read_plugins(spec: SweepSpec, table) -> None:
    """``[plugins]``: the plugin of a kind for every task, and the writers."""
    from oval_core.api import find_plugins

    if not isinstance(table, dict):
        raise spec.error(f"expected a table [plugins], got {table!r}", "plugins")
    known = find_plugins()
    plugins = dict(spec.plugins)
    for kind, value in table.items():
        where = f"plugins.{kind}"
        if kind == "writers":
            if not isinstance(value, list) or not all(isinstance(v, str) and v for v in value):
                raise spec.error(f"expected a list of writer names, got {value!r}", where)
            names = [("writer", v) for v in value]
        elif kind in PLUGIN_KINDS:
            if not isinstance(value, str) or not value:
                raise spec.error(f"expected a plugin name, got {value!r}", where)
            names = [(kind, value)]
        else:
            raise spec.error(f"unknown plugin kind {kind!r}; allowed: "
                             f"{', '.join((*PLUGIN_KINDS, 'writers'))}", where)  # fmt: skip
        for k, name in names:
            if f"{k}.{name}" not in known:
                others = sorted(i.name for i in known.values() if i.kind == k)
                raise spec.error(f"unknown plugin '{k}.{name}'; {k} plugins available: "
                                 f"{', '.join(others) or 'none'}", where)  # fmt: skip
        plugins[kind] = list(value) if kind == "writers" else value
    plugins.setdefault("writers", list(DEFAULT_WRITERS))
    spec.plugins = plugins


def _flatten(table: dict, prefix: str = ""):
    """(dotted key, value) of a table whose sub-tables are parts of the keys."""
    for key, value in table.items():
        path = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value, dict):
            yield from _flatten(value, path)
        else:
            yield path, value


def _overrides(spec: SweepSpec, table, where: str):
    """The (Override, value) pairs of a [set] or [[case]] table."""
    if not isinstance(table, dict):
        raise spec.error(f"expected a table [{where.split('#')[0]}], got {table!r}", where)
    for key, value in _flatten(table):
        yield parse_key(spec, key, f"{where}.{key}"), value


def _read_grid(spec: SweepSpec, table) -> list[tuple[Override, list]]:
    if not isinstance(table, dict):
        raise spec.error(f"expected a table [grid], got {table!r}", "grid")
    grid, seen = [], set()
    for key, values in _flatten(table):
        override = parse_key(spec, key, f"grid.{key}")
        if not isinstance(values, list) or not values:
            raise spec.error(f"expected a non-empty list of values, got {values!r}",
                             override.path, key)  # fmt: skip
        labels = [json.dumps(v, sort_keys=True, default=str) for v in values]
        if len(set(labels)) != len(labels):
            raise spec.error(f"a value is listed twice in {values!r}", override.path, key)
        if override.key in seen:
            raise spec.error(f"{override.key} is in the grid twice", override.path, key)
        seen.add(override.key)
        grid.append((override, values))
    return grid


def parse_key(spec: SweepSpec, key: str, path: str) -> Override:
    """The :class:`Override` of a sweep key: ``frict`` / ``params.frict``,
    ``pcrit.2``, ``segment.K.FIELD`` (K 1-based or ``all``; FIELD a
    segment field or ``rate_11`` … ``rate_23``), ``plugins.KIND``,
    ``plugin_params.KIND.NAME.KEY``."""
    parts = key.split(".")
    if parts[0] == "params":
        parts = parts[1:]
    head = parts[0] if parts else ""

    def bad(message: str) -> InputError:
        return spec.error(message, path, key)

    if head in PARAM_FIELDS:
        index = _index(parts[1:], getattr(spec.params, head), bad)
        canonical = head if index is None else f"{head}.{index + 1}"
        return Override(canonical, "params", head, index=index, path=path)
    if head == "segment":
        if len(parts) not in (3, 4):
            raise bad("expected segment.K.FIELD (K the segment, 1-based, or 'all')")
        number = 0 if parts[1] == "all" else (int(parts[1]) if parts[1].isdigit() else -1)
        if not 0 <= number <= len(spec.segments) or parts[1] == "0":
            raise bad(f"the base has segments 1 to {len(spec.segments)} (or 'all'), "
                      f"not {parts[1]!r}")  # fmt: skip
        name, rest = parts[2], parts[3:]
        if name in RATE_KEYS and not rest:
            name, index = "defrat", RATE_KEYS[name]
        elif name in SEGMENT_FIELDS:
            index = _index(rest, getattr(spec.segments[0], name), bad)
        else:
            raise bad(f"unknown segment field {name!r}; expected one of "
                      f"{', '.join(sorted(SEGMENT_FIELDS | set(RATE_KEYS)))}")  # fmt: skip
        canonical = f"segment.{parts[1]}.{parts[2]}" + (f".{rest[0]}" if rest else "")
        return Override(canonical, "segment", name, segment=number, index=index, path=path)
    if head == "plugins" and len(parts) == 2 and parts[1] in PLUGIN_KINDS:
        return Override(key, "plugins", parts[1], path=path)
    if head == "plugin_params" and len(parts) >= 4:
        return Override(key, "plugin_params", ".".join(parts[3:]),
                        plugin=f"{parts[1]}.{parts[2]}", path=path)  # fmt: skip
    raise bad("expected a RunFile field (frict, kn, pcrit.1 …), segment.K.FIELD, "
              "plugins.KIND or plugin_params.KIND.NAME.KEY")


def _index(rest: list[str], current, bad) -> int | None:
    """The 0-based element named by ``rest`` (``['2']`` → 1) of a list field."""
    if not rest:
        return None
    if len(rest) > 1 or not isinstance(current, tuple) or not rest[0].isdigit():
        raise bad("only a list field takes an element number, e.g. pcrit.1")
    index = int(rest[0]) - 1
    if not 0 <= index < len(current):
        raise bad(f"expected an element number from 1 to {len(current)}, got {rest[0]}")
    return index


# --------------------------------------------------------------------------- tasks


@dataclass
class Task:
    """One run of a sweep: a StartFile with one set of overrides.

    ``index`` is its position in the dataset's task dimensions;
    ``runfile_text`` the RunFile it runs (written as ``<name>`` in its
    folder); ``digest`` the hash of every input, StartFile bytes included:
    a committed result of another digest is stale."""

    id: str
    index: tuple[int, ...]
    startfile: str
    values: dict
    name: str
    runfile_text: str
    plugins: dict
    plugin_params: dict
    digest: str


def _typed(value, current, index: int | None, name: str, bad):
    """``value`` as the type of the field it replaces (``current``)."""

    def one(v, like):
        if isinstance(v, bool):
            raise bad(f"expected a number, got {v!r}")
        if isinstance(like, int) and not isinstance(like, bool):
            if not isinstance(v, int):
                raise bad(f"expected an integer, got {v!r}")
            return v
        if isinstance(like, float):
            if not isinstance(v, int | float) or not math.isfinite(v):
                raise bad(f"expected a finite real number, got {v!r}")
            return float(v)
        if not isinstance(v, str):
            raise bad(f"expected a string, got {v!r}")
        return v

    if isinstance(current, tuple):
        like = 0 if name == "extra_ints" else 0.0
        if index is not None:
            return current[:index] + (one(value, current[index]),) + current[index + 1 :]
        if not isinstance(value, list) or (current and len(value) != len(current)):
            raise bad(f"expected a list of {len(current)} numbers, got {value!r}")
        return tuple(one(v, current[k] if current else like) for k, v in enumerate(value))
    return one(value, current)


def apply_overrides(spec: SweepSpec, pairs) -> tuple:
    """(params, segments, plugins, plugin_params) of the base with ``pairs``
    of (Override, value) applied, in order."""
    params, segments = spec.params, list(spec.segments)
    plugins = dict(spec.plugins)
    plugin_params = {k: dict(v) for k, v in spec.plugin_params.items()}
    for o, value in pairs:

        def bad(message, o=o):
            return spec.error(message, o.path, o.key)

        if o.section == "params":
            new = _typed(value, getattr(params, o.name), o.index, o.name, bad)
            params = replace(params, **{o.name: new})
        elif o.section == "segment":
            for k in range(len(segments)) if o.segment == 0 else [o.segment - 1]:
                new = _typed(value, getattr(segments[k], o.name), o.index, o.name, bad)
                segments[k] = replace(segments[k], **{o.name: new})
        elif o.section == "plugins":
            if not isinstance(value, str) or not value:
                raise bad(f"expected a plugin name, got {value!r}")
            _check_plugin(spec, o, value)
            plugins[o.name] = value
        else:
            plugin_params.setdefault(o.plugin, {})[o.name] = value
    return params, segments, plugins, plugin_params


def _check_plugin(spec: SweepSpec, o: Override, name: str) -> None:
    from oval_core.api import find_plugins

    known = find_plugins()
    if f"{o.name}.{name}" not in known:
        others = sorted(i.name for i in known.values() if i.kind == o.name)
        raise spec.error(f"unknown plugin '{o.name}.{name}'; {o.name} plugins available: "
                         f"{', '.join(others) or 'none'}", o.path, o.key)  # fmt: skip


def _runfile_text(spec: SweepSpec, params, segments, pairs, scratch: Path) -> str:
    """The RunFile of a task, written and read back by oval's RunFile reader
    (so an override is checked as a RunFile value is); its errors name the
    sweep file and the override's key."""
    from oval_core.api import read_runfile, write_runfile

    path = scratch / spec.base_name
    write_runfile(path, params, segments)
    try:
        read_runfile(path)
    except InputError as exc:
        culprit = next((o for o, _ in pairs if exc.field and o.name in exc.field),
                       pairs[0][0] if pairs else None)  # fmt: skip
        what = f"{exc.field}: {exc.detail}" if exc.field else exc.detail
        if culprit is None:
            raise
        raise spec.error(what, culprit.path, culprit.key) from None
    return path.read_text(encoding="utf-8")


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._=+-]+", "_", str(text)).strip("_") or "x"


def _file_digest(path: Path, cache: dict) -> str:
    if path not in cache:
        try:
            cache[path] = hashlib.sha256(path.read_bytes()).hexdigest()
        except OSError as exc:
            cache[path] = f"unreadable: {type(exc).__name__}"
    return cache[path]


def expand(spec) -> list[Task]:
    """Every task of a sweep, in the order of its dimensions (C order):
    StartFiles × grid values × cases, each with ``[set]`` applied first."""
    spec = load_spec(spec)
    grid_choices = [range(len(values)) for _, values in spec.grid]
    case_choices = range(len(spec.cases)) if spec.cases else [None]
    combos = []
    with tempfile.TemporaryDirectory(prefix="oval-sweep-") as scratch:
        for grid_index in itertools.product(*grid_choices):
            for case in case_choices:
                pairs = list(spec.fixed)
                pairs += [(o, values[i]) for (o, values), i in zip(spec.grid, grid_index,
                                                                   strict=True)]  # fmt: skip
                if case is not None:
                    pairs += spec.cases[case]
                params, segments, plugins, plugin_params = apply_overrides(spec, pairs)
                text = _runfile_text(spec, params, segments, pairs, Path(scratch))
                combos.append((grid_index, case, pairs, text, plugins, plugin_params))
    tasks, digests = [], {}
    for s, startfile in enumerate(spec.startfiles):
        for grid_index, case, pairs, text, plugins, plugin_params in combos:
            values = {o.key: choices[i] for (o, choices), i in zip(spec.grid, grid_index,
                                                                   strict=True)}  # fmt: skip
            if case is not None:
                values["case"] = case
            index = (s, *grid_index) + ((case,) if case is not None else ())
            readable = "__".join([_slug(startfile.name)]
                                 + [f"{_slug(k)}={_slug(_coordinate(v))}" for k, v in
                                    values.items()])[:100]  # fmt: skip
            identity = json.dumps([str(startfile), values, [(o.key, v) for o, v in pairs]],
                                  sort_keys=True, default=str)  # fmt: skip
            task_id = f"{readable}-{hashlib.sha1(identity.encode()).hexdigest()[:8]}"
            inputs = json.dumps([task_id, spec.base_name, text, _file_digest(startfile, digests),
                                 plugins, plugin_params], sort_keys=True, default=str)  # fmt: skip
            tasks.append(Task(
                id=task_id, index=index, startfile=str(startfile), values=values,
                name=spec.base_name, runfile_text=text, plugins=plugins,
                plugin_params=plugin_params, digest=hashlib.sha256(inputs.encode()).hexdigest(),
            ))  # fmt: skip
    return tasks


# --------------------------------------------------------------------------- one task


class SweepRecorder(WriterPlugin):
    """Keeps every output record of a run, at full precision, for the
    task's result (the B-file rounds them to its Fortran fields)."""

    name = "sweep_recorder"

    def __init__(self) -> None:
        self.records: list[dict] = []

    @hookimpl
    def oval_output(self, run, record: dict) -> None:
        kept = {name: float(record[name]) for name in SCALAR_CURVES}
        kept["defout"] = np.array(record["defout"], dtype=float)
        kept["stress"] = np.array(record["stress"], dtype=float)
        self.records.append(kept)


def tensor_names(dim: int) -> list[str]:
    """The stress and defout components of the B-file of a ``dim``-D run."""
    pairs = zip(COMPONENT_NAMES, COMPONENTS, strict=True)
    comps = [c for c, (r, s) in pairs if r < dim and s < dim]
    return [f"defout{c}" for c in comps] + [f"stress{c}" for c in comps]


def curves_of(records: list[dict], dim: int) -> dict[str, np.ndarray]:
    """The record quantities of a run, and the derived curves (compression positive)."""
    curves = {name: np.array([r[name] for r in records], dtype=float) for name in SCALAR_CURVES}
    defout = np.array([r["defout"] for r in records], dtype=float).reshape(-1, 3, 3)
    stress = np.array([r["stress"] for r in records], dtype=float).reshape(-1, 3, 3)
    for c, (r, s) in zip(COMPONENT_NAMES, COMPONENTS, strict=True):
        if r < dim and s < dim:
            curves[f"defout{c}"] = defout[:, r, s]
            curves[f"stress{c}"] = stress[:, r, s]
    d = dim
    sigma = -0.5 * (stress[:, :d, :d] + np.swapaxes(stress[:, :d, :d], 1, 2))
    principal = np.linalg.eigvalsh(sigma)  # ascending
    s1, s3 = principal[:, -1], principal[:, 0]
    total = s1 + s3
    with np.errstate(invalid="ignore", divide="ignore"):
        curves["stress_ratio"] = np.where(total > 0.0, (s1 - s3) / total, np.nan)
    curves["deviator"] = s1 - s3
    eps = 0.5 * (defout[:, :d, :d] + np.swapaxes(defout[:, :d, :d], 1, 2))
    curves["strain"] = -np.linalg.eigvalsh(eps)[:, 0]
    curves["volumetric_strain"] = np.linalg.det(defout[:, :d, :d] + np.eye(d)) - 1.0
    return curves


def summarise(curves: dict, run_summary: dict, n: int) -> dict:
    """Peak and final values of a run, with its accuracy indicators."""
    ratio = curves["stress_ratio"]
    out = {f"final_{key}": float(run_summary[key]) for key in ("chi1", "chi2", "psi")}
    out["energy_residual"] = float(run_summary["energy_residual"])
    out["wall_time"] = float(run_summary["wall_time"])
    out["steps"] = float(run_summary["steps"])
    out["n_particles"] = float(n)
    out["n_records"] = float(len(ratio))
    finite = np.isfinite(ratio)
    peak = int(np.argmax(np.where(finite, ratio, -np.inf))) if finite.any() else None
    nan = float("nan")
    out["peak_stress_ratio"] = float(ratio[peak]) if peak is not None else nan
    out["strain_at_peak"] = float(curves["strain"][peak]) if peak is not None else nan
    out["timer_at_peak"] = float(curves["timer"][peak]) if peak is not None else nan
    out["peak_deviator"] = float(np.max(curves["deviator"])) if len(ratio) else nan
    out["final_stress_ratio"] = float(ratio[-1]) if len(ratio) else nan
    out["final_strain"] = float(curves["strain"][-1]) if len(ratio) else nan
    out["final_volumetric_strain"] = float(curves["volumetric_strain"][-1]) if len(ratio) else nan
    out["final_coordination"] = 2.0 * float(curves["ntacts"][-1]) / n if len(ratio) else nan
    return out


def _limit_threads(threads: int) -> None:
    """One kernel thread per worker (or ``threads``): the environment for
    libraries not yet loaded, numba's own count if it is."""
    for key in THREAD_ENV:
        os.environ.setdefault(key, str(threads))
    import sys

    numba = sys.modules.get("numba")
    if numba is not None:
        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))


def _run_in(folder: Path, task: Task) -> dict:
    """Run ``task`` with its outputs in ``folder``: the scene ``oval run
    RUNFILE STARTFILE --with …`` would build; return its result fields."""
    from oval_core.api import Run, scene_from_legacy, write_scene_toml

    runfile = folder / task.name
    runfile.write_text(task.runfile_text, encoding="utf-8")
    scene = scene_from_legacy(runfile, task.startfile)
    scene.plugins.update(task.plugins)
    for key, table in task.plugin_params.items():
        scene.plugin_params[key] = {**scene.plugin_params.get(key, {}), **table}
    write_scene_toml(scene, folder / "scene.toml")  # `oval run scene.toml` runs it again
    run = Run(scene, out_dir=folder)
    recorder = SweepRecorder()
    run.registry.manager.register(recorder, name="writer.sweep_recorder")
    summary = run.run()
    if summary.get("stopped"):
        # not the task's fault: no committed result, Dask may run it again
        raise RuntimeError(f"the run of {task.id} stopped: {summary['stopped']}")
    curves = curves_of(recorder.records, run.dim)
    return {
        "status": "ok",
        "message": "",
        "dim": run.dim,
        "summary": summarise(curves, summary, run.n),
        "curves": {name: values.tolist() for name, values in curves.items()},
    }


def read_result(folder: Path) -> dict | None:
    """The committed result in a task folder, or None."""
    try:
        return json.loads((Path(folder) / RESULT_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def _commit(partial: Path, final: Path, result: dict) -> dict:
    """Make ``partial`` the task's folder ``final`` with one rename; when
    another attempt committed the same inputs first, keep that one."""
    (partial / RESULT_FILE).write_text(json.dumps(result), encoding="utf-8")
    for _ in range(3):
        try:
            os.rename(partial, final)
            return result
        except OSError:
            existing = read_result(final)
            if existing is not None and existing.get("digest") == result["digest"]:
                shutil.rmtree(partial, ignore_errors=True)
                return existing
            stale = final.with_name(f"{final.name}.stale-{uuid.uuid4().hex[:8]}")
            try:
                os.rename(final, stale)
            except OSError:
                continue
            shutil.rmtree(stale, ignore_errors=True)
    raise RuntimeError(f"cannot commit the result of task {final.name} in {final.parent}")


def run_task(task: Task, out_dir: str, threads: int = 1) -> dict:
    """Run one task (on a Dask worker, or anywhere) and commit its folder
    ``<out_dir>/tasks/<id>``; return its result.

    An :class:`~oval_core.api.OvalError` (bad input, a run stopped by its
    guards) is the task's result: status ``failed`` and the one-line
    message. Any other exception is raised, for Dask to retry."""
    _limit_threads(threads)
    tasks = Path(out_dir) / TASKS_DIR
    final = tasks / task.id
    done = read_result(final)
    if done is not None and done.get("digest") == task.digest:
        return done  # committed by an earlier attempt of this task
    tasks.mkdir(parents=True, exist_ok=True)
    partial = tasks / f"{task.id}.partial-{uuid.uuid4().hex[:8]}"
    partial.mkdir()
    started = time.perf_counter()
    try:
        result = _run_in(partial, task)
    except OvalError as exc:
        message = " ".join(str(exc).split())
        result = {"status": "failed", "message": message, "dim": None,
                  "summary": {}, "curves": {}}  # fmt: skip
    except BaseException:
        shutil.rmtree(partial, ignore_errors=True)
        raise
    result.update(id=task.id, digest=task.digest, startfile=task.startfile,
                  values=task.values, task_wall_time=time.perf_counter() - started,
                  host=socket.gethostname(), pid=os.getpid(), oval_version=OVAL_VERSION,
                  finished=time.strftime("%Y-%m-%dT%H:%M:%S%z"))  # fmt: skip
    return _commit(partial, final, result)


# --------------------------------------------------------------------------- the driver


@dataclass
class Progress:
    """Where a sweep stands, for a progress display."""

    total: int
    done: int = 0  # tasks with a result, skipped ones included
    failed: int = 0
    running: int = 0
    skipped: int = 0  # results already there when the sweep started
    elapsed: float = 0.0
    eta: float | None = None
    dashboard: str | None = None


#: Dask settings of the embedded cluster, where every core runs a kernel:
#: the workers' statistical profiler samples the running thread's Python
#: stack every 10 ms, which cannot see into a numba kernel and took 7-15 %
#: more worker CPU time in a sweep of LoadComp runs; the event-loop tick,
#: the memory monitor and the system monitor sample less often (an idle
#: 2-worker cluster took 6.5 % of a core, now 2 %). A cluster reached with
#: ``--scheduler`` keeps its own configuration.
EMBEDDED_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "100ms",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
}


def usable_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def local_cluster(workers: int = 0, threads: int = 1):
    """An embedded LocalCluster sized to the machine: ``workers`` processes
    (0 = cores // threads) of ``threads`` kernel threads each."""
    import importlib.util

    import dask
    from distributed import LocalCluster

    n = workers or max(1, usable_cores() // threads)
    env = {key: str(threads) for key in THREAD_ENV}
    dashboard = None  # the dashboard needs bokeh
    if importlib.util.find_spec("bokeh") is not None:
        dashboard = ":8787" if _port_free(8787) else ":0"  # Dask's usual port, else any
    # the workers' nannies pass this configuration on to the workers
    with dask.config.set(EMBEDDED_CONFIG):
        return LocalCluster(n_workers=n, threads_per_worker=threads, processes=True, env=env,
                            dashboard_address=dashboard)  # fmt: skip


def _port_free(port: int) -> bool:
    with socket.socket() as probe:
        try:
            probe.bind(("", port))
        except OSError:
            return False
    return True


def connect(scheduler: str):
    """A Client of an existing cluster: ``tcp://HOST:PORT`` (any Dask
    address) or the path of a scheduler file."""
    from distributed import Client

    if "://" in scheduler or not Path(scheduler).is_file():
        return Client(scheduler)
    return Client(scheduler_file=scheduler)


def _one_line(exc: BaseException) -> str:
    return " ".join(f"{type(exc).__name__}: {exc}".split())


def _gather(client, spec: SweepSpec, todo: list[Task], results: dict, state: Progress,
            progress: Callable[[Progress], None] | None) -> None:  # fmt: skip
    """Submit ``todo`` to ``client`` and put each result in ``results`` as it comes."""
    from distributed import wait

    keys = [f"oval-sweep-{task.id}-{task.digest[:12]}" for task in todo]
    futures = client.map(run_task, todo, out_dir=str(spec.out), threads=spec.threads, key=keys,
                         retries=spec.retries, pure=False)  # fmt: skip
    task_of = {future.key: task for future, task in zip(futures, todo, strict=True)}
    pending = set(futures)
    started = time.monotonic()
    slots = max(1, sum(client.nthreads().values()))
    prepared = False
    try:
        while pending:
            if not prepared and len(pending) < slots:
                # a core is free from now on: load the dataset's modules
                # (about a second) there instead of after the last task
                prepared = True
                threading.Thread(target=_import_dataset_modules, daemon=True).start()
            try:
                done, _ = wait(list(pending), timeout=0.5, return_when="FIRST_COMPLETED")
            except TimeoutError:
                done = set()
            for future in done:
                pending.discard(future)
                task = task_of[future.key]
                if future.status == "finished":
                    results[task.id] = future.result()
                else:  # retries used up, or the task killed its workers: not committed
                    results[task.id] = {"status": "failed", "message": _future_error(future),
                                        "summary": {}, "curves": {}}  # fmt: skip
                state.done += 1
                state.failed += results[task.id]["status"] != "ok"
            if progress is not None:
                # a worker may hold more tasks than it has threads; those wait
                processing = client.processing()
                threads = client.nthreads()
                state.running = sum(min(len(set(keys_) & task_of.keys()), threads.get(w, 1))
                                    for w, keys_ in processing.items())  # fmt: skip
                state.elapsed = time.monotonic() - started
                ran = state.done - state.skipped
                left = state.total - state.done
                state.eta = state.elapsed / ran * left if ran else None
                progress(state)
    except BaseException:
        client.cancel(list(pending))
        raise


def _import_dataset_modules() -> None:
    try:
        import h5netcdf  # noqa: F401
        import xarray  # noqa: F401
    except ImportError:  # write_outputs says what to install
        pass


def _future_error(future) -> str:
    try:
        return _one_line(future.exception())
    except BaseException as exc:  # a cancelled future raises instead
        return _one_line(exc)


def _clean_partials(spec: SweepSpec, tasks: list[Task]) -> None:
    """Remove what attempts that did not commit left behind (killed workers)."""
    folder = spec.out / TASKS_DIR
    ids = {task.id for task in tasks}
    for path in folder.glob("*.partial-*") if folder.is_dir() else []:
        if path.name.rpartition(".partial-")[0] in ids:
            shutil.rmtree(path, ignore_errors=True)


def run(spec, client=None, *, out: str | Path | None = None, workers: int | None = None,
        progress: Callable[[Progress], None] | None = None):  # fmt: skip
    """Run a sweep and return its dataset (also written as ``sweep.h5`` and
    ``summary.csv`` in the sweep's output folder).

    ``spec``: a SWEEP.toml path, a dict of its keys, or a :class:`SweepSpec`.
    ``client``: a :class:`distributed.Client` to run on (a notebook's own,
    or one of a cluster), or a scheduler's address or scheduler file (see
    :func:`connect`; connected only when there is work); without one, an
    embedded LocalCluster of ``workers`` processes (default: the sweep's
    ``workers``, 0 = one per core) is started and closed. Tasks whose results are already complete
    are not run again; when nothing is left to run, no cluster starts.
    ``progress`` is called with a :class:`Progress` about twice a second.
    """
    spec = load_spec(spec, out=out)
    tasks = expand(spec)
    spec.out.mkdir(parents=True, exist_ok=True)
    results: dict[str, dict] = {}
    for task in tasks:
        done = read_result(spec.out / TASKS_DIR / task.id)
        if done is not None and done.get("digest") == task.digest:
            results[task.id] = done
    todo = [task for task in tasks if task.id not in results]
    state = Progress(total=len(tasks), done=len(results), skipped=len(results),
                     failed=sum(r["status"] != "ok" for r in results.values()))  # fmt: skip
    if todo:
        _require_extra()
        cluster, owned = None, client is None or isinstance(client, str | Path)
        if client is None:
            from distributed import Client

            cluster = local_cluster(workers if workers is not None else spec.workers,
                                    spec.threads)  # fmt: skip
            client = Client(cluster)
        elif owned:
            client = connect(str(client))
        try:
            state.dashboard = getattr(client, "dashboard_link", None) if _has_dashboard(
                client) else None  # fmt: skip
            if progress is not None:
                progress(state)
            _gather(client, spec, todo, results, state, progress)
        except BaseException:
            # keep what is done: the next run continues from it
            write_outputs(spec, tasks, results, ran=state.done - state.skipped)
            raise
        finally:
            if owned:
                _close(client, cluster)
    elif progress is not None:
        progress(state)
    _clean_partials(spec, tasks)
    return write_outputs(spec, tasks, results, ran=len(todo))


def _close(client, cluster) -> None:
    """Close an embedded cluster. Its workers may take longer than the
    nanny's 4 s to exit after a run (numba's threads); that is no news."""
    import logging

    nanny = logging.getLogger("distributed.nanny")
    level = nanny.level
    nanny.setLevel(logging.ERROR)
    try:
        client.close()
        if cluster is not None:
            cluster.close()
    finally:
        nanny.setLevel(level)


def _has_dashboard(client) -> bool:
    try:
        return bool(client.scheduler_info().get("services", {}).get("dashboard"))
    except Exception:  # a scheduler that does not say
        return False


# --------------------------------------------------------------------------- results


def build_dataset(spec: SweepSpec, tasks: list[Task], results: dict, ran: int = 0):
    """The sweep's xarray Dataset: dimensions (startfile, grid keys…, [case],
    record) for the record quantities, (startfile, grid keys…, [case]) for
    the per-task status, message and summaries. Missing records are NaN;
    a task without a result has status ``pending``."""
    import xarray as xr

    dims = spec.dims
    names = tuple(name for name, _ in dims)
    shape = tuple(len(values) for _, values in dims)
    good = [results[t.id] for t in tasks if results.get(t.id, {}).get("status") == "ok"]
    dim = max((r["dim"] for r in good), default=2)
    n_records = max((len(r["curves"]["timer"]) for r in good), default=0)
    curve_names = [*SCALAR_CURVES, *tensor_names(dim), *DERIVED_CURVES]
    curves = {name: np.full((*shape, n_records), np.nan) for name in curve_names}
    summaries = {name: np.full(shape, np.nan) for name in SUMMARY_FIELDS}
    status = np.full(shape, "pending", dtype=object)
    message = np.full(shape, "", dtype=object)
    task_ids = np.full(shape, "", dtype=object)
    for task in tasks:
        task_ids[task.index] = task.id
        result = results.get(task.id)
        if result is None:
            continue
        status[task.index] = result["status"]
        message[task.index] = result.get("message", "")
        for name, value in result.get("summary", {}).items():
            if name in summaries:
                summaries[name][task.index] = value
        for name, values in result.get("curves", {}).items():
            if name in curves:
                curves[name][task.index][: len(values)] = values
    variables = {}
    for name, values in curves.items():
        doc = DERIVED_CURVES.get(name, f"{name} of each output record (B-file, manual §10.3-10.4)")
        variables[name] = ((*names, "record"), values, {"description": doc})
    for name, values in summaries.items():
        variables[name] = (names, values, {"description": SUMMARY_FIELDS[name]})
    variables["status"] = (names, status, {"description": "ok, failed or pending"})
    variables["message"] = (names, message, {"description": "the one-line error of a failure"})
    variables["task"] = (names, task_ids, {"description": f"the task's folder under {TASKS_DIR}/"})
    coords = {name: values for name, values in dims}
    coords["record"] = np.arange(n_records)
    coords["startfile_path"] = (ENSEMBLE_DIM, [str(p) for p in spec.startfiles])
    if spec.cases:
        coords["case_label"] = ("case", [", ".join(f"{o.key}={_coordinate(v)}" for o, v in case)
                                         for case in spec.cases])  # fmt: skip
    attrs = {
        "title": spec.name,
        "source": spec.source,
        "spec": spec.text,
        "base": spec.base_name,
        "ensemble_dim": ENSEMBLE_DIM,
        "parameter_dims": json.dumps([n for n in names if n != ENSEMBLE_DIM]),
        "dim": dim,
        "tasks_run": ran,
        "oval_version": OVAL_VERSION,
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }
    return xr.Dataset(variables, coords=coords, attrs=attrs)


def write_outputs(spec: SweepSpec, tasks: list[Task], results: dict, ran: int = 0):
    """Write ``sweep.h5`` and ``summary.csv`` (each replaced whole, atomically)."""
    _require_extra("xarray", "h5netcdf")
    ds = build_dataset(spec, tasks, results, ran=ran)
    spec.out.mkdir(parents=True, exist_ok=True)
    target = spec.out / DATASET_FILE
    scratch = target.with_name(f".{target.name}.{uuid.uuid4().hex[:8]}")
    ds.to_netcdf(scratch, engine="h5netcdf")
    os.replace(scratch, target)
    write_csv(spec, tasks, results, spec.out / CSV_FILE)
    return ds


def write_csv(spec: SweepSpec, tasks: list[Task], results: dict, path: Path) -> Path:
    """The tidy table: one row per task, its parameters, status and summary."""
    keys = [o.key for o, _ in spec.grid] + (["case"] if spec.cases else [])
    header = ["task", ENSEMBLE_DIM, *keys, "status", "message", *SUMMARY_FIELDS]
    scratch = path.with_name(f".{path.name}.{uuid.uuid4().hex[:8]}")
    with scratch.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        for task in tasks:
            result = results.get(task.id, {})
            summary = result.get("summary", {})
            writer.writerow([task.id, Path(task.startfile).name,
                             *[_coordinate(task.values[k]) for k in keys],
                             result.get("status", "pending"), result.get("message", ""),
                             *[repr(summary[k]) if k in summary else "" for k in
                               SUMMARY_FIELDS]])  # fmt: skip
    os.replace(scratch, path)
    return path


def open_dataset(path: str | Path):
    """A sweep dataset read into memory (the file is closed again)."""
    _require_extra("xarray", "h5netcdf")
    import xarray as xr

    path = Path(path)
    if not path.is_file():
        raise InputError("file not found", file=str(path))
    try:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            ds = ds.load()
    except (OSError, ValueError) as exc:
        raise InputError(f"not a sweep dataset: {_one_line(exc)}", file=str(path)) from None
    if "status" not in ds or ds.attrs.get("ensemble_dim") not in ds.dims:
        raise InputError("not a sweep dataset (no status variable or ensemble dimension); "
                         "expected the sweep.h5 of oval sweep", file=str(path))  # fmt: skip
    return ds


def ensemble_stats(ds, quantities=REPORT_QUANTITIES) -> list[dict]:
    """Per combination of the parameter dimensions: the number of ok,
    failed and pending members of the ensemble, and the mean and standard
    deviation (ddof = 1; NaN for one member) of each quantity over the ok
    members."""
    ensemble = ds.attrs.get("ensemble_dim", ENSEMBLE_DIM)
    pdims = [d for d in ds["status"].dims if d != ensemble]
    rows = []
    for combo in itertools.product(*(range(ds.sizes[d]) for d in pdims)):
        part = ds.isel(dict(zip(pdims, combo, strict=True)))
        status = np.asarray(part["status"].values, dtype=str)
        ok = status == "ok"
        row = {
            "labels": {d: _label(ds, d, i) for d, i in zip(pdims, combo, strict=True)},
            "index": dict(zip(pdims, combo, strict=True)),
            "ok": int(ok.sum()),
            "failed": int((status == "failed").sum()),
            "pending": int((status == "pending").sum()),
        }
        for name in quantities:
            values = np.asarray(part[name].values, dtype=float)[ok]
            mean = float(np.mean(values)) if len(values) else float("nan")
            std = float(np.std(values, ddof=1)) if len(values) > 1 else float("nan")
            row[name] = (mean, std)
        rows.append(row)
    return rows


def _label(ds, dim: str, i: int):
    """The value of parameter ``dim`` at ``i``; a case is named by its overrides."""
    if dim == "case" and "case_label" in ds.coords:
        return f"{i}: {ds['case_label'].values[i]}"
    return ds[dim].values[i].item()


def _fmt(value: float) -> str:
    return "nan" if not math.isfinite(value) else f"{value:.4g}"


def format_report(ds) -> str:
    """The report of a sweep dataset: one line per parameter combination,
    mean ± std over the ensemble, then the failed tasks."""
    ensemble = ds.attrs.get("ensemble_dim", ENSEMBLE_DIM)
    status = np.asarray(ds["status"].values, dtype=str)
    lines = [f"sweep {ds.attrs.get('title', '')}: {status.size} tasks "
             f"({(status == 'ok').sum()} ok, {(status == 'failed').sum()} failed, "
             f"{(status == 'pending').sum()} pending); mean ± std over the {ds.sizes[ensemble]} "
             f"{ensemble}s of each line"]  # fmt: skip
    rows = ensemble_stats(ds)
    pdims = list(rows[0]["labels"]) if rows else []
    header = [*pdims, "ok", *REPORT_QUANTITIES]
    table = [header]
    for row in rows:
        cells = [str(_coordinate(v)) for v in row["labels"].values()]
        cells.append(f"{row['ok']}/{row['ok'] + row['failed'] + row['pending']}")
        cells += [f"{_fmt(m)} ± {_fmt(s)}" for m, s in (row[q] for q in REPORT_QUANTITIES)]
        table.append(cells)
    widths = [max(len(r[c]) for r in table) for c in range(len(header))]
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip()
              for r in table]  # fmt: skip
    failed = np.argwhere(status == "failed")
    for index in failed:
        where = tuple(int(i) for i in index)
        lines.append(f"failed: {ds['task'].values[where]}: {ds['message'].values[where]}")
    return "\n".join(lines)


PALETTE = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2",
           "#17becf", "#7f7f7f", "#bcbd22")  # fmt: skip


def write_report_svg(ds, path: str | Path, x: str = "strain", y: str = "stress_ratio") -> Path:
    """The curves of a sweep: for each parameter combination the ensemble's
    mean of ``y`` against the mean of ``x``, record by record, with a band
    of ± one standard deviation of ``y``."""
    import svgwrite

    from oval_core.api import nice_number

    path = Path(path)
    rows = ensemble_stats(ds, quantities=())
    ensemble = ds.attrs.get("ensemble_dim", ENSEMBLE_DIM)
    series = []
    for row in rows:
        part = ds.isel(row["index"])
        ok = np.asarray(part["status"].values, dtype=str) == "ok"
        if not ok.any() or ds.sizes["record"] == 0:
            continue
        xs = np.asarray(part[x].values, dtype=float)[ok]
        ys = np.asarray(part[y].values, dtype=float)[ok]
        keep = np.isfinite(xs).all(axis=0) & np.isfinite(ys).all(axis=0)
        mean_x, mean_y = xs.mean(axis=0)[keep], ys.mean(axis=0)[keep]
        std_y = ys.std(axis=0, ddof=1)[keep] if len(ys) > 1 else np.zeros(keep.sum())
        label = ", ".join(f"{d}={_coordinate(v)}" for d, v in row["labels"].items()) or "all"
        series.append((f"{label} (n={int(ok.sum())})", mean_x, mean_y, std_y))
    longest = max((len(name) for name, *_ in series), default=0)
    right = max(230, int(5.6 * longest) + 60)  # room for the legend's labels
    width, height, left, top, bottom = 530 + right, 500, 80, 50, 60
    plot_w, plot_h = width - left - right, height - top - bottom
    drawing = svgwrite.Drawing(str(path), size=(width, height), profile="full")
    drawing.add(drawing.rect((0, 0), (width, height), fill="white"))
    font = dict(font_size=12, font_family="sans-serif")
    drawing.add(drawing.text(f"sweep {ds.attrs.get('title', '')}: mean ± std over the "
                             f"{ensemble}s", insert=(left, 28), font_size=16,
                             font_family="sans-serif"))  # fmt: skip
    if not series:
        drawing.add(drawing.text("no task finished", insert=(left + 20, top + 40), **font))
        drawing.save()
        return path
    xmax = max(float(np.max(sx)) for _, sx, _, _ in series)
    xmin = min(0.0, min(float(np.min(sx)) for _, sx, _, _ in series))
    ymax = max(float(np.max(sy + sd)) for _, _, sy, sd in series)
    ymin = min(0.0, min(float(np.min(sy - sd)) for _, _, sy, sd in series))
    xstep, ystep = nice_number((xmax - xmin) / 5 or 1.0), nice_number((ymax - ymin) / 5 or 1.0)
    x0, x1 = math.floor(xmin / xstep) * xstep, math.ceil(xmax / xstep) * xstep
    y0, y1 = math.floor(ymin / ystep) * ystep, math.ceil(ymax / ystep) * ystep
    x1, y1 = (x1 if x1 > x0 else x0 + xstep), (y1 if y1 > y0 else y0 + ystep)

    def page(px, py):
        return (left + (px - x0) / (x1 - x0) * plot_w,
                top + plot_h - (py - y0) / (y1 - y0) * plot_h)  # fmt: skip

    for k in range(int(round((x1 - x0) / xstep)) + 1):
        value = x0 + k * xstep
        px, _ = page(value, y0)
        drawing.add(drawing.line((px, top), (px, top + plot_h), stroke="#dddddd"))
        drawing.add(drawing.text(f"{value:.3g}", insert=(px - 12, top + plot_h + 18), **font))
    for k in range(int(round((y1 - y0) / ystep)) + 1):
        value = y0 + k * ystep
        _, py = page(x0, value)
        drawing.add(drawing.line((left, py), (left + plot_w, py), stroke="#dddddd"))
        drawing.add(drawing.text(f"{value:.3g}", insert=(left - 50, py + 4), **font))
    drawing.add(drawing.rect((left, top), (plot_w, plot_h), fill="none", stroke="black"))
    drawing.add(drawing.text(DERIVED_CURVES.get(x, x).split(" (")[0] if x in DERIVED_CURVES
                             else x, insert=(left, height - 20), **font))  # fmt: skip
    label = drawing.text(f"{y}", insert=(0, 0), **font)
    label.rotate(-90)
    label.translate(-(top + plot_h / 2 + 40), 20)
    drawing.add(label)
    for k, (name, sx, sy, sd) in enumerate(series):
        colour = PALETTE[k % len(PALETTE)]
        band = [page(a, b) for a, b in zip(sx, sy + sd, strict=True)]
        band += [page(a, b) for a, b in zip(sx[::-1], (sy - sd)[::-1], strict=True)]
        drawing.add(drawing.polygon(band, fill=colour, fill_opacity=0.2, stroke="none"))
        drawing.add(drawing.polyline([page(a, b) for a, b in zip(sx, sy, strict=True)],
                                     fill="none", stroke=colour, stroke_width=1.5))  # fmt: skip
        ly = top + 14 + 18 * k
        drawing.add(drawing.line((left + plot_w + 15, ly - 4), (left + plot_w + 35, ly - 4),
                                 stroke=colour, stroke_width=3))  # fmt: skip
        drawing.add(drawing.text(name, insert=(left + plot_w + 40, ly), font_size=10,
                                 font_family="sans-serif"))  # fmt: skip
    drawing.save()
    return path


# --------------------------------------------------------------------------- the command line


class _SweepGroup(click.Group):
    """``oval sweep SWEEP.toml`` is ``oval sweep run SWEEP.toml``."""

    def parse_args(self, ctx, args):
        if args and args[0] not in self.commands and args[0] not in ("--help", "-h"):
            args = ["run", *args]
        return super().parse_args(ctx, args)


@click.group("sweep", cls=_SweepGroup)
def sweep_command() -> None:
    """Ensembles and parameter studies: many oval runs on Dask.

    \b
    oval sweep SWEEP.toml [options]     run a sweep (same as: oval sweep run …)
    oval sweep report sweep.h5          ensemble mean ± std and an SVG of the curves

    See docs/sweep.md for the sweep file.
    """


def _show_progress():
    """A rich progress bar over the tasks; returns (callback, stop)."""
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        TextColumn,
        TimeElapsedColumn,
    )
    from rich.progress import Progress as Bar

    bar = Bar(TextColumn("sweep"), BarColumn(), MofNCompleteColumn(),
              TextColumn("{task.fields[state]}"), TimeElapsedColumn(),
              TextColumn("eta {task.fields[eta]}"),
              console=Console(stderr=True), transient=False)  # fmt: skip
    handle = {"task": None, "dashboard": None}

    def show(state: Progress) -> None:
        if handle["task"] is None:
            bar.start()
            handle["task"] = bar.add_task("sweep", total=state.total, state="", eta="-")
        if state.dashboard and handle["dashboard"] != state.dashboard:
            handle["dashboard"] = state.dashboard
            bar.console.print(f"Dask dashboard: {state.dashboard}")
        text = (f"done {state.done - state.failed} · running {state.running} · "
                f"failed {state.failed}" + (f" · {state.skipped} already done"
                                            if state.skipped else ""))  # fmt: skip
        eta = "-" if state.eta is None else time.strftime("%H:%M:%S", time.gmtime(state.eta))
        bar.update(handle["task"], completed=state.done, state=text, eta=eta)

    return show, bar.stop


@sweep_command.command("run")
@click.argument("sweep_file", metavar="SWEEP.toml", type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", default=None, type=click.Path(file_okay=False),
              help="Output folder (default: the sweep's `out`, or NAME.sweep beside "
                   "it).")  # fmt: skip
@click.option("--workers", type=click.IntRange(0), default=None,
              help="Workers of the embedded LocalCluster (default: the sweep's, 0 = one per "
                   "core).")  # fmt: skip
@click.option("--scheduler", default=None, metavar="ADDRESS|FILE",
              help="Run on an existing Dask cluster: its address (tcp://host:8786) or "
                   "scheduler file.")  # fmt: skip
@click.option("--quiet", is_flag=True, help="No progress bar.")
@user_errors
def run_command(sweep_file, out_dir, workers, scheduler, quiet) -> None:
    """Run SWEEP.toml: every task once, skipping those already complete."""
    import sys

    spec = load_spec(sweep_file, out=out_dir)
    show, stop = (None, None) if quiet else _show_progress()
    try:
        ds = run(spec, client=scheduler, workers=workers, progress=show)
    except KeyboardInterrupt:
        click.echo(f"oval sweep: interrupted; what finished is in {spec.out / DATASET_FILE}, "
                   "run the sweep again to continue", err=True)  # fmt: skip
        sys.exit(130)
    except OSError as exc:  # the scheduler unreachable or lost (CommClosedError is one)
        click.echo(f"oval sweep: lost the Dask cluster ({_one_line(exc)}); what finished is in "
                   f"{spec.out / DATASET_FILE}, run the sweep again to continue",
                   err=True)  # fmt: skip
        sys.exit(1)
    finally:
        if stop is not None:
            stop()
    status = np.asarray(ds["status"].values, dtype=str)
    for index in np.argwhere(status == "failed"):
        where = tuple(int(i) for i in index)
        click.echo(f"failed: {ds['task'].values[where]}: {ds['message'].values[where]}", err=True)
    click.echo(f"wrote {spec.out / DATASET_FILE} and {spec.out / CSV_FILE}: {status.size} tasks, "
               f"{(status == 'ok').sum()} ok, {(status == 'failed').sum()} failed "
               f"({ds.attrs['tasks_run']} run now)")  # fmt: skip
    if (status != "ok").any():
        sys.exit(1)


@sweep_command.command("report")
@click.argument("dataset", metavar="sweep.h5", type=click.Path(dir_okay=False))
@click.option("--svg", "svg_path", default=None, type=click.Path(dir_okay=False),
              help="The SVG of the curves (default: sweep.svg beside the dataset).")  # fmt: skip
@click.option("-x", "x_name", default="strain", show_default=True,
              help="Record quantity on the x axis.")  # fmt: skip
@click.option("-y", "y_name", default="stress_ratio", show_default=True,
              help="Record quantity on the y axis.")  # fmt: skip
@user_errors
def report_command(dataset, svg_path, x_name, y_name) -> None:
    """Print the ensemble statistics of a sweep and draw its curves."""
    ds = open_dataset(dataset)
    for name, option in ((x_name, "-x"), (y_name, "-y")):
        if name not in ds or "record" not in ds[name].dims:
            known = sorted(v for v in ds.data_vars if "record" in ds[v].dims)
            raise InputError(f"{option} {name}: expected a record quantity, one of "
                             f"{', '.join(known)}", file=str(dataset), field=option)  # fmt: skip
    click.echo(format_report(ds))
    target = Path(svg_path) if svg_path else Path(dataset).with_suffix(".svg")
    write_report_svg(ds, target, x=x_name, y=y_name)
    click.echo(f"wrote {target}")
