"""The public API: everything a plugin or an application imports from oval.

Plugins (``oval_plugins/*``, third-party distributions, ``plugins.d``) and
the applications (``oval_core.apps``) import from the core only this module
(a plugin's numba kernel module may also import ``oval_core.kernels.*``
helpers; tests use ``oval_core.testing``). ``tests/test_architecture.py``
holds them to it.

* Plugin bases: :class:`ShapePlugin` (with :class:`ShapeData`),
  :class:`ContactPlugin`, :class:`BoundaryPlugin`, :class:`ControlPlugin`,
  :class:`BodyForcePlugin` (their kernel contracts are in
  :mod:`oval_core.contracts`), :class:`WriterPlugin`, :class:`PlotType`;
  ``hookimpl`` marks a hook implementation.
* Errors: :class:`OvalError`, :class:`InputError`, :class:`PluginError`,
  :class:`SimulationError`; :func:`user_errors` for click commands.
* Scenes and runs: :class:`Scene`, :class:`Assembly`,
  :class:`RunParameters`, :class:`Segment`, :class:`Run`,
  :class:`Registry`.
* For notebooks and scripts (also offered by the ``oval`` package):
  :func:`run` (a :class:`Result`), :func:`read`, :func:`pack` (a
  :class:`Packed`), :func:`plot`; :class:`Snapshot` for micro data.
  ``Scene`` and ``Segment`` are :mod:`oval_core.scene_api`'s: the core's
  dataclasses with loaders, ``use`` and readable segment keywords.
* Formats: the RunFile, D-file, TOML scene and restart readers and writers.
* Analysis (what writers and plots read): ``contact_table``, ``fabric``,
  ``particle_graph``, ``Graph``, ``snapshot``, ``write_snapshot``,
  ``read_snapshot`` …
* Plotting: :class:`PlotType`, :class:`PlotContext`, :class:`Canvas`, the
  SVG helpers and ``plot_data`` (the module of G-file states and §20's
  micro-quantities).

Only the light names (bases, errors, scene types) are imported with this
module; the others load on first use (PEP 562), so that importing a plugin
or ``oval_core.apps.pack`` does not import numba, h5py or the plotting.
"""

from __future__ import annotations

import importlib

from oval_core import __version__
from oval_core.contracts import (
    BodyForcePlugin,
    BoundaryPlugin,
    ContactPlugin,
    ControlPlugin,
    ShapeData,
    ShapePlugin,
)
from oval_core.errors import InputError, OvalError, PluginError, SimulationError, user_errors
from oval_core.hookspecs import hookimpl
from oval_core.scene import COMPONENTS, IMODEL_PLUGINS, KSHAPE_PLUGINS, Assembly, RunParameters
from oval_core.scene_api import Scene, Segment
from oval_core.writer import WriterPlugin, whole_rows

__all__ = [
    "__version__", "BodyForcePlugin", "BoundaryPlugin", "ContactPlugin", "ControlPlugin",
    "ShapeData", "ShapePlugin", "WriterPlugin", "whole_rows", "hookimpl", "OvalError", "InputError",
    "PluginError", "SimulationError", "user_errors", "COMPONENTS", "IMODEL_PLUGINS",
    "KSHAPE_PLUGINS", "Assembly", "RunParameters", "Scene", "Segment",
]  # fmt: skip

#: the names loaded on first use: module → names
_LAZY_MODULES = {
    "oval_core.run": ["Run"],
    "oval_core.registry": ["Registry", "find_plugins"],
    "oval_core.formats.dfile": ["read_dfile", "write_dfile", "format_dfile", "check_dfile_shape"],
    "oval_core.formats.runfile": ["read_runfile", "write_runfile", "fortran_int",
                                  "fortran_real"],
    "oval_core.formats.legacy": ["scene_from_legacy", "read_startfile"],
    "oval_core.formats.toml_scene": ["read_scene_toml", "write_scene_toml", "format_scene_toml"],
    "oval_core.formats.restart": ["read_cfile", "write_cfile", "read_efile", "write_efile"],
    "oval_core.analysis": ["contact_table", "fabric", "fabric_labels", "afile_extra",
                           "particle_graph", "Graph", "IN_GRAPH", "ISLAND", "PENDANT",
                           "PENINSULA", "EXCLUDED_NAMES", "snapshot", "write_snapshot",
                           "read_snapshot", "quaternion_rotation_vector"],
    "oval_core.plotting.framework": ["PlotType", "PlotContext", "PlotOptions"],
    "oval_core.plotting.svg": ["Canvas", "Layout", "fmt", "nice_number", "rms", "sign_colour",
                               "tint", "hex_colour", "BLUE", "RED", "ARROW_LENGTH_D50"],
    "oval_core.kernels.placement": ["first_free"],
    "oval_core.actions": ["run", "pack", "plot", "Packed"],
    "oval_core.result": ["read", "Result", "Snapshot", "MACRO_FIELDS"],
}  # fmt: skip
#: modules offered whole, by the name they have here
_LAZY_WHOLE = {"plot_data": "oval_core.plotting.data"}

_LAZY = {name: module for module, names in _LAZY_MODULES.items() for name in names}

__all__ += [*_LAZY, *_LAZY_WHOLE]


def __getattr__(name: str):
    if name in _LAZY_WHOLE:
        value = importlib.import_module(_LAZY_WHOLE[name])
    elif name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
    else:
        raise AttributeError(f"module 'oval_core.api' has no attribute {name!r}")
    globals()[name] = value  # once loaded, an ordinary attribute
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
