"""Scenes and segments for Python users: readable names over the manual's codes.

``Scene`` and ``Segment`` are the core's dataclasses
(``oval_core.scene``) with what a notebook needs on top: loading
(``Scene.from_legacy``, ``Scene.from_toml``), building in code
(``Scene.new``), writing (``Scene.to_toml``), plugin selection
(``Scene.use``) and segments written with readable keywords
(``control``, ``rates``, ``goal``, ``final`` …) as well as the RunFile's
(``icontr``, ``defrat``, ``igoal``, ``finalv`` …). Both are subclasses, so
everything that takes a core scene takes these, and a segment compares
equal to the core's segment of the same fields.
"""

from __future__ import annotations

import copy
from collections.abc import Iterable, Mapping
from dataclasses import fields
from pathlib import Path

from oval_core import scene as _core
from oval_core.errors import InputError, PluginError

__all__ = ["Scene", "Segment", "SEGMENT_NAMES", "GOAL_NAMES", "KROTAT_NAMES"]

#: readable keyword → the RunFile's field (manual §8.2)
SEGMENT_NAMES = {
    "control": "icontr",
    "rates": "defrat",
    "goal": "igoal",
    "rotation": "krotat",
    "final": "finalv",
    "output_every": "ipts",
    "restart_file": "idump",
    "boundaries": "iflexc",
    "micro_files": "imicro",
    "plot_file": "iplot",
}
#: the six components in the manual's order (icontr digits, defrat, igoal's first digit − 1)
COMPONENT_LABELS = ("11", "22", "33", "12", "13", "23")
#: krotat (§8.2.4) by name
KROTAT_NAMES = {"free": 0, "no_rotation": 1, "no_translation": 2, "mean_field": 3}
#: igoal by name: "time" (70: finalv is a duration), "F22" (20: F22 crosses finalv),
#: "stress11" (11: σ11 crosses finalv) …
GOAL_NAMES = {"time": 70}
for _k, _c in enumerate(COMPONENT_LABELS, start=1):
    GOAL_NAMES[f"F{_c}"] = 10 * _k
    GOAL_NAMES[f"stress{_c}"] = 10 * _k + 1
_CONTROL_WORDS = {"strain": "0", "deformation": "0", "rate": "0", "0": "0",
                  "stress": "1", "1": "1"}  # fmt: skip


def _bad(readable: str, message: str) -> InputError:
    legacy = SEGMENT_NAMES.get(readable, readable)
    label = readable if legacy == readable else f"{readable} ({legacy})"
    return InputError(message, field=label)


def _per_component(value, readable: str, convert) -> list:
    """Six values from a sequence of six or a mapping ``{"22": v, …}`` (others left None)."""
    if isinstance(value, Mapping):
        out = [None] * 6
        for key, item in value.items():
            if str(key) not in COMPONENT_LABELS:
                raise _bad(readable, f"unknown component {key!r}; expected one of "
                                     + ", ".join(COMPONENT_LABELS))  # fmt: skip
            out[COMPONENT_LABELS.index(str(key))] = convert(item)
        return out
    items = list(value)
    if len(items) != 6:
        raise _bad(readable, f"expected six values (11, 22, 33, 12, 13, 23) or a mapping "
                             f"like {{'22': ...}}, got {len(items)}")  # fmt: skip
    return [convert(item) for item in items]


def _control_code(value) -> str:
    if isinstance(value, str) and value.isdigit():
        return value.zfill(6)

    def digit(word):
        text = str(word).strip().lower()
        if text not in _CONTROL_WORDS:
            raise _bad("control", f"expected 'strain' or 'stress' (or 0/1), got {word!r}")
        return _CONTROL_WORDS[text]

    return "".join(d or "0" for d in _per_component(value, "control", digit))


def _goal_code(value) -> int:
    if isinstance(value, str) and not value.isdigit():
        if value not in GOAL_NAMES:
            raise _bad("goal", f"unknown goal {value!r}; expected 'time', 'F11'..'F23', "
                               "'stress11'..'stress23' or the two-digit code")  # fmt: skip
        return GOAL_NAMES[value]
    return int(value)


def _krotat_code(value) -> int:
    if isinstance(value, str) and not value.isdigit():
        if value not in KROTAT_NAMES:
            raise _bad("rotation", f"unknown rotation {value!r}; expected one of "
                                   + ", ".join(KROTAT_NAMES))  # fmt: skip
        return KROTAT_NAMES[value]
    return int(value)


_CONVERT = {
    "icontr": _control_code,
    "defrat": lambda v: tuple(r or 0.0 for r in _per_component(v, "rates", float)),
    "igoal": _goal_code,
    "krotat": _krotat_code,
    "idump": int,
    "imicro": int,
    "iplot": int,
}


class Segment(_core.Segment):
    """One segment of the deformation-stress path (manual §8.2).

    Give the fields by the RunFile's names or by readable ones (not both
    for one field):

    ==================  ==========  ===============================================
    readable            RunFile     value
    ==================  ==========  ===============================================
    ``control``         icontr      ``"100000"``, six words ``"strain"``/``"stress"``
                                    or ``{"11": "stress"}`` (others: strain)
    ``rates``           defrat      six rates or ``{"22": -5e-7}`` (others 0)
    ``goal``            igoal       ``"time"``, ``"F22"``, ``"stress11"`` … or 70, 20, 11
    ``final``           finalv      the goal's threshold, or the duration for ``"time"``
    ``rotation``        krotat      ``"free"``, ``"no_rotation"``, ``"no_translation"``,
                                    ``"mean_field"`` or 0–3
    ``output_every``    ipts        output every so many steps
    ``restart_file``    idump       True: a C-file at the end of the segment
    ``micro_files``     imicro      True: F-files at its start
    ``plot_file``       iplot       True: a G-file at its start (for plots, snapshots)
    ``boundaries``      iflexc      the two boundary digits (0: periodic)
    ==================  ==========  ===============================================

    Every value is checked as in a RunFile; a bad one raises
    ``InputError`` naming the field.

    Example: compression in x2 with σ11 held, for 2000 time units::

        Segment(control={"11": "stress"}, rates={"22": -1e-6}, goal="time",
                final=2000.0, output_every=100)
    """

    def __init__(self, *args, **given) -> None:
        values = {}
        for key, value in given.items():
            legacy = SEGMENT_NAMES.get(key, key)
            if legacy in values:
                raise _bad(key, f"given twice (as {legacy} and as {key})")
            if key in SEGMENT_NAMES or legacy in _CONVERT:
                try:
                    value = _CONVERT.get(legacy, lambda v: v)(value)
                except (TypeError, ValueError) as exc:
                    raise _bad(key, f"cannot read {value!r}: {exc}") from None
            values[legacy] = value
        known = {f.name for f in fields(_core.Segment)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise InputError(f"unknown segment field(s) {', '.join(unknown)}; expected "
                             + ", ".join([*SEGMENT_NAMES, *sorted(known)]))  # fmt: skip
        super().__init__(*args, **values)
        self._check()

    def _check(self) -> None:
        from oval_core.formats.runfile import SEGMENT_FIELDS, check_segment

        readable = {legacy: name for name, legacy in SEGMENT_NAMES.items()}
        for spec in SEGMENT_FIELDS:
            value = getattr(self, spec.attr)
            if spec.index is not None:
                value = value[spec.index]
            problem = check_segment(spec.name, value)
            if problem is not None:
                raise _bad(readable.get(spec.attr, spec.attr), problem)

    def __eq__(self, other) -> bool:
        """Equal fields, wherever the segments came from (``line`` only places messages)."""
        if not isinstance(other, _core.Segment):
            return NotImplemented
        return all(getattr(self, f.name) == getattr(other, f.name)
                   for f in fields(_core.Segment) if f.name != "line")  # fmt: skip

    __hash__ = None  # type: ignore[assignment]  (mutable, as the core's)

    @property
    def control(self) -> dict[str, str]:
        """Per component 11 … 23: ``"strain"`` (rate driven) or ``"stress"`` (held)."""
        return {c: ("stress" if d == "1" else "strain")
                for c, d in zip(COMPONENT_LABELS, self.icontr, strict=True)}  # fmt: skip

    @property
    def goal(self) -> str:
        """``igoal`` by name (``"time"``, ``"F22"``, ``"stress11"`` …)."""
        first, second = divmod(self.igoal, 10)
        if first == 7:
            return "time"
        return ("stress" if second == 1 else "F") + COMPONENT_LABELS[first - 1]


def _as_segment(segment) -> Segment:
    if isinstance(segment, Segment):
        return segment
    if isinstance(segment, _core.Segment):
        return Segment(**{f.name: getattr(segment, f.name) for f in fields(segment)})
    if isinstance(segment, Mapping):
        return Segment(**segment)
    raise InputError(f"a segment is a Segment or a mapping of its fields, got {segment!r}")


class Scene(_core.Scene):
    """Everything a run needs: the assembly, the parameters, the path, the plugins.

    Load one (``from_legacy``, ``from_toml``) or build one
    (``new``); choose plugins with ``use``; run it with
    ``oval.run``. ``segments`` (also ``path``) is a list of
    ``Segment``; ``params`` the RunFile's general parameters
    (``RunParameters``, the manual's names).
    """

    def __init__(self, *args, **given) -> None:
        super().__init__(*args, **given)
        if isinstance(self.params, Mapping):
            self.params = _params(self.params)
        if not self.plugins:
            from oval_core.formats.legacy import default_plugins

            self.plugins = default_plugins(self.assembly, self.params.imodel)
        self.segments = [_as_segment(s) for s in self.segments]

    # ------------------------------------------------------------- loading
    @classmethod
    def _of(cls, scene: _core.Scene) -> Scene:
        return cls(**{f.name: getattr(scene, f.name) for f in fields(_core.Scene)})

    @classmethod
    def from_legacy(cls, runfile: str | Path, startfile: str | Path) -> Scene:
        """The scene of an OVAL RunFile and its StartFile (D-, E- or C-file, as istart says)."""
        from oval_core.formats.legacy import scene_from_legacy

        return cls._of(scene_from_legacy(runfile, startfile))

    @classmethod
    def from_toml(cls, path: str | Path) -> Scene:
        """The scene of a TOML scene file (docs/formats.md, "TOML scene")."""
        from oval_core.formats.toml_scene import read_scene_toml

        return cls._of(read_scene_toml(path))

    @classmethod
    def new(
        cls,
        assembly,
        segments: Iterable,
        *,
        name: str = "scene",
        plugins: Mapping | None = None,
        **params,
    ) -> Scene:
        """A scene built in code.

        ``assembly``: an ``Assembly``, the path of a
        D-file, or what ``oval.pack`` returns. ``segments``:
        ``Segment`` objects (or mappings of their fields). ``params``:
        RunFile parameters by the manual's names (``algori=2``, ``frict=0.5``,
        ``pcrit=(0.05, 0.05, 0.0)`` …), the rest at their defaults. Plugins
        follow OVAL's choices (the shape the assembly names, contact from imodel,
        periodic, servo, A-, B-file and screen writers) unless ``plugins``
        names others.
        """
        from oval_core.formats.dfile import read_dfile

        startfile = ""
        if hasattr(assembly, "assembly"):  # a Packed
            startfile = str(assembly.path or "")
            assembly = assembly.assembly
        elif isinstance(assembly, str | Path):
            startfile = str(assembly)
            assembly = read_dfile(assembly)
        scene = cls(
            name=name,
            params=_params(params),
            segments=list(segments),
            assembly=assembly,
            plugins=dict(plugins or {}),
            startfile=startfile,
        )
        if not scene.segments:
            raise InputError("a scene needs at least one segment", field="segments")
        return scene

    # ------------------------------------------------------------- changing
    @property
    def path(self) -> list[Segment]:
        """The deformation-stress path: the list of segments (the same list as ``segments``)."""
        return self.segments

    def use(self, key: str, **params) -> Scene:
        """Select plugin ``kind.name`` and give it parameters; returns the scene.

        A shape, contact, boundary, control or body plugin replaces the
        scene's choice; a writer is added to the writers. ``params`` go to
        ``plugin_params[key]`` (what a TOML scene's ``[plugin_params."key"]``
        holds), e.g. ``scene.use("contact.hertz_mindlin", G=29e9, nu=0.15)``.
        Only the plugins' metadata is read here; an unknown name raises
        ``PluginError`` listing those of its kind.
        """
        from oval_core.registry import find_plugins

        kind, sep, name = key.partition(".")
        if not sep or not name:
            raise PluginError(f"use({key!r}): expected 'kind.name', e.g. 'contact.linear'")
        found = find_plugins()
        if key not in found:
            names = sorted(info.name for info in found.values() if info.kind == kind)
            raise PluginError(f"unknown plugin '{key}'; {kind} plugins available: "
                              + (", ".join(names) or "none"))  # fmt: skip
        if kind == "writer":
            writers = list(self.plugins.get("writers", []))
            if name not in writers:
                writers.append(name)
            self.plugins["writers"] = writers
        elif kind in ("shape", "contact", "boundary", "control", "body"):
            self.plugins[kind] = name
        else:
            raise PluginError(f"use({key!r}): a scene selects shape, contact, boundary, "
                              "control, body or writer plugins")  # fmt: skip
        if params:
            self.plugin_params.setdefault(key, {}).update(params)
        return self

    def copy(self) -> Scene:
        """An independent copy (parameters, path, plugins; the assembly's arrays too)."""
        return copy.deepcopy(self)

    # ------------------------------------------------------------- writing
    def to_toml(self, path: str | Path | None = None) -> str:
        """The scene as a TOML scene file's text; with ``path``, also written there.

        A scene built in code from an assembly with no file gets its D-file
        written beside the TOML file first (``D<name>``), which the TOML
        file then names; without ``path`` such a scene cannot be written
        (the TOML file names its StartFile) and raises ``InputError``.
        """
        from oval_core.formats.dfile import write_dfile
        from oval_core.formats.toml_scene import format_scene_toml

        if path is None:
            if not self.startfile:
                raise InputError("the scene's assembly has no file yet: give to_toml a "
                                 "path (its D-file is written beside it)",
                                 field="startfile")  # fmt: skip
            return format_scene_toml(self, Path.cwd() / f"{self.name}.toml")
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        if not self.startfile:
            dfile = path.parent / f"D{self.name}"
            write_dfile(dfile, self.assembly)
            self.startfile = str(dfile)
        text = format_scene_toml(self, path)
        path.write_text(text, encoding="utf-8")
        return text


def _params(values) -> _core.RunParameters:
    if isinstance(values, _core.RunParameters):
        return values
    known = {f.name for f in fields(_core.RunParameters)}
    unknown = sorted(set(values) - known)
    if unknown:
        raise InputError(f"unknown RunFile parameter(s) {', '.join(unknown)}; expected "
                         + ", ".join(sorted(known)))  # fmt: skip
    params = _core.RunParameters(**{k: (tuple(v) if isinstance(v, list) else v)
                                    for k, v in values.items()})  # fmt: skip
    from oval_core.formats.runfile import GENERAL_FIELDS, check_general

    for spec in GENERAL_FIELDS:
        value = getattr(params, spec.attr)
        if spec.index is not None:
            value = value[spec.index]
        problem = check_general(spec.name, value)
        if problem is not None:
            raise InputError(problem, field=spec.name)
    if params.nloop1 == 0:
        params.nloop1 = 3  # §8.1.13, as in a RunFile
    return params
