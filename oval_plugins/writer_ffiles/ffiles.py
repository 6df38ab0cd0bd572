"""The F-files: micro-data text files of manual §10.5–10.7, and their readers.

At the start of every segment with ``imicro = 1`` the writer leaves, in the
run's output folder,

* 2D: ``Fa<iii><name>``, ``Fb<iii><name>``, ``Fc<iii><name>``, ``Fd<iii><name>``;
* 3D: ``Fa<iii><name>``, ``Fb<iii><name>``, ``Fc<iii><name>``;
* with rigid walls (``boundary.rigid_flat``; beyond OVAL, whose F-files
  know no walls) also ``Fw<iii><name>``, one line per particle-wall contact,
  and each Fb line ends with the field ``nwall`` (``i3``): the number of
  walls the particle touches, 0 inside the assembly (a field added at the
  end of a line, as Hertz-Mindlin's Tstar is added to Fc);
* with boundary particles (``boundary.external_particles``' platens,
  ``boundary.tight_fitting``'s strings; beyond OVAL) each Fb line ends with
  the field ``bset`` (``i4``, one wider than ``nwall`` so that a reader
  tells the two apart by the line width): 0 for a particle of the
  assembly, k for a particle of the boundary's k-th set (platens: the k-th
  platen file; strings: 1). A periodic run's F-files are OVAL's, unchanged;

where ``<iii>`` is the 3-digit segment number (``005``) and ``<name>`` the
run's core name (§10.5, Table 3; Table 2's ``F[1-4]?<RunFile>`` is the
naming of OVAL before 0.6.1, which §22.2 says was changed to ``Fa…``).

Every line is written with the manual's edit descriptors through
``fortranformat``. The layouts below list, per file, each field's name and
descriptor; writer, readers and tests all work from them.

Where the manual is inconsistent, oval decides so (see also docs/micro.md):

* Fa: the format's last group ``3(1pe17.9,/)`` holds three reals, but the
  manual lists four (kn, kratio, frict, beta) and says the file has sixteen
  lines. oval writes all four, one ``1pe17.9`` per line: sixteen lines.
  (Fortran's format reversion would put an empty line before beta.)
* Fa: ``xcell`` is the *current* cell matrix F·xcell₀ (the size of the
  assembly now); ``def`` is F, relative to the start of the run, so the
  reference cell is def⁻¹·xcell.
* 3D Fc of spheres: the text gives the branch components as ``1pe16.8``,
  the format statement ``3(1pe17.9)``; oval follows the format statement
  (as the 2D and ovoid files do).
* Fb ``hv`` is 0 for every particle that is not a vertex of the particle
  graph (islands, pendants, peninsulas), not only for particles without
  contacts.
* Fc lists every contact now touching; F1, F2, P1, P2 are 0 for contacts
  that are not edges of the particle graph. ``ftold`` is the tangential
  force on V1 (the negative of the core's force on j).
* With rigid walls (2D) the Fc-file has, after the contacts, a row per wall
  contact (Fw's order), V2 = −k for the k-th wall: the walled particle
  graph's edges to the walls, so ``hv``, F1…P2 and Fd carry that graph;
  P2 of a wall row is 0 (the edges along a wall have no rows). See
  docs/micro.md and docs/formats.md.
"""

from __future__ import annotations

import re
from pathlib import Path

import fortranformat as ff
import numpy as np

from oval_core.api import (
    WriterPlugin,
    contact_table,
    hookimpl,
    particle_graph,
    quaternion_rotation_vector,
)

#: Version of oval's F-file layouts, the Fa-file's ``file_identifier`` (i3).
FILE_IDENTIFIER = 1

Layout = tuple[tuple[str, str], ...]

_MATRIX = tuple((f"{name}({r},{c})", "1pe25.17") for name in ("xcell", "def", "stress")
                for r in (1, 2, 3) for c in (1, 2, 3))  # fmt: skip

#: §10.6.1: one tuple of fields per line (16 lines), ``i3,/,1pe14.7,/,9(3(1pe25.17),/),i2,/,…``.
FA_LAYOUT: tuple[Layout, ...] = (
    (("file_identifier", "i3"),),
    (("timer", "1pe14.7"),),
    *(tuple(_MATRIX[3 * k : 3 * k + 3]) for k in range(9)),
    (("kshape", "i2"),),
    (("kn", "1pe17.9"),),
    (("kratio", "1pe17.9"),),
    (("frict", "1pe17.9"),),
    (("beta", "1pe17.9"),),
)

#: §10.6.2: ``i7,4(1pe17.9),1(1pe18.9)``.
FB_2D: Layout = (
    ("hv", "i7"),
    ("half_width", "1pe17.9"),
    ("ratio", "1pe17.9"),
    ("x1", "1pe17.9"),
    ("x2", "1pe17.9"),
    ("theta", "1pe18.9"),
)
#: §10.7.2, spheres: ``4(1pe17.9),3(1pe18.9e3)``.
FB_3D_SPHERE: Layout = (
    ("radius", "1pe17.9"),
    ("x1", "1pe17.9"),
    ("x2", "1pe17.9"),
    ("x3", "1pe17.9"),
    ("theta1", "1pe18.9e3"),
    ("theta2", "1pe18.9e3"),
    ("theta3", "1pe18.9e3"),
)
#: §10.7.2, ovoids: ``7(1pe17.9),3(1pe18.9e3)``.
FB_3D_OVOID: Layout = (
    ("half_width", "1pe17.9"),
    ("ratio", "1pe17.9"),
    ("x1", "1pe17.9"),
    ("x2", "1pe17.9"),
    ("x3", "1pe17.9"),
    ("gamma1", "1pe17.9"),
    ("gamma2", "1pe17.9"),
    ("theta1", "1pe18.9e3"),
    ("theta2", "1pe18.9e3"),
    ("theta3", "1pe18.9e3"),
)
#: §10.6.3: ``4(i7),2(i8),2(1pe17.9),5(1pe13.5)`` (+ Tstar ``1pe13.5`` with Hertz–Mindlin).
FC_2D: Layout = (
    ("V1", "i7"),
    ("V2", "i7"),
    ("F1", "i7"),
    ("F2", "i7"),
    ("P1", "i8"),
    ("P2", "i8"),
    ("branch1", "1pe17.9"),
    ("branch2", "1pe17.9"),
    ("c_eta1", "1pe13.5"),
    ("c_eta2", "1pe13.5"),
    ("fn", "1pe13.5"),
    ("ft1", "1pe13.5"),
    ("ft2", "1pe13.5"),
)
#: §10.7.3, spheres: ``2i7,3(1pe17.9),4(1pe13.5)`` (+ Tstar).
FC_3D_SPHERE: Layout = (
    ("V1", "i7"),
    ("V2", "i7"),
    ("branch1", "1pe17.9"),
    ("branch2", "1pe17.9"),
    ("branch3", "1pe17.9"),
    ("fn", "1pe13.5"),
    ("ft1", "1pe13.5"),
    ("ft2", "1pe13.5"),
    ("ft3", "1pe13.5"),
)
#: §10.7.3, ovoids (and any aspherical 3D shape): ``2i7,3(1pe17.9),10(1pe13.5)`` (+ Tstar).
FC_3D_OVOID: Layout = (
    ("V1", "i7"),
    ("V2", "i7"),
    ("branch1", "1pe17.9"),
    ("branch2", "1pe17.9"),
    ("branch3", "1pe17.9"),
    ("rx1", "1pe13.5"),
    ("rx2", "1pe13.5"),
    ("rx3", "1pe13.5"),
    ("fn", "1pe13.5"),
    ("ft1", "1pe13.5"),
    ("ft2", "1pe13.5"),
    ("ft3", "1pe13.5"),
    ("c_eta1", "1pe13.5"),
    ("c_eta2", "1pe13.5"),
    ("c_eta3", "1pe13.5"),
)
TSTAR: tuple[str, str] = ("Tstar", "1pe13.5")
#: beyond OVAL, with rigid walls: the field ending each Fb line, the number of
#: walls the particle touches (0: not a boundary particle)
NWALL: tuple[str, str] = ("nwall", "i3")
#: beyond OVAL, with boundary particles (platens, tight-fitting strings): the
#: field ending each Fb line, the particle's boundary set (0: none; k: the
#: k-th set, 1-based). ``i4``: one wider than ``nwall``, so the width tells them apart
BSET: tuple[str, str] = ("bset", "i4")
#: beyond OVAL, the Fw-file of a run with rigid walls: one line per
#: particle-wall contact. ``V1`` the particle (1-based, its Fb line),
#: ``wall`` the wall's name (``x2lo``: the x2 face through the origin,
#: ``x2hi`` the opposite one; the faces of Fa's ``xcell``), ``arm`` the
#: vector from V1's centre to the contact point on the wall, ``c_eta`` the
#: unit normal outward from V1 there (into the wall), ``fn`` the normal force
#: (positive compressive), ``ft`` the tangential force on V1 — Fc's
#: conventions with the wall as V2.
FW_2D: Layout = (
    ("V1", "i7"),
    ("wall", "a5"),
    ("arm1", "1pe17.9"),
    ("arm2", "1pe17.9"),
    ("c_eta1", "1pe13.5"),
    ("c_eta2", "1pe13.5"),
    ("fn", "1pe13.5"),
    ("ft1", "1pe13.5"),
    ("ft2", "1pe13.5"),
)
FW_3D: Layout = (
    ("V1", "i7"),
    ("wall", "a5"),
    ("arm1", "1pe17.9"),
    ("arm2", "1pe17.9"),
    ("arm3", "1pe17.9"),
    ("c_eta1", "1pe13.5"),
    ("c_eta2", "1pe13.5"),
    ("c_eta3", "1pe13.5"),
    ("fn", "1pe13.5"),
    ("ft1", "1pe13.5"),
    ("ft2", "1pe13.5"),
    ("ft3", "1pe13.5"),
)
#: §10.6.4: ``i7``.
FD_LAYOUT: Layout = (("hf", "i7"),)

_WIDTH = re.compile(r"^(?:\d+p)?[a-z]+(\d+)")


def field_width(descriptor: str) -> int:
    """Characters taken by one edit descriptor: ``1pe17.9`` → 17, ``i7`` → 7."""
    match = _WIDTH.match(descriptor.lower())
    if match is None:
        raise ValueError(f"cannot tell the width of edit descriptor {descriptor!r}")
    return int(match.group(1))


def field_columns(layout: Layout) -> list[tuple[str, int, int]]:
    """``(name, start, end)`` character span of each field of a line (0-based, end exclusive)."""
    spans, start = [], 0
    for name, descriptor in layout:
        end = start + field_width(descriptor)
        spans.append((name, start, end))
        start = end
    return spans


def line_width(layout: Layout) -> int:
    return sum(field_width(d) for _, d in layout)


def format_string(layout: Layout) -> str:
    return "(" + ",".join(d for _, d in layout) + ")"


_WRITERS: dict[str, ff.FortranRecordWriter] = {}


def _writer(layout: Layout) -> ff.FortranRecordWriter:
    fmt = format_string(layout)
    if fmt not in _WRITERS:
        _WRITERS[fmt] = ff.FortranRecordWriter(fmt)
    return _WRITERS[fmt]


def format_lines(layout: Layout, columns: list[np.ndarray]) -> str:
    """Lines of ``layout`` for the rows of ``columns`` (one array per field), newline-ended."""
    writer = _writer(layout)
    kinds = [d.lower().lstrip("0123456789p")[0] for _, d in layout]
    converters = {"i": lambda c: np.asarray(c).astype(np.int64).tolist(),
                  "a": lambda c: [str(v) for v in c]}  # fmt: skip
    lists = [
        converters[kind](c) if kind in converters else np.asarray(c, float).tolist()
        for c, kind in zip(columns, kinds, strict=True)
    ]
    if not lists or not lists[0]:
        return ""
    return "".join(writer.write(list(row)) + "\n" for row in zip(*lists, strict=True))


# ---------------------------------------------------------------- the files
def ffile_names(index: int, name: str, dim: int, walls: bool = False) -> dict[str, str]:
    """``{"Fa": "Fa005Load1", …}``: the F-file names of segment ``index``
    (with ``walls``, the Fw-file's too)."""
    kinds = ("Fa", "Fb", "Fc", "Fd") if dim == 2 else ("Fa", "Fb", "Fc")
    if walls:
        kinds += ("Fw",)
    return {kind: f"{kind}{int(index):03d}{name}" for kind in kinds}


def fa_text(run) -> str:
    record = run.macro()
    values = {
        "file_identifier": FILE_IDENTIFIER,
        "timer": float(record["timer"]),
        "kshape": int(run.shape.kshape),
        "kn": float(run.params.kn),
        "kratio": float(run.params.kratio),
        "frict": float(run.params.frict),
        "beta": float(run.scene.assembly.beta or 0.0),
    }
    matrices = {"xcell": run.cell_matrix(), "def": run.F, "stress": record["stress"]}
    for name, matrix in matrices.items():
        for r in range(3):
            for c in range(3):
                values[f"{name}({r + 1},{c + 1})"] = float(matrix[r, c])
    return "".join(
        format_lines(line, [np.array([values[field]]) for field, _ in line]) for line in FA_LAYOUT
    )


def _shape_columns(run) -> np.ndarray:
    """Half-width and aspect ratio (2D, ovoids) or radius (spheres) of each particle."""
    fb_columns = getattr(run.shape, "fb_columns", None)
    if fb_columns is not None:
        return np.asarray(fb_columns(run.shape_data), dtype=np.float64).reshape(run.n, -1)
    if run.dim == 3 and run.shape.kshape == 4:
        return run.radius.reshape(run.n, 1)
    return np.column_stack([run.radius, np.ones(run.n)])


def fb_layout(run, walls: bool = False, sets: bool = False) -> Layout:
    if run.dim == 2:
        layout = FB_2D
    else:
        layout = FB_3D_SPHERE if run.shape.kshape == 4 else FB_3D_OVOID
    if walls:
        layout = layout + (NWALL,)
    return layout + (BSET,) if sets else layout


def boundary_sets(run) -> np.ndarray | None:
    """(n,) int: each particle's boundary set, 0 for none and k for the
    boundary's k-th set of boundary particles (the boundary plugin's
    ``boundary_sets``, else 1 for each of its ``boundary_particles``); None
    when the boundary has no boundary particles (periodic sides, walls)."""
    boundary = run.boundary
    if hasattr(boundary, "boundary_sets"):
        return np.asarray(boundary.boundary_sets(run), dtype=np.int64)
    if hasattr(boundary, "boundary_particles"):
        return np.asarray(boundary.boundary_particles(run), dtype=bool).astype(np.int64)
    return None


def fb_text(run, graph=None, wall_table=None, sets=None) -> str:
    """The Fb lines; with ``wall_table`` (the walls' contacts) each ends with
    ``nwall``, the number of walls the particle touches; with ``sets`` ((n,)
    int, :func:`boundary_sets`) with ``bset``, the particle's boundary set."""
    shape = _shape_columns(run)
    layout = fb_layout(run, wall_table is not None, sets is not None)
    if run.dim == 2:
        hv = graph.hv_rows() if graph is not None else np.zeros(run.n, dtype=np.int64)
        columns = [hv, shape[:, 0], shape[:, 1], run.pos[:, 0], run.pos[:, 1], run.orient[:, 0]]
    else:
        theta = quaternion_rotation_vector(run.orient)
        if run.shape.kshape == 4:
            columns = [shape[:, 0], *run.pos.T, *theta.T]
        else:
            # ovoids: γ1, γ2 in degrees, as the D-file writes them (§9.2.5)
            rows = run.shape.dfile_rows(run.shape_data, run.pos, run.orient)
            gamma = rows[:, -run.shape.orientation_columns :][:, :2]
            columns = [shape[:, 0], shape[:, 1], *run.pos.T, gamma[:, 0], gamma[:, 1], *theta.T]
    if wall_table is not None:
        columns.append(np.bincount(wall_table["particle"], minlength=run.n))
    if sets is not None:
        columns.append(sets)
    return format_lines(layout, columns)


def fw_layout(dim: int) -> Layout:
    return FW_2D if dim == 2 else FW_3D


def fw_text(run, walls: dict) -> str:
    """The Fw lines: one per particle-wall contact (``walls``: the boundary's
    ``wall_snapshot``)."""
    table, names = walls["contacts"], walls["attrs"]["names"].split(",")
    dim = run.dim
    columns = [table["particle"] + 1, [names[k] for k in table["wall"]],
               *table["arm"][:, :dim].T, *(-table["normal"][:, :dim]).T, table["fn"],
               *table["ft"][:, :dim].T]  # fmt: skip
    return format_lines(fw_layout(dim), columns)


def _tstar(run, table) -> np.ndarray | None:
    """T* of each contact where the contact plugin keeps it in a history column."""
    column = getattr(run.contact, "tstar_column", None)
    if column is None:
        return None
    return np.asarray(run.hist[table["entry"], int(column)], dtype=np.float64)


def fc_layout(run, tstar: bool = False) -> Layout:
    if run.dim == 2:
        layout = FC_2D
    else:
        layout = FC_3D_SPHERE if run.shape.kshape == 4 else FC_3D_OVOID
    return layout + (TSTAR,) if tstar else layout


def fc_text(run, table, graph=None, wall_table=None) -> str:
    """The Fc lines; in 2D with ``wall_table`` (the walls' contacts) a line
    per wall contact follows the contacts, V2 = −k for the k-th wall (1-based,
    the order of the Fw-file's names), branch the arm to the contact point,
    Fw's c_eta, fn and ft (on V1), T* 0 (docs/formats.md)."""
    tstar = _tstar(run, table)
    layout = fc_layout(run, tstar is not None)
    v1, v2 = table["i"] + 1, table["j"] + 1
    branch, normal = table["branch"], table["normal"]
    fn = table["fn"]
    ft_v1 = -table["ft"]  # the manual's ftold acts on V1; the core's ft acts on j
    if run.dim == 2 and wall_table is not None and wall_table["particle"].size:
        branch = np.vstack([branch, wall_table["arm"]])
        normal = np.vstack([normal, -wall_table["normal"]])  # outward from V1, into the wall
        fn = np.concatenate([fn, wall_table["fn"]])
        ft_v1 = np.vstack([ft_v1, wall_table["ft"]])  # the walls' ft acts on the particle
        if tstar is not None:
            tstar = np.concatenate([tstar, np.zeros(wall_table["particle"].size)])
        v1 = np.concatenate([v1, wall_table["particle"] + 1])
        v2 = np.concatenate([v2, -(wall_table["wall"] + 1)])
    if run.dim == 2:
        if graph is not None:
            dcel = graph.dcel(table["i"], table["j"])
        else:
            dcel = np.zeros((v1.size, 6), dtype=np.int64)
            dcel[:, 0], dcel[:, 1] = v1, v2
        columns = [*dcel.T, branch[:, 0], branch[:, 1], normal[:, 0], normal[:, 1], fn,
                   ft_v1[:, 0], ft_v1[:, 1]]  # fmt: skip
    elif run.shape.kshape == 4:
        columns = [v1, v2, *branch.T, fn, *ft_v1.T]
    else:
        columns = [v1, v2, *branch.T, *table["arm_i"].T, fn, *ft_v1.T, *normal.T]
    if tstar is not None:
        columns.append(tstar)
    return format_lines(layout, columns)


def fd_text(graph) -> str:
    return format_lines(FD_LAYOUT, [graph.hf_rows()])


def write_ffiles(run, index: int, out_dir: str | Path | None = None) -> dict[str, Path]:
    """Write the F-files of segment ``index`` for the present state; return kind → path."""
    folder = Path(run.out_dir if out_dir is None else out_dir)
    folder.mkdir(parents=True, exist_ok=True)
    walls = None
    present = getattr(run, "walls", None)
    if present is not None and present.plane.shape[0] and hasattr(run.boundary, "wall_snapshot"):
        walls = run.boundary.wall_snapshot(run)
    names = ffile_names(index, run.scene.name, run.dim, walls is not None)
    table = contact_table(run)
    graph = particle_graph(run, walls=walls) if run.dim == 2 else None
    wall_table = walls["contacts"] if walls is not None else None
    sets = boundary_sets(run) if walls is None else None
    texts = {"Fa": fa_text(run), "Fb": fb_text(run, graph, wall_table, sets),
             "Fc": fc_text(run, table, graph, wall_table)}  # fmt: skip
    if run.dim == 2:
        texts["Fd"] = fd_text(graph)
    if walls is not None:
        texts["Fw"] = fw_text(run, walls)
    paths = {}
    for kind, text in texts.items():
        path = folder / names[kind]
        with open(path, "w", encoding="ascii", newline="\n") as handle:
            handle.write(text)
        paths[kind] = path
    return paths


class FFilesWriter(WriterPlugin):
    """Writes the F-files at the start of each segment with ``imicro = 1``."""

    name = "ffiles"

    @hookimpl
    def oval_segment_start(self, run, segment, index: int) -> None:
        if getattr(segment, "imicro", 0):
            write_ffiles(run, index)


# ---------------------------------------------------------------- reading
def _parse(text: str, descriptor: str):
    text = text.strip()
    if descriptor.lower().startswith("a"):
        return text
    if descriptor.lower().startswith("i"):
        return int(text) if text else 0
    if not text or set(text) == {"*"}:
        return float("nan")
    text = text.replace("D", "E").replace("d", "e")
    # an exponent beyond two digits drops its letter in Ew.d: 1.00000-120
    return float(_NO_LETTER.sub(r"\1E\2", text))


_NO_LETTER = re.compile(r"(\d)([+-]\d+)$")


def _read_lines(path: str | Path) -> list[str]:
    with open(path, encoding="ascii") as handle:
        return [line.rstrip("\n") for line in handle if line.strip()]


def _read_table(lines: list[str], layout: Layout) -> dict[str, np.ndarray]:
    spans = field_columns(layout)
    descriptors = dict(layout)
    columns: dict[str, list] = {name: [] for name, _, _ in spans}
    for number, line in enumerate(lines, start=1):
        for name, start, end in spans:
            try:
                columns[name].append(_parse(line[start:end], descriptors[name]))
            except ValueError as exc:
                raise ValueError(
                    f"line {number}: field '{name}' (columns {start + 1}-{end}) is not a "
                    f"number: {line[start:end]!r}"
                ) from exc
    out = {}
    for name, values in columns.items():
        kind = descriptors[name].lower()[0]
        out[name] = np.array(values, dtype={"i": np.int64, "a": str}.get(kind, np.float64))
    return out


def _stack(data: dict, prefix: str, count: int) -> np.ndarray:
    return np.column_stack([data.pop(f"{prefix}{k}") for k in range(1, count + 1)])


def read_fa(path: str | Path) -> dict:
    """An Fa-file: ``file_identifier``, ``timer``, ``xcell``, ``def``, ``stress`` (3×3),
    ``kshape``, ``kn``, ``kratio``, ``frict``, ``beta``."""
    lines = [line.rstrip("\n") for line in open(path, encoding="ascii")]
    if len(lines) < len(FA_LAYOUT):
        raise ValueError(f"{path}: an Fa-file has {len(FA_LAYOUT)} lines, this one {len(lines)}")
    values = {}
    for number, (line, layout) in enumerate(zip(lines, FA_LAYOUT, strict=False), start=1):
        for name, start, end in field_columns(layout):
            try:
                values[name] = _parse(line[start:end], dict(layout)[name])
            except ValueError as exc:
                raise ValueError(f"{path}: line {number}: field '{name}' is not a number") from exc
    out = {k: v for k, v in values.items() if "(" not in k}
    for matrix in ("xcell", "def", "stress"):
        out[matrix] = np.array(
            [[values[f"{matrix}({r},{c})"] for c in (1, 2, 3)] for r in (1, 2, 3)]
        )
    return out


def _layout_by_width(path, width: int, layouts: dict, kind: str):
    """The layout whose line is ``width`` characters wide; F-files tell 2D,
    spheres, ovoids and walled runs apart by it."""
    if width not in layouts:
        raise ValueError(f"{path}: line width {width} is no {kind} layout ({sorted(layouts)})")
    return layouts[width]


def read_fb(path: str | Path) -> dict[str, np.ndarray]:
    """An Fb-file (2D, 3D spheres or ovoids, told apart by the line width).

    2D: ``hv``, ``half_width``, ``ratio``, ``x`` (n, 2), ``theta``; spheres:
    ``radius``, ``x`` (n, 3), ``theta`` (n, 3); ovoids: ``half_width``,
    ``ratio``, ``x``, ``gamma`` (n, 2, degrees), ``theta`` (n, 3). A
    walled run's also ``nwall``, a run with boundary particles' ``bset``.
    """
    lines = _read_lines(path)
    layouts = {}
    for lay in (FB_2D, FB_3D_SPHERE, FB_3D_OVOID):
        layouts[line_width(lay)] = lay
        layouts[line_width(lay) + field_width(NWALL[1])] = lay + (NWALL,)  # a walled run's
        layouts[line_width(lay) + field_width(BSET[1])] = lay + (BSET,)  # boundary particles
    layout = _layout_by_width(path, len(lines[0]) if lines else line_width(FB_2D), layouts, "Fb")
    data = _read_table(lines, layout)
    if layout[0][0] == "hv":
        data["x"] = _stack(data, "x", 2)
    else:
        data["x"] = _stack(data, "x", 3)
        data["theta"] = _stack(data, "theta", 3)
        if "gamma1" in data:
            data["gamma"] = _stack(data, "gamma", 2)
    return data


def read_fc(path: str | Path) -> dict[str, np.ndarray]:
    """An Fc-file (layout told apart by the line width, Tstar included when present).

    2D: ``V1``, ``V2``, ``F1``, ``F2``, ``P1``, ``P2`` (1-based, as written),
    ``branch`` (m, 2), ``c_eta`` (m, 2), ``fn``, ``ft`` (m, 2, on V1); 3D
    spheres: ``V1``, ``V2``, ``branch`` (m, 3), ``fn``, ``ft`` (m, 3); ovoids
    also ``rx`` (m, 3) and ``c_eta`` (m, 3). ``Tstar`` with Hertz–Mindlin.
    """
    lines = _read_lines(path)
    layouts = {}
    for layout in (FC_2D, FC_3D_SPHERE, FC_3D_OVOID):
        layouts[line_width(layout)] = layout
        layouts[line_width(layout) + field_width(TSTAR[1])] = layout + (TSTAR,)
    if not lines:
        return {}
    layout = _layout_by_width(path, len(lines[0]), layouts, "Fc")
    data = _read_table(lines, layout)
    dim = 2 if layout[2][0] == "F1" else 3
    data["branch"] = _stack(data, "branch", dim)
    data["ft"] = _stack(data, "ft", dim)
    if "c_eta1" in data:
        data["c_eta"] = _stack(data, "c_eta", dim)
    if "rx1" in data:
        data["rx"] = _stack(data, "rx", 3)
    return data


def read_fw(path: str | Path) -> dict[str, np.ndarray]:
    """An Fw-file (a run with rigid walls; 2D or 3D by the line width):
    ``V1`` (1-based), ``wall`` (names, ``x2lo``…), ``arm``, ``c_eta``,
    ``ft`` (m, dim) and ``fn`` (m,)."""
    lines = _read_lines(path)
    layouts = {line_width(lay): lay for lay in (FW_2D, FW_3D)}
    if not lines:
        return {}
    layout = _layout_by_width(path, len(lines[0]), layouts, "Fw")
    data = _read_table(lines, layout)
    dim = 2 if layout is FW_2D else 3
    for prefix in ("arm", "c_eta", "ft"):
        data[prefix] = _stack(data, prefix, dim)
    return data


def read_fd(path: str | Path) -> np.ndarray:
    """An Fd-file: the ``hf`` pointer (1-based Fc row) of each void cell."""
    return _read_table(_read_lines(path), FD_LAYOUT)["hf"]
