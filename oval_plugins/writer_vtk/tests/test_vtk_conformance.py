"""writer.vtk passes the kit's writer checks: its files appear, read back, survive a stop."""

from __future__ import annotations

import pytest

from oval_core.testing import WriterSpec, parametrize_with_checks

pytest.importorskip("meshio", reason="writer.vtk needs the extra oval[vtk]")

from oval_plugins.writer_vtk import plugin, read_vtk  # noqa: E402


@parametrize_with_checks([WriterSpec(plugin, files=("*.pvd", "*_vtk/*.vtu"), read=read_vtk)])
def test_conformance(spec, check):
    check(spec)
