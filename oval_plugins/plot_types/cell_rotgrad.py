"""ktype 20 (oval's), ``*_cell_rotgrad``: particle rotation gradients around the void cells.

OVALPLOT listed this type (§18) but never drew it (§3.3.2). oval's
definition (docs/plots.md): the gradient of the particle rotations over
void cell i, by Green's theorem from the rotations of its corner
particles,

    κ^i = (1/A^i) ∮ ω n ds = (1/A^i) Σ_sides ½(ω_a + ω_b) R(x_b − x_a),

R the 90° clockwise turn, drawn as an arrow at the cell's centroid in the
dimensionless form κ^i D50 / |D̄|. It is the micro-curvature that a
Cosserat continuum pairs with couple stress (Murakami et al. 1997 discuss
couple stress in shear bands): arrows point to where the particles turn
more counter-clockwise. A uniform rotation has no gradient, so idef does
not apply.
"""

from __future__ import annotations

import numpy as np

from oval_core.api import ARROW_LENGTH_D50, PlotType, nice_number, rms
from oval_core.api import plot_data as pd


def rotation_gradients(cells, dtheta: np.ndarray) -> np.ndarray:
    """(F, 2) ∇ω of each void cell (Green's theorem over its polygon)."""
    g = cells.state.graph
    out = np.zeros((cells.count, 2))
    for f, walk in enumerate(cells.walks):
        omega = dtheta[g.origin(walk)]
        poly = cells.corners[f]
        side = np.roll(poly, -1, axis=0) - poly
        mean = 0.5 * (omega + np.roll(omega, -1))
        out[f] = (mean[:, None] * pd.rot_cw(side)).sum(axis=0) / cells.area[f]
    return out


class CellRotationGradients(PlotType):
    name = "cell_rotgrad"
    ktype = 20
    title = "Particle rotation gradients around the void cells"
    n_gfiles = 2
    options = frozenset({"ilabel", "ielast"})

    def draw(self, ctx) -> None:
        state = ctx.ref
        canvas = ctx.canvas
        layout = ctx.opts.layout
        motion = ctx.motion(relative=False)
        cells = ctx.cells()
        values = rotation_gradients(cells, motion.dtheta) * state.d50 / motion.Dnorm
        magnitude = np.linalg.norm(values, axis=1)
        reference = rms(magnitude) or 1.0
        factor = layout.vivid * ARROW_LENGTH_D50 / reference
        ctx.background()
        outlines = canvas.layer("cells", fill="none", stroke="#d0d0d0", stroke_width=0.3)
        canvas.polygons(outlines, cells.corners, "none")
        group = canvas.layer("arrows")
        group["data-arrow-factor"] = f"{factor:.6g}"
        circles = canvas.layer("origins") if layout.icircl else None
        width = max(0.3, 0.035 * canvas.d50_pt)
        canvas.arrows(
            group,
            cells.centroid,
            factor * state.d50 * values,
            width=width,
            circles_group=circles,
            heads=bool(layout.iarrow),
            values=magnitude,
        )
        step = nice_number(reference)
        samples = [0.5 * step * k for k in range(1, 6)]
        canvas.arrow_scale(samples, [factor * v * canvas.d50_pt for v in samples],
                           "\u2207\u03c9 D\u2085\u2080 / |D|", width)  # fmt: skip
        ctx.cell_labels()


plugin = CellRotationGradients()
