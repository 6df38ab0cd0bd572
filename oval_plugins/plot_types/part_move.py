"""ktype 10, ``*_part_move``: particle movements as arrows (manual §20.5, eq. 21, Fig. 17a).

The arrow of particle k is its movement between two G-files as the
dimensionless rate v^k / (D50 |D̄|), or (v^k − L̄ x^k) / (D50 |D̄|)
relative to the mean field (idef 1); elastic or inelastic parts with three
G-files (ielast). Only the particles of the particle graph are drawn.
"""

from __future__ import annotations

import numpy as np

from oval_core.api import ARROW_LENGTH_D50, PlotType, nice_number, rms


class ParticleMovements(PlotType):
    name = "part_move"
    ktype = 10
    title = "Particle movements"
    n_gfiles = 2
    options = frozenset({"idef", "ielast"})

    def draw(self, ctx) -> None:
        state = ctx.ref
        canvas = ctx.canvas
        layout = ctx.opts.layout
        motion = ctx.motion()
        index = np.flatnonzero(state.in_graph)
        values = motion.du[index] / (state.d50 * motion.Dnorm)  # eq. (21)
        magnitude = np.linalg.norm(values, axis=1)
        reference = rms(magnitude) or 1.0
        factor = layout.vivid * ARROW_LENGTH_D50 / reference  # D50 of arrow per unit value
        ctx.background(index)
        group = canvas.layer("arrows")
        group["data-arrow-factor"] = f"{factor:.6g}"
        circles = canvas.layer("origins") if layout.icircl else None
        width = max(0.3, 0.035 * canvas.d50_pt)
        canvas.arrows(
            group,
            state.pos[index],
            factor * state.d50 * values,
            width=width,
            circles_group=circles,
            heads=bool(layout.iarrow),
            values=magnitude,
        )
        step = nice_number(reference)
        samples = [0.5 * step * k for k in range(1, 6)]
        caption = ("(v \u2212 Lx) / (D\u2085\u2080 |D|)" if ctx.opts.idef
                   else "v / (D\u2085\u2080 |D|)")  # fmt: skip
        canvas.arrow_scale(samples, [factor * v * canvas.d50_pt for v in samples], caption, width)


plugin = ParticleMovements()
