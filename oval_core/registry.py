"""Finding plugins without importing them, and loading the ones a scene picks.

Finding reads metadata only:

* entry points of the group ``oval`` (names ``kind.name``, values
  ``module:object``), from every installed distribution, oval's own included;
* drop-ins in plugins.d folders: the project's ``plugins.d/``, ``./plugins.d``,
  the user's config dir (``~/.config/oval/plugins.d``, or
  ``$XDG_CONFIG_HOME/oval/plugins.d``) and every folder of
  ``$OVAL_PLUGINS_PATH`` (``os.pathsep``-separated). A drop-in is either a
  ``.py`` module that declares ``OVAL_PLUGIN = "kind.name"`` as a literal at
  top level (read with :mod:`ast`, never executed while listing), or a
  ``.toml`` manifest::

      [plugin]
      name = "contact.my_model"
      target = "my_model.py:plugin"     # file next to the manifest, or module:object
      version = "0.1"

Loading imports exactly one plugin, when a scene or a command selects it,
and registers its hook implementations with the run's plugin manager.
"""

from __future__ import annotations

import ast
import hashlib
import importlib
import importlib.metadata as metadata
import importlib.util
import os
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

import pluggy

from oval_core import hookspecs
from oval_core.errors import PluginError

GROUP = "oval"
#: drop-in files that could not be read as plugins: path → message (filled by listing)
KINDS = ("shape", "contact", "boundary", "control", "body", "writer", "plot")
PROJECT_PLUGINS_D = Path(__file__).resolve().parent.parent / "plugins.d"
BROKEN: dict[str, str] = {}


@dataclass(frozen=True)
class PluginInfo:
    """What is known of a plugin before it is imported."""

    kind: str
    name: str
    target: str  # "module:object" or "/path/file.py:object"
    origin: str  # "built-in", "entry point" or "drop-in"
    version: str
    source: str  # distribution name or drop-in file

    @property
    def key(self) -> str:
        return f"{self.kind}.{self.name}"


def plugin_dirs() -> list[Path]:
    """The plugins.d folders searched for drop-ins, in order."""
    dirs = [PROJECT_PLUGINS_D, Path.cwd() / "plugins.d"]
    config = os.environ.get("XDG_CONFIG_HOME") or os.path.join(Path.home(), ".config")
    dirs.append(Path(config) / "oval" / "plugins.d")
    for item in os.environ.get("OVAL_PLUGINS_PATH", "").split(os.pathsep):
        if item:
            dirs.append(Path(item))
    unique: list[Path] = []
    for d in dirs:
        d = d.resolve()
        if d not in unique:
            unique.append(d)
    return unique


def _split_key(key: str, where: str) -> tuple[str, str]:
    kind, sep, name = key.partition(".")
    if not sep or not name or kind not in KINDS:
        raise PluginError(
            f"{where}: plugin name '{key}' must be 'kind.name' with kind one of {', '.join(KINDS)}"
        )
    return kind, name


def _entry_point_plugins() -> list[PluginInfo]:
    found = []
    for ep in metadata.entry_points(group=GROUP):
        dist = ep.dist
        dist_name = dist.metadata["Name"] if dist is not None else "?"
        version = dist.version if dist is not None else "?"
        origin = "built-in" if dist_name == "oval" else "entry point"
        try:
            kind, name = _split_key(ep.name, f"entry point of {dist_name}")
        except PluginError:
            continue
        found.append(PluginInfo(kind, name, ep.value, origin, version, dist_name))
    return found


def _literal_assignments(path: Path) -> dict:
    """Top-level ``NAME = <literal>`` assignments of a module, without running it."""
    try:
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    except SyntaxError as exc:
        # a drop-in that means to be a plugin but does not parse is reported
        text = path.read_text(encoding="utf-8", errors="replace")
        return {"__syntax_error__": str(exc)} if "OVAL_PLUGIN" in text else {}
    except (OSError, UnicodeDecodeError):
        return {}
    values = {}
    for node in tree.body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1:
            target = node.targets[0]
            if isinstance(target, ast.Name):
                try:
                    values[target.id] = ast.literal_eval(node.value)
                except ValueError:
                    pass
    return values


def _dropin_plugins() -> list[PluginInfo]:
    found = []
    BROKEN.clear()
    for folder in plugin_dirs():
        if not folder.is_dir():
            continue
        for path in sorted(folder.iterdir()):
            if path.suffix == ".py":
                values = _literal_assignments(path)
                key = values.get("OVAL_PLUGIN")
                if values.get("__syntax_error__"):
                    BROKEN[str(path)] = f"{path}: not valid Python: {values['__syntax_error__']}"
                    continue
                if not isinstance(key, str):
                    continue
                try:
                    kind, name = _split_key(key, str(path))
                except PluginError as exc:
                    BROKEN[str(path)] = str(exc)
                    continue
                obj = values.get("OVAL_PLUGIN_OBJECT", "plugin")
                version = str(values.get("__version__", "0"))
                found.append(PluginInfo(kind, name, f"{path}:{obj}", "drop-in", version, str(path)))
            elif path.suffix == ".toml":
                try:
                    manifest = tomllib.loads(path.read_text(encoding="utf-8"))["plugin"]
                    key, target = manifest["name"], manifest["target"]
                    kind, name = _split_key(key, str(path))
                except (OSError, KeyError, TypeError, tomllib.TOMLDecodeError, PluginError) as exc:
                    # one broken manifest must not stop every run: list it as broken
                    BROKEN[str(path)] = (
                        f"{path}: a plugin manifest needs a [plugin] table with 'name' "
                        f"('kind.name') and 'target' ('file.py:object' or 'module:object'); "
                        f"{type(exc).__name__}: {exc}"
                    )
                    continue
                module, _, obj = target.partition(":")
                if module.endswith(".py"):
                    module = str((path.parent / module).resolve())
                target = f"{module}:{obj or 'plugin'}"
                version = str(manifest.get("version", "0"))
                found.append(PluginInfo(kind, name, target, "drop-in", version, str(path)))
    return found


def find_plugins() -> dict[str, PluginInfo]:
    """Every plugin that can be had, ``"kind.name" → PluginInfo``; imports nothing.

    A drop-in overrides an entry point of the same name (a user's local
    version wins), and a later plugins.d folder overrides an earlier one.
    """
    plugins: dict[str, PluginInfo] = {}
    for info in _entry_point_plugins():
        plugins.setdefault(info.key, info)
    for info in _dropin_plugins():
        plugins[info.key] = info
    return plugins


def _import_target(info: PluginInfo):
    module_name, _, obj_name = info.target.rpartition(":")
    try:
        if module_name.endswith(".py"):
            path = Path(module_name).resolve()
            # one module per file, whatever its stem: two x.py in two folders differ
            digest = hashlib.sha1(str(path).encode()).hexdigest()[:12]
            mod_name = f"oval_dropin_{path.stem}_{digest}"
            module = sys.modules.get(mod_name)
            if module is None:
                spec = importlib.util.spec_from_file_location(mod_name, path)
                module = importlib.util.module_from_spec(spec)
                sys.modules[mod_name] = module
                try:
                    spec.loader.exec_module(module)
                except BaseException:
                    del sys.modules[mod_name]  # a fixed file is loaded afresh next time
                    raise
        else:
            module = importlib.import_module(module_name)
        return getattr(module, obj_name)
    except Exception as exc:  # a broken plugin must not look like a core crash
        raise PluginError(
            f"plugin '{info.key}' ({info.origin}, {info.source}) could not be loaded: "
            f"{type(exc).__name__}: {exc}"
        ) from exc


class Registry:
    """The plugins of one run: found lazily, imported on demand."""

    def __init__(self) -> None:
        self.manager = pluggy.PluginManager("oval")
        self.manager.add_hookspecs(hookspecs)
        self._found: dict[str, PluginInfo] | None = None
        self.loaded: dict[str, object] = {}

    @property
    def found(self) -> dict[str, PluginInfo]:
        if self._found is None:
            self._found = find_plugins()
        return self._found

    def names(self, kind: str) -> list[str]:
        return sorted(info.name for info in self.found.values() if info.kind == kind)

    def load(self, kind: str, name: str):
        """Import plugin ``kind.name``, register its hooks, return its object."""
        key = f"{kind}.{name}"
        if key in self.loaded:
            return self.loaded[key]
        info = self.found.get(key)
        if info is None:
            known = ", ".join(self.names(kind)) or "none"
            broken = "".join(f"; {message}" for message in BROKEN.values())
            raise PluginError(f"unknown plugin '{key}'; {kind} plugins available: {known}{broken}")
        obj = _import_target(info)
        self.loaded[key] = obj
        if self.manager.get_plugin(key) is None:
            self.manager.register(obj, name=key)
        return obj

    @property
    def hook(self):
        return self.manager.hook


def loaded_modules_of(prefix: str = "oval_plugins.") -> list[str]:
    """Names of the plugin modules imported in this process (for checks)."""
    return sorted(m for m in sys.modules if m.startswith(prefix))
