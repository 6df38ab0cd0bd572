"""ktype 1, ``*_part_posn``: the particles drawn to scale (manual §20.1, Fig. 16a)."""

from __future__ import annotations

import numpy as np

from oval_core.api import PlotType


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
        ctx.canvas.particles(group, state, index, fill="#d9d9d9", stroke="black", width=0.5)
        ctx.particle_labels(index)


plugin = ParticlePositions()
