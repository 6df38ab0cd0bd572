"""Shared helpers for the core tests: small assemblies and scenes built in memory."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from oval_core.scene import Assembly, RunParameters, Scene, Segment

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"
STARTFILES = SHARED / "reference" / "startfiles"


def in_ci() -> bool:
    """True when the suite runs in CI (``CI`` set and not "0"/"false"): what a
    developer's checkout may lack, such as ../shared, must be there."""
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")


def pytest_sessionstart(session):
    if in_ci() and not STARTFILES.is_dir():
        pytest.exit(
            f"CI is set but {STARTFILES} is absent: the Table 5, restart, control and "
            "micro-data checks would all skip; check out ../shared beside the repository",
            returncode=3,
        )


def reference_startfile(name: str) -> Path:
    """One of OVAL's own sample assemblies (Table 5); skip when ../shared is
    absent on a developer's machine, fail in CI."""
    path = STARTFILES / name
    if not path.exists():
        if in_ci():
            pytest.fail(f"{path} is not available (../shared absent) and CI is set")
        pytest.skip(f"{path} is not available (../shared absent)")
    return path


def disks(radii, positions, cell) -> Assembly:
    """A 2D assembly of circles in a periodic cell (cell: 2×2 or 3×3 upper triangular)."""
    radii = np.asarray(radii, dtype=float)
    n = radii.size
    pos = np.zeros((n, 3))
    pos[:, :2] = np.asarray(positions, dtype=float)[:, :2]
    xcell = np.eye(3)
    cell = np.asarray(cell, dtype=float)
    xcell[: cell.shape[0], : cell.shape[1]] = cell
    return Assembly(kshape=1, dim=2, xcell=xcell, shape_params=radii.reshape(n, 1),
                    positions=pos, orientations=np.zeros((n, 0)), source="<test>")  # fmt: skip


def spheres(radii, positions, cell) -> Assembly:
    radii = np.asarray(radii, dtype=float)
    n = radii.size
    return Assembly(kshape=4, dim=3, xcell=np.asarray(cell, dtype=float),
                    shape_params=radii.reshape(n, 1),
                    positions=np.asarray(positions, dtype=float),
                    orientations=np.zeros((n, 0)), source="<test>")  # fmt: skip


def scene(assembly, segments=None, writers=(), contact="linear", control="servo", **params):
    """A scene with OVAL-like defaults; keyword arguments set RunParameters fields."""
    defaults = dict(algori=1, kn=1.0, kratio=1.0, frict=0.5, sep=0.4, pcrit=(0.0, 0.0, 0.0),
                    rho=1.0, dt=0.0, iupdtm=200)  # fmt: skip
    defaults.update(params)
    if segments is None:
        segments = [Segment(igoal=70, finalv=10.0, ipts=5)]
    shape = {1: "circle", 2: "oval", 3: "ellipse", 4: "sphere"}[assembly.kshape]
    return Scene(name="test", params=RunParameters(**defaults), segments=list(segments),
                 assembly=assembly,
                 plugins={"shape": shape, "contact": contact, "boundary": "periodic",
                          "control": control, "writers": list(writers)})  # fmt: skip


def fixed(steps: float, dt: float = 1.0, ipts: int = 1, **fields) -> Segment:
    """A segment of fixed duration (igoal 70)."""
    return Segment(igoal=70, finalv=steps * dt, ipts=ipts, **fields)
