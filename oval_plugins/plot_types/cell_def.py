"""ktype 13, ``*_cell_def``: deformations within the void cells (manual §20.8, eqs. 23–25,
Fig. 18c).

The average velocity gradient L̄^i of each void cell comes from the
movements of the particles at its corners (Green's theorem, Bagi 1996,
Kuhn 1999; periodic images through the contacts' shifts). It is filtered
with Φ (ifiltr, §21.4) and shown as L̄^i : Φ / (|D̄| |Φ|) (ialin 0) or as
the alignment L̄^i : Φ / (|L̄^i| |Φ|) (ialin 1), |D̄| the mean-field rate of
the assembly. inorm keeps only the normal or the tangential parts of the
movements at the contacts; idef 1 subtracts the mean field; ielast splits
elastic and inelastic parts; --sign shows only one sign.
"""

from __future__ import annotations

from oval_core.api import PlotType
from oval_core.api import plot_data as pd


class CellDeformation(PlotType):
    name = "cell_def"
    ktype = 13
    title = "void-cell deformation"
    n_gfiles = 2
    options = frozenset({"ilabel", "idef", "inorm", "ifiltr", "ialin", "ielast", "sign"})
    filters = "movement"

    def describe(self, ctx) -> str:
        what = "Alignment" if ctx.opts.ialin else "Mag."
        due = ["", " (due to normal movements)", " (due to tangential movements)"][ctx.opts.inorm]
        words = ctx.filter_words()
        if "deformation" not in words:
            words += " deformation"
        return f"{what} of {words}{due}"

    def gradients(self, ctx):
        state = ctx.ref
        motion = ctx.motion()
        change = pd.split_normal_tangential(motion.branch_change(state.contacts),
                                            state.contacts.normal, ctx.opts.inorm)  # fmt: skip
        return pd.cell_gradients(ctx.cells(), change), motion

    def draw(self, ctx) -> None:
        gradients, motion = self.gradients(ctx)
        phi = ctx.filter(ctx.total().Lbar)
        if ctx.opts.ialin:
            values = pd.alignment(gradients, phi)
            caption = "L(cell) : \u03a6 / (|L(cell)| |\u03a6|)"
            ctx.cell_fills(values, caption, sign=ctx.opts.sign, vmax=1.0)
        else:
            values = pd.contract(gradients, phi) / (motion.Dnorm * pd.norm(phi))  # eq. (24)
            caption = "L(cell) : \u03a6 / (|D| |\u03a6|)"
            ctx.cell_fills(values, caption, sign=ctx.opts.sign)
        ctx.cell_labels()


plugin = CellDeformation()
