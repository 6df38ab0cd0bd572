"""The docs site (mkdocs.yml) builds with warnings as errors, holds the API reference
made from the docstrings, and fails on a broken link or anchor."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys

import pytest
from conftest import REPO

pytest.importorskip("mkdocs", reason="the docs site needs oval[docs]")
pytest.importorskip("mkdocstrings", reason="the docs site needs oval[docs]")
pytest.importorskip("material", reason="the docs site needs oval[docs]")


def build(config, site):
    return subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(config),
                           "-d", str(site)], capture_output=True, text=True,
                          env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})  # fmt: skip


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp("site")
    done = build(REPO / "mkdocs.yml", out)
    assert done.returncode == 0, done.stderr[-4000:]
    return out


def copy_of_the_docs(tmp_path):
    """docs/ and mkdocs.yml in a scratch folder (the repository is not touched)."""
    shutil.copytree(REPO / "docs", tmp_path / "docs")
    for readme in (REPO / "samples").rglob("README.md"):  # pages link to them
        copy = tmp_path / readme.relative_to(REPO)
        copy.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(readme, copy)
    text = (REPO / "mkdocs.yml").read_text()
    text = text.replace('paths: ["."]', f"paths: [{str(REPO)!r}]")
    (tmp_path / "mkdocs.yml").write_text(text)
    return tmp_path / "mkdocs.yml", tmp_path / "docs"


def test_every_page_is_built_with_the_api_reference(site):
    for page in (
        "index.html",
        "api/index.html",
        "migration/index.html",
        "gallery/index.html",
        "architecture/index.html",
        "plugin-guide/index.html",
        "user-guide/index.html",
    ):
        assert (site / page).is_file(), page
    api = (site / "api" / "index.html").read_text()
    ids = set(re.findall(r'id="(oval_core\.[^"]+)"', api))
    for name in (
        "oval_core.actions.run",
        "oval_core.result.read",
        "oval_core.actions.pack",
        "oval_core.actions.plot",
        "oval_core.scene_api.Scene.from_legacy",
        "oval_core.scene_api.Scene.use",
        "oval_core.result.Result.snapshot",
    ):
        assert name in ids, name
    assert "Run <code>scene</code> and return" in api  # the docstring itself
    gallery = (site / "gallery" / "index.html").read_text()
    for image in re.findall(r'src="([^"]+\.svg)"', gallery):
        assert (site / "gallery" / image).resolve().is_file(), image


def test_a_link_out_of_docs_points_at_a_copy_of_the_file(site):
    samples = (site / "samples" / "index.html").read_text()
    assert 'href="../source/samples/README.md.txt"' in samples
    assert (site / "source" / "samples" / "README.md.txt").read_text() == (
        REPO / "samples" / "README.md").read_text()  # fmt: skip


def test_a_broken_link_or_anchor_fails_the_build_naming_them(tmp_path):
    config, docs = copy_of_the_docs(tmp_path)
    page = docs / "migration.md"
    page.write_text(page.read_text() + "\nSee [the old manual](manual.md) and "
                    "[its index](formats.md#no-such-section).\n")  # fmt: skip
    done = build(config, tmp_path / "site")
    assert done.returncode != 0
    assert "'migration.md' contains a link 'manual.md'" in done.stderr
    assert "does not contain an anchor '#no-such-section'" in done.stderr


def test_a_broken_link_out_of_docs_fails_the_build(tmp_path):
    config, docs = copy_of_the_docs(tmp_path)
    page = docs / "index.md"
    page.write_text(page.read_text() + "\nThe [benchmarks](../benchmarks/GONE.md).\n")
    done = build(config, tmp_path / "site")
    assert done.returncode != 0
    assert "'index.md' contains a link '../benchmarks/GONE.md' to a file that does not exist" in (
        done.stderr)  # fmt: skip
