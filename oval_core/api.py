"""The public API: everything a plugin or an application imports from oval.

The base classes of the physics plugins and their kernel contracts are in
:mod:`oval_core.contracts`; this module re-exports them with the errors and
``hookimpl``.
"""

from __future__ import annotations

from oval_core.contracts import (  # noqa: F401  (re-exported)
    BodyForcePlugin,
    BoundaryPlugin,
    ContactPlugin,
    ControlPlugin,
    ShapeData,
    ShapePlugin,
)
from oval_core.errors import InputError, PluginError, SimulationError  # noqa: F401  (re-exported)
from oval_core.hookspecs import hookimpl  # noqa: F401  (re-exported)

__all__ = ["ShapeData", "ShapePlugin", "ContactPlugin", "BoundaryPlugin", "ControlPlugin",
           "BodyForcePlugin", "InputError", "PluginError", "SimulationError",
           "hookimpl"]  # fmt: skip
