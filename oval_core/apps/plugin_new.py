"""``oval plugin new KIND NAME``: a ready third-party plugin distribution.

It writes ``oval-<kind>-<name>/`` with a ``pyproject.toml`` declaring the
entry point ``<kind>.<name>``, the package ``oval_<kind>_<name>`` (the
plugin object and, for shapes and contacts, its numba kernels, each with
its contract in comments), tests calling :mod:`oval_core.testing`'s
conformance checks and a README. As written it installs
(``pip install -e``), ``oval plugins`` lists it and its tests pass; the
author then replaces the starting physics with their own
(docs/plugin-guide.md, "Starting a plugin: oval plugin new").
"""

from __future__ import annotations

import re
from pathlib import Path
from string import Template

import click

from oval_core.api import InputError, __version__, user_errors
from oval_core.apps.plugin_templates import KINDS, PYPROJECT, README

__all__ = ["new_plugin", "plugin_command"]

_NAME = re.compile(r"[a-z][a-z0-9_]*\Z")


def new_plugin(kind: str, name: str, where: str | Path = ".") -> Path:
    """Write the distribution of plugin ``kind.name`` in folder ``where``; return its folder.

    Raises
    ------
    InputError
        For a kind with no template, a name that is not a lower-case Python
        identifier, or a folder that exists already.
    """
    if kind not in KINDS:
        raise InputError(f"no template for kind {kind!r}; expected one of {', '.join(KINDS)} "
                         "(boundary, control, body and plot plugins: see docs/plugin-guide.md)",
                         field="KIND")  # fmt: skip
    if not _NAME.match(name):
        raise InputError(f"{name!r}: expected a lower-case name of letters, digits and _, "
                         "starting with a letter (it becomes part of a Python package name)",
                         field="NAME")  # fmt: skip
    what, usage, files = KINDS[kind]
    values = {
        "name": name,
        "kind": kind,
        "key": f"{kind}.{name}",
        "package": f"oval_{kind}_{name}",
        "dist": f"oval-{kind}-{name.replace('_', '-')}",
        "title": f"{name.replace('_', ' ')} ({kind})",
        "version": __version__,
    }
    folder = Path(where) / values["dist"]
    if folder.exists():
        raise InputError("exists already; choose another NAME or remove it", file=str(folder))
    values["usage"] = Template(usage).substitute(values)
    values["what"] = what
    texts = {"pyproject.toml": PYPROJECT, "README.md": README, **files}
    for relative, template in texts.items():
        path = folder / Template(relative).substitute(values)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(Template(template).substitute(values), encoding="utf-8")
    return folder


@click.group("plugin")
def plugin_command() -> None:
    """Start a plugin of your own (see docs/plugin-guide.md)."""


@plugin_command.command("new")
@click.argument("kind", metavar="KIND")
@click.argument("name", metavar="NAME")
@click.option("--dir", "where", default=".", show_default=True, type=click.Path(file_okay=False),
              help="Folder to write the distribution in.")  # fmt: skip
@user_errors
def new_command(kind: str, name: str, where: str) -> None:
    """Write oval-KIND-NAME/, a plugin distribution that installs and passes its tests.

    KIND is shape, contact or writer. Then: cd oval-KIND-NAME; pip install -e .; pytest.
    """
    folder = new_plugin(kind, name, where)
    click.echo(f"wrote {folder}/ (entry point {kind}.{name}); next:\n"
               f"  pip install -e {folder}\n  pytest {folder}")  # fmt: skip
