"""Composing one time-step kernel per scene.

Each stage of the time step that has variants is filled by a plugin's
kernel module (:class:`KernelPlan`): the boundary's ``branch_vector`` and
``boundary_interactions``, the shape's ``pair_contact``, the contact
model's ``contact_force`` and ``reset_history``, a body force's
``body_forces`` (or the core's empty one), the control's ``cell_rate``,
and the rotation integrator the shape names. :func:`compose` writes a copy
of :mod:`oval_core.kernels.step_template` with those imports into oval's
kernel cache and imports it. numba sees the chosen functions as module
globals, inlines them into ``run_steps`` and caches the compiled result on
disk, keyed by the module's name and source.

Why a generated module and not a closure: a closure-composed kernel is as
fast, but numba's on-disk cache never hits for closures (their cells pickle
differently in every process), so every run would recompile (~10 s). Passing
the jitted functions as arguments instead was 12× slower (DESIGN.md).

The module name is a hash of the composed source, the source of every
module it imports from oval or from the plugins' packages (followed
through their own imports) and numba's version, so editing any of them
makes a new kernel.
The hash reads the sources on disk: a long-running process that imported a
kernel module before it was edited must be restarted (or the kernel cache
folder emptied), or it would compile the old code under the new name.
"""

from __future__ import annotations

import ast
import contextlib
import hashlib
import importlib
import importlib.util
import os
import re
import sys
import threading
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import numba

from oval_core.errors import PluginError

ROTATIONS = {
    "planar": "rotate_planar",
    "isotropic": "rotate_isotropic",
}

_BLOCK = re.compile(
    r"# --- composed imports: replaced per scene by oval_core.compose ---\n.*?"
    r"# --- end of composed imports ---\n",
    re.S,
)


_CACHE_UNSAVED: list[str] = []  # the reasons numba's cache could not be saved, once each
_DEFERRED: list[str] = []  # warnings held while a compile notice is on the line
_NOTICE_ON = threading.Event()


def _warn(line: str) -> None:
    if _NOTICE_ON.is_set():
        _DEFERRED.append(line)
    else:
        sys.stderr.write(line + "\n")


def _numba_cache_saves_never_fail() -> None:
    """numba saves each function it compiles with ``cache=True`` to its cache
    folder in the middle of the compile, and an OSError there (a full disk, a
    quota, a folder made read-only) ran out of the compile and crashed the
    run. Only the cache is lost when it cannot be written: the compiled code
    is in memory already (numba adds the overload before it saves it, and
    removes its half-written temporary file). So the save is guarded: one
    line on stderr says the kernel will compile again next time."""
    from numba.core import caching

    if getattr(caching.Cache, "_oval_guarded", False):
        return
    save = caching.Cache.save_overload

    def save_overload(self, sig, data):
        try:
            save(self, sig, data)
        except OSError as exc:
            reason = exc.strerror or str(exc)
            if reason not in _CACHE_UNSAVED:
                _CACHE_UNSAVED.append(reason)
                folder = getattr(self, "_cache_path", None) or "numba's cache folder"
                _warn(
                    f"oval: warning: numba's cache could not be saved in {folder} ({reason}); "
                    "the run goes on, and the kernel compiles again next time"
                )

    caching.Cache.save_overload = save_overload
    caching.Cache._oval_guarded = True


_numba_cache_saves_never_fail()


def cache_dir() -> Path:
    """Where composed kernels live: ``$OVAL_CACHE_DIR`` or ``~/.cache/oval``."""
    root = os.environ.get("OVAL_CACHE_DIR")
    if root:
        base = Path(root)
    else:
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "oval"
    path = base / "kernels"
    path.mkdir(parents=True, exist_ok=True)
    return path


@dataclass(frozen=True)
class KernelPlan:
    """Which plugin kernel module fills each stage of a scene's time step.

    ``body`` is ``None`` when the scene selects no body force (the core's
    empty stage is composed); ``rotation`` is a key of :data:`ROTATIONS` or a
    shape plugin's own integrator as ``"package.module:function"``.
    """

    shape: str
    contact: str
    boundary: str
    control: str
    rotation: str
    dim: int
    body: str | None = None
    #: whether the boundary has rigid walls: its ``wall_planes`` and the
    #: shape's ``wall_contact`` fill the core's wall stage
    walls: bool = False
    #: whether the contact model declares a reach (acts across a gap): the
    #: shape's ``pair_gap`` then gives the geometry of every candidate pair
    reach: bool = False
    #: with a reach: the model keeps its history while apart within the reach
    persistent_history: bool = False
    #: with a reach: the model's history column that is > 0 while bonded (-1: none)
    bond_column: int = -1
    #: per-contact geometry history columns the shape declares (0: none): the
    #: kernel then calls the shape's ``pair_contact_history`` with them
    geometry_history: int = 0
    #: the first of those columns in the contact history block (after the model's)
    geometry_column: int = -1
    #: contact points per pair the shape declares (1: its ``pair_contact``);
    #: K > 1 composes its ``pair_contact_point`` over a list of K entries per pair
    contact_points: int = 1
    #: threads of the pair and integration stages, a compile-time constant:
    #: 1 is the plain serial kernel; more split the particles into THREADS
    #: ranges with per-thread force buffers (the same bits for a given count)
    threads: int = 1
    #: whether the boundary's ``boundary_interactions`` reads or changes the
    #: particles' forces (with threads they are then summed before it runs)
    boundary_forces: bool = True
    #: stage module → the plugin that brought it ("shape.capsule"), so that an
    #: error in that module names the plugin; not part of the kernel's identity
    owners: dict[str, str] | None = field(default=None, compare=False, hash=False)

    def imports(self) -> str:
        """The composed import block: one line per stage."""
        if self.rotation not in ROTATIONS and ":" not in self.rotation:
            raise PluginError(
                f"rotation integrator '{self.rotation}' is unknown; known: {', '.join(ROTATIONS)}"
                " (or a shape's own, given as 'package.module:function')"
            )
        body = self.body or "oval_core.kernels.null_stages"
        if self.walls:
            walls = (f"from {self.boundary} import wall_planes\n"
                     f"from {self.shape} import wall_contact\n")  # fmt: skip
        else:
            walls = "from oval_core.kernels.null_stages import wall_planes, wall_contact\n"
        gap = self.shape if self.reach else "oval_core.kernels.null_stages"
        # without a reach the persistence and bond flags mean nothing: one kernel
        persistent = bool(self.reach and self.persistent_history)
        bond = int(self.bond_column) if self.reach else -1
        geometry = int(self.geometry_history) if self.geometry_history > 0 else 0
        geometry_column = int(self.geometry_column) if geometry else -1
        history = self.shape if geometry else "oval_core.kernels.null_stages"
        points = max(1, int(self.contact_points))
        point = self.shape if points > 1 else "oval_core.kernels.null_stages"
        threads = max(1, int(self.threads))
        # one thread sums no buffers: the flag means nothing there, one kernel
        boundary_forces = bool(self.boundary_forces) or threads == 1
        return (
            "# --- composed imports (generated by oval_core.compose) ---\n"
            f"from {self.boundary} import branch_vector, boundary_interactions\n"
            f"from {self.shape} import pair_contact\n"
            f"from {gap} import pair_gap\n"
            f"from {history} import pair_contact_history\n"
            f"from {point} import pair_contact_point\n"
            f"from {self.contact} import contact_force, reset_history\n"
            f"from {body} import body_forces\n"
            f"{walls}"
            f"from {self.control} import cell_rate\n"
            f"{_rotation_import(self.rotation)}\n"
            "\n"
            f"DIM = {int(self.dim)}  # the scene's dimension, a compile-time constant\n"
            f"HAS_BODY = {self.body is not None}  # whether the body-force stage runs\n"
            f"HAS_WALLS = {bool(self.walls)}  # whether the wall stage runs\n"
            f"HAS_REACH = {bool(self.reach)}  # whether the contact model acts across a gap\n"
            f"PERSISTENT_HISTORY = {persistent}  # the model keeps its history while apart\n"
            f"BOND_COLUMN = {bond}  # the history column > 0 while bonded (-1: none)\n"
            f"GEOMETRY_HISTORY = {geometry}  # the shape's per-contact geometry columns\n"
            f"GEOMETRY_COLUMN = {geometry_column}  # the first of them in the history block\n"
            f"CONTACT_POINTS = {points}  # contact points per pair (entries per pair in the list)\n"
            f"THREADS = {threads}  # threads of the pair and integration stages\n"
            f"BOUNDARY_FORCES = {boundary_forces}  # the boundary stage uses the forces\n"
            "# --- end of composed imports ---\n"
        )


def _rotation_import(rotation: str) -> str:
    """The import line of the rotation stage: a built-in integrator by its
    key in :data:`ROTATIONS`, or a shape plugin's own as ``module:function``
    (aspherical bodies bring theirs)."""
    if ":" in rotation:
        module, function = rotation.split(":", 1)
        return f"from {module} import {function} as rotate"
    return f"from oval_core.kernels.rotation import {ROTATIONS[rotation]} as rotate"


def _find(module: str):
    spec = importlib.util.find_spec(module)
    if spec is None or spec.origin is None:
        raise PluginError(f"kernel module '{module}' cannot be found")
    return spec


def _module_source(module: str) -> str:
    return Path(_find(module).origin).read_text(encoding="utf-8")


def _imported_modules(source: str, package: str | None) -> set[str]:
    """Absolute names of the modules a source imports (``from x import y``
    also names ``x.y``, in case y is a module)."""
    names = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = importlib.util.resolve_name("." * node.level + base, package or "")
            names.add(base)
            names.update(f"{base}.{alias.name}" for alias in node.names)
    return names


def kernel_dependencies(source: str, roots: set[str]) -> dict[str, str]:
    """Every module the composed source imports, directly or through other
    modules, whose top-level package is in ``roots``: name → source text.
    The kernel's hash covers all of them, so editing any (a helper such as
    ``oval_core/kernels/mat3.py`` included) makes a new kernel."""
    found: dict[str, str] = {}
    pending = [(source, None)]
    while pending:
        text, package = pending.pop()
        for name in sorted(_imported_modules(text, package)):
            if name in found or name.split(".")[0] not in roots:
                continue
            spec = _spec_or_none(name)
            if spec is None or spec.origin is None or not spec.origin.endswith(".py"):
                continue
            found[name] = Path(spec.origin).read_text(encoding="utf-8")
            is_package = spec.submodule_search_locations is not None
            pending.append((found[name], name if is_package else name.rpartition(".")[0]))
    return found


def _spec_or_none(name: str):
    """The module's spec, or None when ``name`` is not a module (an imported
    function's name, say)."""
    try:
        return importlib.util.find_spec(name)
    except (ImportError, AttributeError, ValueError):
        return None


#: the pair stage's geometry call, which a multi-point shape's replaces
_POINT_CALL = "pair_contact(params, orient, i, j, bx, by, bz)\n"
_POINT_MARK = "(POINT_CALL)\n"


def kernel_source(plan: KernelPlan) -> str:
    """The text of the composed module.

    For a shape with ``contact_points`` K > 1 the pair stage's call of
    ``pair_contact`` (the line after the template's POINT_CALL mark) becomes
    a call of the shape's ``pair_contact_point`` for the entry's point; a
    one-point shape's kernel is the template's, byte for byte."""
    template = _module_source("oval_core.kernels.step_template")
    source, count = _BLOCK.subn(plan.imports(), template)
    if count != 1:
        raise PluginError("the kernel template lost its import block")
    if plan.contact_points > 1:
        mark = source.find(_POINT_MARK)
        call = source.find(_POINT_CALL, mark)
        if mark < 0 or call < 0 or source.count(_POINT_MARK) != 1:
            raise PluginError("the kernel template lost its POINT_CALL mark")
        point = ("pair_contact_point(params, orient, i, j, bx, by, bz,"
                 " (e - start[i]) % CONTACT_POINTS)\n")  # fmt: skip
        source = source[:call] + point + source[call + len(_POINT_CALL) :]
    return source


def compose(plan: KernelPlan):
    """Import (writing it first if needed) the composed kernel module.

    Returns a :class:`CheckedKernel`: the module, whose entry points turn a
    numba typing or lowering error in a plugin's kernel into a
    :class:`PluginError` naming the plugin, its file and line."""
    stage_modules = [plan.shape, plan.contact, plan.boundary, plan.control, plan.body]
    if ":" in plan.rotation:
        stage_modules.append(plan.rotation.split(":", 1)[0])
    owners = plan.owners or {}
    for module in stage_modules:
        if module:
            _find(module)  # a clear error for a module that does not exist
            _import_stage(module, owners.get(module))
    _check_stage_functions(plan, owners)
    source = kernel_source(plan)
    roots = {"oval_core"} | {m.split(".")[0] for m in stage_modules if m}
    digest = hashlib.sha256()
    digest.update(source.encode())
    for name, text in sorted(kernel_dependencies(source, roots).items()):
        digest.update(name.encode())
        digest.update(text.encode())
    digest.update(numba.__version__.encode())
    name = f"oval_kernel_{digest.hexdigest()[:16]}"
    if name in sys.modules:
        return CheckedKernel(sys.modules[name], plan, owners)
    folder = cache_dir()
    path = folder / f"{name}.py"
    if not path.exists() or path.read_text(encoding="utf-8") != source:
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        try:
            tmp.write_text(source, encoding="utf-8")
            os.replace(tmp, path)  # atomic: a parallel run never sees half a file
        except OSError as exc:  # a full disk: compile from memory, uncached
            tmp.unlink(missing_ok=True)
            return CheckedKernel(_module_in_memory(name, source, path, exc), plan, owners)
    if str(folder) not in sys.path:
        sys.path.append(str(folder))
    importlib.invalidate_caches()
    return CheckedKernel(importlib.import_module(name), plan, owners)


def _module_in_memory(name: str, source: str, path: Path, exc: OSError):
    """The composed kernel module made from its source text without a file
    (the cache folder could not take it): numba cannot cache a function
    without a source file, so ``cache=True`` is dropped; the kernel compiles
    on every run until the folder has room again."""
    import types

    sys.stderr.write(
        f"oval: warning: the kernel could not be written to {path.parent} "
        f"({exc.strerror or exc}); it is compiled without numba's cache\n"
    )
    module = types.ModuleType(name)
    module.__file__ = str(path)
    text = source.replace("cache=True", "cache=False")
    exec(compile(text, f"<oval kernel {name}>", "exec"), module.__dict__)
    sys.modules[name] = module
    return module


#: the functions each stage module must define (docs/plugin-guide.md, stage contracts)
STAGE_FUNCTIONS = {
    "shape": ("pair_contact",),
    "contact": ("contact_force", "reset_history"),
    "boundary": ("branch_vector", "boundary_interactions"),
    "control": ("cell_rate",),
    "body": ("body_forces",),
}


def _check_stage_functions(plan: KernelPlan, owners: dict[str, str]) -> None:
    """Each stage module defines its stage's functions, or one line says which
    is missing (instead of an ImportError from the generated module)."""
    wanted = [(getattr(plan, kind), kind, names) for kind, names in STAGE_FUNCTIONS.items()]
    if ":" in plan.rotation:
        module, function = plan.rotation.split(":", 1)
        wanted.append((module, "rotation", (function,)))
    if plan.reach:
        wanted.append((plan.shape, "shape-gap", ("pair_gap",)))
    if plan.geometry_history > 0:
        wanted.append((plan.shape, "shape", ("pair_contact_history",)))
    if plan.contact_points > 1:
        wanted.append((plan.shape, "shape", ("pair_contact_point",)))
    for module, kind, names in wanted:
        if not module:
            continue
        loaded = sys.modules[module]
        missing = [n for n in names if not callable(getattr(loaded, n, None))]
        if missing and kind == "shape-gap":
            raise PluginError(
                f"{_who(plan.contact, owners.get(plan.contact))} acts across a gap (it declares a "
                f"reach), but {_who(module, owners.get(module))} gives no gap geometry (its kernel "
                f"module {module} has no pair_gap); choose a contact model without a reach"
            )
        if missing:
            raise PluginError(
                f"{_who(module, owners.get(module))}: its kernel module {module} has no "
                f"{', '.join(missing)} (the {kind} stage's contract, docs/plugin-guide.md)"
            )


def _who(module: str, owner: str | None) -> str:
    return f"plugin '{owner}'" if owner else f"kernel module '{module}'"


def _import_stage(module: str, owner: str | None) -> None:
    """Import one stage module; any failure becomes one line naming the plugin,
    the file and the line (OVAL_DEBUG=1 keeps Python's whole traceback)."""
    try:
        importlib.import_module(module)
    except SyntaxError as exc:
        if os.environ.get("OVAL_DEBUG"):
            raise
        raise PluginError(
            f"{_who(module, owner)}: syntax error in {exc.filename}, line {exc.lineno}: {exc.msg}"
            " (OVAL_DEBUG=1 for the full traceback)"
        ) from exc
    except Exception as exc:
        if os.environ.get("OVAL_DEBUG"):
            raise
        frames = traceback.extract_tb(exc.__traceback__)
        own = [f for f in frames if "importlib" not in f.filename and f.filename != __file__]
        where = f" ({own[-1].filename}, line {own[-1].lineno})" if own else ""
        raise PluginError(
            f"{_who(module, owner)}: its kernel module {module} fails to import{where}: "
            f"{type(exc).__name__}: {exc} (OVAL_DEBUG=1 for the full traceback)"
        ) from exc


_ANSI = re.compile(r"\x1b\[[0-9;]*m")  # numba colours its messages on terminals
_LOCATION = re.compile(r'File "([^"]+)", line (\d+)')
_NOISE = ("Failed in ", "During: ", "File ", "<source", "Enable logging", "- Resolution",
          "Rewrite ", "- Of which", "There are ")  # fmt: skip


def numba_error_line(message: str, files: dict[str, str]) -> tuple[str, str | None]:
    """From numba's many-line error message: its first meaningful line and
    the first ``file, line N`` that lies in one of ``files`` (path → plugin),
    or ``None``. The generated kernel module is never blamed when a plugin's
    file appears in the message."""
    message = _ANSI.sub("", message)
    reason = ""
    lines = [line.strip() for line in message.splitlines()]
    for number, line in enumerate(lines):
        text = line.strip(":")
        if text and not text.startswith(_NOISE) and not text.startswith(("def ", "^", "@")):
            reason = text
            if text.endswith("signature"):  # say which: numba's next line
                following = [t for t in lines[number + 1:] if t]
                if following:
                    reason += " " + following[0].lstrip(">").strip()
            break
    where = None
    for path, number in _LOCATION.findall(message):
        resolved = str(Path(path).resolve()) if not path.startswith("<") else path
        for own, owner in files.items():
            if resolved == own:
                where = f"{owner}: {own}, line {number}"
                break
        if where:
            break
    return reason[:300], where


#: seconds a kernel may take to load before the user is told it is compiling
NOTICE_AFTER_S = 2.0
NOTICE = "oval: compiling the kernel for this scene (once; later runs load it from the cache)"


@contextlib.contextmanager
def compile_notice(stream=None):
    """Say on stderr that the scene's kernel is compiling when loading it takes
    more than :data:`NOTICE_AFTER_S` (a cold cache: the first run of a scene,
    or after an upgrade), with the seconds elapsed; silent when it loads from
    numba's cache. On a terminal the count updates in place."""
    stream = stream or sys.stderr
    done = threading.Event()
    started = time.perf_counter()
    tty = getattr(stream, "isatty", lambda: False)()

    def tell():
        if done.wait(NOTICE_AFTER_S):
            return
        stream.write(NOTICE)
        stream.flush()
        while not done.wait(1.0):
            if tty:
                stream.write(f"\r{NOTICE} … {time.perf_counter() - started:.0f} s")
                stream.flush()
        stream.write(f" — done in {time.perf_counter() - started:.0f} s\n")
        stream.flush()

    reporter = threading.Thread(target=tell, daemon=True)
    _NOTICE_ON.set()
    reporter.start()
    try:
        yield
    finally:
        done.set()
        reporter.join()
        _NOTICE_ON.clear()
        while _DEFERRED:  # after the notice's line, not inside it
            stream.write(_DEFERRED.pop(0) + "\n")


class CheckedKernel:
    """The composed kernel module, with its Python-called entry points
    checked on their first call: numba compiles there, so that is where a
    plugin's typing or lowering error surfaces. After a first call succeeds
    the raw dispatcher takes its place (no cost per call afterwards)."""

    ENTRY_POINTS = ("run_steps", "evaluate")

    def __init__(self, module, plan: KernelPlan, owners: dict[str, str]) -> None:
        self._module = module
        self._plan = plan
        self._owners = owners
        self.__name__ = module.__name__

    def __getattr__(self, name: str):
        value = getattr(self._module, name)
        if name in self.ENTRY_POINTS:
            return self._checked(name, value)
        return value

    def _files(self) -> dict[str, str]:
        files = {}
        for module, owner in self._owners.items():
            spec = _spec_or_none(module)
            if spec is not None and spec.origin:
                files[str(Path(spec.origin).resolve())] = f"plugin '{owner}'"
        return files

    def _checked(self, name: str, dispatcher):
        def first_call(*args):
            try:
                if not dispatcher.signatures:
                    # load it from numba's cache or compile it, saying so when slow
                    with compile_notice():
                        dispatcher.compile(tuple(numba.typeof(a) for a in args))
                result = dispatcher(*args)
            except numba.core.errors.NumbaError as exc:
                if os.environ.get("OVAL_DEBUG"):
                    raise
                reason, where = numba_error_line(str(exc), self._files())
                blame = where or "a plugin kernel (none of the selected plugins' files is named)"
                raise PluginError(
                    f"numba cannot compile the scene's kernel — {blame}: {reason} "
                    "(OVAL_DEBUG=1 for numba's full message)"
                ) from exc
            self.__dict__[name] = dispatcher  # compiled: later calls go straight to numba
            return result

        return first_call
