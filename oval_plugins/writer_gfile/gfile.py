"""The G-files: one state of the assembly for the plots (manual §8.2.13, §17).

At the start of every segment with ``iplot = 1`` the writer leaves
``G<iii><name>.h5`` in the run's output folder: ``<iii>`` is the 3-digit
segment number, ``<name>`` the run's core name. OVAL's G-files were
unformatted binaries that only OVALPLOT could read; oval's are HDF5 (the
design's choice for the binary legacy files), holding one
:func:`oval_core.analysis.snapshot`: everything a plot of one state needs
(particle positions, orientations and shapes, contacts with forces, branch
vectors, normals and sliding, the cell, stress, D50, the fabric, the
cumulative energies, in 2D the particle graph with its DCEL and, with
rigid walls, the walls and their contacts). Rate plots difference two
G-files. The schema is in docs/micro.md (the walls in docs/formats.md).
"""

from __future__ import annotations

from pathlib import Path

import h5py

from oval_core.api import WriterPlugin, hookimpl, read_snapshot, snapshot, write_snapshot

GFILE_FORMAT = "oval-gfile"


def gfile_name(index: int, name: str) -> str:
    """``G005Load1.h5``: the G-file of segment ``index``."""
    return f"G{int(index):03d}{name}.h5"


def write_gfile(run, index: int, out_dir: str | Path | None = None) -> Path:
    """Write the G-file of segment ``index`` for the present state; return its path."""
    folder = Path(run.out_dir if out_dir is None else out_dir)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / gfile_name(index, run.scene.name)
    snap = snapshot(run)
    snap["attrs"]["file"] = GFILE_FORMAT
    snap["attrs"]["segment_file_index"] = int(index)
    tmp = path.with_suffix(".h5.tmp")
    with h5py.File(tmp, "w") as handle:
        write_snapshot(handle, snap)
    tmp.replace(path)  # a reader never sees half a file
    return path


def read_gfile(path: str | Path) -> dict:
    """A G-file as nested dicts of numpy arrays (groups → dicts, attributes under ``attrs``).

    ``data["particles"]["pos"]``, ``data["contacts"]["fn"]``,
    ``data["cell"]["F"]``, ``data["attrs"]["d50"]``; in 2D
    ``oval_core.analysis.Graph.from_arrays(data["graph"])`` rebuilds the graph.
    """
    with h5py.File(path, "r") as handle:
        data = read_snapshot(handle)
    if data.get("attrs", {}).get("file") != GFILE_FORMAT:
        raise ValueError(f"{path}: not an oval G-file (attribute file != {GFILE_FORMAT!r})")
    return data


class GFileWriter(WriterPlugin):
    """Writes a G-file at the start of each segment with ``iplot = 1``."""

    name = "gfile"

    @hookimpl
    def oval_segment_start(self, run, segment, index: int) -> None:
        if getattr(segment, "iplot", 0):
            write_gfile(run, index)
