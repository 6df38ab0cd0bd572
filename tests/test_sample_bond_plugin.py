"""The sample contact law with bonds, samples/plugins/oval-contact-bond,
installed with pip from a copy outside the repository into a throw-away
virtualenv (which sees this environment's oval, numba … but leaves it
untouched): ``oval plugins`` lists it by its entry point, and its own tests
— oval's conformance kit, two disks pulled apart, a packed sample stretched,
``oval run --with contact.bond --param …`` — pass there."""

from __future__ import annotations

import re
import shutil
import subprocess

import pytest
from conftest import REPO
from test_plugin_new import make_venv

SAMPLE = REPO / "samples" / "plugins" / "oval-contact-bond"


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(python of the virtualenv, the copy installed in it)."""
    root = tmp_path_factory.mktemp("bond")
    copy = root / SAMPLE.name
    shutil.copytree(SAMPLE, copy, ignore=shutil.ignore_patterns("build", "*.egg-info",
                                                                "__pycache__"))  # fmt: skip
    python = make_venv(root / "venv")
    done = subprocess.run([str(python), "-m", "pip", "install", "--no-deps", "-q",
                           "--disable-pip-version-check", "-e", str(copy)],
                          capture_output=True, text=True)  # fmt: skip
    if done.returncode != 0:
        pytest.skip(f"cannot pip install {SAMPLE.name} (no network, or no setuptools for a "
                    f"local build): {done.stderr.strip()[-400:]}")  # fmt: skip
    return python, copy


def test_oval_plugins_lists_it_by_its_entry_point(installed):
    python, _ = installed
    listing = subprocess.run([str(python), "-m", "oval_core.cli", "plugins"], capture_output=True,
                             text=True, check=True).stdout  # fmt: skip
    rows = [line.split() for line in listing.splitlines()]
    assert ["contact", "bond", "entry", "point", "0.1.0", "no", "oval-contact-bond"] in rows, (
        listing
    )


def test_its_own_tests_pass_installed(installed):
    python, copy = installed
    done = subprocess.run([str(python), "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           "--import-mode=importlib", str(copy / "tests")],
                          capture_output=True, text=True, cwd=copy)  # fmt: skip
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-2000:]
    summary = done.stdout.strip().splitlines()[-1]
    # every test ran: none failed, none skipped (the conformance kit's one
    # expected failure, a bond's shear beyond mu fn, is an xfail)
    assert re.search(r"\b\d+ passed", summary), summary
    assert not re.search(r"\b\d+ (failed|skipped|error)", summary), summary
