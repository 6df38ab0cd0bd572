"""The import rules of the architecture (DESIGN.md, STYLE.md §6), checked on the source.

(a) Kernel modules — ``oval_core/kernels/*`` and every plugin's
    ``kernels*.py`` — import only numpy, numba, math (and ``collections``
    for namedtuple records), ``oval_core.kernels.*`` and the kernel modules
    of their own plugin package: they are compiled into one step kernel.
(b) Plugin modules (``oval_plugins/**``, ``samples/plugins/**``,
    ``plugins.d/**``, not their tests) import from the core only
    ``oval_core.api`` (kernel modules also ``oval_core.kernels.*``), and
    never another plugin package.
(c) Applications (``oval_core/apps/**``) import from the core only
    ``oval_core.api`` and ``oval_core.apps.*``, as a third party would.
(d) ``oval_core/formats``, ``analysis`` and ``plotting`` never import
    ``oval_core.apps`` or ``oval_core.cli``.
(e) The plotting framework (``oval_core/plotting/**``) imports from the
    core only ``oval_core.api`` and ``oval_core.plotting.*``: plot types
    and the framework see the same surface.

Every ``import`` statement counts, at module level or inside a function.
The check reads the files with :mod:`ast` and imports nothing.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

#: what a kernel module may import besides oval_core.kernels.* and its own kernels
KERNEL_LIBRARIES = {"__future__", "math", "numpy", "numba", "collections"}


def _top(name: str) -> str:
    return name.split(".")[0]


def _within(name: str, package: str) -> bool:
    return name == package or name.startswith(package + ".")


def module_name(relpath: str) -> tuple[str, str]:
    """(dotted name of the module, its plugin package or '') of a repository path."""
    parts = list(Path(relpath).with_suffix("").parts)
    if parts[:2] == ["samples", "plugins"]:
        parts = parts[3:]  # samples/plugins/<distribution>/<package>/...
        package = parts[0] if parts else ""
    elif parts[0] == "plugins.d":
        parts = parts[1:]
        package = parts[0] if parts else ""
    elif parts[0] == "oval_plugins":
        package = ".".join(parts[:2])
    else:
        package = ""
    if parts and parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts), package


def imports(source: str, name: str, is_package: bool) -> list[tuple[int, str, list[str]]]:
    """(line, module, names) of every import in ``source``.

    ``import x`` gives (line, "x", []); ``from x import a, b`` gives
    (line, "x", ["a", "b"]): a and b may be names or submodules. Relative
    imports are resolved against the module ``name``."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name, []) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = name.split(".") if is_package else name.split(".")[:-1]
                anchor = anchor[: len(anchor) - (node.level - 1)]
                base = ".".join([*anchor, base] if base else anchor)
            names = [alias.name for alias in node.names if alias.name != "*"]
            found.append((node.lineno, base, names))
    return found


def _allowed(ok, module: str, names: list[str], only: bool) -> tuple[bool, str]:
    """Whether an import keeps the rule ``ok``, and the module to name when it does not.

    An *only* rule (only these modules) is kept when the module, or each
    imported submodule, is allowed; a *never* rule when neither the module
    nor any imported name is forbidden."""
    subs = [f"{module}.{n}" for n in names]
    if only:
        if ok(module) or (subs and all(ok(s) for s in subs)):
            return True, ""
        return False, module if "." in module or not subs else next(s for s in subs if not ok(s))
    bad = [m for m in [module, *subs] if not ok(m)]
    return (not bad), (bad[0] if bad else "")


def _is_kernel_module(relpath: str) -> bool:
    path = Path(relpath)
    return path.parts[:2] == ("oval_core", "kernels") or (
        path.name.startswith("kernels") and _is_plugin_module(relpath)
    )


def _is_plugin_module(relpath: str) -> bool:
    parts = Path(relpath).parts
    if "tests" in parts or Path(relpath).name == "conftest.py":
        return False
    return parts[0] in ("oval_plugins", "plugins.d") or parts[:2] == ("samples", "plugins")


def violations(relpath: str, source: str, plugin_packages=()) -> list[str]:
    """The broken rules of one file: ``'path:line: imports x (rule)'`` each.

    ``plugin_packages``: top-level names of plugin packages besides
    ``oval_plugins`` (the sample distributions' packages, plugins.d modules)."""
    name, package = module_name(relpath)
    is_package = Path(relpath).name == "__init__.py"
    kernel, plugin = _is_kernel_module(relpath), _is_plugin_module(relpath)
    parts = Path(relpath).parts
    app = parts[:2] == ("oval_core", "apps")
    layer = parts[0] == "oval_core" and len(parts) > 2 and parts[1] in (
        "formats", "analysis", "plotting")  # fmt: skip
    plotting = parts[:2] == ("oval_core", "plotting")
    others = {"oval_plugins", *plugin_packages}
    out: list[str] = []

    def kernel_ok(module):
        own = package and _within(module, package) and module != package and (
            module[len(package) + 1 :].split(".")[0].startswith("kernels"))  # fmt: skip
        return _top(module) in KERNEL_LIBRARIES or _within(module, "oval_core.kernels") or own

    def core_ok(module):
        return _top(module) != "oval_core" or _within(module, "oval_core.api") or (
            kernel and _within(module, "oval_core.kernels"))  # fmt: skip

    def plugin_ok(module):
        return _top(module) not in others or bool(package and _within(module, package))

    def app_ok(module):
        return _top(module) != "oval_core" or any(
            _within(module, m) for m in ("oval_core.api", "oval_core.apps"))  # fmt: skip

    def plotting_ok(module):
        return _top(module) != "oval_core" or any(
            _within(module, m) for m in ("oval_core.api", "oval_core.plotting"))  # fmt: skip

    def layer_ok(module):
        return not (_within(module, "oval_core.apps") or _within(module, "oval_core.cli"))

    rules = [
        (kernel, kernel_ok, True, "a kernel module imports only numpy, numba, math, "
                                  "oval_core.kernels.* and its own plugin's kernel modules"),
        (plugin, core_ok, True, "a plugin imports from the core only oval_core.api"),
        (plugin, plugin_ok, False, "a plugin never imports another plugin"),
        (app, app_ok, True, "an application imports from the core only oval_core.api"),
        (layer, layer_ok, False, "formats, analysis and plotting never import apps or cli"),
        (plotting, plotting_ok, True, "the plotting imports from the core only oval_core.api"),
    ]  # fmt: skip
    for line, module, names in imports(source, name, is_package):
        for applies, ok, only, rule in rules:
            if not applies:
                continue
            kept, shown = _allowed(ok, module, names, only)
            if not kept:
                out.append(f"{relpath}:{line}: imports {shown} ({rule})")
                break  # one message per import
    return out


def _checked_files() -> list[Path]:
    roots = ["oval_core", "oval_plugins", "samples/plugins", "plugins.d"]
    files = []
    for root in roots:
        files += sorted((REPO / root).rglob("*.py"))
    return [f for f in files if "__pycache__" not in f.parts]


def _plugin_packages() -> set[str]:
    names = {
        p.name for p in (REPO / "samples" / "plugins").glob("*/*") if (p / "__init__.py").is_file()
    }
    names |= {p.stem for p in (REPO / "plugins.d").glob("*.py")}
    return names


def test_the_tree_keeps_the_import_rules():
    packages = _plugin_packages()
    found = []
    for path in _checked_files():
        relpath = path.relative_to(REPO).as_posix()
        found += violations(relpath, path.read_text(encoding="utf-8"), packages)
    assert not found, "import rules broken:\n" + "\n".join(found)


@pytest.mark.parametrize("relpath, source, expected", [
    ("oval_core/kernels/extra.py", "import numpy as np\nimport os\n",
     "oval_core/kernels/extra.py:2: imports os (a kernel module"),
    ("oval_plugins/shape_x/kernels.py", "from oval_core.api import ShapePlugin\n",
     "oval_plugins/shape_x/kernels.py:1: imports oval_core.api (a kernel module"),
    ("oval_plugins/shape_x/kernels.py", "from oval_plugins.shape_oval.kernels import k\n",
     "imports oval_plugins.shape_oval.kernels (a kernel module"),
    ("oval_plugins/writer_x/__init__.py", "\nfrom oval_core.hookspecs import hookimpl\n",
     "oval_plugins/writer_x/__init__.py:2: imports oval_core.hookspecs (a plugin imports"),
    ("oval_plugins/writer_x/x.py", "def f():\n    from oval_core.run import Run\n",
     "oval_plugins/writer_x/x.py:2: imports oval_core.run (a plugin imports"),
    ("oval_plugins/writer_x/x.py", "import oval_core\n", "imports oval_core (a plugin imports"),
    ("oval_plugins/writer_x/x.py", "from oval_plugins.writer_bfile import bfile\n",
     "imports oval_plugins.writer_bfile (a plugin never imports another plugin)"),
    ("oval_plugins/writer_x/x.py", "from oval_core.kernels.mat3 import det3\n",
     "imports oval_core.kernels.mat3 (a plugin imports from the core only oval_core.api)"),
    ("plugins.d/writer_y.py", "from oval_plugins.writer_afile import read_afile\n",
     "plugins.d/writer_y.py:1: imports oval_plugins.writer_afile (a plugin never"),
    ("samples/plugins/d/pkg/__init__.py", "from oval_core.errors import InputError\n",
     "samples/plugins/d/pkg/__init__.py:1: imports oval_core.errors (a plugin imports"),
    ("oval_core/apps/tool.py", "from oval_core.scene import Scene\n",
     "oval_core/apps/tool.py:1: imports oval_core.scene (an application imports"),
    ("oval_core/formats/x.py", "from oval_core.apps.pack import pack\n",
     "oval_core/formats/x.py:1: imports oval_core.apps.pack (formats, analysis"),
    ("oval_core/plotting/x.py", "from oval_core import cli\n",
     "oval_core/plotting/x.py:1: imports oval_core.cli (formats, analysis"),
    ("oval_core/plotting/x.py", "def f():\n    from oval_core.registry import Registry\n",
     "oval_core/plotting/x.py:2: imports oval_core.registry (the plotting imports"),
])  # fmt: skip
def test_the_checker_catches_a_broken_rule(relpath, source, expected):
    found = violations(relpath, source)
    assert any(expected in message for message in found), found


@pytest.mark.parametrize("relpath, source", [
    ("oval_plugins/shape_x/kernels.py",
     "import math\nimport numpy as np\nfrom numba import njit\n"
     "from oval_core.kernels.tangential import turn_into_plane\n"
     "from oval_plugins.shape_x.kernels_extra import helper\nfrom . import kernels_more\n"),
    ("oval_plugins/shape_x/__init__.py",
     "from oval_core.api import ShapePlugin\nfrom oval_plugins.shape_x import kernels as k\n"
     "from .kernels import N_PARAMS\n"),
    ("samples/plugins/d/pkg/__init__.py",
     "from oval_core.api import ContactPlugin\nfrom pkg import kernels\n"),
    ("oval_core/apps/tool.py",
     "from oval_core.api import Run\nfrom oval_core.apps.pack import pack\n"),
    ("oval_core/formats/x.py", "from oval_core.scene import Assembly\n"),
    ("oval_core/plotting/x.py", "from oval_core.api import Registry\nfrom . import svg as ps\n"),
    ("oval_plugins/shape_x/tests/test_x.py", "from oval_core.run import Run\n"),
])  # fmt: skip
def test_the_checker_lets_the_rules_be(relpath, source):
    assert violations(relpath, source) == []


def test_every_name_of_the_api_resolves():
    """``oval_core.api.__all__`` promises only names that exist (the lazy ones included)."""
    import oval_core
    from oval_core import api

    missing = [name for name in api.__all__ if not hasattr(api, name)]
    assert not missing
    assert oval_core.Run is api.Run and oval_core.PlotType is api.PlotType
