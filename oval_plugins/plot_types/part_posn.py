"""ktype 1, ``*_part_posn``: the particles drawn to scale (manual §20.1, Fig. 16a).

With rigid walls (beyond OVAL) the walls are drawn as thick dark lines and
the particles touching them are filled blue; the boundary particles of
external-particle platens are filled blue too."""

from __future__ import annotations

import numpy as np

from oval_core.api import PlotType

#: the fill of particles touching a rigid wall
BOUNDARY_FILL = "#9ecae1"


class ParticlePositions(PlotType):
    name = "part_posn"
    ktype = 1
    title = "Particle locations"
    n_gfiles = 1
    options = frozenset({"ilabel"})
    scale_rows = 0.0

    def draw(self, ctx) -> None:
        state = ctx.ref
        index = np.arange(state.n)
        group = ctx.canvas.layer("particles")
        fill = "#d9d9d9"
        if state.walls is not None:
            fill = np.full(state.n, fill, dtype=object)
            fill[state.walls.touching] = BOUNDARY_FILL
        if getattr(state, "boundary", None) is not None:  # external-particle platens
            fill = np.full(state.n, fill, dtype=object) if isinstance(fill, str) else fill
            fill[state.boundary] = BOUNDARY_FILL
        ctx.canvas.particles(group, state, index, fill=fill, stroke="black", width=0.5)
        ctx.draw_walls()
        ctx.particle_labels(index)


plugin = ParticlePositions()
