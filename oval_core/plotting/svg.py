"""The SVG page of a plot: layout (§16, §19), the periodic scene, particle
outlines of every 2D shape, and the primitives the plot types draw with.

Page units are points (1/72 inch): the root ``<svg>`` has ``width`` and
``height`` in pt and a ``viewBox`` of the same numbers. A model point x
(G-file coordinates) is drawn at

    X = x0 + s (x1 − e1),   Y = y0 + s (e2 − x2)

with ``s = Canvas.scale`` (pt per model length), ``(x0, y0)`` the top-left
corner of the plot box and ``e1``/``e2`` the left and top edges of the
drawn region in model coordinates. The scale is recorded on the plot group
(``data-scale``, ``data-d50-pt``) so a reader can check any coordinate.

Periodic scenes: each item is drawn once, anchored in the periodic cell
(its anchor wrapped into [0, 1)² of the cell), inside a *layer* group
(``<g id="layer-NAME">``); the periodic images and the ``ncopy`` tiles are
``<use>`` copies of the layer, and the whole scene is clipped to the tiled
cell. The layers thus hold exactly one element per plotted item. A
direction closed by rigid walls has neither images nor tiles.
"""

from __future__ import annotations

import functools
import math
import os
import time
from dataclasses import dataclass

import numpy as np

#: LaTeX font sizes (pt) by base size ifont and relative size jfont (§16.11–12)
LATEX_SIZES = {
    10: (5.0, 7.0, 8.0, 9.0, 10.0, 12.0, 14.4, 17.28, 20.74, 24.88),
    11: (6.0, 8.0, 9.0, 10.0, 10.95, 12.0, 14.4, 17.28, 20.74, 24.88),
    12: (6.0, 8.0, 10.0, 10.95, 12.0, 14.4, 17.28, 20.74, 24.88, 24.88),
}
#: ipaper (§16.4): page sizes in pt (US letter, A4); margins in pt
PAPER = {1: (612.0, 792.0), 2: (595.28, 841.89)}
PAPER_MARGIN = 54.0  # 0.75 inch
SPECIAL_MARGIN = 7.2  # 0.1 inch
FONT = "DejaVu Sans, Helvetica, Arial, sans-serif"

BLUE = (0, 60, 255)  # positive (Fig. 14; counter-clockwise)
RED = (230, 0, 0)  # negative (clockwise)
BLACK = (0, 0, 0)
OUTLINE_GREY = "#b0b0b0"

#: default scaling (§16.17; each multiplied by vivid): a line of the reference
#: value (the rms of the plotted values) is this many D50 wide; arrows of the
#: reference value are this many D50 long; colours saturate at this many
#: reference values (so a larger vivid gives paler colours)
LINE_WIDTH_D50 = 0.12
LINE_WIDTH_CAP_D50 = 0.8
ARROW_LENGTH_D50 = 0.6
COLOUR_SATURATION = 2.0


def hex_colour(rgb) -> str:
    r, g, b = (int(round(min(255, max(0, c)))) for c in rgb)
    return f"#{r:02x}{g:02x}{b:02x}"


def tint(rgb, t: float) -> str:
    """``rgb`` mixed with white: t = 0 white, t = 1 the full colour."""
    t = min(1.0, max(0.0, float(t)))
    return hex_colour([255.0 + (c - 255.0) * t for c in rgb])


def sign_colour(value: float) -> tuple:
    return BLUE if value >= 0 else RED


def rms(values) -> float:
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    if values.size == 0:
        return 0.0
    return float(np.sqrt(np.mean(values**2)))


def nice_number(x: float) -> float:
    """1, 2, 2.5 or 5 times a power of ten, the nearest at or below x."""
    if not x > 0 or not math.isfinite(x):
        return 1.0
    power = 10.0 ** math.floor(math.log10(x))
    for step in (5.0, 2.5, 2.0, 1.0):
        if step * power <= x * 1.0000001:
            return step * power
    return power


def nice_ceiling(x: float) -> float:
    """1, 2, 2.5 or 5 times a power of ten, the nearest at or above x."""
    if not x > 0 or not math.isfinite(x):
        return 1.0
    power = 10.0 ** math.floor(math.log10(x))
    for step in (1.0, 2.0, 2.5, 5.0, 10.0):
        if step * power >= x * 0.9999999:
            return step * power
    return 10.0 * power


def fmt(value: float) -> str:
    """A short label for a scale value: 0.5, 1., 2.50, 1.2e-05."""
    if value == 0:
        return "0"
    if 1e-3 <= abs(value) < 1e4:
        text = f"{value:.3g}"
        return text if "." in text or "e" in text else text + "."
    return f"{value:.2g}"


def r2(value: float) -> float:
    return round(float(value), 2)


@dataclass
class Layout:
    """The page options of the ConfigFile (§16) that the canvas uses."""

    ipaper: int = 0
    mheight: float = 9.0  # inches (ipaper = 0)
    mwidth: float = 6.5
    iheadr: int = 1
    iscal1: int = 1
    iscal2: int = 1
    icircl: int = 0
    iarrow: int = 1
    ifont: int = 10
    jfont: int = 0
    ncopy: tuple = (1, 1)
    isub: int = 0
    window: tuple = (0.0, 1.0, 0.0, 1.0)  # x1min, x1max, x2min, x2max
    vivid: float = 1.0
    sclwid: float = 0.0  # inches; 0: half the plot width

    @property
    def base_font(self) -> float:
        return LATEX_SIZES[self.ifont][4]

    @property
    def label_font(self) -> float:
        return LATEX_SIZES[self.ifont][self.jfont]


class Canvas:
    """One SVG page with its periodic scene, for the reference state ``state``."""

    def __init__(self, state, layout: Layout, *, scale_rows: float = 4.2,
                 headers: tuple = ("", "", "", "")) -> None:  # fmt: skip
        import svgwrite

        self.state = state
        self.layout = layout
        self.H = np.asarray(state.H, dtype=float)
        self.Hinv = np.linalg.inv(self.H)
        self.d50 = float(state.d50)
        self.periodic = not layout.isub
        n1, n2 = (int(v) for v in layout.ncopy)
        # rigid walls (state.walls): no images and no tiles across them
        walls = getattr(state, "walls", None)
        self.walled = {int(name[1]) - 1 for name in walls.names} if walls is not None else set()
        # directions bounded by boundary particles (external-particle platens):
        # no images, no wrapping, and the region takes in the platens' outer halves
        self.closed = set(getattr(state, "closed", ()))
        self.walled |= self.closed
        n1, n2 = (1 if 0 in self.walled else n1), (1 if 1 in self.walled else n2)
        self.ncopy = (n1, n2) if self.periodic else (1, 1)
        # the drawn region, in fractional coordinates of the cell
        if self.periodic:
            frac = np.array([[0, 0], [n1, 0], [n1, n2], [0, n2]], dtype=float)
            for d in self.closed:
                if state.n:
                    reach = np.asarray(state.bound_radius) * np.linalg.norm(self.Hinv[d])
                    f = np.asarray(state.pos, dtype=float) @ self.Hinv[d]
                    low, high = min(0.0, float(np.min(f - reach))), float(np.max(f + reach))
                    frac[:, d] = np.where(frac[:, d] > 0.0, max(frac[:, d].max(), high), low)
            margin = 0.0
        else:
            x1a, x1b, x2a, x2b = layout.window
            frac = np.array([[x1a, x2a], [x1b, x2a], [x1b, x2b], [x1a, x2b]], dtype=float)
            margin = float(np.max(state.bound_radius)) if state.n else 0.0
        self.region_frac = frac
        self.region = frac @ self.H.T
        lo = self.region.min(axis=0) - margin
        hi = self.region.max(axis=0) + margin
        self.extent = (lo, hi)

        # ---- page layout (pt)
        font = layout.base_font
        self.font = font
        self.small = LATEX_SIZES[layout.ifont][2]
        page_w0 = PAPER[layout.ipaper][0] if layout.ipaper in PAPER else 72.0 * layout.mwidth
        margin0 = PAPER_MARGIN if layout.ipaper in PAPER else SPECIAL_MARGIN
        left, right, foot_left, foot_right = headers
        self.header_lines = wrap(left, right, page_w0 - 2 * margin0, font)
        self.footer_lines = wrap(foot_left, foot_right, page_w0 - 2 * margin0, self.small)
        self.header_right, self.footer_right = right, foot_right
        header = (0.7 + 1.25 * len(self.header_lines)) * font if layout.iheadr else 0.0
        footer = (0.7 + 1.25 * len(self.footer_lines)) * self.small if layout.iheadr else 0.0
        lscale = 2.6 * font if layout.iscal1 else 0.0
        iscale = scale_rows * font if layout.iscal2 else 0.0
        if layout.ipaper in PAPER:
            page_w, page_h = PAPER[layout.ipaper]
            margin_pt = PAPER_MARGIN
            avail_w = page_w - 2 * margin_pt
            avail_h = page_h - 2 * margin_pt - header - footer - lscale - iscale
        else:
            page_w = 72.0 * float(layout.mwidth)
            margin_pt = SPECIAL_MARGIN
            avail_w = page_w - 2 * margin_pt
            decorations = header + footer + lscale + iscale
            avail_h = 72.0 * float(layout.mheight) - 2 * margin_pt - decorations
        width, height = hi - lo
        self.scale = max(1e-9, min(avail_w / width, max(avail_h, 1.0) / height))
        plot_w, plot_h = self.scale * width, self.scale * height
        if layout.ipaper not in PAPER:
            page_h = 2 * margin_pt + header + footer + lscale + iscale + plot_h
        self.page = (page_w, page_h)
        self.margin = margin_pt
        self.plot_x0 = margin_pt + 0.5 * (avail_w - plot_w)
        self.header_y = margin_pt
        self.lscale_y = margin_pt + header
        self.plot_y0 = margin_pt + header + lscale
        self.plot_box = (self.plot_x0, self.plot_y0, plot_w, plot_h)
        self.iscale_y = self.plot_y0 + plot_h
        self.footer_y = self.iscale_y + iscale
        if layout.ipaper in PAPER:
            self.footer_y = page_h - margin_pt - footer
        self.d50_pt = self.scale * self.d50

        self.dwg = svgwrite.Drawing(size=(f"{r2(page_w)}pt", f"{r2(page_h)}pt"), debug=False)
        self.dwg.viewbox(0, 0, r2(page_w), r2(page_h))
        self.dwg.add(self.dwg.rect(insert=(0, 0), size=(r2(page_w), r2(page_h)), fill="white",
                                   id="background"))  # fmt: skip
        self.plot = self.dwg.g(id="plot")
        self.plot["data-scale"] = f"{self.scale:.9g}"
        self.plot["data-d50-pt"] = f"{self.d50_pt:.9g}"
        self.plot["data-origin"] = f"{self.plot_x0:.9g} {self.plot_y0:.9g}"
        self.plot["data-extent"] = f"{lo[0]:.9g} {hi[1]:.9g}"
        self.plot["data-periodic"] = "1" if self.periodic else "0"
        if self.periodic:
            clip = self.dwg.clipPath(id="cell-clip")
            clip.add(self.dwg.polygon([tuple(p) for p in self.to_page(self.region).round(2)]))
            self.dwg.defs.add(clip)
            self.plot["clip-path"] = "url(#cell-clip)"
        self.dwg.add(self.plot)
        self.layers: list = []
        self.legend = self.dwg.g(id="decorations", font_family=FONT)
        self.dwg.add(self.legend)

    # ------------------------------------------------------------ coordinates
    def to_page(self, xy) -> np.ndarray:
        xy = np.asarray(xy, dtype=float)
        lo, hi = self.extent
        out = np.empty_like(xy)
        out[..., 0] = self.plot_x0 + self.scale * (xy[..., 0] - lo[0])
        out[..., 1] = self.plot_y0 + self.scale * (hi[1] - xy[..., 1])
        return out

    def wrap(self, points) -> np.ndarray:
        """(k, 2) offsets that bring each point into the periodic cell [0, 1)²."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        frac = points @ self.Hinv.T
        shift = -np.floor(frac)
        for d in getattr(self, "closed", ()):
            shift[:, d] = 0.0
        return shift @ self.H.T

    def frac(self, points) -> np.ndarray:
        return np.asarray(points, dtype=float).reshape(-1, 2) @ self.Hinv.T

    def placement(self, anchors, extents=None) -> tuple[np.ndarray, np.ndarray]:
        """Where items go: (offsets (k, 2), kept (k,) bool).

        Periodic scenes keep every item and move it by the offset that wraps its
        anchor into the cell. A subset (isub = 1) keeps the items whose anchor
        (and every extent point, model coordinates, (k, p, 2)) lies in the
        window, after the same wrapping (§16.16, §16.19)."""
        anchors = np.asarray(anchors, dtype=float).reshape(-1, 2)
        offset = self.wrap(anchors)
        if self.periodic:
            return offset, np.ones(anchors.shape[0], dtype=bool)
        x1a, x1b, x2a, x2b = self.layout.window
        eps = 1e-12

        def inside(points):
            f = self.frac(points)
            return ((f[:, 0] >= x1a - eps) & (f[:, 0] <= x1b + eps)
                    & (f[:, 1] >= x2a - eps) & (f[:, 1] <= x2b + eps))  # fmt: skip

        keep = inside(anchors + offset)
        if extents is not None:
            extents = np.asarray(extents, dtype=float)
            for p in range(extents.shape[1]):
                keep &= inside(extents[:, p] + offset)
        return offset, keep

    # ------------------------------------------------------------ layers
    def layer(self, name: str, **attrs):
        """A group of the scene; its periodic images are added by :meth:`finish`."""
        group = self.dwg.g(id=f"layer-{name}", **{k.replace("_", "-"): v for k, v in attrs.items()})
        group["class"] = name
        self.plot.add(group)
        self.layers.append(group)
        return group

    def _images(self) -> None:
        if not self.periodic:
            return
        n1, n2 = self.ncopy
        # move layers into a wrapper so each image copy draws after its original,
        # keeping the layer order: layer 1 (all copies), layer 2 (all copies) …
        elements = list(self.plot.elements)
        self.plot.elements = []
        for element in elements:
            self.plot.add(element)
            if element in self.layers:
                for a in (0,) if 0 in self.walled else range(-1, n1 + 1):
                    for b in (0,) if 1 in self.walled else range(-1, n2 + 1):
                        if a == 0 and b == 0:
                            continue
                        dx, dy = self.scale * (self.H @ np.array([a, b], dtype=float))
                        use = self.dwg.use(element, transform=f"translate({r2(dx)},{r2(-dy)})")
                        use["class"] = "image"
                        self.plot.add(use)

    # ------------------------------------------------------------ primitives
    def particles(self, group, state, index, *, pos=None, theta=None, fill=None,
                  stroke=OUTLINE_GREY, width: float = 0.5, values=None,
                  anchors=None) -> np.ndarray:  # fmt: skip
        """Outlines of particles ``index`` (true shapes: circles, four-arc ovals,
        ellipses); ``fill`` one colour or one per particle; ``anchors`` (model, one per
        particle; default the centres) decide the wrapping and the subset. Returns
        the kept mask."""
        index = np.asarray(index, dtype=np.int64)
        pos = state.pos if pos is None else pos
        theta = state.theta if theta is None else theta
        centres = pos[index]
        offset, keep = self.placement(centres if anchors is None else anchors)
        if stroke is not None:
            group["stroke"] = stroke
            group["stroke-width"] = r2(width) if width >= 0.01 else width
        if fill is None or isinstance(fill, str):
            group["fill"] = fill or "none"
            fills = None
        else:
            fills = list(fill)
        dwg = self.dwg
        for k in np.flatnonzero(keep):
            p = int(index[k])
            c = self.to_page(centres[k] + offset[k])
            element = outline(dwg, state, p, c, float(theta[p]), self.scale)
            if fills is not None:
                element["fill"] = fills[k]
            if values is not None:
                element["data-v"] = f"{values[k]:.4g}"
            group.add(element)
        return keep

    def lines(self, group, starts, vectors, widths, colours=None, values=None,
              anchors=None, ends=None) -> np.ndarray:  # fmt: skip
        """Segments from ``starts`` along ``vectors`` (model), stroke widths in pt,
        ``colours`` one or one per segment; ``anchors`` and ``ends`` (default the
        segment's ends) decide the wrapping and the subset. Returns the kept mask."""
        starts = np.asarray(starts, dtype=float).reshape(-1, 2)
        vectors = np.asarray(vectors, dtype=float).reshape(-1, 2)
        anchors = starts if anchors is None else np.asarray(anchors, dtype=float).reshape(-1, 2)
        ends = starts + vectors if ends is None else np.asarray(ends, dtype=float).reshape(-1, 2)
        offset, keep = self.placement(anchors, ends[:, None, :])
        a = self.to_page(starts + offset)
        b = self.to_page(starts + vectors + offset)
        group["stroke-linecap"] = "round"
        single = colours is None or isinstance(colours, str)
        if single:
            group["stroke"] = colours or "black"
        uniform = np.ndim(widths) == 0
        if uniform:
            group["stroke-width"] = f"{float(widths):.3g}"
        widths = np.broadcast_to(np.asarray(widths, dtype=float), (starts.shape[0],))
        for k in np.flatnonzero(keep):
            # a path "M x1,y1 L x2,y2" is the shortest form of a segment
            line = self.dwg.path(d=f"M{r2(a[k, 0])},{r2(a[k, 1])}L{r2(b[k, 0])},{r2(b[k, 1])}")
            if not uniform:
                line["stroke-width"] = f"{widths[k]:.3g}"
            if not single:
                line["stroke"] = colours[k]
            if values is not None:
                line["data-v"] = f"{values[k]:.4g}"
            group.add(line)
        return keep

    def polygons(self, group, polys, fills, values=None, anchors=None) -> np.ndarray:
        """Filled polygons (model corners, each (k, 2)); returns the kept mask."""
        if anchors is None:
            anchors = np.array([p[0] for p in polys]).reshape(-1, 2)
        keep_all = np.zeros(len(polys), dtype=bool)
        offsets = self.wrap(anchors)
        for k, poly in enumerate(polys):
            offset, keep = self.placement(np.asarray(anchors[k])[None, :], poly[None, :, :])
            if not keep[0]:
                continue
            keep_all[k] = True
            page = self.to_page(poly + offsets[k])
            element = self.dwg.polygon([(r2(x), r2(y)) for x, y in page])
            element["fill"] = fills[k] if not isinstance(fills, str) else fills
            if values is not None:
                element["data-v"] = f"{values[k]:.4g}"
            group.add(element)
        return keep_all

    def arrows(self, group, starts, vectors, *, width: float, colour: str = "black",
               circles_group=None, heads: bool = True, values=None) -> np.ndarray:  # fmt: skip
        """Arrows (one ``<path>`` each: shaft and, with ``heads``, an open head);
        small circles at the origins into ``circles_group`` (icircl)."""
        starts = np.asarray(starts, dtype=float).reshape(-1, 2)
        vectors = np.asarray(vectors, dtype=float).reshape(-1, 2)
        offset, keep = self.placement(starts)
        a = self.to_page(starts + offset)
        b = self.to_page(starts + vectors + offset)
        group["stroke"] = colour
        group["stroke-width"] = f"{width:.3g}"
        group["fill"] = "none"
        group["stroke-linecap"] = "round"
        group["stroke-linejoin"] = "round"
        head = 0.18 * self.d50_pt * self.layout.vivid**0.5
        if circles_group is not None:
            circles_group["stroke"] = colour
            circles_group["stroke-width"] = f"{0.6 * width:.3g}"
            circles_group["fill"] = "none"
        for k in np.flatnonzero(keep):
            d = f"M{r2(a[k, 0])},{r2(a[k, 1])}L{r2(b[k, 0])},{r2(b[k, 1])}"
            length = float(np.hypot(*(b[k] - a[k])))
            if heads and length > 0:
                u = (b[k] - a[k]) / length
                h = min(head, 0.5 * length)
                left = b[k] - h * u + 0.5 * h * np.array([-u[1], u[0]])
                right = b[k] - h * u - 0.5 * h * np.array([-u[1], u[0]])
                d += (f"M{r2(left[0])},{r2(left[1])}L{r2(b[k, 0])},{r2(b[k, 1])}"
                      f"L{r2(right[0])},{r2(right[1])}")  # fmt: skip
            path = self.dwg.path(d=d)
            if values is not None:
                path["data-v"] = f"{values[k]:.4g}"
            group.add(path)
            if circles_group is not None:
                circles_group.add(self.dwg.circle(center=(r2(a[k, 0]), r2(a[k, 1])),
                                                  r=r2(0.08 * self.d50_pt)))  # fmt: skip
        return keep

    def labels(self, group, points, texts, size: float | None = None) -> np.ndarray:
        """Numeric labels centred on model points (ilabel, §21.1)."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        offset, keep = self.placement(points)
        page = self.to_page(points + offset)
        size = self.layout.label_font if size is None else size
        group["font-size"] = r2(size)
        group["font-family"] = FONT
        group["text-anchor"] = "middle"
        group["fill"] = "black"
        for k in np.flatnonzero(keep):
            insert = (r2(page[k, 0]), r2(page[k, 1] + 0.35 * size))
            group.add(self.dwg.text(str(texts[k]), insert=insert))
        return keep

    def cell_outline(self) -> None:
        """The boundary of the drawn region (the tiled cell or the subset window)."""
        page = self.to_page(self.region).round(2)
        self.legend.add(self.dwg.polygon([tuple(p) for p in page], fill="none", stroke="black",
                                         stroke_width=0.5, id="cell-outline"))  # fmt: skip

    # ------------------------------------------------------------ decorations
    def text(self, x, y, text, *, size=None, anchor="start", **attrs):
        attrs = {k: v for k, v in attrs.items() if v is not None}
        element = self.dwg.text(text, insert=(r2(x), r2(y)), font_size=r2(size or self.font),
                                text_anchor=anchor, **attrs)  # fmt: skip
        self.legend.add(element)
        return element

    def headers(self) -> None:
        """§19.1: description and strain at the top, G-files, date and versions below
        (the texts given to the constructor, wrapped to the page)."""
        if not self.layout.iheadr:
            return
        page_w = self.page[0]
        y = self.header_y + 1.1 * self.font
        for k, line in enumerate(self.header_lines):
            self.text(self.margin, y + 1.25 * k * self.font, line,
                      id="header-left" if k == 0 else None)  # fmt: skip
        self.text(page_w - self.margin, y, self.header_right, anchor="end", id="header-right")
        y = self.footer_y + 1.2 * self.small + 0.3 * self.font
        for k, line in enumerate(self.footer_lines):
            self.text(self.margin, y + 1.25 * k * self.small, line, size=self.small,
                      id="footer-left" if k == 0 else None)  # fmt: skip
        self.text(page_w - self.margin, y, self.footer_right, size=self.small, anchor="end",
                  id="footer-right")  # fmt: skip

    def length_scale(self) -> None:
        """§19.2: a bar of whole D50 above the plot, about a quarter of its width."""
        if not self.layout.iscal1:
            return
        plot_w = self.plot_box[2]
        n_d50 = max(1, int(nice_number(0.25 * plot_w / self.d50_pt)))
        step = 1 if n_d50 <= 10 else max(1, n_d50 // 5)
        x0 = self.plot_x0
        y = self.lscale_y + 1.5 * self.font
        height = 0.35 * self.font
        group = self.dwg.g(id="length-scale", stroke="black", stroke_width=0.5)
        for k in range(0, n_d50, step):
            fill = "black" if (k // step) % 2 == 0 else "white"
            group.add(self.dwg.rect(insert=(r2(x0 + k * self.d50_pt), r2(y - height)),
                                    size=(r2(min(step, n_d50 - k) * self.d50_pt), r2(height)),
                                    fill=fill))  # fmt: skip
        group["data-d50"] = str(n_d50)
        self.legend.add(group)
        self.text(x0, y - height - 0.3 * self.font, "0", size=0.8 * self.font, anchor="middle")
        self.text(x0 + n_d50 * self.d50_pt, y - height - 0.3 * self.font, f"{n_d50} D\u2085\u2080",
                  size=0.8 * self.font, anchor="middle")  # fmt: skip

    def _scale_origin(self) -> tuple[float, float, float]:
        x0 = self.plot_x0 + 1.5 * self.font  # room for the first label
        width = 72.0 * self.layout.sclwid if self.layout.sclwid > 0 else 0.5 * self.plot_box[2]
        width = max(4.0 * self.font, min(width, self.page[0] - self.margin - 1.5 * self.font - x0))
        return x0, self.iscale_y + 0.6 * self.font, width

    def colour_scale(self, vmax: float, caption: str, *, sign: str = "both",
                     steps: int = 41) -> None:  # fmt: skip
        """§19.3: a bar of colours from −vmax (red) through white to +vmax (blue)."""
        if not self.layout.iscal2:
            return
        x0, y0, width = self._scale_origin()
        height = 0.8 * self.font
        group = self.dwg.g(id="intensity-scale")
        group["data-vmax"] = f"{vmax:.6g}"
        lo = 0.0 if sign == "positive" else -1.0
        hi = 0.0 if sign == "negative" else 1.0
        cell_w = width / steps
        for k in range(steps):
            t = lo + (hi - lo) * (k + 0.5) / steps
            colour = tint(BLUE if t >= 0 else RED, abs(t))
            group.add(self.dwg.rect(insert=(r2(x0 + k * cell_w), r2(y0)),
                                    size=(r2(cell_w + 0.3), r2(height)), fill=colour))  # fmt: skip
        group.add(self.dwg.rect(insert=(r2(x0), r2(y0)), size=(r2(width), r2(height)),
                                fill="none", stroke="black", stroke_width=0.4))  # fmt: skip
        self.legend.add(group)
        ticks = np.linspace(lo, hi, 5 if sign == "both" else 3)
        for t in ticks:
            x = x0 + width * (t - lo) / (hi - lo)
            self.text(x, y0 + height + 0.9 * self.font, fmt(t * vmax), size=0.8 * self.font,
                      anchor="middle")  # fmt: skip
        self.text(x0, y0 + height + 2.1 * self.font, caption, size=0.9 * self.font,
                  id="scale-caption")  # fmt: skip

    def line_scale(self, samples, widths, caption: str, colours=("black",)) -> None:
        """§19.3: sample lines of the given values and widths (pt); with two colours
        (blue, red) the red samples show the negative values."""
        if not self.layout.iscal2:
            return
        x0, y0, _ = self._scale_origin()
        group = self.dwg.g(id="intensity-scale", stroke_linecap="round")
        length = 1.2 * self.d50_pt + 1.6 * self.font
        x = x0
        y = y0 + 0.5 * self.font
        for colour in colours:
            negative = colour == hex_colour(RED)
            for value, w in zip(samples, widths, strict=True):
                group.add(self.dwg.line(start=(r2(x), r2(y)), end=(r2(x + length), r2(y)),
                                        stroke=colour, stroke_width=f"{w:.3g}"))  # fmt: skip
                self.text(x + 0.5 * length, y + 1.4 * self.font, fmt(-value if negative else value),
                          size=0.8 * self.font, anchor="middle")  # fmt: skip
                x += length + 0.6 * self.font
            x += 0.8 * self.font
        self.legend.add(group)
        self.text(x0, y + 2.7 * self.font, caption, size=0.9 * self.font, id="scale-caption")

    def arrow_scale(self, samples, lengths, caption: str, width: float) -> None:
        """§19.3: sample arrows ∘→ of the given values and lengths (pt)."""
        if not self.layout.iscal2:
            return
        x0, y0, _ = self._scale_origin()
        group = self.dwg.g(id="intensity-scale", stroke="black", fill="none",
                           stroke_width=f"{width:.3g}")  # fmt: skip
        x = x0
        y = y0 + 0.5 * self.font
        head = 0.18 * self.d50_pt * self.layout.vivid**0.5
        for value, length in zip(samples, lengths, strict=True):
            slot = max(length, 3.2 * self.font)
            x += 0.5 * (slot - length)
            if self.layout.icircl:
                group.add(self.dwg.circle(center=(r2(x), r2(y)), r=r2(0.08 * self.d50_pt)))
            d = f"M{r2(x)},{r2(y)}L{r2(x + length)},{r2(y)}"
            if self.layout.iarrow:
                h = min(head, 0.5 * length)
                d += (f"M{r2(x + length - h)},{r2(y - 0.5 * h)}L{r2(x + length)},{r2(y)}"
                      f"L{r2(x + length - h)},{r2(y + 0.5 * h)}")  # fmt: skip
            group.add(self.dwg.path(d=d))
            self.text(x + 0.5 * length, y + 1.4 * self.font, fmt(value), size=0.8 * self.font,
                      anchor="middle")  # fmt: skip
            x += length + 0.5 * (slot - length) + 0.6 * self.font
        self.legend.add(group)
        self.text(x0, y + 2.7 * self.font, caption, size=0.9 * self.font, id="scale-caption")

    # ------------------------------------------------------------ output
    def finish(self) -> str:
        self._images()
        return self.dwg.tostring()


def text_width(text: str, size: float) -> float:
    """A generous estimate of the width of ``text`` in DejaVu Sans / Helvetica (pt)."""
    return 0.6 * size * len(text)


def wrap(left: str, right: str, width: float, size: float) -> list[str]:
    """``left`` broken into lines at spaces: the first line leaves room for ``right``."""
    room = width - (text_width(right, size) + 1.5 * size if right else 0.0)
    lines, line = [], ""
    for word in left.split(" "):
        trial = f"{line} {word}" if line else word
        if line and text_width(trial, size) > (room if not lines else width):
            lines.append(line)
            line = word
        else:
            line = trial
    lines.append(line)
    return lines


@functools.cache
def shape_plugin(name: str):
    """The shape plugin of a G-file's ``shape``, or None where it is not installed."""
    from oval_core.api import PluginError, Registry

    try:
        return Registry().load("shape", name)
    except PluginError:
        return None


def outline(dwg, state, p: int, centre_pt, theta: float, scale: float):
    """The SVG element of particle p's true outline, centred at ``centre_pt`` (page).

    The shape plugin says what the outline is (its ``outline(columns, beta,
    scale)``, in the body frame: ``("circle", r)``, ``("ellipse", rx, ry)``,
    ``("arcs", points, radii)`` or ``("polygon", points)``); this turns it to the page at the
    angle θ. A shape that cannot say (its plugin absent here, or without
    ``outline``) is drawn as its mean-radius circle.
    """
    cx, cy = (r2(v) for v in centre_pt)
    draw = getattr(shape_plugin(state.shape), "outline", None)
    if draw is None:
        return dwg.circle(center=(cx, cy), r=r2(float(state.radius[p]) * scale))
    kind, *sizes = draw((state.half_width[p], state.ratio[p]), state.beta, scale)
    if kind == "circle":
        return dwg.circle(center=(cx, cy), r=r2(sizes[0]))
    if kind == "ellipse":
        element = dwg.ellipse(center=(cx, cy), r=(r2(sizes[0]), r2(sizes[1])))
        element["transform"] = f"rotate({-math.degrees(theta):.2f},{cx},{cy})"
        return element
    if kind == "arcs":
        return dwg.path(d=arc_path(sizes[0], sizes[1], theta, centre_pt))
    if kind == "polygon":  # flat-sided shapes, or any outline given point by point
        return dwg.path(d=polygon_path(sizes[0], theta, centre_pt))
    raise ValueError(f"shape '{state.shape}' gave an outline of unknown kind {kind!r}")


def polygon_path(points, theta: float, centre_pt) -> str:
    """SVG path of a closed polygon given by its corners in the body frame
    (counter-clockwise, y up), turned by θ and centred at ``centre_pt``
    (page units). A curved outline sampled densely is drawn this way too."""
    c, s = math.cos(theta), math.sin(theta)
    corners = [(r2(centre_pt[0] + c * x - s * y), r2(centre_pt[1] - (s * x + c * y)))
               for x, y in points]  # fmt: skip
    return "M" + " L".join(f"{x},{y}" for x, y in corners) + "Z"


def arc_path(points, radii, theta: float, centre_pt) -> str:
    """SVG path of a closed chain of circular arcs, in page units.

    ``points`` (body frame, counter-clockwise, y up) and ``radii``: arc k runs
    from point k to point k + 1 (the last back to the first), turned by θ
    and centred at ``centre_pt``.
    """
    c, s = math.cos(theta), math.sin(theta)

    def page(x, y):
        # body frame → model direction → page (y down)
        return (r2(centre_pt[0] + c * x - s * y), r2(centre_pt[1] - (s * x + c * y)))

    corners = [page(x, y) for x, y in points]
    d = f"M{corners[0][0]},{corners[0][1]}"
    for k, radius in enumerate(radii):
        end = corners[(k + 1) % len(corners)]
        r = r2(radius)
        # counter-clockwise in the model is, on the y-down page, the direction
        # of decreasing angle: sweep-flag 0
        d += f"A{r},{r} 0 0 0 {end[0]},{end[1]}"
    return d + "Z"


def today() -> str:
    """The date for the footer; ``SOURCE_DATE_EPOCH`` makes it reproducible."""
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    stamp = time.gmtime(int(epoch)) if epoch and epoch.isdigit() else time.localtime()
    return time.strftime("%Y-%m-%d", stamp)
