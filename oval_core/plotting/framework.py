"""``oval plot``: OVALPLOT's plots (manual §15–21) as SVG, and the plot framework.

    oval plot --type NAME G1 [G2 [G3]] [options] [-o PREFIX]

writes ``PREFIX_<name>.svg`` (or ``.png``/``.pdf`` with ``--format``).
``NAME`` is a file-name stem of Table 7 (``cell_def``) or its ktype (``13``).
Every plot type is a ``plot.<stem>`` plugin (entry point or drop-in) whose
object is a :class:`PlotType`: it says how many G-files it needs and which
options of Table 7 apply, and draws itself with a :class:`PlotContext`.
Only the selected type is imported.

This module keeps its imports light (the command line imports it at
start-up); numpy, svgwrite and h5py are imported when a plot is made.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

import click

from oval_core.api import InputError, OvalError, PluginError, user_errors

# ------------------------------------------------------------------ Table 7
#: ktype → file-name stem: Table 7, and types 19–21 (§18's menu, defined in docs/plots.md)
BUILTIN_TYPES = {
    1: "part_posn",
    2: "graph",
    3: "contact_forc",
    4: "contact_stress",
    10: "part_move",
    11: "part_rotat",
    12: "move_rotat",
    13: "cell_def",
    15: "contact_move",
    16: "contact_def",
    17: "contact_dforc",
    18: "contact_dstres",
    19: "cell_rotat",
    20: "cell_rotgrad",
    21: "contact_disloc",
    22: "contact_slip",
    23: "contact_dis",
}

#: the options of Table 7 (and oval's additions), with the flag that sets each
OPTION_FLAGS = {
    "ilabel": "--labels",
    "idef": "--idef",
    "inorm": "--inorm",
    "ifiltr": "--ifiltr",
    "ialin": "--ialin",
    "ielast": "--ielast",
    "sign": "--sign",
    "motion": "--motion",
    "threshold": "--threshold",
}

IDEF = {"actual": 0, "relative": 1}
INORM = {"total": 0, "normal": 1, "tangential": 2}
IALIN = {"magnitude": 0, "alignment": 1}
IELAST = {"elastic": 1, "inelastic": 2, "total": 3}
SIGNS = ("both", "positive", "negative")
MOTIONS = ("translation", "sliding", "rolling")
FILTER_NAMES = {
    "mean-field": 1, "average": 1, "stress": 1,
    "rotation": 2, "unsymmetric": 2,
    "dilation": 3, "mean": 3,
    "right-slip": 4, "left-slip": 5,
    "shear": 6, "pure-shear": 6,
    "user": 7,
    "simple-shear-12": 8, "simple-shear-21": 9,
}  # fmt: skip
PAPERS = {"special": 0, "letter": 1, "a4": 2}


class PlotType:
    """Base of every plot type (a ``plot.<name>`` plugin).

    ``name`` the Table 7 file-name stem, ``ktype`` its number, ``n_gfiles``
    1 (a state) or 2 (a change; 3 with ``ielast``), ``options`` the names of
    :data:`OPTION_FLAGS` that apply, ``filters`` ``"movement"`` or
    ``"stress"`` (which list of §21.4 ``--ifiltr`` offers), ``title`` the
    start of the left header (§19.1). :meth:`draw` does the drawing.
    """

    kind = "plot"
    name = ""
    ktype = 0
    title = ""
    n_gfiles = 1
    options: frozenset = frozenset()
    filters: str | None = None
    #: the height of the intensity scale, in base font sizes
    scale_rows = 4.2

    def describe(self, ctx: PlotContext) -> str:
        """The left header (§19.1)."""
        return self.title

    def check(self, ctx: PlotContext) -> None:
        """Refuse a combination of options the type cannot draw (InputError)."""

    def draw(self, ctx: PlotContext) -> None:  # pragma: no cover - interface
        raise NotImplementedError


# ------------------------------------------------------------------ ConfigFile
@dataclass
class ConfigFile:
    """The 25 lines of OVALPLOT's ConfigFile (§16), by the manual's names."""

    title: str = ""
    path: str = "."
    iform: int = 1
    ipaper: int = 0
    iheadr: int = 1
    iscal1: int = 1
    iscal2: int = 1
    icircl: int = 0
    iarrow: int = 1
    ilabel: int = 0
    ifont: int = 10
    jfont: int = 0
    istran: int = 0
    ncopy1: int = 1
    ncopy2: int = 1
    iplast: int = 0
    isub: int = 0
    vivid: float = 1.0
    mheight: float = 9.0
    mwidth: float = 6.5
    x1min: float = 0.0
    x1max: float = 1.0
    x2min: float = 0.0
    x2max: float = 1.0
    sclwid: float = 0.0
    source: str | None = None


#: line number → (field, kind, what is allowed (for messages), check)
_BOOL = ("0 or 1", lambda v: v in (0, 1))
CONFIG_LINES = {
    3: ("iform", int, "1 or 2 (graphics; oval writes SVG)", lambda v: v in (1, 2)),
    4: ("ipaper", int, "0 (special), 1 (US letter) or 2 (A4)", lambda v: v in (0, 1, 2)),
    5: ("iheadr", int, *_BOOL),
    6: ("iscal1", int, *_BOOL),
    7: ("iscal2", int, *_BOOL),
    8: ("icircl", int, *_BOOL),
    9: ("iarrow", int, *_BOOL),
    10: ("ilabel", int, *_BOOL),
    11: ("ifont", int, "10, 11 or 12", lambda v: v in (10, 11, 12)),
    12: ("jfont", int, "0 (tiny) to 9 (Huge)", lambda v: 0 <= v <= 9),
    13: ("istran", int, "0 (none), 1 (11), 2 (22) or 3 (12)", lambda v: v in (0, 1, 2, 3)),
    14: ("ncopy1", int, "a whole number >= 1", lambda v: v >= 1),
    15: ("ncopy2", int, "a whole number >= 1", lambda v: v >= 1),
    16: ("iplast", int, *_BOOL),
    17: ("isub", int, *_BOOL),
    18: ("vivid", float, "a number > 0", lambda v: v > 0),
    19: ("mheight", float, "a height in inches > 0", lambda v: v > 0),
    20: ("mwidth", float, "a width in inches > 0", lambda v: v > 0),
    21: ("x1min", float, "a fraction 0..1", lambda v: 0 <= v <= 1),
    22: ("x1max", float, "a fraction 0..1", lambda v: 0 <= v <= 1),
    23: ("x2min", float, "a fraction 0..1", lambda v: 0 <= v <= 1),
    24: ("x2max", float, "a fraction 0..1", lambda v: 0 <= v <= 1),
    25: ("sclwid", float, "a width in inches >= 0 (0: half the plot)", lambda v: v >= 0),
}
#: the names the manual's Fig. 11 prints for the fields
CONFIG_LABELS = {"ncopy1": "ncopy(1)", "ncopy2": "ncopy(2)"}


def read_config(path: str | Path) -> ConfigFile:
    """Read a legacy ConfigFile (§16, Fig. 11): ``a80,/,a80,15(/,i16),7(/,f16.7)``
    and the ``sclwid`` line OVALPLOT 0.4 added (25 lines).

    As with oval's RunFile reader, a value is the first token of its line (the
    rest is a comment), in Fortran spellings; the title is the whole first
    line. A file of 24 lines (before 0.4, without ``sclwid``) is accepted.
    Errors name the file, the line and the field.
    """
    from oval_core.api import fortran_int, fortran_real

    path = Path(path)
    where = str(path)
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except FileNotFoundError:
        raise InputError("ConfigFile not found", file=where) from None
    except IsADirectoryError:
        raise InputError("expected a ConfigFile, got a directory", file=where) from None
    lines = [line.rstrip("\r") for line in text.split("\n")]
    while lines and not lines[-1].strip():
        lines.pop()
    if len(lines) < 24:
        missing = CONFIG_LINES.get(len(lines) + 1, ("path",))[0] if lines else "title"
        raise InputError(
            f"a ConfigFile has 25 lines (§16: title, path, 15 integers, 8 reals); this one "
            f"ends at line {len(lines)}", file=where, line=len(lines) + 1,
            field=CONFIG_LABELS.get(missing, missing))  # fmt: skip
    if len(lines) > 25 and any(line.strip() for line in lines[25:]):
        raise InputError("a ConfigFile has 25 lines (§16); unexpected text after sclwid",
                         file=where, line=26)  # fmt: skip
    cfg = ConfigFile(source=where)
    cfg.title = lines[0][:80].rstrip()
    tokens = lines[1].split()
    if not tokens or lines[1][:1].isspace():
        raise InputError("expected the output directory, starting in column 1 (§16.2)",
                         file=where, line=2, field="path")  # fmt: skip
    cfg.path = tokens[0][:80]
    for number, (name, kind, allowed, check) in CONFIG_LINES.items():
        label = CONFIG_LABELS.get(name, name)
        if number > len(lines):  # 24 lines: no sclwid
            continue
        tokens = lines[number - 1].split()
        what = "an integer (i16)" if kind is int else "a real number (f16.7)"
        if not tokens or tokens[0].startswith(":"):
            raise InputError(f"expected {what}, got a blank field", file=where, line=number,
                             field=label)  # fmt: skip
        value = fortran_int(tokens[0]) if kind is int else fortran_real(tokens[0])
        if value is None:
            raise InputError(f"expected {what}, got {tokens[0]!r}", file=where, line=number,
                             field=label)  # fmt: skip
        if not check(value):
            raise InputError(f"expected {allowed}, got {tokens[0]}", file=where, line=number,
                             field=label)  # fmt: skip
        setattr(cfg, name, value)
    if cfg.isub:
        for lo, hi, line in (("x1min", "x1max", 21), ("x2min", "x2max", 23)):
            if not getattr(cfg, lo) < getattr(cfg, hi):
                raise InputError(f"the subset window needs {lo} < {hi} (isub = 1, §16.19)",
                                 file=where, line=line, field=lo)  # fmt: skip
    return cfg


def format_config(cfg: ConfigFile) -> str:
    """The text of a ConfigFile in the layout of Fig. 11 (values in the i16/f16.7 columns)."""
    comments = {
        "iform": "format of output           latex graphics=1",
        "ipaper": "paper size      0=special 1=USletter 2=EuroA4",
        "iheadr": "include headers and footers ?      0=no 1=yes",
        "iscal1": "include a length scale bar ?      0=no 1=yes",
        "iscal2": "include an intensity scale bar?    0=no 1=yes",
        "icircl": "circles at the origins of arrows?  0=no 1=yes",
        "iarrow": "an arrow at the terminus of arrows? 0=no 1=yes",
        "ilabel": "labels for particles and void cells? 0=no 1=yes",
        "ifont": "base font size (Latex choices: 10, 11, or 12 pt)",
        "jfont": "font size (Latex: 0=tiny -> 4=normal -> 9=Huge)",
        "istran": "reported strain: 0=none, 1=(11), 2=(22), 3=(12)",
        "ncopy1": "wallpaper copies in the x_1 direction",
        "ncopy2": "wallpaper copies in the x_2 direction",
        "iplast": "plots of elastic/inelastic rates?  0=no 1=yes",
        "isub": "plot a subset of the assembly?     0=no 1=yes",
        "vivid": "alter the default vividness of the plots",
        "mheight": "max. height of the plot (when ipaper=0)",
        "mwidth": "max. width  of the plot (when ipaper=0)",
        "x1min": "min. x1 of a subset (when isub=1)",
        "x1max": "max. x1 of a subset (when isub=1)",
        "x2min": "min. x2 of a subset (when isub=1)",
        "x2max": "max. x2 of a subset (when isub=1)",
        "sclwid": "width of the color scale bar (0.=default)",
    }
    out = [cfg.title[:80], f"{cfg.path:<16}: apath    | path of the output directory"]
    for _number, (name, kind, _allowed, _check) in CONFIG_LINES.items():
        value = getattr(cfg, name)
        text = f"{value:d}" if kind is int else f"{value:.7f}".rstrip("0")
        label = CONFIG_LABELS.get(name, name)
        out.append(f"{text:<16}: {label:<8} | {comments[name]}")
    return "\n".join(out) + "\n"


# ------------------------------------------------------------------ options
@dataclass
class PlotOptions:
    """Everything that shapes one plot: Table 7's options and the ConfigFile's layout."""

    idef: int = 0
    inorm: int = 0
    ifiltr: int = 1
    beta: float | None = None
    phi: tuple | None = None
    ialin: int = 0
    ielast: int = 0  # 0: no separation (two G-files)
    sign: str = "both"
    motion: str = "translation"
    threshold: float | None = None
    ilabel: int = 0
    istran: int = 0
    iplast: int = 0
    layout: object = None  # oval_core.plotting.svg.Layout
    config: ConfigFile | None = None
    given: frozenset = field(default_factory=frozenset)  # options set on the command line


#: rigid walls in the plots: stroke width (pt) and colour
WALL_WIDTH = 3.0
WALL_COLOUR = "#404040"


@dataclass
class PlotContext:
    """What a plot type's ``draw`` works with.

    ``states`` the G-files (:class:`oval_core.plotting.data.State`, the first is
    the reference whose geometry is drawn), ``opts`` the :class:`PlotOptions`,
    ``canvas`` the :class:`oval_core.plotting.svg.Canvas`. The helpers compute
    the movement the options ask for and draw the usual kinds of plot.
    """

    plugin: PlotType
    states: list
    opts: PlotOptions
    canvas: object = None
    notes: list = field(default_factory=list)
    _cache: dict = field(default_factory=dict)

    @property
    def ref(self):
        return self.states[0]

    # ---- quantities
    def motion(self, *, relative: bool | None = None):
        """The movement of the plot: A → B (two G-files), or its elastic,
        inelastic or total part (three, ielast); relative to the mean field
        when idef = 1 (or ``relative``)."""
        from oval_core.plotting import data as pd

        key = ("motion", relative)
        if key not in self._cache:
            if self.opts.ielast:
                motion = pd.elastic_split(*self.states[:3], self.opts.istran, self.opts.ielast)
            else:
                motion = pd.total_motion(self.states[0], self.states[1])
            use_relative = self.opts.idef == 1 if relative is None else relative
            self._cache[key] = motion.relative() if use_relative else motion
        return self._cache[key]

    def total(self):
        """The whole movement A → B (for |D̄| and the mean field L̄)."""
        from oval_core.plotting import data as pd

        if "total" not in self._cache:
            self._cache["total"] = pd.total_motion(self.states[0], self.states[1])
        return self._cache["total"]

    def cells(self):
        from oval_core.plotting import data as pd

        if "cells" not in self._cache:
            self._cache["cells"] = pd.void_cells(self.ref)
        return self._cache["cells"]

    def filter(self, reference):
        """Φ of §21.4 for this plot (``reference`` is Φ of filter 1)."""
        from oval_core.plotting import data as pd

        o = self.opts
        if self.plugin.filters == "stress":
            return pd.stress_filter_tensor(o.ifiltr, reference, o.beta, o.phi)
        return pd.filter_tensor(o.ifiltr, reference, o.beta, o.phi)

    # ---- words for the header
    def filter_words(self) -> str:
        from oval_core.plotting.data import MOVEMENT_FILTERS, STRESS_FILTERS

        o = self.opts
        names = STRESS_FILTERS if self.plugin.filters == "stress" else MOVEMENT_FILTERS
        text = names[o.ifiltr]
        if o.ifiltr in (4, 5):
            text += f" (\u03b2 = {o.beta:g}\u00b0)"
        if o.ifiltr == 7:
            text += " [" + " ".join(f"{v:g}" for v in o.phi[:2]) + "; " + " ".join(
                f"{v:g}" for v in o.phi[2:]) + "]"  # fmt: skip
        return text

    def option_words(self) -> str:
        o, opts = self.opts, self.plugin.options
        words = []
        if "idef" in opts:
            words.append("(rel. to avg. def.)" if o.idef else "(actual)")
        if "ielast" in opts and o.ielast:
            words.append(f"({['', 'elastic', 'inelastic', 'total'][o.ielast]}, eq. 17)")
        if "sign" in opts and o.sign != "both":
            words.append(f"({o.sign} values only)")
        return " ".join(words)

    # ---- drawing helpers (the usual kinds of plot)
    def background(self, index=None, state=None, fill: str | None = None) -> None:
        """Faint outlines of the particles (all, or ``index``)."""
        import numpy as np

        state = self.ref if state is None else state
        index = np.arange(state.n) if index is None else index
        group = self.canvas.layer("outlines")
        self.canvas.particles(group, state, index, fill=fill, width=0.4)

    def contact_lines(self, rows, values, *, signed: bool, caption: str, state=None,
                      name: str = "contacts", starts=None, vectors=None):  # fmt: skip
        """Lines along the branch vectors of contact ``rows`` (of ``state``), width
        ∝ |value|; black, or blue/red by sign (Fig. 14). Draws the scale. Returns
        the kept mask."""
        import numpy as np

        from oval_core.plotting import svg as ps

        state = self.ref if state is None else state
        c = state.contacts
        rows = np.asarray(rows, dtype=np.int64)
        values = np.asarray(values, dtype=float)
        canvas = self.canvas
        vivid = self.opts.layout.vivid
        reference = ps.rms(values)
        unit = vivid * ps.LINE_WIDTH_D50 * canvas.d50_pt
        cap = vivid * ps.LINE_WIDTH_CAP_D50 * canvas.d50_pt
        widths = np.minimum(cap, unit * np.abs(values) / reference) if reference > 0 else (
            np.zeros_like(values))  # fmt: skip
        colours = None
        if signed:
            colours = [ps.hex_colour(ps.sign_colour(v)) for v in values]
        group = canvas.layer(name)
        group["data-value-ref"] = f"{reference:.6g}"
        group["data-width-ref"] = f"{unit:.6g}"
        starts = state.pos[c.i[rows]] if starts is None else starts
        vectors = c.branch[rows] if vectors is None else vectors
        keep = canvas.lines(group, starts, vectors, widths, colours, values)
        step = ps.nice_number(reference) if reference > 0 else 1.0
        samples = [0.5 * step * k for k in range(1, 4 if signed else 6)]
        sample_widths = [min(cap, unit * v / reference) if reference > 0 else 0 for v in samples]
        canvas.line_scale(samples, sample_widths, caption,
                          colours=(ps.hex_colour(ps.BLUE), ps.hex_colour(ps.RED)) if signed
                          else ("black",))  # fmt: skip
        return keep

    def draw_walls(self, state=None) -> None:
        """The rigid walls of ``state`` (none for a periodic one) as thick dark
        lines along the cell faces, each labelled by name (``x2lo``…)."""
        import numpy as np

        state = self.ref if state is None else state
        walls = state.walls
        if walls is None or not len(walls.names):
            return
        canvas = self.canvas
        group = canvas.layer("walls")
        group["data-walls"] = ",".join(walls.names)
        # anchored just inside the cell, so the far wall is not wrapped onto the near one
        inside = 1e-6 * float(np.max(np.abs(state.H)))
        anchors = walls.point + 0.5 * walls.edge + inside * walls.normal
        canvas.lines(group, walls.point, walls.edge, WALL_WIDTH, WALL_COLOUR, anchors=anchors)

    def wall_force_lines(self, inorm: int, state=None):
        """(starts, vectors, values) of the wall contacts of ``state`` for a
        contact-force plot: from the particle's centre to its contact point on
        the wall, the value of the force as :class:`ContactForces` shows it
        for pairs (|f|, fn, or the tangential force signed as in Fig. 14);
        empty without walls."""
        import numpy as np

        state = self.ref if state is None else state
        walls = state.walls
        if walls is None or walls.particle.size == 0:
            return np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0)
        if inorm == 1:
            values = walls.fn
        elif inorm == 2:
            values = walls.tangential_force()
        else:
            values = np.linalg.norm(walls.force_on_particle(), axis=1)
        return state.pos[walls.particle], walls.arm, values

    def stress_contributions(self, tensors, starts, vectors, phi, caption_core: str):
        """Lines for contact stress contributions (ktype 4 and 18): with ialin 0 the
        magnitude C : Φ / (D50² |Φ|) (eq. 19) as widths, blue/red by sign; with
        ialin 1 the alignment C : Φ / (|C| |Φ|) (eq. 20) as colours. Returns the values."""
        from oval_core.plotting import data as pd
        from oval_core.plotting import svg as ps

        canvas = self.canvas
        if self.opts.ialin == 1:
            values = pd.alignment(tensors, phi)
            group = canvas.layer("contributions")
            width = self.opts.layout.vivid * 0.12 * canvas.d50_pt
            colours = [ps.tint(ps.sign_colour(v), abs(v)) for v in values]
            canvas.lines(group, starts, vectors, width, colours, values)
            canvas.colour_scale(1.0, f"{caption_core} : \u03a6 / (|{caption_core}| |\u03a6|)")
            return values
        values = pd.contract(tensors, phi) / (self.ref.d50**2 * pd.norm(phi))
        self.contact_lines(range(len(values)), values, signed=True, name="contributions",
                           caption=f"{caption_core} : \u03a6 / (D\u2085\u2080\u00b2 |\u03a6|)",
                           starts=starts, vectors=vectors)  # fmt: skip
        return values

    def colour_fills(self, values, sign: str = "both", vmax: float | None = None):
        """Fill colours for signed values (blue positive, red negative; paler with
        vivid), and the value where the colours saturate (``vmax``, or chosen from the
        rms). With ``sign`` positive or negative, the other values are left white."""
        import numpy as np

        from oval_core.plotting import svg as ps

        values = np.asarray(values, dtype=float)
        shown = values.copy()
        if sign == "positive":
            shown[shown < 0] = 0.0
        elif sign == "negative":
            shown[shown > 0] = 0.0
        if vmax is None:
            vmax = ps.nice_ceiling(self.opts.layout.vivid * ps.COLOUR_SATURATION * ps.rms(values))
        fills = [ps.tint(ps.sign_colour(v), abs(v) / vmax) if v != 0 else "#ffffff"
                 for v in shown]  # fmt: skip
        return fills, vmax

    def cell_fills(self, values, caption: str, *, sign: str = "both", vmax: float | None = None):
        """Void cells filled by value (eq. 24 style), with the colour scale."""
        cells = self.cells()
        fills, auto = self.colour_fills(values, sign, vmax)
        group = self.canvas.layer("cells", stroke="#c8c8c8", stroke_width=0.3)
        keep = self.canvas.polygons(group, cells.corners, fills, values)
        self.canvas.colour_scale(vmax or auto, caption, sign=sign)
        return keep

    def cell_labels(self) -> None:
        """Void-cell numbers at the centroids (ilabel)."""
        if not self.opts.ilabel:
            return
        cells = self.cells()
        group = self.canvas.layer("cell-labels")
        self.canvas.labels(group, cells.centroid, [str(f + 1) for f in range(cells.count)])
        group["fill"] = "#505050"

    def particle_labels(self, index) -> None:
        if not self.opts.ilabel:
            return
        group = self.canvas.layer("particle-labels")
        self.canvas.labels(group, self.ref.pos[index], [str(int(p) + 1) for p in index])


# ------------------------------------------------------------------ making a plot
def resolve_type(text: str):
    """The plot plugin for a stem or a ktype number (imports that one only)."""
    from oval_core.api import Registry

    registry = Registry()
    key = str(text).strip()
    if key.isdigit():
        number = int(key)
        stem = BUILTIN_TYPES.get(number)
        if stem is None or stem not in registry.names("plot"):
            # a third-party type with its own number: look at the plot plugins
            for name in registry.names("plot"):
                if name in BUILTIN_TYPES.values():
                    continue
                candidate = registry.load("plot", name)
                if int(getattr(candidate, "ktype", -1)) == number:
                    return candidate
            known = ", ".join(str(k) for k in sorted(BUILTIN_TYPES))
            raise PluginError(f"no plot type has ktype {number}; known: {known}")
        key = stem
    if key not in registry.names("plot"):
        known = ", ".join(f"{v} ({k})" for k, v in sorted(BUILTIN_TYPES.items()))
        others = [n for n in registry.names("plot") if n not in BUILTIN_TYPES.values()]
        extra = f"; also {', '.join(others)}" if others else ""
        raise PluginError(f"unknown plot type '{text}'; plot types: {known}{extra}")
    return registry.load("plot", key)


def _files_needed(plugin: PlotType, ielast: bool) -> int:
    return 3 if ielast else int(plugin.n_gfiles)


def _type_label(plugin: PlotType) -> str:
    return f"{plugin.name} (ktype {plugin.ktype})"


def check_options(plugin: PlotType, opts: PlotOptions, n_files: int) -> None:
    """Refuse options Table 7 marks not applicable, a wrong number of G-files and
    incomplete filters (InputError, one line each)."""
    applicable = set(plugin.options)
    label = _type_label(plugin)
    for name in sorted(opts.given):
        if name in OPTION_FLAGS and name not in applicable:
            takes = ", ".join(OPTION_FLAGS[o] for o in OPTION_FLAGS if o in applicable) or "none"
            raise InputError(f"plot type {label} does not take {OPTION_FLAGS[name]} (Table 7: "
                             f"not applicable); its options: {takes}")  # fmt: skip
    need = _files_needed(plugin, bool(opts.ielast))
    if n_files != need:
        if plugin.n_gfiles == 1:
            what = "1 G-file (a state)"
        else:
            what = ("3 G-files (states A, B, C of Fig. 12, for --ielast)" if opts.ielast else
                    "2 G-files (the change between them)")  # fmt: skip
            if "ielast" in applicable and not opts.ielast:
                what += ", or 3 with --ielast"
        raise InputError(f"plot type {label} needs {what}; got {n_files}")
    if "ifiltr" in applicable:
        top = 7 if plugin.filters == "stress" else 9
        if not 1 <= opts.ifiltr <= top:
            raise InputError(f"plot type {label} filters {plugin.filters}: --ifiltr is 1..{top} "
                             f"(§21.4), got {opts.ifiltr}")  # fmt: skip
        if opts.ifiltr in (4, 5) and opts.beta is None:
            raise InputError(f"--ifiltr {opts.ifiltr} ({'right' if opts.ifiltr == 4 else 'left'} "
                             "slip) needs the slip angle: --beta DEGREES (Fig. 15)")  # fmt: skip
        if opts.ifiltr == 7 and opts.phi is None:
            raise InputError("--ifiltr 7 (your filter) needs its components: "
                             "--phi PHI11 PHI12 PHI21 PHI22")  # fmt: skip
    if opts.beta is not None and not ("ifiltr" in applicable and opts.ifiltr in (4, 5)):
        raise InputError("--beta is the slip angle of --ifiltr 4 or 5 (right or left slip)")
    if opts.phi is not None and not ("ifiltr" in applicable and opts.ifiltr == 7):
        raise InputError("--phi gives the components of --ifiltr 7 (your filter)")
    if opts.ielast in (1, 2) and not opts.istran:
        raise InputError("--ielast separates with eq. (17) on the stress component istran: "
                         "give --istran 1 (11), 2 (22) or 3 (12)")  # fmt: skip
    layout = opts.layout
    if layout.isub and tuple(layout.ncopy) != (1, 1):
        raise InputError(
            "a subset (--subset, isub = 1) cannot be tiled (--ncopy); "
            "OVALPLOT's subsets do not straddle periodic boundaries (§16.19)"
        )


def draw_svg(plugin: PlotType, gfiles, opts: PlotOptions) -> str:
    """The SVG text of plot type ``plugin`` (an object) drawn from ``gfiles``."""
    from oval_core.plotting import data as pd
    from oval_core.plotting import svg as ps

    if "ielast" not in plugin.options:
        opts = replace(opts, ielast=0)
    check_options(plugin, opts, len(gfiles))
    states = [pd.load_state(path) for path in gfiles]
    pd.check_same_assembly(states)
    ctx = PlotContext(plugin=plugin, states=states, opts=opts)
    plugin.check(ctx)
    ctx.canvas = ps.Canvas(states[0], opts.layout, scale_rows=plugin.scale_rows,
                           headers=header_texts(ctx))  # fmt: skip
    plugin.draw(ctx)
    ctx.canvas.cell_outline()
    ctx.canvas.length_scale()
    ctx.canvas.headers()
    return ctx.canvas.finish()


def make_plot(type_name: str, gfiles, opts: PlotOptions, prefix: str | None = None,
              fmt: str = "svg") -> Path:  # fmt: skip
    """Make one plot; return the path written."""
    plugin = resolve_type(type_name)
    if opts.config is not None and opts.config.iplast and "ielast" in plugin.options:
        if not opts.ielast:
            opts = replace(opts, ielast=IELAST["total"])
    svg = draw_svg(plugin, gfiles, opts)
    if "ielast" not in plugin.options:
        opts = replace(opts, ielast=0)
    out = _output_path(plugin, gfiles, opts, prefix, fmt)
    out.parent.mkdir(parents=True, exist_ok=True)
    if fmt == "svg":
        out.write_text(svg, encoding="utf-8")
    else:
        convert_svg(svg, out, fmt)
    return out


def header_texts(ctx: PlotContext) -> tuple[str, str, str, str]:
    """Left and right header, left and right footer (§19.1)."""
    from oval_core.api import __version__
    from oval_core.plotting import svg as ps

    plugin, opts = ctx.plugin, ctx.opts
    left = plugin.describe(ctx)
    extra = ctx.option_words()
    if extra:
        left = f"{left} {extra}"
    right = ""
    if opts.istran:
        comp = {1: "11", 2: "22", 3: "12"}[opts.istran]
        values = [s.strain(opts.istran) for s in ctx.states[:2]]
        right = f"strain {comp} = {values[0]:.6f}"
        if len(values) > 1:
            right += f" to {values[1]:.6f}"
    files = ", ".join(s.name for s in ctx.states)
    run_version = ctx.ref.attrs.get("oval_version", "?")
    versions = f"oval {run_version} (run), {__version__} (plot)"
    return left, right, f"G-files: {files}", f"{ps.today()}   {versions}"


def _output_path(plugin, gfiles, opts: PlotOptions, prefix: str | None, fmt: str) -> Path:
    if prefix is None:
        prefix = Path(gfiles[0]).stem
    target = Path(prefix)
    if opts.config is not None and not target.is_absolute() and target.parent == Path("."):
        target = Path(opts.config.path) / target
    return target.parent / f"{target.name}_{plugin.name}.{fmt}"


def convert_svg(svg: str, out: Path, fmt: str) -> None:
    """PNG or PDF through cairosvg (the optional extra ``oval[plot]``)."""
    try:
        import cairosvg
    except (ImportError, OSError) as exc:
        raise OvalError(
            f"--format {fmt} needs cairosvg (and the cairo library): "
            f"pip install 'oval[plot]' ({type(exc).__name__}: {exc})"
        ) from None
    if fmt == "png":
        cairosvg.svg2png(bytestring=svg.encode("utf-8"), write_to=str(out), dpi=144, scale=2.0)
    else:
        cairosvg.svg2pdf(bytestring=svg.encode("utf-8"), write_to=str(out))


# ------------------------------------------------------------------ command line


def _choice(table: dict, option: str, value):
    """A value given by name or by the manual's number."""
    if value is None:
        return None
    text = str(value).strip().lower()
    if text in table:
        return table[text]
    numbers = set(table.values())
    if text.lstrip("-").isdigit() and int(text) in numbers:
        return int(text)
    names = ", ".join(f"{k} ({v})" for k, v in table.items())
    raise InputError(f"{option} {value}: expected one of {names}")


def _filter_choice(value) -> int | None:
    if value is None:
        return None
    text = str(value).strip().lower()
    if text.isdigit():
        return int(text)
    if text in FILTER_NAMES:
        return FILTER_NAMES[text]
    raise InputError(f"--ifiltr {value}: expected 1..9 or a name: {', '.join(FILTER_NAMES)}")


def _types_epilog() -> str:
    rows = "  ".join(f"{k}={v}" for k, v in sorted(BUILTIN_TYPES.items()))
    return f"Plot types (ktype=stem): {rows}. See docs/plots.md."


@click.command("plot", epilog=_types_epilog())
@click.argument("gfiles", nargs=-1, required=True, type=click.Path(dir_okay=False))
@click.option(
    "--type",
    "type_name",
    required=True,
    metavar="NAME|KTYPE",
    help="Plot type: a Table 7 file-name stem (cell_def) or its ktype (13).",
)
@click.option(
    "-o",
    "--out",
    "prefix",
    default=None,
    metavar="PREFIX",
    help="Output prefix: writes PREFIX_<name>.svg [default: the first G-file's stem; "
    "inside the ConfigFile's path].",
)
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["svg", "png", "pdf"]),
    default="svg",
    show_default=True,
    help="png and pdf need cairosvg (pip install 'oval[plot]').",
)
@click.option(
    "--config",
    "config_path",
    type=click.Path(dir_okay=False),
    default=None,
    help="A legacy ConfigFile (§16, 25 lines) for the layout; flags override it.",
)
# ---- Table 7 options (§21)
@click.option(
    "--idef",
    default=None,
    metavar="0|1|actual|relative",
    help="0 actual | 1 relative to the mean field (§21.2).",
)
@click.option(
    "--inorm",
    default=None,
    metavar="0|1|2|total|normal|tangential",
    help="0 total | 1 normal | 2 tangential (§21.3).",
)
@click.option(
    "--ifiltr",
    default=None,
    metavar="1..9|NAME",
    help="Filter Φ (§21.4): 1 mean-field/average stress, 2 rotation (un-symmetric "
    "stress), 3 dilation (mean stress), 4 right slip, 5 left slip, 6 shear, "
    "7 your filter, 8 simple shear [0 1;0 0], 9 simple shear [0 0;1 0].",
)
@click.option("--beta", type=float, default=None, help="Slip angle β in degrees (ifiltr 4, 5).")
@click.option(
    "--phi",
    type=float,
    nargs=4,
    default=None,
    metavar="P11 P12 P21 P22",
    help="Your filter's components (ifiltr 7).",
)
@click.option(
    "--ialin",
    default=None,
    metavar="0|1|magnitude|alignment",
    help="0 magnitude A:Φ | 1 alignment (§21.5).",
)
@click.option(
    "--ielast",
    default=None,
    metavar="1|2|3|elastic|inelastic|total",
    help="1 elastic | 2 inelastic | 3 total (§21.6; three G-files, eq. 17).",
)
@click.option(
    "--sign",
    default=None,
    type=click.Choice(SIGNS),
    help="Values shown (ktype 11, 13, 19): both, only positive, only negative.",
)
@click.option(
    "--motion",
    default=None,
    type=click.Choice(MOTIONS),
    help="contact_move: relative translation of the centres (OVALPLOT), sliding "
    "(material points at the contact) or rolling.",
)
@click.option(
    "--threshold",
    type=float,
    default=None,
    help="contact_disloc: the dimensionless slip above which a contact is "
    "dislocated [default: the rms].",
)
@click.option(
    "--labels/--no-labels",
    "ilabel",
    default=None,
    help="Number the particles and void cells (ilabel).",
)
# ---- ConfigFile layout (§16)
@click.option(
    "--paper",
    type=click.Choice(list(PAPERS)),
    default=None,
    help="ipaper: special (--width x --height inches), letter or a4.",
)
@click.option("--width", "mwidth", type=float, default=None, help="mwidth, inches (special).")
@click.option("--height", "mheight", type=float, default=None, help="mheight, inches (special).")
@click.option("--headers/--no-headers", "iheadr", default=None, help="iheadr (§19.1).")
@click.option(
    "--length-scale/--no-length-scale", "iscal1", default=None, help="iscal1: a bar of D50 (§19.2)."
)
@click.option(
    "--intensity-scale/--no-intensity-scale", "iscal2", default=None, help="iscal2 (§19.3)."
)
@click.option(
    "--scale-width",
    "sclwid",
    type=float,
    default=None,
    help="sclwid: width of the colour scale, inches (0: half the plot).",
)
@click.option(
    "--circles/--no-circles", "icircl", default=None, help="icircl: circles at arrow origins."
)
@click.option(
    "--arrowheads/--no-arrowheads", "iarrow", default=None, help="iarrow: heads on arrows."
)
@click.option(
    "--font-size",
    "ifont",
    type=click.Choice(["10", "11", "12"]),
    default=None,
    help="ifont: base font size, pt.",
)
@click.option(
    "--label-font",
    "jfont",
    type=click.IntRange(0, 9),
    default=None,
    help="jfont: 0 tiny .. 4 normal .. 9 Huge.",
)
@click.option(
    "--istran",
    type=click.IntRange(0, 3),
    default=None,
    help="Reported strain 0 none, 1 (11), 2 (22), 3 (12); also eq. (17)'s stress.",
)
@click.option(
    "--ncopy",
    type=click.IntRange(1, 10),
    nargs=2,
    default=None,
    metavar="N1 N2",
    help="Wallpaper copies of the periodic cell (ncopy(1), ncopy(2)).",
)
@click.option(
    "--subset",
    type=float,
    nargs=4,
    default=None,
    metavar="X1MIN X1MAX X2MIN X2MAX",
    help="Plot only particles whose centres lie in this window (fractions, isub=1).",
)
@click.option(
    "--vivid",
    type=float,
    default=None,
    help="> 1: longer arrows, thicker lines, paler colours (§16.17).",
)
@user_errors
def plot_command(gfiles, type_name, prefix, fmt, config_path, idef, inorm, ifiltr, beta, phi,
                 ialin, ielast, sign, motion, threshold, ilabel, paper, mwidth, mheight, iheadr,
                 iscal1, iscal2, sclwid, icircl, iarrow, ifont, jfont, istran, ncopy, subset,
                 vivid) -> None:  # fmt: skip
    """Draw an OVALPLOT plot of one, two or three G-files as SVG (manual §15–21)."""
    opts = build_options(
        config_path=config_path, idef=idef, inorm=inorm, ifiltr=ifiltr, beta=beta,
        phi=tuple(phi) if phi else None, ialin=ialin, ielast=ielast, sign=sign, motion=motion,
        threshold=threshold, ilabel=ilabel, paper=paper, mwidth=mwidth, mheight=mheight,
        iheadr=iheadr, iscal1=iscal1, iscal2=iscal2, sclwid=sclwid, icircl=icircl,
        iarrow=iarrow, ifont=int(ifont) if ifont else None, jfont=jfont, istran=istran,
        ncopy=tuple(ncopy) if ncopy else None, subset=tuple(subset) if subset else None,
        vivid=vivid,
    )  # fmt: skip
    out = make_plot(type_name, list(gfiles), opts, prefix, fmt)
    click.echo(f"Output file: {out}")


def build_options(config_path=None, **given) -> PlotOptions:
    """PlotOptions from the flags (None = not given) over a ConfigFile over the defaults."""
    from oval_core.plotting.svg import Layout

    cfg = read_config(config_path) if config_path else None
    base = cfg or ConfigFile()
    if given.get("vivid") is not None and not given["vivid"] > 0:
        raise InputError(f"--vivid must be > 0 (§16.17), got {given['vivid']}")
    for name in ("mwidth", "mheight"):
        if given.get(name) is not None and not given[name] > 0:
            raise InputError(f"--{name[1:]} must be > 0 inches, got {given[name]}")
    if given.get("sclwid") is not None and given["sclwid"] < 0:
        raise InputError(f"--scale-width must be >= 0 inches, got {given['sclwid']}")
    subset = given.get("subset")
    if subset is not None:
        x1a, x1b, x2a, x2b = subset
        if not (0 <= x1a < x1b <= 1 and 0 <= x2a < x2b <= 1):
            raise InputError(f"--subset {' '.join(f'{v:g}' for v in subset)}: expected "
                             "0 <= X1MIN < X1MAX <= 1 and 0 <= X2MIN < X2MAX <= 1")  # fmt: skip

    def pick(name, cfg_value):
        value = given.get(name)
        return cfg_value if value is None else value

    layout = Layout(
        ipaper=PAPERS[given["paper"]] if given.get("paper") else base.ipaper,
        mheight=pick("mheight", base.mheight),
        mwidth=pick("mwidth", base.mwidth),
        iheadr=int(pick("iheadr", base.iheadr)),
        iscal1=int(pick("iscal1", base.iscal1)),
        iscal2=int(pick("iscal2", base.iscal2)),
        icircl=int(pick("icircl", base.icircl)),
        iarrow=int(pick("iarrow", base.iarrow)),
        ifont=int(pick("ifont", base.ifont)),
        jfont=int(pick("jfont", base.jfont)),
        ncopy=tuple(pick("ncopy", (base.ncopy1, base.ncopy2))),
        isub=1 if subset is not None else base.isub,
        window=subset if subset is not None else (base.x1min, base.x1max, base.x2min, base.x2max),
        vivid=float(pick("vivid", base.vivid)),
        sclwid=float(pick("sclwid", base.sclwid)),
    )
    table7 = {"idef", "inorm", "ifiltr", "ialin", "ielast", "sign", "motion", "threshold"}
    marked = {name for name in table7 if given.get(name) is not None}
    if given.get("ilabel"):
        marked.add("ilabel")
    if given.get("threshold") is not None and not given["threshold"] > 0:
        raise InputError(f"--threshold must be > 0, got {given['threshold']}")
    ilabel = given.get("ilabel")
    return PlotOptions(
        idef=_choice(IDEF, "--idef", given.get("idef")) or 0,
        inorm=_choice(INORM, "--inorm", given.get("inorm")) or 0,
        ifiltr=_filter_choice(given.get("ifiltr")) or 1,
        beta=given.get("beta"),
        phi=given.get("phi"),
        ialin=_choice(IALIN, "--ialin", given.get("ialin")) or 0,
        ielast=_choice(IELAST, "--ielast", given.get("ielast")) or 0,
        sign=given.get("sign") or "both",
        motion=given.get("motion") or "translation",
        threshold=given.get("threshold"),
        ilabel=int(base.ilabel if ilabel is None else ilabel),
        istran=int(pick("istran", base.istran)),
        iplast=base.iplast,
        layout=layout,
        config=cfg,
        given=frozenset(marked),
    )


__all__ = [
    "BUILTIN_TYPES",
    "ConfigFile",
    "PlotContext",
    "PlotOptions",
    "PlotType",
    "build_options",
    "check_options",
    "format_config",
    "make_plot",
    "plot_command",
    "read_config",
    "resolve_type",
]
