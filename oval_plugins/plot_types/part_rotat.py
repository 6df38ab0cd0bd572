"""ktype 11, ``*_part_rotat``: particle rotations as shading (manual §20.6, eq. 22, Fig. 18b).

Each particle of the particle graph is filled in proportion to ω^k / |D̄|:
counter-clockwise blue, clockwise red; relative to the mean-field spin with
idef 1; elastic or inelastic parts with ielast; only positive or only
negative values with --sign.
"""

from __future__ import annotations

import numpy as np

from oval_core.api import PlotType


class ParticleRotations(PlotType):
    name = "part_rotat"
    ktype = 11
    title = "Particle rotations"
    n_gfiles = 2
    options = frozenset({"ilabel", "idef", "ielast", "sign"})

    def draw(self, ctx) -> None:
        state = ctx.ref
        motion = ctx.motion()
        index = np.flatnonzero(state.in_graph)
        values = motion.dtheta[index] / motion.Dnorm  # eq. (22)
        fills, vmax = ctx.colour_fills(values, ctx.opts.sign)
        group = ctx.canvas.layer("particles")
        ctx.canvas.particles(group, state, index, fill=fills, stroke="#808080", width=0.3,
                             values=values)  # fmt: skip
        caption = "(\u03c9 \u2212 w) / |D|" if ctx.opts.idef else "\u03c9 / |D|"
        ctx.canvas.colour_scale(vmax, caption + "  (blue: counter-clockwise)", sign=ctx.opts.sign)
        ctx.particle_labels(index)


plugin = ParticleRotations()
