"""One state as nested arrays (:func:`snapshot`) and its HDF5 form
(:func:`write_snapshot`, :func:`read_snapshot`): what G-files and the run
archive hold and what plots read."""

from __future__ import annotations

import numpy as np

from oval_core.analysis.contacts import contact_table
from oval_core.analysis.fabric import fabric
from oval_core.analysis.graph import particle_graph

SNAPSHOT_FORMAT = "oval-snapshot"
SNAPSHOT_VERSION = 1


def quaternion_rotation_vector(q: np.ndarray) -> np.ndarray:
    """(n, 3) rotation vectors (axis × angle, radians, angle in [0, π]) of unit quaternions
    (w, x, y, z)."""
    q = np.asarray(q, dtype=np.float64)
    q = np.where(q[:, :1] < 0.0, -q, q)
    vector = q[:, 1:4]
    sine = np.linalg.norm(vector, axis=1)
    angle = 2.0 * np.arctan2(sine, q[:, 0])
    scale = np.where(sine > 0.0, angle / np.where(sine > 0.0, sine, 1.0), 2.0)
    return vector * scale[:, None]


def snapshot(run, *, graph: bool = True) -> dict:
    """One state of a run as nested dicts of numpy arrays (the G-file schema).

    Groups: ``particles``, ``contacts`` (the :func:`contact_table` plus the
    model history ``hist``), ``cell``, ``record`` (the macro record of
    :meth:`~oval_core.run.Run.macro`, its ``extra`` a sub-group), ``energy``
    (the cumulative totals), ``fabric``, in 2D with ``graph``, ``graph``
    (the :class:`Graph` arrays) and, with rigid walls, ``walls`` (their
    planes and forces and every particle-wall contact: the boundary
    plugin's ``wall_snapshot``), with boundary particles ``boundary``
    (``particle``, ``periodic`` and the arrays of the boundary plugin's
    ``boundary_snapshot``). The key ``attrs`` of any dict holds its
    scalar attributes. docs/micro.md documents every array.
    """
    import oval_core

    table = contact_table(run)
    record = run.macro()
    extra = record.pop("extra", {}) or {}
    fab = fabric(table, run.n, run.dim)
    shape = run.shape
    particles = {
        "pos": run.pos.copy(),
        "orient": run.orient.copy(),
        "vel": run.vel.copy(),
        "omega": run.omega.copy(),
        "radius": run.radius.copy(),
        "bound_radius": run.bound_r.copy(),
        "volume": np.asarray(run.shape_data.volume, dtype=np.float64).copy(),
        "mass": run.mass.copy(),
        "shape_params": run.params_block.copy(),
    }
    if run.dim == 3:
        particles["rotation_vector"] = quaternion_rotation_vector(run.orient)
    if hasattr(shape, "fb_columns"):
        particles["fb_columns"] = np.asarray(shape.fb_columns(run.shape_data), dtype=np.float64)
    contacts = {key: value for key, value in table.items()}
    contacts["hist"] = run.hist[table["entry"]].copy()
    # per-contact dissipation arrays, where a core version keeps them
    for name in ("cslide", "cdiss", "cslip"):
        values = getattr(run, name, None)
        if values is not None:
            contacts[name] = np.asarray(values)[table["entry"]].copy()
    tstar_column = getattr(run.contact, "tstar_column", None)
    if tstar_column is not None:
        contacts["tstar"] = run.hist[table["entry"], int(tstar_column)].copy()
    H = run.cell_matrix()
    cell = {
        "H0": run.H0.copy(),
        "F": run.F.copy(),
        "Fdot": run.Fdot.copy(),
        "H": H,
        "L": run.Fdot @ np.linalg.inv(run.F),
        "stress": np.asarray(record["stress"]).copy(),
        "attrs": {"volume": run.cell_volume(), "V0": float(run.V0)},
    }
    energy = {key: float(record[key]) for key in
              ("work1t", "slidet", "viscbt", "viscct", "knrgy", "pnrgy")}  # fmt: skip
    energy["acc"] = run.acc.copy()
    energy["attrs"] = {"per": "initial cell volume V0 (acc is raw, not divided)"}
    record_group = {}
    for key, value in record.items():
        record_group[key] = np.asarray(value)
    if extra:
        record_group["extra"] = {key: np.asarray(value) for key, value in extra.items()}
    fabric_group = {k: v for k, v in fab.items()}
    beta = run.scene.assembly.beta
    attrs = {
        "format": SNAPSHOT_FORMAT,
        "format_version": SNAPSHOT_VERSION,
        "oval_version": oval_core.__version__,
        "name": run.scene.name,
        "dim": int(run.dim),
        "n": int(run.n),
        "shape": shape.name,
        "kshape": int(shape.kshape),
        "beta": float(beta) if beta is not None else 0.0,
        "contact": run.contact.name,
        "imodel": int(getattr(run.contact, "imodel", 0)),
        "kn": float(run.params.kn),
        "kratio": float(run.params.kratio),
        "frict": float(run.params.frict),
        "dt": float(run.dt),
        "timer": float(record["timer"]),
        "step": int(run.cycles),
        "step_count": int(run.step_count),
        "segment": int(run.istep),
        "iout": int(record["iout"]),
        "d50": float(run.d50()),
        "stress_sign": "compression negative",
        "force_convention": "force on j = fn*normal + ft; normal outward from i",
    }
    snap = {
        "attrs": attrs,
        "particles": particles,
        "contacts": contacts,
        "cell": cell,
        "record": record_group,
        "energy": energy,
        "fabric": fabric_group,
    }
    walls = getattr(run, "walls", None)
    if walls is not None and walls.plane.shape[0] and hasattr(run.boundary, "wall_snapshot"):
        # rigid walls (docs/boundaries.md); a periodic run's snapshot has no such group
        snap["walls"] = run.boundary.wall_snapshot(run)
    marked = getattr(run.boundary, "boundary_particles", None)
    if marked is not None:
        # boundary particles (external-particle platens): which, and which directions
        # keep periodic images; a periodic run's snapshot has no such group
        snap["boundary"] = {"particle": np.asarray(marked(run), dtype=bool),
                            "periodic": np.asarray(run.periodic, dtype=np.int64)}  # fmt: skip
        own = getattr(run.boundary, "boundary_snapshot", None)
        if own is not None:
            # the boundary's own arrays (a membrane's segments, the sets' numbers)
            snap["boundary"].update(own(run))
    if run.dim == 2 and graph:
        g = particle_graph(run, cell=H)
        arrays = g.to_arrays()
        arrays["attrs"] = {
            "n_vertices": g.n_vertices,
            "n_edges": g.n_edges,
            "n_faces": g.n_faces,
            "euler_characteristic": g.euler_characteristic(),
            "effective_void_ratio": g.effective_void_ratio(),
        }
        arrays["face_area"] = g.face_areas()
        snap["graph"] = arrays
    return snap


def write_snapshot(group, snap: dict) -> None:
    """Write a :func:`snapshot` into an h5py group (nested dicts become groups;
    ``attrs`` become attributes)."""
    for key, value in snap.items():
        if key == "attrs":
            for name, item in value.items():
                group.attrs[name] = item
        elif isinstance(value, dict):
            write_snapshot(group.require_group(key), value)
        else:
            array = np.asarray(value)
            is_bool = array.dtype == bool
            if is_bool:
                array = array.astype(np.uint8)  # HDF5 has no boolean type
            if array.ndim and array.size > 64:
                dataset = group.create_dataset(key, data=array, compression="gzip", shuffle=True)
            else:
                dataset = group.create_dataset(key, data=array)
            if is_bool:
                dataset.attrs["bool"] = 1


def read_snapshot(group) -> dict:
    """Read back what :func:`write_snapshot` wrote: nested dicts of arrays,
    scalars as Python/numpy scalars, attributes under ``attrs``."""
    import h5py

    out: dict = {}
    attrs = {}
    for name, value in group.attrs.items():
        if isinstance(value, bytes):
            value = value.decode()
        elif isinstance(value, np.generic):
            value = value.item()
        attrs[name] = value
    if attrs:
        out["attrs"] = attrs
    for key, item in group.items():
        if isinstance(item, h5py.Group):
            out[key] = read_snapshot(item)
        else:
            value = item[()]
            if item.attrs.get("bool", 0):
                value = np.asarray(value, dtype=bool)
            out[key] = value
    return out
