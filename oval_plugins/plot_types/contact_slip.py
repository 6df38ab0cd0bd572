"""ktype 22, ``*_contact_slip``: frictional contact sliding (manual §20.13, eq. 28).

Only the contacts that slid between the two G-files are drawn, along
their branch vectors, with widths ∝ the slip (sliding rate)/(D50 |D̄|):
blue positive, red negative (Fig. 14). The slip of a contact is the
energy it dissipated by sliding in the interval (the core's per-contact
count) divided by its mean tangential force; its sign is that of the
friction force, which points the way the contact slides. inorm 0 and 2
draw this slip; inorm 1 draws instead the normal movement of the sliding
contacts (positive, blue: opening), which shows whether sliding contacts
dilate.
"""

from __future__ import annotations

import numpy as np

from oval_core.api import PlotType
from oval_core.api import plot_data as pd


class ContactSliding(PlotType):
    name = "contact_slip"
    ktype = 22
    title = "Frictional contact sliding"
    n_gfiles = 2
    options = frozenset({"inorm"})

    def describe(self, ctx) -> str:
        if ctx.opts.inorm == 1:
            return "Normal movements at the sliding contacts"
        return "Frictional contact sliding (rate of slip)"

    def draw(self, ctx) -> None:
        a, b = ctx.states[:2]
        motion = ctx.total()
        sliding = pd.sliding_changes(a, b)
        if ctx.opts.inorm == 1:
            c = b.contacts
            dl = motion.branch_change(c)[sliding.rows]
            values = np.sum(dl * c.normal[sliding.rows], axis=1) / (a.d50 * motion.Dnorm)
            caption = "normal \u0394u at sliding contacts / (D\u2085\u2080 |D|), + opening"
        else:
            values = sliding.slip / (a.d50 * motion.Dnorm)  # eq. (28)
            caption = "slip / (D\u2085\u2080 |D|), sign of Fig. 14"
        ctx.background()
        ctx.contact_lines(sliding.rows, values, signed=True, caption=caption, state=b,
                          name="sliding")  # fmt: skip


plugin = ContactSliding()
