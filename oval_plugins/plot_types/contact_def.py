"""ktype 16, ``*_contact_def``: contributions of inter-particle movements to the average
deformation (manual §20.10).

Each contact is a side of two void cells, f1 on its left and f2 on its
right. Written with the movements across the sides (Bagi 1996; Kuhn
1999), the cells' gradients add up to the assembly's: A L̄ = Σ_contacts T,
with T = Δu ⊗ R(c_f1 − c_f2), Δu the movement across the contact, c the
cells' centroids and R the 90° clockwise turn. Each contact is drawn with
its T filtered as in ktype 13: T : Φ / (D50² |D̄| |Φ|) (ialin 0; the
contribution of the contact to the deformation of an area D50²) or the
alignment T : Φ / (|T| |Φ|) (ialin 1). inorm keeps the normal or the
tangential part of Δu; idef 1 subtracts the mean field.
"""

from __future__ import annotations

import numpy as np

from oval_core.api import PlotType, sign_colour, tint
from oval_core.api import plot_data as pd


def dual_vectors(cells) -> np.ndarray:
    """(E, 2) c_f1 − c_f2 for each graph edge, in the edge's own frame."""
    g = cells.state.graph
    c = cells.state.contacts
    d1 = np.zeros((g.n_edges, 2))
    d2 = np.zeros((g.n_edges, 2))
    for f, walk in enumerate(cells.walks):
        rel = cells.centroid[f] - cells.corners[f]  # centroid seen from each corner
        forward = walk % 2 == 0
        d1[walk[forward] // 2] = rel[forward]
        d2[walk[~forward] // 2] = rel[~forward]
    rows = np.asarray(g.rows)  # the contact edges (with walls, the wall edges follow them)
    return (d1 - d2)[: rows.size] - c.branch[rows]


class ContactDeformation(PlotType):
    name = "contact_def"
    ktype = 16
    title = "Contributions of inter-particle movements to the deformation"
    n_gfiles = 2
    options = frozenset({"idef", "inorm", "ifiltr", "ialin"})
    filters = "movement"

    def describe(self, ctx) -> str:
        what = "Alignment" if ctx.opts.ialin else "Mag."
        due = ["", " (normal movements)", " (tangential movements)"][ctx.opts.inorm]
        words = ctx.filter_words()
        if "deformation" not in words:
            words += " deformation"
        return f"{what} of contact contributions to {words}{due}"

    def draw(self, ctx) -> None:
        state = ctx.ref
        c = state.contacts
        canvas = ctx.canvas
        cells = ctx.cells()
        rows = np.asarray(state.graph.rows)
        motion = ctx.motion()
        du = pd.split_normal_tangential(motion.branch_change(c), c.normal, ctx.opts.inorm)[rows]
        tensors = np.einsum("ka,kb->kab", du, pd.rot_cw(dual_vectors(cells)))
        phi = ctx.filter(ctx.total().Lbar)
        ctx.background()
        if ctx.opts.ialin:
            values = pd.alignment(tensors, phi)
            group = canvas.layer("contributions")
            colours = [tint(sign_colour(v), abs(v)) for v in values]
            canvas.lines(group, state.pos[c.i[rows]], c.branch[rows],
                         ctx.opts.layout.vivid * 0.12 * canvas.d50_pt, colours, values)  # fmt: skip
            canvas.colour_scale(1.0, "T : \u03a6 / (|T| |\u03a6|)")
            return
        values = pd.contract(tensors, phi) / (state.d50**2 * motion.Dnorm * pd.norm(phi))
        ctx.contact_lines(rows, values, signed=True, name="contributions",
                          caption="T : \u03a6 / (D\u2085\u2080\u00b2 |D| |\u03a6|)")  # fmt: skip


plugin = ContactDeformation()
