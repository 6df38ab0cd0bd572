"""ktype 17, ``*_contact_dforc``: contact force rates (manual §20.11, eq. 26).

The change of each contact force between two G-files as ḟ / (p D50 |D̄|)
(p the mean stress of the first): inorm 0 its magnitude (black), 1 the
change of the normal force (blue: more compression), 2 the change of the
tangential force with the sign of Fig. 14. All contacts of either file are
drawn (one that opened lost its force, one that formed gained it). idef 1
subtracts the change the mean-field movement alone would make with the
linear contact springs.
"""

from __future__ import annotations

import numpy as np

from oval_core.api import PlotType
from oval_core.api import plot_data as pd


class ContactForceRates(PlotType):
    name = "contact_dforc"
    ktype = 17
    title = "Contact force rates"
    n_gfiles = 2
    options = frozenset({"idef", "inorm"})

    def describe(self, ctx) -> str:
        part = ["Magnitude of c", "Normal c", "Tangential c"][ctx.opts.inorm]
        return f"{part}ontact force rates"

    def draw(self, ctx) -> None:
        a, b = ctx.states[:2]
        motion = ctx.total()
        change = pd.force_changes(a, b)
        df = change.df
        if ctx.opts.idef:
            df = df - pd.affine_force_change(a, change, motion.Lbar)
        scale = a.mean_stress * a.d50 * motion.Dnorm  # eq. (26)
        if ctx.opts.inorm == 1:
            values = np.sum(df * change.normal, axis=1) / scale
            caption = "\u0394fn / (p D\u2085\u2080 |D|)"
        elif ctx.opts.inorm == 2:
            values = -np.sum(df * change.tangent, axis=1) / scale
            caption = "\u0394ft / (p D\u2085\u2080 |D|), sign of Fig. 14"
        else:
            values = np.linalg.norm(df, axis=1) / scale
            caption = "|\u0394f| / (p D\u2085\u2080 |D|)"
        ctx.background()
        ctx.contact_lines(np.arange(change.count), values, signed=ctx.opts.inorm != 0,
                          caption=caption, name="force-rates", starts=change.pos,
                          vectors=change.branch)  # fmt: skip


plugin = ContactForceRates()
