"""The picture of docs/shapes.md: two ovoids in contact, cut through both axes.

An oblate and a prolate ovoid with their axes and the branch vector in the
x1–x3 plane, placed by the kernel itself to overlap by a small amount: the
cut shows each meridian's four arcs (caps and torus, in two colours), the
circles they are arcs of, the core points (cap centres on the axis, the
torus's tube centres off it), and the contact point with its normal.

    python -m oval_plugins.shape_ovoid.figure docs/img/ovoid_contact.svg
"""

from __future__ import annotations

import math
import sys

import numpy as np

CAP = "#1f77b4"
TORUS = "#d62728"
FAINT = "#bbbbbb"


def _pose():
    from oval_core.api import Assembly
    from oval_plugins.shape_ovoid import plugin
    from oval_plugins.shape_ovoid.kernels import contact_with_sweeps

    body = Assembly(kshape=5, dim=3, xcell=np.eye(3) * 10.0,
                    shape_params=np.array([[1.0, 0.65], [0.8, 1.6]]), positions=np.zeros((2, 3)),
                    orientations=np.array([[20.0, 0.0], [35.0, 180.0]]), beta=45.0,
                    source="<figure>")  # fmt: skip
    data = plugin.build(body)
    u = np.array([math.cos(math.radians(10.0)), 0.0, math.sin(math.radians(10.0))])
    # slide j in from afar until the kernel reports an overlap of 0.02
    lo, hi = 0.5, 3.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        result, *_ = contact_with_sweeps(data.params, data.orient, 0, 1, *(mid * u))
        if result[0] and result[1] > 0.02:
            lo = mid
        else:
            hi = mid
    result, sweeps, kind, _ = contact_with_sweeps(data.params, data.orient, 0, 1, *(lo * u))
    return data, lo * u, result, sweeps, kind


def _arcs(params, axis_angle, centre):
    """The meridian's arcs in the x1–x3 plane: (kind, circle centre, radius,
    start angle, end angle), angles of the outward normal from x1."""
    from oval_plugins.shape_ovoid import kernels as k

    beta = math.acos(params[k.P_COS_BETA])
    a = np.array([math.sin(axis_angle), math.cos(axis_angle)])  # (x1, x3) of the axis
    t = np.array([a[1], -a[0]])  # the transverse direction in the cut
    up = math.atan2(a[1], a[0])
    out = []
    for sign in (1.0, -1.0):
        c = centre + sign * params[k.P_Y_CAP] * a
        mid = up if sign > 0 else up + math.pi
        out.append(("cap", c, params[k.P_R_CAP], mid - beta, mid + beta))
        c = centre + sign * params[k.P_X_TORUS] * t
        side = math.atan2(sign * t[1], sign * t[0])
        out.append(("torus", c, params[k.P_R_TORUS], side - (0.5 * math.pi - beta),
                    side + (0.5 * math.pi - beta)))  # fmt: skip
    return out


def contact_section_svg(path: str) -> dict:
    """Write the figure to ``path``; return what it shows (overlap, kind, sweeps)."""
    import svgwrite

    data, b, result, sweeps, kind = _pose()
    scale, origin = 125.0, np.array([190.0, 250.0])

    def at(p):  # x1 right, x3 up
        return (float(origin[0] + scale * p[0]), float(origin[1] - scale * p[1]))

    drawing = svgwrite.Drawing(path, size=("600px", "470px"))
    drawing.add(drawing.rect((0, 0), ("100%", "100%"), fill="white"))
    bodies = ((data.params[0], math.radians(20.0), np.zeros(2)),
              (data.params[1], -math.radians(35.0), np.array([b[0], b[2]])))  # fmt: skip
    for params, angle, centre in bodies:
        for piece, c, r, start, end in _arcs(params, angle, centre):
            colour = CAP if piece == "cap" else TORUS
            drawing.add(drawing.circle(at(c), r * scale, fill="none", stroke=FAINT,
                                       stroke_width=0.6, stroke_dasharray="3,3"))  # fmt: skip
            points = [at(c + r * np.array([math.cos(s), math.sin(s)]))
                      for s in np.linspace(start, end, 60)]  # fmt: skip
            drawing.add(drawing.polyline(points, fill="none", stroke=colour, stroke_width=2.2))
            drawing.add(drawing.circle(at(c), 3, fill=colour))
        a = np.array([math.sin(angle), math.cos(angle)])
        drawing.add(drawing.line(at(centre - 1.7 * a), at(centre + 1.7 * a), stroke="#555555",
                                 stroke_width=0.8, stroke_dasharray="8,4"))  # fmt: skip
        drawing.add(drawing.circle(at(centre), 2.5, fill="black"))
    point = np.array([result[5], result[7]])
    normal = np.array([result[2], result[4]])
    drawing.add(drawing.line(at(point - 0.6 * normal), at(point + 0.6 * normal), stroke="black",
                             stroke_width=1.2))  # fmt: skip
    drawing.add(drawing.circle(at(point), 4, fill="none", stroke="black", stroke_width=1.5))
    text = dict(font_size="13px", font_family="sans-serif")
    drawing.add(drawing.text("i: oblate, ratio 0.65", at((-1.4, -0.95)), **text))
    drawing.add(drawing.text("j: prolate, ratio 1.6", at((b[0] + 0.35, 1.2)), **text))
    drawing.add(drawing.text("caps", (20, 430), fill=CAP, **text))
    drawing.add(drawing.text("torus", (60, 430), fill=TORUS, **text))
    legend = "dots: core points; ring: contact point, with its normal; dashed: axes"
    drawing.add(drawing.text(legend, (110, 430), **text))
    kinds = {1: "cap–cap", 2: "cap–torus", 3: "torus–torus"}
    drawing.add(drawing.text(f"β = 45°, overlap {result[1]:.3f}, {kinds[kind]} contact",
                             (20, 455), **text))  # fmt: skip
    drawing.save()
    return {"overlap": result[1], "kind": kinds[kind], "sweeps": sweeps}


if __name__ == "__main__":
    print(contact_section_svg(sys.argv[1] if len(sys.argv) > 1 else "ovoid_contact.svg"))
