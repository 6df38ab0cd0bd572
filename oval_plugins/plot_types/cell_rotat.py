"""ktype 19 (oval's), ``*_cell_rotat``: particle rotations around the void cells.

OVALPLOT listed this type (§18) but never drew it (§3.3.2). oval's
definition (docs/plots.md): for void cell i with corner particles
k = 1..m, the mean rotation of the particles around the cell relative to
the rigid rotation (spin) of the cell itself,

    (ω̄^i − w^i) / |D̄|,   ω̄^i = (1/m) Σ_k ω^k,   w^i = (L̄^i_21 − L̄^i_12) / 2,

L̄^i the cell's velocity gradient (as ktype 13). It is the Cosserat
relative rotation at the scale of one void: zero when the ring of
particles turns with the cell as one body, positive (blue) when the
particles turn counter-clockwise faster than their cell, as when they
roll around it. The mean field cancels, so idef does not apply.
"""

from __future__ import annotations

import numpy as np

from oval_core.api import PlotType
from oval_core.api import plot_data as pd


def cell_mean_rotation(cells, dtheta: np.ndarray) -> np.ndarray:
    """(F,) the mean rotation of the corner particles of each cell."""
    g = cells.state.graph
    return np.array([float(np.mean(dtheta[g.origin(walk)])) for walk in cells.walks])


class CellRotations(PlotType):
    name = "cell_rotat"
    ktype = 19
    title = "Particle rotations around the void cells, relative to the cells' spin"
    n_gfiles = 2
    options = frozenset({"ilabel", "ielast", "sign"})

    def draw(self, ctx) -> None:
        motion = ctx.motion(relative=False)
        cells = ctx.cells()
        gradients = pd.cell_gradients(cells, motion.branch_change(ctx.ref.contacts))
        spins = 0.5 * (gradients[:, 1, 0] - gradients[:, 0, 1])
        values = (cell_mean_rotation(cells, motion.dtheta) - spins) / motion.Dnorm
        ctx.cell_fills(values, "(mean \u03c9(cell) \u2212 w(cell)) / |D|  (blue: "
                       "counter-clockwise)", sign=ctx.opts.sign)  # fmt: skip
        group = ctx.canvas.layer("outlines")
        ctx.canvas.particles(group, ctx.ref, np.flatnonzero(ctx.ref.in_graph), width=0.3,
                             stroke="#909090")  # fmt: skip
        ctx.cell_labels()


plugin = CellRotations()
