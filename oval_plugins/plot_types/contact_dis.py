"""ktype 23, ``*_contact_dis``: energy dissipation at the sliding contacts (manual §20.14,
eq. 29).

Black lines along the branch vectors of the contacts that slid between
the two G-files, widths ∝ (energy dissipated by sliding)/(p D50² |D̄|),
from the core's per-contact count of sliding dissipation. Friction
dissipates in the tangential direction only: inorm 0 and 2 draw the same,
inorm 1 is refused.
"""

from __future__ import annotations

from oval_core.api import InputError, PlotType
from oval_core.api import plot_data as pd


class ContactDissipation(PlotType):
    name = "contact_dis"
    ktype = 23
    title = "Energy dissipation at sliding contacts"
    n_gfiles = 2
    options = frozenset({"inorm"})

    def check(self, ctx) -> None:
        if ctx.opts.inorm == 1:
            raise InputError("plot type contact_dis (ktype 23): sliding dissipates energy in the "
                             "tangential direction only; --inorm 1 (normal) has nothing to "
                             "draw, use 0 or 2")  # fmt: skip

    def draw(self, ctx) -> None:
        a, b = ctx.states[:2]
        motion = ctx.total()
        sliding = pd.sliding_changes(a, b)
        values = sliding.dissipated / (a.mean_stress * a.d50**2 * motion.Dnorm)  # eq. (29)
        ctx.background()
        ctx.contact_lines(sliding.rows, values, signed=False, state=b, name="dissipation",
                          caption="dissipation / (p D\u2085\u2080\u00b2 |D|)")  # fmt: skip


plugin = ContactDissipation()
