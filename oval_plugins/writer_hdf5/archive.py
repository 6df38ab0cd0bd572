"""writer.hdf5: one HDF5 archive of a run, ``<name>.h5`` (schema: docs/hdf5-schema.md).

* ``/macro``: the time series of every ``oval_output`` record, one resizable
  dataset per record key (scalars (N,), 3×3 arrays (N, 3, 3)), the extra
  columns of other plugins in ``/macro/extra``. Dimension scales ``record``,
  ``row`` and ``col`` name the axes, so xarray (h5netcdf engine) reads the
  group as a Dataset.
* ``/snapshots/<index>``: micro snapshots (:func:`oval_core.analysis.snapshot`,
  the G-file schema), at the start of each segment with ``imicro`` or
  ``iplot`` set, and every K-th output record when the scene sets
  ``plugin_params["writer.hdf5"]["snapshot_every"] = K``.

The file is flushed after every record and snapshot, so a run that stops
loses nothing written. Its root attribute ``status`` is ``running`` until
the run ends (``finished``, or the error message).
"""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np

from oval_core.api import (
    MACRO_FIELDS,
    WriterPlugin,
    hookimpl,
    read_snapshot,
    snapshot,
    write_snapshot,
)
from oval_core.api import __version__ as oval_version

ARCHIVE_FORMAT = "oval-archive"
ARCHIVE_VERSION = 1
CHUNK = 256

#: description and units of the record keys: the Result's own table, so an
#: archive and ``oval.read`` say the same of each quantity
DESCRIPTIONS = MACRO_FIELDS


def archive_path(run) -> Path:
    return Path(run.out_dir) / f"{run.scene.name}.h5"


class _Archive:
    """One open archive: the file, its record count and its datasets."""

    def __init__(self, run) -> None:
        self.path = archive_path(run)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        records = getattr(run, "resume_records", None)
        if records is not None and self.path.exists():
            self._reopen(run, int(records))
            return
        self.file = h5py.File(self.path, "w")
        self.count = 0
        self.snapshots = 0
        params = run.scene.params
        settings = run.scene.plugin_params.get("writer.hdf5", {}) or {}
        self.every = int(settings.get("snapshot_every", 0) or 0)
        attrs = self.file.attrs
        attrs["format"] = ARCHIVE_FORMAT
        attrs["format_version"] = ARCHIVE_VERSION
        attrs["oval_version"] = oval_version
        attrs["name"] = run.scene.name
        attrs["runfile"] = str(run.scene.runfile or "")
        attrs["startfile"] = str(run.scene.startfile or "")
        attrs["title"] = str(params.title)
        attrs["dim"] = int(run.dim)
        attrs["n"] = int(run.n)
        attrs["shape"] = run.shape.name
        attrs["kshape"] = int(run.shape.kshape)
        attrs["contact"] = run.contact.name
        attrs["imodel"] = int(getattr(run.contact, "imodel", 0))
        attrs["kn"] = float(params.kn)
        attrs["kratio"] = float(params.kratio)
        attrs["frict"] = float(params.frict)
        attrs["dt"] = float(run.dt)
        attrs["d50"] = float(run.d50())
        attrs["snapshot_every"] = self.every
        attrs["units"] = (
            "those of the RunFile and StartFile (OVAL is unit-free); 2D: unit thickness"
        )
        attrs["stress_sign"] = "compression negative"
        attrs["strain"] = "defout = F - I; shears as F12, F13, F23"
        attrs["status"] = "running"
        macro = self.file.create_group("macro")
        self.macro = macro
        self.extra = macro.create_group("extra")
        record = macro.create_dataset("record", shape=(0,), maxshape=(None,), dtype=np.int64,
                                      chunks=(CHUNK,))  # fmt: skip
        record.make_scale("record")
        record.attrs["description"] = "row number of the time series"
        for axis in ("row", "col"):
            scale = macro.create_dataset(axis, data=np.arange(1, 4, dtype=np.int64))
            scale.make_scale(axis)
            scale.attrs["description"] = f"{axis} of a 3x3 tensor, 1-based as in the manual"
        self.snap_group = self.file.create_group("snapshots")
        self.file.flush()

    def _reopen(self, run, records: int) -> None:
        """A resumed run (``oval run --resume``): keep the records and snapshots
        up to its restart state, drop those written after it, append."""
        self.file = h5py.File(self.path, "r+")
        self.macro = self.file["macro"]
        self.extra = self.macro["extra"]
        self.snap_group = self.file["snapshots"]
        self.count = min(records, int(self.macro["record"].shape[0]))
        for group in (self.macro, self.extra):
            for key, dataset in group.items():
                if isinstance(dataset, h5py.Dataset) and key not in ("row", "col"):
                    dataset.resize((self.count, *dataset.shape[1:]))
        for key in list(self.snap_group):
            if int(self.snap_group[key].attrs.get("record", -1)) >= self.count:
                del self.snap_group[key]
        self.snapshots = len(self.snap_group)
        settings = run.scene.plugin_params.get("writer.hdf5", {}) or {}
        self.every = int(settings.get("snapshot_every", 0) or 0)
        self.file.attrs["status"] = "running"
        self.file.flush()

    # ---- time series
    def _dataset(self, group, key: str, value):
        if key in group:
            return group[key]
        array = np.asarray(value)
        is_int = np.issubdtype(array.dtype, np.integer) or array.dtype == bool
        dtype = np.int64 if is_int else np.float64
        fill = -1 if is_int else np.nan
        shape = (self.count, *array.shape)
        dataset = group.create_dataset(key, shape=shape, maxshape=(None, *array.shape),
                                       dtype=dtype, chunks=(CHUNK, *array.shape),
                                       fillvalue=fill)  # fmt: skip
        dataset.dims[0].attach_scale(self.macro["record"])
        if array.shape == (3, 3):
            dataset.dims[1].attach_scale(self.macro["row"])
            dataset.dims[2].attach_scale(self.macro["col"])
        description, units = DESCRIPTIONS.get(key, ("extra column of a plugin", ""))
        dataset.attrs["description"] = description
        dataset.attrs["units"] = units
        return dataset

    def append(self, record: dict) -> None:
        row = self.count
        values = {key: value for key, value in record.items() if key != "extra"}
        extra = record.get("extra", {}) or {}
        targets = [(self.macro, key, value) for key, value in values.items() if value is not None]
        targets += [(self.extra, str(key), value) for key, value in extra.items()
                    if value is not None]  # fmt: skip
        # numbers only: a text value (none today) has no place in a numeric series
        targets = [t for t in targets if np.asarray(t[2]).dtype.kind in "biuf"]
        for group, key, value in targets:
            self._dataset(group, key, value)
        self.count += 1
        self.macro["record"].resize((self.count,))
        self.macro["record"][row] = row
        for group in (self.macro, self.extra):
            for key, dataset in group.items():
                if key in ("record", "row", "col") and group is self.macro:
                    continue
                if isinstance(dataset, h5py.Dataset):
                    dataset.resize((self.count, *dataset.shape[1:]))
        for group, key, value in targets:
            group[key][row] = np.asarray(value)
        self.file.flush()

    # ---- snapshots
    def add_snapshot(self, run, trigger: str, segment: int) -> None:
        group = self.snap_group.create_group(f"{self.snapshots:06d}")
        snap = snapshot(run)
        snap["attrs"]["trigger"] = trigger
        snap["attrs"]["segment_index"] = int(segment)
        # the /macro row of the same state (the last record written), -1 before any
        snap["attrs"]["record"] = int(self.count - 1)
        write_snapshot(group, snap)
        self.snapshots += 1
        self.file.flush()

    def close(self, summary: dict) -> None:
        stopped = summary.get("stopped")
        self.file.attrs["status"] = "finished" if stopped is None else f"stopped: {stopped}"
        for key in ("wall_time", "steps", "deformation_steps", "particle_steps_per_s",
                    "energy_residual"):  # fmt: skip
            if summary.get(key) is not None:
                self.file.attrs[f"summary_{key}"] = summary[key]
        self.file.close()


#: archives whose writes failed (kept alive until the process ends)
_UNWRITABLE: list = []


def _exit_before_hdf5_teardown() -> None:
    import os
    import sys

    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(3)


def _set_aside(path: Path) -> str:
    """A write failed half-way, so the archive's metadata may point past its
    end (h5py then opens it and fails on the first group it reads): it is
    renamed, so that ``oval.read`` of the folder falls back to the B-file and
    a resumed run starts a new archive. Says where it went."""
    kept = path.with_name(path.name + ".incomplete")
    try:
        path.replace(kept)  # a rename needs no room on the disk
    except OSError:
        return "it may be unreadable"
    return f"what it holds is kept as {kept.name}, which HDF5 may not open"


def _is_hdf5_release(exc_type, tb, where: str = "") -> bool:
    """An h5py object failing to release its id (a failed write left the
    file unwritable), not an error of the run."""
    import traceback

    frames = traceback.extract_tb(tb) if tb is not None else []
    return issubclass(exc_type, RuntimeError) and (
        "ObjectID.__dealloc__" in where or any("h5py/_objects" in f.filename for f in frames)
    )


def _quiet_hdf5_teardown() -> None:
    """After a failed write (a full disk), each h5py object that goes out of
    use (a dataset, a group) fails to release its id, and Cython printed two
    tracebacks for each ("Exception ignored in ... ObjectID.__dealloc__",
    through sys.excepthook and sys.unraisablehook) around the run's one-line
    message. Those, and only those, are left unsaid."""
    import sys

    if getattr(sys.unraisablehook, "_oval_hdf5", False):
        return
    unraisable_hook, except_hook = sys.unraisablehook, sys.excepthook

    def unraisable(info) -> None:
        where = f"{info.object!r} {info.err_msg or ''}"
        if not _is_hdf5_release(info.exc_type, info.exc_traceback, where):
            unraisable_hook(info)

    def excepthook(exc_type, value, tb) -> None:
        if not _is_hdf5_release(exc_type, tb):
            except_hook(exc_type, value, tb)

    unraisable._oval_hdf5 = True
    sys.unraisablehook, sys.excepthook = unraisable, excepthook


class HDF5Writer(WriterPlugin):
    """Writes the run archive ``<name>.h5`` (see the module docstring)."""

    name = "hdf5"

    def __init__(self) -> None:
        self._open: dict[int, _Archive] = {}

    @hookimpl
    def oval_run_start(self, run) -> None:
        _quiet_hdf5_teardown()
        try:
            self._open[id(run)] = _Archive(run)
        except (OSError, RuntimeError) as exc:
            self._failed(run, exc)

    def _failed(self, run, exc, archive=None) -> None:
        """A write the HDF5 library could not make (a full disk, a quota):
        stop using the archive and stop the run with one line. The library
        is not asked to write again, which could crash the process."""
        import atexit

        from oval_core.api import SimulationError

        archive = self._open.pop(id(run), archive)
        # HDF5 retries the failed flush when the file object is freed, which
        # crashes the interpreter as it shuts down: keep the object, and end
        # the process, once its output is out, before that (with the exit
        # status of a stopped run)
        _UNWRITABLE.append(archive)
        if len(_UNWRITABLE) == 1:
            atexit.register(_exit_before_hdf5_teardown)
        reason = str(exc).split("(")[-1].split(",")[0] if "error message" not in str(exc) else (
            str(exc).split("error message = ")[-1].split(",")[0].strip("'"))  # fmt: skip
        raise SimulationError(f"{archive_path(run)}: the archive could not be written "
                              f"({reason}); {_set_aside(archive_path(run))}; the A- and B-files "
                              "keep every whole record") from None  # fmt: skip

    @hookimpl
    def oval_output(self, run, record: dict) -> None:
        archive = self._open.get(id(run))
        if archive is None:
            raise RuntimeError("writer.hdf5: oval_output called before oval_run_start")
        try:
            archive.append(record)
            if archive.every and int(record["iout"]) % archive.every == 0:
                archive.add_snapshot(run, "every", int(record.get("istep", 0)))
        except (OSError, RuntimeError) as exc:
            self._failed(run, exc)

    @hookimpl
    def oval_segment_start(self, run, segment, index: int) -> None:
        archive = self._open.get(id(run))
        if archive is not None and (getattr(segment, "imicro", 0) or getattr(segment, "iplot", 0)):
            try:
                archive.add_snapshot(run, "segment_start", index)
            except (OSError, RuntimeError) as exc:
                self._failed(run, exc)

    @hookimpl
    def oval_run_end(self, run, summary: dict) -> None:
        archive = self._open.pop(id(run), None)
        if archive is not None:
            try:
                archive.close(summary)
            except (OSError, RuntimeError) as exc:  # the disk filled at the last write
                self._failed(run, exc, archive)


def read_archive(path: str | Path, snapshots: bool = True) -> dict:
    """The archive as nested dicts: ``attrs``, ``macro`` (key → array, ``extra`` a dict)
    and ``snapshots`` (index string → snapshot dict, as :func:`read_snapshot` gives)."""
    with h5py.File(path, "r") as handle:
        if handle.attrs.get("format") != ARCHIVE_FORMAT:
            raise ValueError(
                f"{path}: not an oval archive (attribute format != {ARCHIVE_FORMAT!r})"
            )
        out = {"attrs": {k: (v.item() if isinstance(v, np.generic) else v)
                         for k, v in handle.attrs.items()}}  # fmt: skip
        macro = {}
        for key, item in handle["macro"].items():
            if key in ("row", "col"):
                continue
            if isinstance(item, h5py.Group):
                macro[key] = {k: v[()] for k, v in item.items()}
            else:
                macro[key] = item[()]
        out["macro"] = macro
        if snapshots:
            out["snapshots"] = {k: read_snapshot(g) for k, g in handle["snapshots"].items()}
    return out
