"""ktype 1, ``*_part_posn``: the particles drawn to scale (manual §20.1, Fig. 16a).

With rigid walls (beyond OVAL) the walls are drawn as thick dark lines and
the particles touching them are filled blue; the boundary particles of
external-particle platens and tight-fitting strings are filled blue too,
and a tight-fitting membrane (§7.2: the branch vectors between consecutive
string particles) is drawn as a dark blue line through their centres."""

from __future__ import annotations

import numpy as np

from oval_core.api import PlotType

#: the fill of particles touching a rigid wall
BOUNDARY_FILL = "#9ecae1"
#: a tight-fitting membrane's line: colour and width (pt)
MEMBRANE_COLOUR = "#08519c"
MEMBRANE_WIDTH = 1.5


def draw_membrane(ctx, state=None) -> None:
    """The tight-fitting membrane of ``state`` (none without one): its
    segments from string particle to string particle."""
    state = ctx.ref if state is None else state
    membrane = getattr(state, "membrane", None)
    if membrane is None or not len(membrane):
        return
    group = ctx.canvas.layer("membrane")
    ctx.canvas.lines(group, membrane[:, 0], membrane[:, 1], MEMBRANE_WIDTH, MEMBRANE_COLOUR)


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
        draw_membrane(ctx)
        ctx.particle_labels(index)


plugin = ParticlePositions()
