"""ktype 21 (oval's), ``*_contact_disloc``: contact dislocation lines.

OVALPLOT listed this type (§18, after Murakami, Sakaguchi and Hasegawa
1997) but never drew it (§3.3.2). Following their idea — a granular
"dislocation" is a jump of displacement across contacts, and dislocation
lines are chains of contacts where the two sides slip past each other —
oval defines (docs/plots.md):

1. The dislocation of contact k is the tangential relative movement of
   the two material points at the contact, rotations included, with the
   sign of Fig. 14: b^k = Δu_c · t / (D50 |D̄|) (idef 1: relative to the
   mean field; ielast: its elastic or inelastic part).
2. A contact of the particle graph is dislocated when |b^k| reaches the
   threshold (``--threshold``; default the rms of |b| over the graph).
3. Two dislocated contacts are linked when they are sides of one void
   cell, slip in the same sense, and the segment between their contact
   points lies within 45° of both contact tangents — so that the line
   runs along the slip planes, through the void between them.
4. Each dislocated contact is drawn as a short stroke along its tangent
   through the contact point (the slip plane), and each link as a line
   between two contact points: chains of links are the dislocation lines.
   Widths ∝ |b| (of the contact, or the mean of the link's two); blue for
   counter-clockwise (left-lateral) slip, red for clockwise (right-lateral).
"""

from __future__ import annotations

import numpy as np

from oval_core.api import BLUE, RED, PlotType, hex_colour, rms, sign_colour

#: the largest angle between a link and the tangents of its two contacts
MAX_ANGLE_DEGREES = 45.0
#: length of the stroke marking a dislocated contact, in D50
STROKE_D50 = 0.6
#: width of a stroke or line at the threshold, and the widest, in D50 (× vivid)
WIDTH_AT_THRESHOLD_D50 = 0.06
WIDTH_CAP_D50 = 0.3


def dislocation_links(cells, b: np.ndarray, threshold: float):
    """Links between dislocated graph edges: (edge1, edge2, start, vector) arrays.

    ``b`` (E,) the dislocation of each graph edge; start (k, 2) the contact
    point of edge1 and vector (k, 2) to that of edge2, in the cell's frame.
    """
    state = cells.state
    g = state.graph
    c = state.contacts
    rows = np.asarray(g.rows)
    tangent = c.tangent[rows]
    cos_max = np.cos(np.radians(MAX_ANGLE_DEGREES))
    hot = np.abs(b) >= threshold
    e1, e2, starts, vectors = [], [], [], []
    for f, walk in enumerate(cells.walks):
        edges = walk // 2
        mask = hot[edges]
        if np.count_nonzero(mask) < 2:
            continue
        forward = walk % 2 == 0
        arms = np.where(forward[:, None], c.arm_i[rows[edges]], c.arm_j[rows[edges]])
        points = cells.corners[f] + arms
        chosen = np.flatnonzero(mask)
        for x in range(chosen.size):
            for y in range(x + 1, chosen.size):
                p, q = chosen[x], chosen[y]
                ep, eq = int(edges[p]), int(edges[q])
                if ep == eq or b[ep] * b[eq] <= 0:
                    continue
                seg = points[q] - points[p]
                length = float(np.hypot(*seg))
                if length == 0:
                    continue
                if (abs(seg @ tangent[ep]) >= cos_max * length
                        and abs(seg @ tangent[eq]) >= cos_max * length):  # fmt: skip
                    e1.append(ep)
                    e2.append(eq)
                    starts.append(points[p])
                    vectors.append(seg)
    return (np.array(e1, dtype=np.int64), np.array(e2, dtype=np.int64),
            np.array(starts).reshape(-1, 2), np.array(vectors).reshape(-1, 2))  # fmt: skip


class DislocationLines(PlotType):
    name = "contact_disloc"
    ktype = 21
    title = "Contact dislocation lines (after Murakami et al. 1997)"
    n_gfiles = 2
    options = frozenset({"idef", "ielast", "threshold"})

    def dislocations(self, ctx) -> np.ndarray:
        state = ctx.ref
        c = state.contacts
        rows = np.asarray(state.graph.rows)
        motion = ctx.motion()
        slide = motion.contact_sliding(c)[rows]
        return np.sum(slide * c.tangent[rows], axis=1) / (state.d50 * motion.Dnorm)

    def lines(self, ctx):
        """(b, threshold, dislocated (E,) bool, links (e1, e2, starts, vectors))."""
        b = self.dislocations(ctx)
        threshold = ctx.opts.threshold if ctx.opts.threshold is not None else rms(b)
        links = dislocation_links(ctx.cells(), b, threshold)
        return b, threshold, np.abs(b) >= threshold, links

    def draw(self, ctx) -> None:
        state = ctx.ref
        canvas = ctx.canvas
        c = state.contacts
        rows = np.asarray(state.graph.rows)
        b, threshold, hot, (e1, e2, starts, vectors) = self.lines(ctx)
        ctx.background()
        graph = canvas.layer("graph")
        canvas.lines(graph, state.pos[c.i[rows]], c.branch[rows], 0.3, "#dcdcdc")
        # a stroke along the tangent through the contact point of each dislocated contact
        hot_rows = rows[hot]
        half = 0.5 * STROKE_D50 * state.d50 * c.tangent[hot_rows]
        point = state.pos[c.i[hot_rows]] + c.arm_i[hot_rows]
        # widths ∝ |b| / threshold: the threshold is drawn 0.08 D50 wide (× vivid)
        unit = ctx.opts.layout.vivid * WIDTH_AT_THRESHOLD_D50 * canvas.d50_pt
        cap = ctx.opts.layout.vivid * WIDTH_CAP_D50 * canvas.d50_pt
        reference = threshold if threshold > 0 else 1.0
        widths = np.minimum(cap, unit * np.abs(b[hot]) / reference)
        strokes = canvas.layer("dislocated")
        canvas.lines(strokes, point - half, 2.0 * half, widths,
                     [hex_colour(sign_colour(v)) for v in b[hot]], b[hot])  # fmt: skip
        values = 0.5 * (b[e1] + b[e2]) if e1.size else np.zeros(0)
        link_widths = np.minimum(cap, unit * np.abs(values) / reference)
        lines = canvas.layer("dislocation-lines")
        lines["data-value-ref"] = f"{reference:.6g}"
        lines["data-width-ref"] = f"{unit:.6g}"
        canvas.lines(lines, starts, vectors, link_widths,
                     [hex_colour(sign_colour(v)) for v in values], values)  # fmt: skip
        samples = [threshold * k for k in (1, 2, 4)]
        canvas.line_scale(samples, [min(cap, unit * v / reference) for v in samples],
                          f"slip b / (D\u2085\u2080 |D|) of the contacts with |b| \u2265 "
                          f"{threshold:.3g}, and the lines joining them",
                          colours=(hex_colour(BLUE), hex_colour(RED)))  # fmt: skip


plugin = DislocationLines()
