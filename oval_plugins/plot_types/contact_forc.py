"""ktype 3, ``*_contact_forc``: contact forces as line widths (manual §20.3, eq. 18, Fig. 18a).

|f^k| / (p D50) along each edge of the particle graph; with inorm the
normal force fn (black) or the tangential force with the sign of Fig. 14
(blue positive: it spins both particles counter-clockwise; red negative).
With rigid walls (beyond OVAL) every contact is drawn (the particle graph
of §20.2 wraps a periodic cell, which walls cut), the walls too, and each
wall contact's force is a line of the same scale from the particle's centre
to its contact point on the wall. A tight-fitting membrane is drawn as
part_posn draws it.
"""

from __future__ import annotations

import numpy as np

from oval_core.api import PlotType
from oval_core.api import plot_data as pd

from .part_posn import draw_membrane


class ContactForces(PlotType):
    name = "contact_forc"
    ktype = 3
    title = "Contact forces"
    n_gfiles = 1
    options = frozenset({"inorm"})

    def describe(self, ctx) -> str:
        return ["Contact forces |f|/(p D50)", "Normal contact forces fn/(p D50)",
                "Tangential contact forces ft/(p D50)"][ctx.opts.inorm]  # fmt: skip

    def draw(self, ctx) -> None:
        state = ctx.ref
        c = state.contacts
        rows = np.asarray(state.graph.rows)
        if state.walls is not None or getattr(state, "closed", ()):
            # walls or platens cut the torus: no framework wraps the cell, so every
            # contact is drawn
            rows = np.arange(c.m)
        scale = state.mean_stress * state.d50  # eq. (18)
        if ctx.opts.inorm == 1:
            values, caption = c.fn[rows] / scale, "fn / (p D\u2085\u2080)"
        elif ctx.opts.inorm == 2:
            values = pd.tangential_force(c)[rows] / scale
            caption = "ft / (p D\u2085\u2080), sign of Fig. 14"
        else:
            values = np.linalg.norm(c.force_on_j()[rows], axis=1) / scale
            caption = "|f| / (p D\u2085\u2080)"
        ctx.background()
        if state.walls is None:
            ctx.contact_lines(rows, values, signed=ctx.opts.inorm == 2, caption=caption,
                              name="forces")  # fmt: skip
            draw_membrane(ctx)
            return
        ctx.draw_walls()
        starts, vectors, wall_values = ctx.wall_force_lines(ctx.opts.inorm)
        ctx.contact_lines(range(rows.size + wall_values.size),
                          np.concatenate([values, wall_values / scale]),
                          signed=ctx.opts.inorm == 2, caption=caption, name="forces",
                          starts=np.concatenate([state.pos[c.i[rows]], starts]),
                          vectors=np.concatenate([c.branch[rows], vectors]))  # fmt: skip


plugin = ContactForces()
