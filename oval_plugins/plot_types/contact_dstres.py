"""ktype 18, ``*_contact_dstres``: contact force rate contributions to the average stress
rate (manual §20.12, eq. 27).

As ktype 4 with the force rates: C = ḟ ⊗ l for every contact of either
file (ḟ = Δf/Δt, Δt from the files' timers; l the branch vector; f on the
particle at the tail of l), filtered with Φ = σ̄̇ (ifiltr 1) or a filter of
§21.4: (ḟ ⊗ l) : Φ / (D50² |Φ|) (ialin 0, eq. 27 — a rate per unit time,
as the manual writes it) or the alignment (ialin 1). The rates l̇ are not
included (§20.12).
"""

from __future__ import annotations

import numpy as np

from oval_core.api import InputError, PlotType
from oval_core.api import plot_data as pd


class ContactStressRates(PlotType):
    name = "contact_dstres"
    ktype = 18
    title = "Contact force rate contributions to the stress rate"
    n_gfiles = 2
    options = frozenset({"inorm", "ifiltr", "ialin"})
    filters = "stress"

    def describe(self, ctx) -> str:
        what = "Alignment" if ctx.opts.ialin else "Mag."
        words = ctx.filter_words().replace("the average stress", "the average stress rate")
        part = ["", " (normal forces)", " (tangential forces)"][ctx.opts.inorm]
        return f"{what} of contact force rate contributions (\u1e1f \u2297 l){part} to {words}"

    def draw(self, ctx) -> None:
        a, b = ctx.states[:2]
        dt = b.timer - a.timer
        if not dt > 0:
            raise InputError(f"{a.name} and {b.name} are at the same time (timer {a.timer:g}); "
                             "eq. (27) needs the rates ḟ = Δf/Δt", file=str(b.path))  # fmt: skip
        change = pd.force_changes(a, b)
        rate = pd.split_normal_tangential(change.df / dt, change.normal, ctx.opts.inorm)
        tensors = np.einsum("ka,kb->kab", -rate, change.branch)
        phi = ctx.filter((b.stress - a.stress) / dt)
        if not pd.norm(phi) > 0:
            raise InputError("the average stress did not change between the G-files, so the "
                             "filter σ̄̇ is zero", file=str(b.path))  # fmt: skip
        ctx.background()
        ctx.stress_contributions(tensors, change.pos, change.branch, phi, "(\u1e1f \u2297 l)")


plugin = ContactStressRates()
