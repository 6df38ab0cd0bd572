"""A broken plugin is named in one line, with its file and line, and the
command exits 2: a syntax error in its package or in its kernel module, a
kernel module that does not import, a missing stage function, and a numba
typing error (which surfaces only when the kernel compiles)."""

from __future__ import annotations

import sys
import textwrap

import pytest
from click.testing import CliRunner
from conftest import disks, fixed, scene

from oval_core.cli import main
from oval_core.compose import numba_error_line
from oval_core.errors import PluginError
from oval_core.run import Run

PLUGIN = '''
from oval_core.api import ShapePlugin
import oval_plugins.shape_circle as circle


class Square(type(circle.plugin)):
    name = "square"
    kernel_module = "squarepkg.kernels"


plugin = Square()
'''

GOOD_KERNEL = '''
import math
from numba import njit


@njit(cache=True)
def pair_contact(params, orient, i, j, bx, by, bz):
    reach = params[i, 0] + params[j, 0]
    d2 = bx * bx + by * by
    if d2 >= reach * reach:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    d = math.sqrt(d2)
    return (True, reach - d, bx / d, by / d, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
'''

BROKEN = {
    # variant: (file to break, text, what the one line must say)
    "syntax in kernel": ("kernels.py", GOOD_KERNEL.replace("reach = ", "reach == = "),
                         ["shape.square", "syntax error", "kernels.py", "line 8"]),
    "import in kernel": ("kernels.py", "import no_such_module_here\n" + GOOD_KERNEL,
                         ["shape.square", "fails to import", "kernels.py", "line 1",
                          "no_such_module_here"]),
    "missing function": ("kernels.py", GOOD_KERNEL.replace("def pair_contact", "def pair_touch"),
                         ["shape.square", "has no pair_contact", "shape stage"]),
    "numba typing": ("kernels.py", GOOD_KERNEL.replace("d = math.sqrt(d2)",
                                                       'd = math.sqrt(d2) + "one"'),
                     ["shape.square", "kernels.py", "line 12", "numba cannot compile"]),
}  # fmt: skip


@pytest.fixture
def square(tmp_path, monkeypatch):
    """Install the drop-in plugin 'shape.square' from a temporary package;
    yields a function writing its kernel module."""
    package = tmp_path / "squarepkg"
    package.mkdir()
    (package / "__init__.py").write_text(textwrap.dedent(PLUGIN))
    folder = tmp_path / "plugins.d"
    folder.mkdir()
    (folder / "square.toml").write_text(
        '[plugin]\nname = "shape.square"\ntarget = "squarepkg:plugin"\n'
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("OVAL_PLUGINS_PATH", str(folder))
    monkeypatch.delenv("OVAL_DEBUG", raising=False)

    def write(name, text):
        (package / name).write_text(textwrap.dedent(text))

    yield write
    for name in [m for m in sys.modules if m.startswith("squarepkg")]:
        del sys.modules[name]


def _square_scene():
    sc = scene(disks([0.5, 0.5], [[3.0, 5.0], [3.9, 5.0]], [[20, 0], [0, 20]]),
               [fixed(20, 0.01, ipts=20)], dt=0.01)  # fmt: skip
    sc.plugins["shape"] = "square"
    return sc


@pytest.mark.parametrize("variant", sorted(BROKEN))
def test_a_broken_kernel_module_is_one_line_naming_the_plugin(square, variant):
    name, text, expected = BROKEN[variant]
    square(name, text)
    with pytest.raises(PluginError) as caught:
        Run(_square_scene()).run()
    message = str(caught.value)
    assert "\n" not in message
    for piece in expected:
        assert piece in message, (piece, message)
    assert "oval_kernel_" not in message  # never blames the generated module


def test_the_sound_plugin_runs(square):
    """The same plugin with a sound kernel runs: the checks above are about
    the breakage, not about the drop-in."""
    square("kernels.py", GOOD_KERNEL)
    run = Run(_square_scene())
    run.run()
    assert run.n_contacts == 1


def test_the_command_line_prints_one_line_and_exits_2(square, tmp_path):
    square("kernels.py", BROKEN["numba typing"][1])
    from oval_core.formats.dfile import write_dfile
    from oval_core.formats.toml_scene import write_scene_toml

    sc = _square_scene()
    sc.startfile = str(tmp_path / "Dsquares")
    write_dfile(sc.startfile, sc.assembly)
    path = tmp_path / "square.toml"
    write_scene_toml(sc, path)
    result = CliRunner().invoke(main, ["run", str(path), "--out", str(tmp_path / "out")])
    assert result.exit_code == 2, result.output
    lines = [line for line in result.output.splitlines() if line.startswith("oval: error")]
    assert len(lines) == 1 and "shape.square" in lines[0]
    assert "Traceback" not in result.output


def test_numba_message_reduced_to_its_reason_and_the_plugins_line(tmp_path):
    own = tmp_path / "kernels.py"
    own.write_text("x\n")
    message = (
        "Failed in nopython mode pipeline (step: nopython frontend)\n"
        "No implementation of function Function(<built-in function add>) found for signature:\n"
        f' File "/cache/oval_kernel_0123.py", line 200:\n'
        f' File "{own}", line 12:\n'
        "def pair_contact(...):\n"
        "During: typing of intrinsic-call at x\n"
    )
    reason, where = numba_error_line(message, {str(own.resolve()): "plugin 'shape.square'"})
    assert reason.startswith("No implementation of function")
    assert where == f"plugin 'shape.square': {own.resolve()}, line 12"


def test_a_slow_kernel_load_says_it_is_compiling(monkeypatch):
    """A cold start is announced (with the seconds it took); a kernel that
    loads from the cache at once says nothing."""
    import io
    import time

    from oval_core import compose

    monkeypatch.setattr(compose, "NOTICE_AFTER_S", 0.05)
    slow, fast = io.StringIO(), io.StringIO()
    with compose.compile_notice(stream=slow):
        time.sleep(0.3)
    with compose.compile_notice(stream=fast):
        pass
    assert slow.getvalue().startswith("oval: compiling the kernel for this scene")
    assert slow.getvalue().rstrip().endswith("s") and "done in" in slow.getvalue()
    assert fast.getvalue() == ""


def test_the_kernel_compiles_once_for_the_types_it_is_called_with(square):
    """Compiling ahead of the first call (to announce it) must produce the
    signature the call uses, or every cold start would compile twice."""
    square("kernels.py", GOOD_KERNEL)
    run = Run(_square_scene())
    run.run()
    assert len(run.kernel.run_steps.signatures) == 1
    assert len(run.kernel.evaluate.signatures) == 1


def test_a_syntax_error_in_the_plugin_package_names_it(square):
    square("kernels.py", GOOD_KERNEL)
    square("__init__.py", PLUGIN.replace("class Square(", "class Square(("))
    with pytest.raises(PluginError) as caught:
        Run(_square_scene())
    message = str(caught.value)
    assert "\n" not in message and "shape.square" in message and "__init__.py" in message
