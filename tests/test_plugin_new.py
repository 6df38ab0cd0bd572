"""``oval plugin new KIND NAME`` writes a distribution that installs, is listed by
``oval plugins`` and passes its own tests as generated — checked in a throw-away
virtualenv that sees this environment's oval but leaves it untouched."""

from __future__ import annotations

import site
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest
from click.testing import CliRunner

from oval_core.apps.plugin_new import new_plugin
from oval_core.cli import main


def make_venv(folder: Path) -> Path:
    """A virtualenv whose own site-packages come first and that also sees the
    packages of the interpreter running the tests (oval, numba …); returns its python."""
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(folder)], check=True)
    python = folder / "bin" / "python"
    inner = subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_path("
                            "'purelib'))"], capture_output=True, text=True, check=True)  # fmt: skip
    outer = {sysconfig.get_path("purelib"), *site.getsitepackages()}
    lines = [f"import site; site.addsitedir({path!r})" for path in sorted(outer)]
    (Path(inner.stdout.strip()) / "_outer_env.pth").write_text("\n".join(lines) + "\n")
    return python


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    """shape, contact and writer plugins named pebble, installed in a fresh virtualenv
    (a name no installed distribution has: samples/plugins/oval-shape-capsule is
    installed where CI runs this)."""
    root = tmp_path_factory.mktemp("plugins")
    runner = CliRunner()
    folders = []
    for kind in ("shape", "contact", "writer"):
        result = runner.invoke(main, ["plugin", "new", kind, "pebble", "--dir", str(root)])
        assert result.exit_code == 0, result.output
        folders.append(root / f"oval-{kind}-pebble")
    python = make_venv(root / "venv")
    install = [str(python), "-m", "pip", "install", "--no-deps", "-q"]
    for folder in folders:
        install += ["-e", str(folder)]
    done = subprocess.run(install, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    return python, folders


def test_the_distribution_has_its_entry_point_kernel_tests_and_readme(tmp_path):
    folder = new_plugin("shape", "pebble", tmp_path)
    assert folder.name == "oval-shape-pebble"
    pyproject = (folder / "pyproject.toml").read_text()
    assert '"shape.pebble" = "oval_shape_pebble:plugin"' in pyproject
    kernels = (folder / "oval_shape_pebble" / "kernels.py").read_text()
    assert "def pair_contact(params, orient, i, j, bx, by, bz):" in kernels
    assert "Contract" in kernels
    test = (folder / "tests" / "test_pebble.py").read_text()
    assert "from oval_core.testing import ShapeSpec" in test
    assert "oval plugin new shape pebble" in (folder / "README.md").read_text()


def test_oval_plugins_lists_the_installed_plugins(generated):
    python, _ = generated
    listing = subprocess.run([str(python), "-m", "oval_core.cli", "plugins"], capture_output=True,
                             text=True, check=True).stdout  # fmt: skip
    rows = {tuple(line.split()[:3]) for line in listing.splitlines()}
    for kind in ("shape", "contact", "writer"):
        assert (kind, "pebble", "entry") in rows, listing
    # and this environment is left as it was
    here = subprocess.run([sys.executable, "-m", "oval_core.cli", "plugins"], capture_output=True,
                          text=True, check=True).stdout  # fmt: skip
    assert "pebble" not in here


def test_the_generated_tests_pass_as_generated(generated):
    python, folders = generated
    done = subprocess.run(
        [str(python), "-m", "pytest", "-q", "-p", "no:cacheprovider", "--import-mode=importlib",
         *[str(f / "tests") for f in folders]],
        capture_output=True, text=True, cwd=folders[0].parent,
    )  # fmt: skip
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-2000:]
    assert " passed" in done.stdout and "failed" not in done.stdout


@pytest.mark.parametrize("args, message", [
    (["boundary", "wall"], "no template for kind 'boundary'; expected one of shape, contact, "
                           "writer"),
    (["shape", "Pebble"], "'Pebble': expected a lower-case name"),
    (["shape", "2d"], "'2d': expected a lower-case name"),
])  # fmt: skip
def test_a_bad_kind_or_name_is_one_line_and_exit_2(tmp_path, args, message):
    result = CliRunner().invoke(main, ["plugin", "new", *args, "--dir", str(tmp_path)])
    assert result.exit_code == 2
    assert message in result.output
    assert not any(tmp_path.iterdir())


def test_an_existing_folder_is_not_overwritten(tmp_path):
    new_plugin("writer", "pebble", tmp_path)
    readme = tmp_path / "oval-writer-pebble" / "README.md"
    readme.write_text("mine")
    result = CliRunner().invoke(main, ["plugin", "new", "writer", "pebble", "--dir",
                                       str(tmp_path)])  # fmt: skip
    assert result.exit_code == 2 and "exists already" in result.output
    assert readme.read_text() == "mine"
