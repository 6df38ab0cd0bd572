"""writer.vtk: every output as a ParaView ``.vtu`` (through meshio) and a ``.pvd`` time series."""

from oval_plugins.writer_vtk.vtk import (
    KIND_CELL,
    KIND_CONTACT,
    KIND_OUTLINE,
    KIND_PARTICLE,
    VTKWriter,
    outline_points,
    read_pvd,
    read_vtk,
    state_mesh,
)

plugin = VTKWriter()

__all__ = [
    "KIND_CELL",
    "KIND_CONTACT",
    "KIND_OUTLINE",
    "KIND_PARTICLE",
    "VTKWriter",
    "outline_points",
    "plugin",
    "read_pvd",
    "read_vtk",
    "state_mesh",
]
