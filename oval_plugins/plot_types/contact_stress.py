"""ktype 4, ``*_contact_stress``: contact force contributions to the average stress
(manual §20.4, eqs. 19–20).

For each edge of the particle graph, C = f ⊗ l (f the force on the
particle at the tail of the branch vector l, so that Σ C / A is the
average stress, compression negative). Magnitude (ialin 0): C : Φ /
(D50² |Φ|) as line widths, blue where positive and red where negative;
alignment (ialin 1): C : Φ / (|C| |Φ|) in −1..1 as the colour of lines of
one width. Φ is the average stress σ̄ (ifiltr 1) or a filter of §21.4.
"""

from __future__ import annotations

import numpy as np

from oval_core.api import PlotType
from oval_core.api import plot_data as pd


class ContactStress(PlotType):
    name = "contact_stress"
    ktype = 4
    title = "Contact force contributions to the stress"
    n_gfiles = 1
    options = frozenset({"inorm", "ifiltr", "ialin"})
    filters = "stress"

    def describe(self, ctx) -> str:
        what = "Alignment" if ctx.opts.ialin else "Mag."
        part = ["", " (normal forces)", " (tangential forces)"][ctx.opts.inorm]
        return f"{what} of contact force contributions (f \u2297 l){part} to {ctx.filter_words()}"

    def draw(self, ctx) -> None:
        state = ctx.ref
        c = state.contacts
        rows = np.asarray(state.graph.rows)
        tensors = pd.contact_stress_tensors(c, ctx.opts.inorm)[rows]
        phi = ctx.filter(state.stress)
        ctx.background()
        ctx.stress_contributions(tensors, state.pos[c.i[rows]], c.branch[rows], phi,
                                 "(f \u2297 l)")  # fmt: skip


plugin = ContactStress()
