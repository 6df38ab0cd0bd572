"""What a run leaves, as Python objects: ``Result`` and ``Snapshot``.

A ``Result`` comes from ``oval.run`` (records collected while the
run goes) or from ``read`` (a finished run's output folder or its HDF5
archive). Either way it offers the macro records as numpy arrays
(``Result.records``) and as an ``xarray.Dataset`` (``Result.macro``,
dimension ``record``, each variable with its meaning and units), the run
summary, the final state where known, and the micro snapshots of the
G-files or of the archive (``Result.snapshot``).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from oval_core.errors import InputError, OvalError

__all__ = ["MACRO_FIELDS", "Result", "Snapshot", "read", "records_dataset"]

#: meaning and units of every record key (units are those of the RunFile's
#: inputs: OVAL has none of its own; 2D stress is force per length)
MACRO_FIELDS = {
    "iout": ("output record number, from 0", "1"),
    "timer": ("simulated time", "time"),
    "istep": ("segment of the deformation-stress path (0: before the first)", "1"),
    "defout": ("F - I, the strain of the A- and B-files (shears are F12 ...)", "1"),
    "F": ("deformation gradient from the start of the run, upper triangular", "1"),
    "stress": ("average Cauchy stress, compression negative", "stress"),
    "knrgy": ("kinetic energy per initial volume", "energy/volume"),
    "pnrgy": ("elastic contact energy per initial volume", "energy/volume"),
    "ntacts": ("number of contacts", "1"),
    "chi1": ("mean unbalanced force / mean contact force", "1"),
    "chi2": ("mean unbalanced moment / (mean contact force x mean radius)", "1"),
    "chi3": ("contact-damping force / mean contact force", "1"),
    "chi4": ("body-damping force / mean contact force", "1"),
    "psi": ("stress-control deviation / mean stress", "1"),
    "viscbt": ("cumulative body-damping dissipation per initial volume", "energy/volume"),
    "viscct": ("cumulative contact-damping dissipation per initial volume", "energy/volume"),
    "slidet": ("cumulative frictional dissipation per initial volume", "energy/volume"),
    "work1t": ("cumulative boundary work per initial volume", "energy/volume"),
    "work_body": ("cumulative work of the body forces per initial volume", "energy/volume"),
    "xloops": ("mean relaxation loops per deformation step (algori 2)", "1"),
    "nupd": ("neighbour-list rebuilds so far", "1"),
    "ipt2": ("candidate pairs in the neighbour list", "1"),
    "sweep": ("mean ovoid contact sweeps (0 for other shapes)", "1"),
    "nslide": ("number of sliding contacts", "1"),
    "step_count": ("deformation steps taken so far", "1"),
    "energy_residual": ("relative residual of the energy balance since the start", "1"),
}
_TENSORS = ("defout", "F", "stress")


def records_dataset(records: dict[str, np.ndarray], attrs: dict | None = None):
    """An ``xarray.Dataset`` of record arrays (key → (N,) or (N, 3, 3)).

    Dimensions ``record`` (0 … N−1), ``row`` and ``col`` (1, 2, 3, as the
    manual writes components); ``timer`` is also a coordinate. Each
    variable carries ``description`` and ``units``; the plugins' extra
    columns (fabric, graph counts) carry ``group = "extra"``.
    """
    try:
        import xarray as xr
    except ImportError:
        raise OvalError(
            "Result.macro needs xarray: pip install 'oval[notebook]' (Result.records holds "
            "the same numbers as numpy arrays)"
        ) from None
    count = len(records["timer"])
    variables = {}
    for key, values in records.items():
        if key == "extra":
            continue
        values = np.asarray(values)
        meaning, units = MACRO_FIELDS.get(key, (key, "1"))
        dims = ("record", "row", "col") if values.ndim == 3 else ("record",)
        variables[key] = xr.Variable(dims, values, {"description": meaning, "units": units})
    for label, values in (records.get("extra") or {}).items():
        variables[label] = xr.Variable(
            ("record",), np.asarray(values), {"description": label, "units": "1", "group": "extra"}
        )
    coords = {"record": np.arange(count), "row": [1, 2, 3], "col": [1, 2, 3]}
    dataset = xr.Dataset(variables, coords=coords, attrs=dict(attrs or {}))
    return dataset.set_coords("timer")


def stack_records(records: Iterable[dict]) -> dict:
    """Record dicts (as ``oval_output`` gives them) → key → array over the records.

    A key that a record lacks is NaN (floats) or −1 (integers) there, as
    in the HDF5 archive."""
    records = list(records)
    keys: list[str] = []
    extras: list[str] = []
    for record in records:
        keys += [k for k in record if k != "extra" and k not in keys]
        extras += [k for k in (record.get("extra") or {}) if k not in extras]

    def column(get):
        values = [get(r) for r in records]
        sample = next((v for v in values if v is not None), 0.0)
        array = np.asarray(sample)
        fill = -1 if np.issubdtype(array.dtype, np.integer) else np.nan
        filled = [np.full(array.shape, fill) if v is None else np.asarray(v) for v in values]
        return np.array(filled, dtype=array.dtype if fill == -1 else np.float64)

    out = {key: column(lambda r, k=key: r.get(k)) for key in keys}
    out["extra"] = {
        label: column(lambda r, k=label: (r.get("extra") or {}).get(k)) for label in extras
    }
    return out


@dataclass
class Snapshot:
    """The micro data of one state (a G-file or an archive snapshot; docs/micro.md).

    ``particles``, ``contacts``, ``cell``, ``record``, ``energy``,
    ``fabric`` are dicts of numpy arrays as the G-file holds them
    (contacts: ``i``, ``j``, ``normal``, ``fn`` (compression positive),
    ``ft``, ``branch``, ``point``, ``sliding`` …); ``attrs`` the scalars
    (``timer``, ``segment``, ``d50`` …); ``graph`` the particle graph
    (2D). ``source`` is the file it was read from.
    """

    data: dict
    source: str = ""

    @property
    def attrs(self) -> dict:
        return self.data.get("attrs", {})

    @property
    def particles(self) -> dict:
        return self.data["particles"]

    @property
    def contacts(self) -> dict:
        return self.data["contacts"]

    @property
    def cell(self) -> dict:
        return self.data["cell"]

    @property
    def record(self) -> dict:
        return self.data.get("record", {})

    @property
    def graph(self):
        """The ``Graph`` of the state (2D), or None."""
        from oval_core.analysis import Graph

        arrays = self.data.get("graph")
        return None if arrays is None else Graph.from_arrays(arrays)


@dataclass
class Result:
    """The records, summary, final state and snapshots of one run.

    Attributes
    ----------
    name : str
        The run's core name (``B<name>`` …).
    out : Path
        The output folder.
    records : dict
        Record key → array over the output records: ``timer`` (N,),
        ``stress``/``defout``/``F`` (N, 3, 3), ``chi1`` … and ``extra``
        (label → (N,)). From a B-file only its fields.
    summary : dict
        ``wall_time`` (s), ``steps``, ``deformation_steps``,
        ``particle_steps_per_s`` (throughput), ``chi1``, ``chi2``, ``psi``,
        ``energy_residual``, ``stopped`` (None or why); what is known when
        read back.
    final : Snapshot or None
        The state at the end of the run (from ``oval.run``), or the
        last snapshot of an archive.
    final_assembly : Assembly or None
        The end state as an assembly, ready for ``write_dfile`` or a next
        scene (from ``oval.run``, or a ``D<name>`` end file).
    """

    name: str
    out: Path
    records: dict = field(repr=False)
    summary: dict = field(default_factory=dict)
    final_assembly: object = None
    dim: int = 2
    archive: Path | None = None
    _final: Snapshot | None = field(default=None, repr=False)
    #: makes the final snapshot when first asked (a finished run keeps its state)
    _final_from: Callable[[], Snapshot] | None = field(default=None, repr=False)
    _macro: object = field(default=None, repr=False)

    @property
    def final(self) -> Snapshot | None:
        """The state at the end of the run (made on first use), or the archive's last snapshot."""
        if self._final is None and self._final_from is not None:
            self._final, self._final_from = self._final_from(), None
        return self._final

    @property
    def macro(self):
        """The records as an ``xarray.Dataset`` (needs xarray: ``oval[notebook]``)."""
        if self._macro is None:
            attrs = {"name": self.name, "dim": self.dim, "stress_sign": "compression negative",
                     "strain": "F - I"}  # fmt: skip
            self._macro = records_dataset(self.records, attrs)
        return self._macro

    @property
    def bfile(self) -> Path:
        """The B-file of the run (where the scene wrote one)."""
        return self.out / f"B{self.name}"

    @property
    def gfiles(self) -> list[Path]:
        """The G-files in the output folder, in segment order."""
        return sorted(self.out.glob(f"G[0-9][0-9][0-9]{self.name}.h5"))

    @property
    def n_snapshots(self) -> int:
        if self.archive is not None:
            import h5py

            with h5py.File(self.archive, "r") as handle:
                return len(handle.get("snapshots", {}))
        return len(self.gfiles)

    def snapshot(self, index: int = 0) -> Snapshot:
        """Micro snapshot ``index`` (negative counts from the end): the archive's
        snapshots in the order written, otherwise the G-files in segment order.

        Raises
        ------
        OvalError
            When the run wrote none (set ``plot_file`` / ``iplot`` on a
            segment, or select ``writer.hdf5``), or ``index`` is out of range.
        """
        from oval_core.analysis import read_snapshot

        if self.archive is not None:
            import h5py

            with h5py.File(self.archive, "r") as handle:
                group = handle.get("snapshots", {})
                names = sorted(group)
                name = names[_pick(index, len(names), self.archive)]
                return Snapshot(read_snapshot(group[name]), f"{self.archive}:snapshots/{name}")
        gfiles = self.gfiles
        path = gfiles[_pick(index, len(gfiles), self.out)]
        import h5py

        with h5py.File(path, "r") as handle:
            return Snapshot(read_snapshot(handle), str(path))


def _pick(index: int, count: int, where) -> int:
    if count == 0:
        raise OvalError(f"{where}: the run wrote no micro snapshots; set plot_file=True "
                        "(iplot = 1) on a segment or select writer.hdf5")  # fmt: skip
    if not -count <= index < count:
        raise OvalError(f"{where}: snapshot {index} out of range; the run has {count}")
    return index % count


# ------------------------------------------------------------------ reading


def read(path: str | Path, name: str | None = None) -> Result:
    """Open a finished run: its HDF5 archive (``<name>.h5``) or its output folder.

    A folder is read from its archive when it holds one (every record key,
    the summary and the snapshots), otherwise from its B-file ``B<name>``
    (the B-file's fields) and its G-files. ``name`` picks the run where a
    folder holds several.

    Raises
    ------
    InputError
        For a path that holds no oval run.
    """
    path = Path(path)
    if path.is_file():
        return _read_archive(path)
    if not path.is_dir():
        raise InputError("no such file or folder", file=str(path))
    archives = [p for p in sorted(path.glob("*.h5")) if _is_archive(p)]
    if name is not None:
        archives = [p for p in archives if p.stem == name]
    if len(archives) == 1:
        return _read_archive(archives[0])
    bfiles = sorted(p for p in path.glob("B*") if _is_bfile(p))
    if name is not None:
        bfiles = [p for p in bfiles if p.name == f"B{name}"]
    if len(bfiles) != 1:
        found = ", ".join(p.name for p in [*archives, *bfiles]) or "none"
        raise InputError(f"expected one run (a B-file or an oval archive), found {found}"
                         + ("" if name else "; pass name=..."), file=str(path))  # fmt: skip
    return _read_bfile(bfiles[0])


def _is_bfile(path: Path) -> bool:
    """A text file whose first line is a B-file header (format 2 or 3, manual §10.2)."""
    if not path.is_file():
        return False
    try:
        with open(path, encoding="utf-8") as handle:
            head = handle.readline()
    except (OSError, UnicodeDecodeError):
        return False
    return head[:4].strip() in ("2", "3") and len(head.rstrip("\n")) >= 56


def _is_archive(path: Path) -> bool:
    import h5py

    try:
        with h5py.File(path, "r") as handle:
            return handle.attrs.get("format") == "oval-archive"
    except OSError:
        return False


def _read_bfile(path: Path) -> Result:
    # the B-file's reader is the writer plugin's: one layout, two directions
    import importlib

    from oval_core.registry import Registry

    plugin = Registry().load("writer", "bfile")
    reader = importlib.import_module(type(plugin).__module__).read_bfile
    try:
        records = reader(path)
    except ValueError as exc:
        raise InputError(str(exc), file=str(path)) from None
    header_format = _bfile_dim(path)
    name = path.name[1:]
    records["iout"] = np.arange(len(records["timer"]))
    records["extra"] = {}
    return Result(name=name, out=path.parent, records=records, dim=header_format,
                  final_assembly=_end_assembly(path.parent, name))  # fmt: skip


def _bfile_dim(path: Path) -> int:
    with open(path, encoding="utf-8") as handle:
        head = handle.readline()[:4].strip()
    return 3 if head == "3" else 2


def _end_assembly(folder: Path, name: str):
    end = folder / f"D{name}"
    if not end.is_file():
        return None
    from oval_core.formats.dfile import read_dfile

    return read_dfile(end)


def _read_archive(path: Path) -> Result:
    import h5py

    from oval_core.analysis import read_snapshot

    if not _is_archive(path):
        raise InputError("not an oval archive (root attribute format != 'oval-archive')",
                         file=str(path))  # fmt: skip
    with h5py.File(path, "r") as handle:
        attrs = {k: (v.item() if isinstance(v, np.generic) else v) for k, v in handle.attrs.items()}
        records: dict = {"extra": {}}
        for key, item in handle["macro"].items():
            if key in ("row", "col", "record"):
                continue
            if isinstance(item, h5py.Group):
                records["extra"] = {k: v[()] for k, v in item.items()}
            else:
                records[key] = item[()]
        snapshots = sorted(handle.get("snapshots", {}))
        final = None
        if snapshots:
            final = Snapshot(read_snapshot(handle["snapshots"][snapshots[-1]]),
                             f"{path}:snapshots/{snapshots[-1]}")  # fmt: skip
    summary = {k[len("summary_") :]: v for k, v in attrs.items() if k.startswith("summary_")}
    status = str(attrs.get("status", ""))
    summary["stopped"] = status[len("stopped: ") :] if status.startswith("stopped") else None
    name = str(attrs.get("name", path.stem))
    return Result(name=name, out=path.parent, records=records, summary=summary, _final=final,
                  final_assembly=_end_assembly(path.parent, name), dim=int(attrs.get("dim", 2)),
                  archive=path)  # fmt: skip
