"""oval: Discrete Element Method element tests for dense granular assemblies.

The core is small: state, cell, time loop, hook points, plugin registry,
scene loading, neighbour search, errors and the command line. Everything
physical (shapes, contact models, boundaries, control, writers, plots) is a
plugin found through the ``oval`` entry-point group or a plugins.d folder.

The public surface is :mod:`oval_core.api`; its names are offered here too
(``oval_core.Run``, ``oval_core.read_dfile`` …), loaded on first use.
"""

__version__ = "0.1.0"

from oval_core import api as _api  # noqa: E402  (after __version__, which api reads)

__all__ = list(_api.__all__)


def __getattr__(name: str):
    if name in _api.__all__:
        return getattr(_api, name)
    raise AttributeError(f"module 'oval_core' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
