"""VTK files for ParaView: one ``.vtu`` per output record and a ``.pvd`` that lists them.

Each ``<name>_vtk/<name>_<iout>.vtu`` (an unstructured grid, written by
meshio) holds one state in three blocks of cells, told apart by the cell
array ``kind``:

* :data:`KIND_PARTICLE` — one ``vertex`` cell per particle, at its centre
  (unwrapped, as oval keeps it). Point arrays: ``radius`` (the shape's
  radius; 0 at points that are not particle centres, so a Glyph scaled by
  it draws nothing there), ``orientation`` (2D: the angle θ in radians;
  3D: the unit quaternion w, x, y, z), ``axis1``, ``axis2`` (and ``axis3``
  in 3D): the body axes, unit vectors for oriented glyphs of ovals and
  ellipses, ``velocity``, ``spin`` (angular velocity), ``coordination``
  (contacts now touching), ``particle`` (0-based index; −1 for the cell's
  corners).
* :data:`KIND_CONTACT` — one ``line`` cell per contact, from the centre of
  i to the centre of j's periodic image (across the boundary an extra
  point stands for the image, ``radius`` 0, ``particle`` = j). Cell
  arrays: ``fn`` (normal force, compression positive), ``ft`` (tangential
  force on j, a vector), ``sliding`` (1 where the slider is active),
  ``normal``, ``i``, ``j``.
* :data:`KIND_CELL` — the periodic cell H = F·xcell as one ``quad`` (2D)
  or ``hexahedron`` (3D); show it as a wireframe.
* :data:`KIND_OUTLINE` (2D) — one ``polygon`` cell per particle: its true
  outline at its pose, as the shape plugin gives it (``outline``: circles
  and ellipses sampled at 48 points, an oval's four arcs at 12 points
  each, a flat-sided shape's corners), so ParaView draws what the
  kernel touches, not a glyph. A shape without ``outline`` is drawn as
  its mean-radius circle. The outline points have ``radius`` 0 and
  ``particle`` = the particle they outline.

Cell arrays a block does not have are 0 there. ``<name>.pvd`` lists the
``.vtu`` files with their simulated times (``timer``), so ParaView opens
the run as one time series; the file name carries the record number
``iout``.

Scene settings (``[plugin_params."writer.vtk"]``): ``every`` (default 1):
write every K-th output record only; ``outlines`` (default true): the
outline block of a 2D run (false leaves it out: 48 points a particle).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from oval_core.api import PluginError, WriterPlugin, contact_table, hookimpl

KIND_PARTICLE, KIND_CONTACT, KIND_CELL, KIND_OUTLINE = 0, 1, 2, 3
#: points of a sampled circle or ellipse; an arc of a chain of K arcs gets
#: this many over K
OUTLINE_SAMPLES = 48


def _meshio():
    try:
        import meshio
    except ImportError:
        raise PluginError("writer.vtk needs meshio: pip install 'oval[vtk]'") from None
    return meshio


def body_axes(orient: np.ndarray, dim: int) -> list[np.ndarray]:
    """The body axes as unit vectors, (n, 3) each: 2D from θ (column 0), 3D the
    columns of the rotation matrix of the quaternion (w, x, y, z)."""
    n = orient.shape[0]
    if dim == 2:
        theta = orient[:, 0]
        first = np.zeros((n, 3))
        first[:, 0], first[:, 1] = np.cos(theta), np.sin(theta)
        second = np.zeros((n, 3))
        second[:, 0], second[:, 1] = -np.sin(theta), np.cos(theta)
        return [first, second]
    w, x, y, z = (orient[:, k] for k in range(4))
    return [
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)], axis=1),
        np.stack([2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)], axis=1),
        np.stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)], axis=1),
    ]


def _arc_samples(p, q, radius, count):
    """``count`` points from p (included) towards q (excluded) on the
    counter-clockwise arc of ``radius`` from p to q (the minor arc)."""
    dx, dy = q[0] - p[0], q[1] - p[1]
    chord = math.hypot(dx, dy)
    rise = math.sqrt(max(radius * radius - 0.25 * chord * chord, 0.0))
    # the centre is on the left of p → q (counter-clockwise travel)
    cx = 0.5 * (p[0] + q[0]) - dy / chord * rise
    cy = 0.5 * (p[1] + q[1]) + dx / chord * rise
    start = math.atan2(p[1] - cy, p[0] - cx)
    sweep = (math.atan2(q[1] - cy, q[0] - cx) - start) % (2.0 * math.pi)
    angles = start + sweep * np.arange(count) / count
    return np.column_stack([cx + radius * np.cos(angles), cy + radius * np.sin(angles)])


def outline_points(outline: tuple) -> np.ndarray:
    """(k, 2) body-frame points, counter-clockwise, of a shape's ``outline``
    (``("circle", r)``, ``("ellipse", rx, ry)``, ``("arcs", points, radii)``
    or ``("polygon", points)``, as :meth:`ShapePlugin.outline` gives it)."""
    kind, *sizes = outline
    if kind in ("circle", "ellipse"):
        rx = float(sizes[0])
        ry = float(sizes[1]) if kind == "ellipse" else rx
        t = 2.0 * math.pi * np.arange(OUTLINE_SAMPLES) / OUTLINE_SAMPLES
        return np.column_stack([rx * np.cos(t), ry * np.sin(t)])
    if kind == "arcs":
        corners, radii = sizes
        count = max(2, math.ceil(OUTLINE_SAMPLES / len(radii)))
        return np.vstack([_arc_samples(corners[k], corners[(k + 1) % len(corners)], float(r),
                                       count) for k, r in enumerate(radii)])  # fmt: skip
    if kind == "polygon":
        return np.asarray(sizes[0], dtype=np.float64).reshape(-1, 2)
    raise PluginError(f"writer.vtk: a shape gave an outline of unknown kind {kind!r}")


def particle_outlines(run) -> list[tuple[int, np.ndarray]]:
    """Each 2D particle's outline at its pose: (particle, (k, 3) world points)."""
    shape = run.shape
    columns = shape.fb_columns(run.shape_data)
    beta = float(run.scene.assembly.beta or 0.0)
    draw = getattr(shape, "outline", None)
    out = []
    for p in range(run.n):
        if draw is None:
            body = outline_points(("circle", float(run.radius[p])))
        else:
            body = outline_points(draw(columns[p], beta, 1.0))
        theta = float(run.orient[p, 0])
        c, s = math.cos(theta), math.sin(theta)
        world = np.zeros((len(body), 3))
        world[:, 0] = run.pos[p, 0] + c * body[:, 0] - s * body[:, 1]
        world[:, 1] = run.pos[p, 1] + s * body[:, 0] + c * body[:, 1]
        out.append((p, world))
    return out


def _cell_box(H: np.ndarray, dim: int) -> tuple[np.ndarray, str, np.ndarray]:
    """Corner points, meshio cell type and connectivity of the cell H (columns = edges)."""
    if dim == 2:
        corners = [(0, 0), (1, 0), (1, 1), (0, 1)]
        points = np.array([H[:, 0] * a + H[:, 1] * b for a, b in corners])
        points[:, 2] = 0.0
        return points, "quad", np.arange(4)[None, :]
    corners = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0),
               (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]  # fmt: skip
    points = np.array([H @ np.array(c, dtype=float) for c in corners])
    return points, "hexahedron", np.arange(8)[None, :]


def state_mesh(run, outlines: bool = True):
    """The meshio Mesh of the run's present state (see the module docstring);
    ``outlines``: the outline block of a 2D run."""
    meshio = _meshio()
    n, dim = run.n, run.dim
    table = contact_table(run)
    i, j = table["i"], table["j"]
    m = len(i)
    # contacts across a boundary end at an extra point: j's image
    across = np.flatnonzero(np.any(table["shift"] != 0, axis=1))
    image_points = run.pos[i[across]] + table["branch"][across]
    ends = j.copy()
    ends[across] = n + np.arange(len(across))
    box_points, box_type, box_cells = _cell_box(run.cell_matrix(), dim)
    first_corner = n + len(across)
    shapes = particle_outlines(run) if outlines and dim == 2 else []
    first_outline = first_corner + len(box_points)
    points = np.vstack([run.pos, image_points, box_points, *(w for _, w in shapes)])
    if dim == 2:
        points[:, 2] = 0.0
    total = len(points)

    def per_point(values, fill=0.0):
        values = np.asarray(values, dtype=np.float64)
        out = np.full((total, *values.shape[1:]), fill, dtype=np.float64)
        out[:n] = values
        return out

    coordination = np.bincount(i, minlength=n) + np.bincount(j, minlength=n)
    particle = np.full(total, -1, dtype=np.int64)
    particle[:n] = np.arange(n)
    particle[n:first_corner] = j[across]
    # the outlines' points, grouped into one polygon block per point count
    by_count: dict[int, list] = {}
    start = first_outline
    for p, world in shapes:
        k = len(world)
        particle[start : start + k] = p
        by_count.setdefault(k, []).append(np.arange(start, start + k))
        start += k
    point_data = {
        "radius": per_point(run.radius),
        "orientation": per_point(run.orient[:, :1] if dim == 2 else run.orient[:, :4]),
        "velocity": per_point(run.vel),
        "spin": per_point(run.omega),
        "coordination": per_point(coordination),
        "particle": particle,
    }
    for k, axis in enumerate(body_axes(run.orient, dim), start=1):
        point_data[f"axis{k}"] = per_point(axis)
    if dim == 2:
        point_data["orientation"] = point_data["orientation"][:, 0]
    blocks = [("vertex", np.arange(n)[:, None])]
    kinds = [np.full(n, KIND_PARTICLE)]
    if m:
        blocks.append(("line", np.stack([i, ends], axis=1)))
        kinds.append(np.full(m, KIND_CONTACT))
    blocks.append((box_type, box_cells + first_corner))
    kinds.append(np.full(1, KIND_CELL))
    for rows in by_count.values():
        blocks.append(("polygon", np.array(rows)))
        kinds.append(np.full(len(rows), KIND_OUTLINE))

    def per_cell(values, width=None):
        shape = () if width is None else (width,)
        out = []
        for cell_type, cells in blocks:
            if cell_type == "line":
                out.append(np.asarray(values, dtype=np.float64).reshape(m, *shape))
            else:
                out.append(np.zeros((len(cells), *shape)))
        return out

    cell_data = {
        "kind": [k.astype(np.int64) for k in kinds],
        "fn": per_cell(table["fn"]),
        "ft": per_cell(table["ft"], 3),
        "normal": per_cell(table["normal"], 3),
        "sliding": per_cell(table["sliding"].astype(np.float64)),
        "i": per_cell(i.astype(np.float64)),
        "j": per_cell(j.astype(np.float64)),
    }
    return meshio.Mesh(points, blocks, point_data=point_data, cell_data=cell_data)


def write_pvd(path: Path, entries: list[tuple[float, str]]) -> None:
    """The ParaView collection: one DataSet (time, file relative to the .pvd) per entry."""
    root = ET.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
    collection = ET.SubElement(root, "Collection")
    for time, file in entries:
        ET.SubElement(collection, "DataSet", timestep=repr(float(time)), group="", part="0",
                      file=file)  # fmt: skip
    tmp = path.with_suffix(".pvd.tmp")
    ET.ElementTree(root).write(tmp, encoding="utf-8", xml_declaration=True)
    tmp.replace(path)  # a ParaView reading it never sees half a list


def read_pvd(path: str | Path) -> dict:
    """A ``.pvd``: ``{"timer": (k,) times, "files": [Path, …]}`` (files resolved)."""
    path = Path(path)
    root = ET.parse(path).getroot()
    sets = root.findall("./Collection/DataSet")
    return {
        "timer": np.array([float(s.get("timestep")) for s in sets]),
        "files": [path.parent / s.get("file") for s in sets],
    }


def read_vtk(path: str | Path) -> dict:
    """Read a file of this writer back: a ``.pvd`` (see :func:`read_pvd`) or a
    ``.vtu`` as ``{"points", point arrays…, "cells": {type: connectivity},
    "cell_<name>": cell arrays joined over the blocks…}``."""
    path = Path(path)
    if path.suffix == ".pvd":
        return read_pvd(path)
    mesh = _meshio().read(path)
    out: dict = {"points": mesh.points, "cells": {b.type: b.data for b in mesh.cells}}
    out.update(mesh.point_data)
    for name, blocks in mesh.cell_data.items():
        out[f"cell_{name}"] = np.concatenate([np.asarray(b) for b in blocks])
    return out


class VTKWriter(WriterPlugin):
    """Writes ``<name>_vtk/<name>_<iout>.vtu`` per output and keeps ``<name>.pvd`` current."""

    name = "vtk"

    def __init__(self) -> None:
        self._runs: dict[int, dict] = {}

    @hookimpl
    def oval_run_start(self, run) -> None:
        _meshio()  # a missing extra is one line before the run, not after it
        settings = run.scene.plugin_params.get("writer.vtk", {}) or {}
        every = settings.get("every", 1)
        if not isinstance(every, int) or isinstance(every, bool) or every < 1:
            raise PluginError(f'[plugin_params."writer.vtk"] every: expected an integer >= 1, '
                              f"got {every!r}")  # fmt: skip
        outlines = settings.get("outlines", True)
        if not isinstance(outlines, bool):
            raise PluginError(f'[plugin_params."writer.vtk"] outlines: expected true or false, '
                              f"got {outlines!r}")  # fmt: skip
        folder = Path(run.out_dir) / f"{run.scene.name}_vtk"
        folder.mkdir(parents=True, exist_ok=True)
        self._runs[id(run)] = {"folder": folder, "every": every, "outlines": outlines,
                               "entries": []}  # fmt: skip

    @hookimpl
    def oval_output(self, run, record: dict) -> None:
        state = self._runs.get(id(run))
        if state is None:
            raise RuntimeError("writer.vtk: oval_output called before oval_run_start")
        iout = int(record["iout"])
        if iout % state["every"]:
            return
        name = run.scene.name
        file = state["folder"] / f"{name}_{iout:06d}.vtu"
        _meshio().write(file, state_mesh(run, state["outlines"]), file_format="vtu")
        state["entries"].append((float(record["timer"]), f"{state['folder'].name}/{file.name}"))
        write_pvd(Path(run.out_dir) / f"{name}.pvd", state["entries"])

    @hookimpl
    def oval_run_end(self, run, summary: dict) -> None:
        self._runs.pop(id(run), None)
