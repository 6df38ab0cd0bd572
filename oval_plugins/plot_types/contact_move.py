"""ktype 15, ``*_contact_move``: inter-particle movements at the contacts (manual §20.9).

Along each edge of the particle graph, the relative movement of the two
particles, dimensionless: Δ/(D50 |D̄|). inorm 0 its magnitude (black),
1 its normal part (positive, blue: the particles separate, which reduces
the normal force), 2 its tangential part with the sign of Fig. 14.

``--motion`` (oval's addition, §3.3.2 "separate effects of rolling and
sliding"): ``translation`` the relative translation of the centres
(OVALPLOT's quantity, Δx_j − Δx_i + ΔH·k), ``sliding`` the relative
movement of the two material points at the contact (rotations included:
what the contact spring and slider see), ``rolling`` the rolling
movement (tangential only: the mean movement of the contact point over
the two surfaces relative to the turning of the branch vector; Kuhn and
Bagi 2004). idef 1 subtracts the mean field, ielast splits elastic and
inelastic parts.
"""

from __future__ import annotations

import numpy as np

from oval_core.api import InputError, PlotType

CAPTIONS = {
    "translation": "relative translation",
    "sliding": "relative movement at the contact point",
    "rolling": "rolling movement",
}


def contact_vectors(ctx, contacts):
    motion = ctx.motion()
    kind = ctx.opts.motion
    if kind == "sliding":
        return motion.contact_sliding(contacts), motion
    if kind == "rolling":
        return motion.contact_rolling(contacts), motion
    return motion.branch_change(contacts), motion


class ContactMovements(PlotType):
    name = "contact_move"
    ktype = 15
    title = "Inter-particle movements"
    n_gfiles = 2
    options = frozenset({"idef", "inorm", "ielast", "motion"})

    def describe(self, ctx) -> str:
        part = ["Magnitude of", "Normal", "Tangential"][ctx.opts.inorm]
        return f"{part} inter-particle movements ({CAPTIONS[ctx.opts.motion]})"

    def check(self, ctx) -> None:
        if ctx.opts.motion == "rolling" and ctx.opts.inorm == 1:
            raise InputError("--motion rolling is tangential: it has no normal part "
                             "(--inorm 1); use --inorm 0 or 2")  # fmt: skip

    def draw(self, ctx) -> None:
        state = ctx.ref
        c = state.contacts
        rows = np.asarray(state.graph.rows)
        vectors, motion = contact_vectors(ctx, c)
        vectors = vectors[rows] / (state.d50 * motion.Dnorm)
        if ctx.opts.inorm == 1:
            values = np.sum(vectors * c.normal[rows], axis=1)
            caption = "normal \u0394u / (D\u2085\u2080 |D|), + opening"
        elif ctx.opts.inorm == 2:
            values = np.sum(vectors * c.tangent[rows], axis=1)  # the sign of Fig. 14
            caption = "tangential \u0394u / (D\u2085\u2080 |D|), sign of Fig. 14"
        else:
            values = np.linalg.norm(vectors, axis=1)
            caption = "|\u0394u| / (D\u2085\u2080 |D|)"
        ctx.background()
        ctx.contact_lines(rows, values, signed=ctx.opts.inorm != 0, caption=caption,
                          name="movements")  # fmt: skip


plugin = ContactMovements()
