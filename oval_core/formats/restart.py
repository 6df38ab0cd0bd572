"""Binary start and restart files: E-files and C-files (manual §8.1.7–8, §8.2.7).

OVAL's binary files were Fortran unformatted records, not portable between
machines (§14 item 5). oval writes them as HDF5 (h5py), which any platform
reads, keeping OVAL's names:

* ``E<RunFile>`` (``iend = 2``; read with ``istart = 2``): the particle
  arrangement, the same information as a D-file, at full precision.
* ``C<RunFile>`` (``iend = 3``), ``C<iii>-<RunFile>`` (``idump = 1`` at the end
  of segment iii; read with ``istart = 3``): everything needed to continue
  exactly — positions, velocities, orientations, the contact list with its
  history, the cell and F, the control targets and servo state, accumulated
  energies, time and counters. A run restarted from a C-file with the same
  RunFile continues bit for bit as if it had not stopped.

Files are written to a temporary name and renamed, so a crash never leaves a
half-written restart file.
"""

from __future__ import annotations

import os
from pathlib import Path

import h5py
import numpy as np

from oval_core.errors import InputError
from oval_core.kernels.slots import I_LOOP, I_SINCE_BUILD
from oval_core.scene import Assembly

FORMAT = "oval-restart-1"

#: the Run attributes a C-file carries, all numpy arrays
STATE_ARRAYS = (
    "pos", "vel", "omega", "orient", "force", "torque", "stress", "stiff",
    "F", "Fdot", "F_build", "target", "ctrl_mask", "ctrl_rate", "fpar", "ipar", "acc",
    "start", "nb_j", "nb_k", "hist", "cfn", "cft", "cnorm", "carm", "cflag",
)  # fmt: skip
#: scalars of the run
STATE_SCALARS = ("n_candidates", "nupd", "iout", "step_count", "V0", "pnrgy0", "knrgy0", "dt",
                 "rho", "istep", "damping_overlap")  # fmt: skip
#: where the run stood on its path, for ``oval run --resume``: the deformation
#: steps since the last output record, whether segment ``istep`` was complete,
#: and whether the state may be resumed at all (not a blow-up's last good state).
#: Files written before these existed read them as "at a segment end".
RESUME_SCALARS = {"since_output": 0, "segment_complete": 1, "resumable": 1}
#: arrays a C-file carries beside STATE_ARRAYS (the control plugin's
#: parameters, the reference cell, which rigid walls may have widened when the
#: run started); older files lack them
OPTIONAL_ARRAYS = ("cparams", "H0")
#: the rigid walls' state (``run.walls``): the planes, each particle-wall
#: entry's tangential history and contact flag, each wall's force and the
#: moments' stress; stored as ``walls_<name>``, empty (w = 0) for a periodic run
WALL_ARRAYS = ("plane", "hist", "flag", "force", "work_stress")
#: the boundary plugin's own state: what its ``restart_arrays(run)`` returns,
#: stored as ``boundary_<name>`` beside the boundary's name (``boundary``);
#: a read C-file holds them as ``restart["boundary_arrays"]`` (none in older
#: files, and for boundaries that keep nothing beyond the core's arrays)
BOUNDARY_PREFIX = "boundary_"


def _atomic(path: Path, write) -> Path:
    """Write an HDF5 file whole or not at all. The file is made in memory and
    written to disk by plain file I/O under a temporary name, then renamed: a
    disk that fills up is one OSError (the HDF5 library, failing a write of
    its own, could crash the process) and leaves neither a half file nor the
    temporary one."""
    import io

    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    buffer = io.BytesIO()
    with h5py.File(buffer, "w") as h5:
        write(h5)
    try:
        with open(tmp, "wb") as handle:
            handle.write(buffer.getbuffer())
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def _write_assembly(group, assembly: Assembly) -> None:
    group.attrs["kshape"] = assembly.kshape
    if assembly.shape:
        group.attrs["shape"] = assembly.shape  # the registered name (any shape, OVAL's too)
    group.attrs["dim"] = assembly.dim
    group.attrs["source"] = str(assembly.source)
    if assembly.beta is not None:
        group.attrs["beta"] = float(assembly.beta)
    group["xcell"] = np.asarray(assembly.xcell, dtype=float)
    group["shape_params"] = np.asarray(assembly.shape_params, dtype=float)
    group["positions"] = np.asarray(assembly.positions, dtype=float)
    group["orientations"] = np.asarray(assembly.orientations, dtype=float)


def _shape_of(group, path, shape: str | None = None) -> str:
    """The shape plugin an HDF5 start file's particles are of: its ``shape``
    attribute (files written before it existed: OVAL's kshape 1–5), checked
    to be installed, else InputError naming the plugin to install."""
    from oval_core.formats.dfile import require_shape_plugin
    from oval_core.scene import KSHAPE_PLUGINS

    kshape = int(group.attrs["kshape"])
    name = shape or str(group.attrs.get("shape", "") or "") or KSHAPE_PLUGINS.get(kshape, "")
    if not name:
        raise InputError(f"kshape {kshape} is none of OVAL's (1-5) and the file names no shape "
                         "plugin", file=str(path), field="kshape")  # fmt: skip
    require_shape_plugin(name, file=str(path))
    return name


def _read_assembly(group, path, shape: str | None = None) -> Assembly:
    return Assembly(
        kshape=int(group.attrs["kshape"]),
        shape=_shape_of(group, path, shape),
        dim=int(group.attrs["dim"]),
        xcell=group["xcell"][()],
        shape_params=group["shape_params"][()],
        positions=group["positions"][()],
        orientations=group["orientations"][()],
        beta=float(group.attrs["beta"]) if "beta" in group.attrs else None,
        source=str(path),
    )


def write_efile(path, assembly: Assembly) -> Path:
    """An E-file: the arrangement of a D-file, in HDF5."""

    def write(h5):
        h5.attrs["format"] = FORMAT
        h5.attrs["kind"] = "E"
        _write_assembly(h5.create_group("assembly"), assembly)

    return _atomic(path, write)


def capture(run, resumable: bool = True) -> dict:
    """Copies of the state a C-file holds (to write later, e.g. after a blow-up).

    ``resumable`` is False for a state kept as the last good one before the
    numbers went bad: it starts new runs (istart = 3) but ``--resume``
    refuses it, as the same path from it would blow up again.
    """
    names = STATE_ARRAYS + tuple(n for n in OPTIONAL_ARRAYS if hasattr(run, n))
    scalars = {name: getattr(run, name) for name in STATE_SCALARS}
    for name, default in RESUME_SCALARS.items():
        scalars[name] = int(getattr(run, name, default))
    scalars["resumable"] = int(resumable)
    arrays = {name: np.array(getattr(run, name), copy=True) for name in names}
    walls = getattr(run, "walls", None)
    if walls is not None:
        arrays.update({f"walls_{name}": np.array(getattr(walls, name), copy=True)
                       for name in WALL_ARRAYS})  # fmt: skip
    keep = getattr(run.boundary, "restart_arrays", None)
    if keep is not None:
        arrays.update({BOUNDARY_PREFIX + name: np.array(value, copy=True)
                       for name, value in keep(run).items()})  # fmt: skip
    return {"arrays": arrays, "scalars": scalars}


def _source(run) -> dict:
    """The attributes that say which scene a C-file continues."""
    import json

    scene = run.scene
    # runfile: the RunFile, or the TOML scene (which names its StartFile)
    source = {"runfile": "", "startfile": "", "name": str(scene.name)}
    for key in ("runfile", "startfile"):
        value = str(getattr(scene, key, "") or "")
        source[key] = str(Path(value).resolve()) if value else ""
    source["plugins"] = json.dumps(scene.plugins, sort_keys=True)
    source["scene_digest"] = scene_digest(scene)
    return source


def scene_digest(scene) -> str:
    """A digest of the files that define a scene's path (RunFile or TOML scene):
    a resumed run refuses a path that changed since the restart file was written."""
    import hashlib

    digest = hashlib.sha256()
    value = getattr(scene, "runfile", "") or ""
    if value and Path(value).is_file():
        digest.update(Path(value).read_bytes())
    return digest.hexdigest()


def write_cfile(path, run, state: dict | None = None) -> Path:
    """A C-file of ``run``'s present state, or of a ``state`` from :func:`capture`."""
    if state is None:
        state = capture(run)

    def write(h5):
        h5.attrs["format"] = FORMAT
        h5.attrs["kind"] = "C"
        h5.attrs["shape"] = run.shape.name
        h5.attrs["contact"] = run.contact.name
        h5.attrs["boundary"] = run.boundary.name
        for key, value in _source(run).items():
            h5.attrs[f"source_{key}"] = value
        _write_assembly(h5.create_group("assembly"), run.scene.assembly)
        group = h5.create_group("state")
        for name, value in state["arrays"].items():
            group[name] = value
        for name, value in state["scalars"].items():
            group.attrs[name] = value

    return _atomic(path, write)


def _open(path, kind: str):
    path = Path(path)
    if not path.exists():
        raise InputError("file not found", file=str(path))
    try:
        h5 = h5py.File(path, "r")
    except OSError as exc:
        raise InputError(
            f"not an HDF5 {kind}-file written by oval ({exc}); istart = 1 reads text D-files",
            file=str(path),
        ) from exc
    if h5.attrs.get("format") != FORMAT:
        h5.close()
        raise InputError(f"not an oval {kind}-file (format {FORMAT} expected)", file=str(path))
    return h5


def read_efile(path) -> Assembly:
    """The arrangement of an E-file (or of a C-file)."""
    with _open(path, "E") as h5:
        return _read_assembly(h5["assembly"], path)


def read_cfile(path) -> dict:
    """A C-file: ``{"assembly": Assembly, "arrays": {...}, "scalars": {...}, ...}``."""
    with _open(path, "C") as h5:
        if h5.attrs.get("kind") != "C":
            raise InputError("an E-file holds no run state; use istart = 2 for it",
                             file=str(path), field="istart")  # fmt: skip
        state = h5["state"]
        arrays = {name: state[name][()] for name in STATE_ARRAYS}
        arrays.update({name: state[name][()] for name in OPTIONAL_ARRAYS if name in state})
        arrays.update({f"walls_{name}": state[f"walls_{name}"][()] for name in WALL_ARRAYS
                       if f"walls_{name}" in state})  # fmt: skip
        boundary_arrays = {name[len(BOUNDARY_PREFIX):]: state[name][()] for name in state
                           if name.startswith(BOUNDARY_PREFIX)}  # fmt: skip
        scalars = {name: state.attrs[name].item() for name in STATE_SCALARS}
        for name, default in RESUME_SCALARS.items():
            scalars[name] = int(state.attrs[name]) if name in state.attrs else default
        source = {key[len("source_"):]: str(value) for key, value in h5.attrs.items()
                  if key.startswith("source_")}  # fmt: skip
        shape = str(h5.attrs["shape"])  # the plugin the run used
        return {
            "assembly": _read_assembly(h5["assembly"], path, shape),
            "shape": shape,
            "contact": str(h5.attrs["contact"]),
            # "" in files written before the boundary's name was kept
            "boundary": str(h5.attrs.get("boundary", "")),
            "arrays": arrays,
            "boundary_arrays": boundary_arrays,
            "scalars": scalars,
            "source": source,
            "path": str(path),
            "resume": False,
        }


def _restore_walls(run, restart: dict) -> dict:
    """Put the C-file's wall state into ``run.walls`` and return the other
    arrays. The walls are made once, when a run starts (docs/boundaries.md),
    so the C-file's run and this one have the same walls: a C-file without
    them (a periodic run's, or one written before they were kept) cannot
    continue a walled run, nor a walled run's C-file a periodic one."""
    arrays = {name: value for name, value in restart["arrays"].items()
              if not name.startswith("walls_")}  # fmt: skip
    saved = {name[len("walls_"):]: value for name, value in restart["arrays"].items()
             if name.startswith("walls_")}  # fmt: skip
    walls = run.walls
    here = walls.plane.shape[0]
    there = saved["plane"].shape[0] if "plane" in saved else 0
    if here != there:
        raise InputError(
            f"the C-file was written by a run with {there} rigid wall(s), this run has {here}: "
            "walls are made when a run starts, so a restart keeps them; to put walls into (or "
            "take them out of) that state, end its run with iend = 2 and start from the "
            "E-file (istart = 2)", file=restart["path"], field="istart",
        )  # fmt: skip
    if here:
        for name in WALL_ARRAYS:
            value = saved[name]
            target = getattr(walls, name)
            if value.shape != target.shape:
                raise InputError(f"the C-file's walls_{name} is {value.shape}, this run's "
                                 f"{target.shape}", file=restart["path"])  # fmt: skip
            target[...] = value  # in place: the kernel state holds these arrays
    return arrays


def check_boundary(run, restart: dict) -> None:
    """Refuse a C-file whose boundary kept state of its own (platens, say)
    for a run of another boundary; called as soon as the run has chosen its
    boundary, before anything is built from the file."""
    there = restart.get("boundary", "")
    if restart.get("boundary_arrays") and there != run.boundary.name:
        raise InputError(
            f"the C-file was written by a run with boundary.{there}, which kept its own state "
            f"there; this run has boundary.{run.boundary.name}, which cannot continue it",
            file=restart["path"], field="istart",
        )  # fmt: skip


def _restore_boundary(run, restart: dict) -> None:
    """Hand the boundary plugin the state it saved (its ``restore_arrays``)."""
    check_boundary(run, restart)
    saved = restart.get("boundary_arrays", {})
    give_back = getattr(run.boundary, "restore_arrays", None)
    if give_back is not None:
        give_back(run, saved)


def restore(run, restart: dict) -> None:
    """Put a C-file's state into a freshly built ``run`` of the same assembly.

    By default (OVAL's istart = 3) the RunFile is the new run's path: its
    segments start from this state, each with its own targets. With
    ``restart["resume"]`` (``oval run --resume``) the run continues the path
    it came from at the segment and step it stopped at: the whole parameter
    and counter blocks, the control targets with the servo's integral terms
    and the control parameters come back as they were.
    """
    arrays = restart["arrays"]
    if arrays["pos"].shape != run.pos.shape:
        raise InputError(
            f"the C-file holds {arrays['pos'].shape[0]} particles, the run {run.n}",
            file=restart["path"],
        )
    if restart["shape"] != run.shape.name or restart["contact"] != run.contact.name:
        raise InputError(
            f"the C-file was written with shape.{restart['shape']} and "
            f"contact.{restart['contact']}; this run selects shape.{run.shape.name} and "
            f"contact.{run.contact.name}",
            file=restart["path"],
        )
    arrays = _restore_walls(run, restart)
    _restore_boundary(run, restart)
    hist = arrays.get("hist")
    if hist is not None and hist.shape[1] < run.hist.shape[1]:
        # written before the shape kept geometry history (its columns sit before
        # the core's last): they start empty, a cold start of each contact
        missing = np.zeros((hist.shape[0], run.hist.shape[1] - hist.shape[1]))
        arrays["hist"] = np.concatenate([hist[:, :-1], missing, hist[:, -1:]], axis=1)
    resume = bool(restart.get("resume"))
    for name, value in arrays.items():
        if resume:
            setattr(run, name, np.ascontiguousarray(value))
            continue
        if name in ("fpar", "cparams"):
            continue  # derived from the RunFile and the segment
        if name == "ipar":
            # only the counters that carry over: steps since the neighbour
            # build and the cycle within the deformation step
            run.ipar[I_SINCE_BUILD] = value[9]
            run.ipar[I_LOOP] = value[10]
            continue
        setattr(run, name, np.ascontiguousarray(value))
    scalars = restart["scalars"]
    for name in ("n_candidates", "nupd", "iout", "step_count", "V0", "pnrgy0", "knrgy0",
                 "damping_overlap"):  # fmt: skip
        setattr(run, name, scalars.get(name, 0.0))
    run.restarted_after_segment = int(scalars["istep"])
    run.resume_point = None
    if resume:
        run.istep = int(scalars["istep"])
        run.since_output = int(scalars["since_output"])
        run.segment_complete = bool(scalars["segment_complete"])
        # the writers keep the records the stopped run wrote up to this state
        run.resume_records = int(scalars["iout"])
        run.resume_point = (run.istep, run.segment_complete)
