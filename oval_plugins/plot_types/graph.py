"""ktype 2, ``*_graph``: the particle graph of the void cells (manual §20.2, Fig. 13, 16b).

Vertices are the centres of the particles of the load-bearing framework,
edges their contacts (branch vectors); islands, pendants and peninsulas
are left out (docs/micro.md). Their outlines are drawn faintly.
"""

from __future__ import annotations

import numpy as np

from oval_core.api import PlotType


class ParticleGraph(PlotType):
    name = "graph"
    ktype = 2
    title = "Particle graph of the void cells"
    n_gfiles = 1
    options = frozenset({"ilabel"})
    scale_rows = 0.0

    def draw(self, ctx) -> None:
        state = ctx.ref
        canvas = ctx.canvas
        ctx.background()
        rows = np.asarray(state.graph.rows)
        edges = canvas.layer("edges")
        width = max(0.3, 0.05 * canvas.d50_pt)
        canvas.lines(edges, state.pos[state.contacts.i[rows]], state.contacts.branch[rows], width)
        vertices = np.flatnonzero(state.in_graph)
        dots = canvas.layer("vertices", fill="black")
        r = max(0.6, 0.07 * canvas.d50_pt)
        offset, keep = canvas.placement(state.pos[vertices])
        page = canvas.to_page(state.pos[vertices] + offset)
        for x, y in page[keep]:
            dots.add(canvas.dwg.circle(center=(round(x, 2), round(y, 2)), r=round(r, 2)))
        ctx.particle_labels(vertices)
        ctx.cell_labels()


plugin = ParticleGraph()
