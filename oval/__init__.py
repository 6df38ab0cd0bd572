"""oval for notebooks and scripts: build a scene, run it, read and plot the results.

::

    import oval

    scene = oval.Scene.from_legacy("samples/runfiles/Biaxial", "samples/startfiles/Dcircles_1000")
    result = oval.run(scene, out="out/biaxial")
    result.macro["stress"].sel(row=2, col=2)        # an xarray DataArray over the records

Everything here is :mod:`oval_core.api`'s (docs/api.md): the same objects
the command line uses. ``oval.sweep`` runs many scenes
(:mod:`oval_core.apps.sweep`); like the rest, it is imported on first use.
"""

from __future__ import annotations

import importlib

from oval_core import __version__
from oval_core import api as _api

#: the names a notebook user reaches for first (the whole api is offered too)
__all__ = [
    "__version__", "Scene", "Segment", "RunParameters", "Assembly", "run", "read", "pack",
    "plot", "sweep", "Result", "Snapshot", "Packed", "OvalError", "InputError", "PluginError",
    "SimulationError",
]  # fmt: skip


def __getattr__(name: str):
    if name == "sweep":  # looked up each time: the application may be installed later
        return importlib.import_module("oval_core.apps.sweep").run
    if name in _api.__all__:
        value = getattr(_api, name)
    else:
        raise AttributeError(f"module 'oval' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__) | set(_api.__all__))
