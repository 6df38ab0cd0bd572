"""ktype 2, ``*_graph``: the particle graph of the void cells (manual §20.2, Fig. 13, 16b).

Vertices are the centres of the particles of the load-bearing framework,
edges their contacts (branch vectors); islands, pendants and peninsulas
are left out (docs/micro.md). Their outlines are drawn faintly. With
rigid walls the edges to the walls' contact points and along the walls
close the cells at the walls.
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
        graph = state.graph
        walled = np.arange(rows.size, graph.n_edges)  # with rigid walls: the wall edges
        if walled.size:
            points = np.vstack([np.asarray(state.pos)[:, :2], graph.wall_points[:, :2]])
            canvas.lines(edges, points[graph.v1[walled]], graph.branch[walled, :2], width)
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
