"""The files ``oval plugin new`` writes, one template per kind (``string.Template``).

Each kind's files make a working plugin distribution: it installs with
``pip install -e``, oval finds it by its entry point, and its tests (the
conformance kit, :mod:`oval_core.testing`) pass as written. The geometry,
force law or output it starts from is the simplest correct one (a disk, a
linear spring with a Coulomb slider, a CSV of the records), to be replaced
by the author's own; the contract each function keeps is in its comments.

Placeholders: ``$name`` (the plugin name), ``$kind``, ``$key`` (kind.name),
``$package`` (the import name), ``$dist`` (the distribution name),
``$title`` (the name in words), ``$version`` (oval's).
"""

from __future__ import annotations

PYPROJECT = """\
[build-system]
requires = ["setuptools>=64"]
build-backend = "setuptools.build_meta"

[project]
name = "$dist"
version = "0.1.0"
description = "$title: a $kind plugin for oval"
readme = "README.md"
license = { text = "BSD-3-Clause" }
requires-python = ">=3.11"
# oval itself: install it first (pip install oval, or pip install -e <oval checkout>)
dependencies = ["oval>=$version", "numpy>=1.26", "numba>=0.59"]

[project.optional-dependencies]
test = ["pytest>=7"]

# The line that makes this a plugin: oval finds it by this entry point
# (kind.name = "module:object") without importing it, and imports it only
# when a scene selects $key.
[project.entry-points.oval]
"$key" = "$package:plugin"

[tool.setuptools]
packages = ["$package"]

[tool.pytest.ini_options]
testpaths = ["tests"]
pythonpath = ["."]

[tool.ruff]
line-length = 100
target-version = "py311"

[tool.ruff.lint]
select = ["E", "F", "W", "I", "B", "UP"]
"""

README = """\
# $dist

`$key`: $title, a $kind plugin for [oval](https://pypi.org/project/oval/).
Made by `oval plugin new $kind $name`.

    pip install -e .            # oval finds it: `oval plugins` lists $key
    pytest                      # the conformance checks of oval_core.testing

$usage

What to change: $what. The contract each function keeps is written beside
it; oval's plugin guide (docs/plugin-guide.md, "The numba kernel
contracts" and "Testing a plugin") says more. Keep the tests green: they
are the checks every oval plugin of this kind passes.
"""

# ------------------------------------------------------------------ shape

SHAPE_INIT = '''\
"""$key: $title, a shape plugin for oval.

As generated it is a disk (columns radius, x1, x2), so that it runs and
passes oval's conformance checks at once. Its D-files carry ``shape.$name``
on line 1 (``oval pack --shape $name`` writes one). Make it your shape: the
D-file columns it reads (``dfile_columns``, ``build``), the mass properties
(``build``), the geometry (``kernels.pair_contact``) and its outline for
plots (``outline``).
"""

from __future__ import annotations

import numpy as np
from oval_core.api import ShapeData, ShapePlugin

__version__ = "0.1.0"


class Shape(ShapePlugin):
    name = "$name"
    #: 0: files name this shape (``shape.$name`` on a D-file's line 1); one of
    #: OVAL's codes 1-5 only to read OVAL's own D-files of that kshape instead
    kshape = 0
    dim = 2
    kernel_module = "$package.kernels"
    #: the rotation integrator: "planar" (2D) or "isotropic" (3D, isotropic inertia)
    rotation = "planar"
    #: columns of a particle line in the D-file, and how many of them are orientation
    dfile_columns = 3
    orientation_columns = 0
    label = "$title"

    def validate(self, assembly) -> None:
        # bad input: InputError naming the file, the particle's line and the field
        self.require_positive(assembly, 0, "radius")

    def build(self, assembly) -> ShapeData:
        """The arrays the core and the kernel use, from the D-file's columns."""
        self.validate(assembly)
        radius = np.ascontiguousarray(assembly.shape_params[:, 0], dtype=np.float64)
        n = radius.size
        inertia = np.zeros((n, 3))
        inertia[:, 2] = 0.5 * radius**2  # a disk: I = m r^2 / 2, per unit mass
        return ShapeData(
            params=radius.reshape(n, 1).copy(),  # (n, P): what pair_contact reads
            orient=np.zeros((n, 4)),  # 2D: column 0 the angle (radians)
            bound_radius=radius.copy(),  # encloses the particle (neighbour search)
            volume=np.pi * radius**2,  # area in 2D; mass = rho * volume
            inertia_per_mass=inertia,  # principal moments / mass, body frame
            mean_radius=radius.copy(),  # the size D50 and chi2 use
        )

    def dfile_rows(self, data: ShapeData, positions: np.ndarray, orient: np.ndarray) -> np.ndarray:
        """The D-file particle lines of the present state (restart and end files)."""
        return np.column_stack([data.params[:, 0], positions[:, 0], positions[:, 1]])

    def outline(self, columns, beta: float, scale: float) -> tuple:
        """The body-frame outline the plots draw, from the Fb columns (half-width, ratio)."""
        return ("circle", float(columns[0]) * scale)


plugin = Shape()
'''

SHAPE_KERNELS = '''\
"""The numba kernels of $key (compiled into oval's step kernel).

A kernel module imports only numpy, numba, math and oval_core.kernels.*.
"""

import math

from numba import njit


@njit(cache=True)
def pair_contact(params, orient, i, j, bx, by, bz):
    """Whether and how particles i and j touch; ``b`` = centre of j's image − centre of i.

    Contract (docs/plugin-guide.md, "Shape"): return 12 values
    ``(touching, overlap, nx, ny, nz, arm_i x, y, z, arm_j x, y, z, rcurv)``:
    the overlap (> 0 when touching), the unit normal from i toward j, the
    arms from each centre to the contact point, and the radius of curvature
    the contact model uses. Swapping i and j (b → −b) must flip the normal
    and swap the arms; rotating both bodies rotates the answer (the kit
    checks both). No contact: False and zeros.
    """
    ri = params[i, 0]
    rj = params[j, 0]
    reach = ri + rj
    d2 = bx * bx + by * by
    if d2 >= reach * reach or d2 == 0.0:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    d = math.sqrt(d2)
    nx = bx / d
    ny = by / d
    overlap = reach - d
    arm_i = ri - 0.5 * overlap
    arm_j = rj - 0.5 * overlap
    return (
        True, overlap, nx, ny, 0.0,
        arm_i * nx, arm_i * ny, 0.0,
        -arm_j * nx, -arm_j * ny, 0.0,
        ri * rj / reach,
    )  # fmt: skip


@njit(cache=True)
def wall_contact(params, orient, i, nx, ny, nz, distance):
    """Particle i against a rigid wall whose unit normal n points into the
    assembly, its centre ``distance`` from the wall: (touching, penetration,
    arm x, y, z to the contact point, radius of curvature)."""
    r = params[i, 0]
    if distance >= r:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0
    return True, r - distance, -distance * nx, -distance * ny, 0.0, r
'''

SHAPE_TEST = '''\
"""$key against oval's conformance kit (oval_core.testing), and its mass properties."""

from __future__ import annotations

import math

import numpy as np
import pytest
from oval_core.testing import ShapeSpec, assembly, parametrize_with_checks
from oval_core.testing.outline import outline_from_curve

from $package import plugin


def sample(rng):
    """Two bodies of the shape, with random sizes (the kit poses and turns them)."""
    return assembly(plugin, rng.uniform(0.3, 1.5, (2, 1)))


def outline(body, k):
    """The true outline of body k, sampled: the kit compares pair_contact with it."""
    r = float(body.shape_params[k, 0])
    return outline_from_curve(lambda t: np.column_stack([r * np.cos(t), r * np.sin(t)]))


@parametrize_with_checks([ShapeSpec(plugin, sample=sample, outline=outline)])
def test_conformance(spec, check):
    check(spec)


def test_mass_properties():
    data = plugin.build(assembly(plugin, [[0.5], [2.0]]))
    assert data.volume == pytest.approx([math.pi * 0.25, math.pi * 4.0])
    assert data.inertia_per_mass[:, 2] == pytest.approx([0.125, 2.0])
'''

# ------------------------------------------------------------------ contact

CONTACT_INIT = '''\
"""$key: $title, a contact-model plugin for oval.

As generated it is a linear spring with a Coulomb slider (the RunFile's
``kn``, ``kratio``, ``frict``, manual §8.1.14–16), so that it runs and
passes oval's conformance checks at once. Make it your model:
``parameters`` (what the kernel reads), ``kernels.contact_force`` (the
force law), ``critical_time_step`` and ``stiffness``.

Parameters, TOML ``[plugin_params."$key"]`` or
``scene.use("$key", kn=...)``: ``kn``, ``kratio``, ``frict`` override
the RunFile's values.
"""

from __future__ import annotations

import math

import numpy as np
from oval_core.api import ContactPlugin, PluginError

__version__ = "0.1.0"

KNOWN = ("kn", "kratio", "frict")


class Contact(ContactPlugin):
    name = "$name"
    #: the RunFile's imodel whose parameters it reads; a scene picks it by name
    imodel = 0
    kernel_module = "$package.kernels"
    #: columns of the per-contact history the kernel keeps (the tangential spring)
    history_size = 3

    def parameters(self, run_params, extra: dict) -> np.ndarray:
        """``mparams`` for the kernel: (kn, kt, mu, pcrit3, 1/kt)."""
        unknown = sorted(set(extra) - set(KNOWN))
        if unknown:
            raise PluginError(f'[plugin_params."$key"]: unknown parameter(s) '
                              f"{', '.join(unknown)}; known: {', '.join(KNOWN)}")  # fmt: skip
        kn = float(extra.get("kn", run_params.kn))
        kratio = float(extra.get("kratio", run_params.kratio))
        mu = float(extra.get("frict", run_params.frict))
        if not kn > 0.0:
            raise PluginError(f'[plugin_params."$key"] kn = {kn!r}: must be > 0')
        half_kn = 0.5 * kn  # OVAL's kn multiplies the indentation, half the overlap
        kt = half_kn * kratio
        return np.array([half_kn, kt, mu, run_params.pcrit[2], 1.0 / kt if kt > 0 else 0.0])

    def critical_time_step(self, mass_min, radius_min, mparams) -> float:
        """The advised time step: 0.4 sqrt(m_min / kn), OVAL's for linear springs."""
        return 0.4 * math.sqrt(mass_min / (2.0 * float(mparams[0])))

    def mass_for_time_step(self, dt, radius_min, mparams) -> float:
        """The smallest mass for which ``dt`` is 0.8 of the advised step (dt given, rho = 0)."""
        return 2.0 * float(mparams[0]) * (dt / (0.8 * 0.4)) ** 2

    def stiffness(self, mparams, overlap=0.0, rcurv=1.0) -> float:
        """The normal stiffness at this overlap (the stress servo's estimate)."""
        return float(mparams[0])


plugin = Contact()
'''

CONTACT_KERNELS = '''\
"""The numba kernels of $key (compiled into oval's step kernel).

``mparams`` = (kn, kt, mu, pcrit3, 1/kt): the normal stiffness against the
overlap, the tangential stiffness, the friction coefficient, the
contact-damping fraction of critical (the RunFile's pcrit(3)) and 1/kt.
History row: the elastic tangential force on j (3 components). A kernel
module imports only numpy, numba, math and oval_core.kernels.* (the
helpers below are oval's public kernel API).
"""

import math

from numba import njit
from oval_core.kernels.damping import normal_damping, tangential_damping
from oval_core.kernels.tangential import turn_into_plane


@njit(cache=True)
def reset_history(hist, e):
    """Forget the history of contact row ``e`` (the contact opened)."""
    hist[e, 0] = 0.0
    hist[e, 1] = 0.0
    hist[e, 2] = 0.0


@njit(cache=True, inline="always")
def contact_force(
    overlap, rcurv, mass_i, mass_j, vn, vtx, vty, vtz, nx, ny, nz, hist, e, dt, mparams
):
    """The force on j for this geometry and history.

    Contract (docs/plugin-guide.md, "Contact model"): ``vn`` is the closing
    speed, ``vt`` the tangential relative velocity of j at the contact,
    ``n`` the unit normal from i to j, ``hist[e]`` this contact's history
    row (update it in place). Return 11 values: ``fn`` (>= 0, compression
    positive), ``ft`` x, y, z (tangential force on j), ``sliding`` (0/1),
    the stored elastic energy, the energy the slider took this step, the
    energy viscous damping took this step, the normal and tangential
    stiffnesses, and the magnitude of the viscous force. The kit checks the
    energy balance, the Coulomb limit, damping and symmetry.
    """
    kn = mparams[0]
    kt = mparams[1]
    mu = mparams[2]
    damping = mparams[3]
    fn_elastic = kn * overlap
    fn, fvn, meff = normal_damping(damping, mass_i, mass_j, kn, fn_elastic, vn)
    if mu <= 0.0:  # frict = 0: no tangential force at all
        hist[e, 0] = 0.0
        hist[e, 1] = 0.0
        hist[e, 2] = 0.0
        energy = 0.5 * fn_elastic * overlap
        return fn, 0.0, 0.0, 0.0, 0, energy, 0.0, -fvn * vn * dt, kn, 0.0, abs(fvn)
    # the stored tangential force turned into the present tangent plane, plus this step's
    tx, ty, tz = turn_into_plane(hist[e, 0], hist[e, 1], hist[e, 2], nx, ny, nz)
    tx -= kt * vtx * dt
    ty -= kt * vty * dt
    tz -= kt * vtz * dt
    magnitude2 = tx * tx + ty * ty + tz * tz
    limit = mu * fn_elastic
    if magnitude2 > limit * limit:  # Coulomb: the slider caps the spring, no damping
        scale = limit / math.sqrt(magnitude2)
        tx *= scale
        ty *= scale
        tz *= scale
        hist[e, 0] = tx
        hist[e, 1] = ty
        hist[e, 2] = tz
        energy = 0.5 * fn_elastic * overlap + 0.5 * limit * limit * mparams[4]
        power = -(tx * vtx + ty * vty + tz * vtz)  # the slider's work this step
        slid = power * dt if power > 0.0 else 0.0
        return fn_elastic, tx, ty, tz, 1, energy, slid, 0.0, kn, kt, 0.0
    hist[e, 0] = tx
    hist[e, 1] = ty
    hist[e, 2] = tz
    energy = 0.5 * fn_elastic * overlap + 0.5 * magnitude2 * mparams[4]
    if damping > 0.0:
        fvx, fvy, fvz, dvisc, fvisc = tangential_damping(
            damping, meff, kt, fvn, vn, vtx, vty, vtz, dt
        )
        return fn, tx + fvx, ty + fvy, tz + fvz, 0, energy, 0.0, dvisc, kn, kt, fvisc
    return fn, tx, ty, tz, 0, energy, 0.0, 0.0, kn, kt, 0.0
'''

CONTACT_TEST = '''\
"""$key against oval's conformance kit (oval_core.testing)."""

from __future__ import annotations

import pytest
from oval_core.api import PluginError, RunParameters
from oval_core.testing import ContactSpec, parametrize_with_checks

from $package import plugin


@parametrize_with_checks([ContactSpec(plugin)])
def test_conformance(spec, check):
    check(spec)


def test_an_unknown_parameter_is_refused_by_name():
    with pytest.raises(PluginError, match="unknown parameter.* stiffness"):
        plugin.parameters(RunParameters(), {"stiffness": 1.0})
'''

# ------------------------------------------------------------------ writer

WRITER_INIT = '''\
"""$key: $title, a writer plugin for oval.

As generated it writes ``<name>_$name.csv`` in the run's output folder: a
header and one row per output record (time, the nine components of
the strain F - I and of the stress, contacts, chi1), and reads it back (:func:`read`). Make it
your output: the hooks are oval's (oval_core/hookspecs.py): open files at
``oval_run_start``, write at ``oval_output`` (every ``ipts`` steps),
``oval_segment_start``/``oval_segment_end``, close at ``oval_run_end``.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
from oval_core.api import WriterPlugin, hookimpl

__version__ = "0.1.0"

#: the columns: record key, and (row, col) of a 3x3 record array (1-based)
COLUMNS = (
    ("timer", None),
    *((key, (r, c)) for key in ("defout", "stress") for r in (1, 2, 3) for c in (1, 2, 3)),
    ("ntacts", None),
    ("chi1", None),
)


def header() -> list[str]:
    return [key if at is None else f"{key}{at[0]}{at[1]}" for key, at in COLUMNS]


def path_for(run) -> Path:
    return Path(run.out_dir) / f"{run.scene.name}_$name.csv"


class Writer(WriterPlugin):
    name = "$name"

    def __init__(self) -> None:
        self._open = {}

    @hookimpl
    def oval_run_start(self, run) -> None:
        handle = open(path_for(run), "w", newline="", encoding="utf-8")
        table = csv.writer(handle)
        table.writerow(header())
        self._open[id(run)] = (handle, table)

    @hookimpl
    def oval_output(self, run, record: dict) -> None:
        handle, table = self._open[id(run)]
        row = []
        for key, at in COLUMNS:
            value = record[key] if at is None else np.asarray(record[key])[at[0] - 1, at[1] - 1]
            row.append(repr(float(value)) if key != "ntacts" else str(int(value)))
        table.writerow(row)
        handle.flush()  # a run that stops later keeps what was written

    @hookimpl
    def oval_run_end(self, run, summary: dict) -> None:
        handle, _ = self._open.pop(id(run), (None, None))
        if handle is not None:
            handle.close()


def read(path: str | Path) -> dict[str, np.ndarray]:
    """The file as arrays: ``timer``, ``ntacts``, ``chi1`` (N,) and ``stress``,
    ``defout`` (N, 3, 3)."""
    with open(path, newline="", encoding="utf-8") as handle:
        rows = list(csv.reader(handle))
    names, body = rows[0], rows[1:]
    out = {"stress": np.zeros((len(body), 3, 3)), "defout": np.zeros((len(body), 3, 3))}
    if names != header():
        raise ValueError(f"{path}: line 1: expected the columns {header()}, got {names}")
    for c, (key, at) in enumerate(COLUMNS):
        values = np.array([float(r[c]) for r in body])
        if at is None:
            out[key] = values.astype(np.int64) if key == "ntacts" else values
        else:
            out[key][:, at[0] - 1, at[1] - 1] = values
    return out


plugin = Writer()
'''

WRITER_TEST = '''\
"""$key against oval's conformance kit: its file appears, reads back with the
run's records, and survives a run that stops."""

from __future__ import annotations

from oval_core.testing import WriterSpec, parametrize_with_checks

from $package import plugin, read


@parametrize_with_checks([WriterSpec(plugin, files=("*_$name.csv",), read=read, records=True)])
def test_conformance(spec, check):
    check(spec)
'''

#: kind → (what the README says to change, how to select it, {relative path: template})
KINDS = {
    "shape": (
        "the D-file columns, mass properties, `pair_contact` geometry and outline (it "
        "starts as a disk)",
        "A D-file of it names it on line 1 (`shape.$name`; `oval pack --shape $name` "
        "makes one) and `oval run RUNFILE DFILE` selects it; in Python "
        '`scene.use("shape.$name")`.',
        {"$package/__init__.py": SHAPE_INIT, "$package/kernels.py": SHAPE_KERNELS,
         "tests/test_$name.py": SHAPE_TEST},
    ),
    "contact": (
        "`parameters`, the force law in `kernels.contact_force`, the time step and "
        "stiffness (it starts as a linear spring with a Coulomb slider)",
        "Select it: `oval run RUNFILE STARTFILE --with contact.$name`, "
        '`contact = "$name"` in a TOML scene, or `scene.use("contact.$name")`.',
        {"$package/__init__.py": CONTACT_INIT, "$package/kernels.py": CONTACT_KERNELS,
         "tests/test_$name.py": CONTACT_TEST},
    ),
    "writer": (
        "the columns, the file and the hooks (it starts as a CSV of the records)",
        "Select it: `oval run RUNFILE STARTFILE --with writer.$name`, "
        'add "$name" to `writers` in a TOML scene, or `scene.use("writer.$name")`.',
        {"$package/__init__.py": WRITER_INIT, "tests/test_$name.py": WRITER_TEST},
    ),
}  # fmt: skip
