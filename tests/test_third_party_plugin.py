"""A third-party plugin distribution, installed with pip, found by its entry
point and run: samples/plugins/oval-contact-viscoelastic.

The distribution is copied out of the repository before it is installed, so
these tests also show that it does not depend on being inside oval's tree.
"""

from __future__ import annotations

import ast
import importlib
import importlib.metadata as metadata
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from oval_core.formats.dfile import read_dfile, write_dfile
from oval_core.run import Run
from oval_core.scene import Assembly, RunParameters, Scene, Segment
from oval_plugins.writer_bfile import read_bfile

REPO = Path(__file__).resolve().parents[1]
SAMPLE = REPO / "samples" / "plugins" / "oval-contact-viscoelastic"
STARTFILES = REPO / "samples" / "startfiles"
DIST = "oval-contact-viscoelastic"
MODULE = "oval_contact_viscoelastic"
KEY = "contact.linear_viscoelastic"

# A RunFile in OVAL's layout (that of samples/runfiles/LoadComp), with two
# short segments: 20 time units at rest, then 20 of stress-held compression.
RUNFILE = """\
Short RunFile for the third-party contact model test
  2      : algori  | the algorithm for advancing the particle positions (1 or 2)
  1      : ivers   | whether to include additional lines in this RunFile
  0      : ncownt  | fequency for updating non-periodic boundaries (0)
  0      : iout(2) | output files with avg. def. and gradients in layers (0 or 1)
  0      : iout(3) | output files with avg. stresses within layers (0 or 1)
  1      : istart  | type of file defining the initial configuration (1, 2, or 3)
  0      : iend    | type of file to be created at end of the run (0, 1, 2, or 3)
  0      : idef    | reference configuration for reporting deformations (0)
 200     : iupdtm  | max. no. of time steps between linked-list updates
  0      : icirct  | compute and regularly update the particle graph (0 or 1)
  0      : imodel  | model for contact force
  0      : nplatn  | number of additional files with boundary particles
  8      : nloop1  | minimum number of iteration loops when algori=2
 1.00    : kn      | normal contact stiffness (force/indentation)
 1.00    : kratio  | ratio of tangential/normal contact stiffnesses
 0.50    : frict   | coefficient of friction at particle contacts
 0.50    : frictw  | coefficient of friction between particles and wall
  0.     : rho     | the mass density of the particle material
 0.400   : sep     | threshold separation during the near-neighbor searches
 0.05    : pcrit(1) | viscosity coefficient for translational body damping
 0.05    : pcrit(2) | viscosity coefficient for rotational body damping
  0.     : pcrit(3) | viscosity coefficient for contact damping
 0.64    : xseed   | seed for assigning random initial velocities (when motion=1)
  0.     : rmsvel  | rms initial velocity (when motion=1)
  0.     : rfree1  | unused input value (0) A placeholder for added features
  0.     : rfree2  | unused input value (0) A placeholder for added features
  0.     : rfree3  | unused input value (0) A placeholder for added features
  0.     : dt      | time increment

                                     imicro
***** Deformation-Stress Path Segments ***** krotat          iflexc |          iplot
      (100000) (10000) (1000) (100) (10) (1)          |          idump | |ibodyf  |ipts2 |
icontr| rate_11 | rate_22 | rate_33 | rate_12 | rate_13 | rate_23 |igoal  finalv |pts | | | defdot | | |
-----|-----|-----|-----|-----|-----|-----|---|-----|-----|---|---|---|-----|-----|---|
000000  0.      0.      0.      0.      0.      0.      70 0      20.    2 0 0 0 0  0.  0 0
100000  0.     -5.0e-5  0.      0.      0.      0.      70 0      20.    5 0 0 0 0  0.  0 0
"""  # noqa: E501 (OVAL's own column header line)


# ----------------------------------------------------------------- install


def _run_pip(args: list[str]) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "pip", *args], capture_output=True, text=True, timeout=600
    )


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """The sample distribution, pip-installed from a copy outside the repository."""
    copy = tmp_path_factory.mktemp("third_party") / SAMPLE.name
    shutil.copytree(
        SAMPLE, copy, ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__")
    )
    try:
        metadata.distribution(DIST)
        was_installed = True
    except metadata.PackageNotFoundError:
        was_installed = False
    base = ["install", "--no-deps", "-q", "--disable-pip-version-check"]
    # Without build isolation setuptools < 70.1 also needs `wheel`; when it is
    # missing, an isolated build (which fetches setuptools) is the fallback.
    attempts = [[*base, "--no-build-isolation", str(copy)], [*base, str(copy)]]
    errors = []
    for args in attempts:
        result = _run_pip(args)
        if result.returncode == 0:
            break
        errors.append(f"pip {' '.join(args[:-1])}: {result.stderr.strip()[-400:]}")
    else:
        pytest.skip(
            f"cannot pip install {DIST} (no network, or no setuptools/wheel for a local "
            "build): " + " | ".join(errors)
        )
    importlib.invalidate_caches()  # let this process see the new distribution
    yield copy
    if not was_installed:
        package = Path(str(metadata.distribution(DIST).locate_file(MODULE)))
        _run_pip(["uninstall", "-y", "-q", "--disable-pip-version-check", DIST])
        # pip leaves the numba cache files (written after the install) behind
        if package.is_dir() and not any(package.glob("*.py")):
            shutil.rmtree(package, ignore_errors=True)
        importlib.invalidate_caches()


# ------------------------------------------------------------------ scenes


def lattice(per_side: int = 5, radius: float = 0.5, spacing: float = 0.98) -> Assembly:
    """A periodic square lattice of equal circles, each just overlapping its
    four neighbours (overlap ``2·radius − spacing``)."""
    n = per_side * per_side
    grid = (np.arange(per_side) + 0.5) * spacing
    x, y = np.meshgrid(grid, grid)
    positions = np.zeros((n, 3))
    positions[:, 0] = x.ravel()
    positions[:, 1] = y.ravel()
    width = per_side * spacing
    return Assembly(
        kshape=1,
        dim=2,
        xcell=np.diag([width, width, 1.0]),
        shape_params=np.full((n, 1), radius),
        positions=positions,
        orientations=np.zeros((n, 0)),
        source="<square lattice>",
    )


def small_circle_assembly() -> Assembly:
    """A small circle D-file from samples/startfiles if there is one, else the lattice."""
    if STARTFILES.is_dir():
        for path in sorted(STARTFILES.iterdir()):
            if not (path.is_file() and path.name.startswith("D")):
                continue
            try:
                assembly = read_dfile(path)
            except Exception:  # not a D-file this test can use
                continue
            if assembly.kshape == 1 and assembly.n <= 1000:
                return assembly
    return lattice()


def visco_scene(assembly, segments, params, plugin_params=None, contact="linear_viscoelastic"):
    return Scene(
        name="visco",
        params=params,
        segments=segments,
        assembly=assembly,
        plugins={
            "shape": "circle",
            "contact": contact,
            "boundary": "periodic",
            "control": "servo",
            "writers": [],
        },
        plugin_params=plugin_params or {},
    )


def impact(contact: str, out_dir: Path, speed: float = 0.1, zeta: float | None = None):
    """Two unit disks meeting head-on at relative ``speed`` in a 20×20 periodic
    cell, no friction, no body damping. Returns (restitution, run)."""
    dt = 0.01  # ~560 steps per contact: the undamped restitution is 1 to 1e-5
    a = Assembly(
        kshape=1,
        dim=2,
        xcell=np.diag([20.0, 20.0, 1.0]),
        shape_params=np.ones((2, 1)),
        positions=np.array([[8.0, 10.0, 0.0], [12.0, 10.0, 0.0]]),
        orientations=np.zeros((2, 0)),
        source="<impact>",
    )
    params = RunParameters(algori=1, kn=1.0, kratio=1.0, frict=0.0, rho=1.0, dt=dt,
                           pcrit=(0.0, 0.0, 0.0), sep=0.4)  # fmt: skip
    # the gap of 2 closes at t = 2/speed, the contact lasts ~5.6
    duration = 2.0 / speed + 12.0
    segment = Segment(icontr="000000", igoal=70, finalv=duration, ipts=int(duration / dt))
    extra = {} if zeta is None else {f"contact.{contact}": {"zeta": zeta}}
    run = Run(visco_scene(a, [segment], params, extra, contact=contact), out_dir=out_dir)
    run.vel[0, 0] = 0.5 * speed
    run.vel[1, 0] = -0.5 * speed
    summary = run.run()
    assert summary["stopped"] is None
    assert run.n_contacts == 0, "the disks should have separated again"
    restitution = (run.vel[1, 0] - run.vel[0, 0]) / speed
    return restitution, run


# ------------------------------------------------------------------- tests


def test_sample_imports_only_the_core():
    """A plugin imports oval_core's public API, never another plugin (STYLE §6)."""
    for path in (SAMPLE / MODULE).glob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
            else:
                continue
            for name in names:
                assert not name.startswith("oval_plugins"), f"{path.name} imports {name}"
                if name.startswith("oval_core"):
                    assert name in ("oval_core.api", "oval_core.errors"), (
                        f"{path.name} imports {name}, not oval_core's public API"
                    )


def test_listed_by_entry_point_without_import(installed):
    code = (
        "import sys\n"
        "from oval_core.registry import find_plugins\n"
        f"info = find_plugins()[{KEY!r}]\n"
        "print(info.origin, info.target, info.source, info.version, sep='|')\n"
        f"print({MODULE!r} in sys.modules)\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            cwd=installed.parent, timeout=120)  # fmt: skip
    assert result.returncode == 0, result.stderr
    first, second = result.stdout.strip().splitlines()[-2:]
    assert first.split("|") == ["entry point", f"{MODULE}:plugin", DIST, "0.1.0"]
    assert second == "False", "finding a plugin must not import it"

    listing = subprocess.run([sys.executable, "-m", "oval_core.cli", "plugins"],
                             capture_output=True, text=True, cwd=installed.parent,
                             timeout=120)  # fmt: skip
    assert listing.returncode == 0, listing.stderr
    row = next(line for line in listing.stdout.splitlines() if "linear_viscoelastic" in line)
    assert row.split()[:5] == ["contact", "linear_viscoelastic", "entry", "point", "0.1.0"]


def test_scene_selects_the_installed_model(installed, tmp_path):
    assembly = small_circle_assembly()
    params = RunParameters(algori=1, kn=1.0, kratio=1.0, frict=0.5, rho=0.0, dt=0.0,
                           pcrit=(0.05, 0.05, 0.0), sep=0.4)  # fmt: skip
    segments = [
        Segment(icontr="000000", igoal=70, finalv=10.0, ipts=5),
        Segment(
            icontr="000000",
            defrat=(-1e-4, -1e-4, 0.0, 0.0, 0.0, 0.0),
            igoal=70,
            finalv=10.0,
            ipts=5,
        ),  # fmt: skip
    ]
    run = Run(visco_scene(assembly, segments, params), out_dir=tmp_path)
    summary = run.run()
    assert run.contact.name == "linear_viscoelastic"
    assert type(run.contact).__module__ == MODULE
    assert run.contact.kernel_module == f"{MODULE}.kernels"
    assert run.registry.found[KEY].origin == "entry point"
    assert summary["stopped"] is None
    assert summary["deformation_steps"] == round(20.0 / run.dt)
    assert run.n_contacts > 0  # the particles touch
    assert np.isfinite(run.pos).all()
    # the default damping ratio (0.2) reached the kernel's parameters
    assert run.mparams[3] == pytest.approx(0.2)
    # compressed: both normal stresses are compressive (negative)
    assert run.stress[0, 0] < 0.0 and run.stress[1, 1] < 0.0


def test_viscoelastic_impact_loses_energy_linear_conserves_it(installed, tmp_path):
    linear, _ = impact("linear", tmp_path / "linear")
    assert linear == pytest.approx(1.0, abs=1e-3)

    default, run = impact("linear_viscoelastic", tmp_path / "visco")
    assert run.contact.name == "linear_viscoelastic"
    assert 0.0 < default < 0.95
    # Kelvin–Voigt with zeta = 0.2: exp(-pi·zeta/sqrt(1 - zeta²)) = 0.527; a little
    # more, since the contact opens when the (tension-free) force reaches zero
    assert default == pytest.approx(math.exp(-math.pi * 0.2 / math.sqrt(1 - 0.04)), abs=0.08)
    # what the dashpot took is booked as contact damping: knrgy + viscct is the
    # initial kinetic energy (per unit volume)
    record = run.macro()
    initial = 0.5 * run.mass.sum() * (0.5 * 0.1) ** 2 / run.V0
    assert record["knrgy"] == pytest.approx(default**2 * initial, rel=1e-3)
    assert record["knrgy"] + record["viscct"] == pytest.approx(initial, rel=1e-3)

    stronger, _ = impact("linear_viscoelastic", tmp_path / "visco3", zeta=0.3)
    assert stronger < default  # zeta from plugin_params reached the kernel


def test_cli_with_option(installed, tmp_path):
    runfile = tmp_path / "ViscoLoad"
    runfile.write_text(RUNFILE, encoding="ascii")
    startfile = tmp_path / "Dlattice"
    write_dfile(startfile, lattice())
    out = tmp_path / "out"
    result = subprocess.run(
        [sys.executable, "-m", "oval_core.cli", "run", str(runfile), str(startfile),
         "--with", KEY, "--out", str(out)],
        capture_output=True, text=True, cwd=tmp_path, timeout=300,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr[-2000:]
    bfile = out / "BViscoLoad"
    assert bfile.exists()
    data = read_bfile(bfile)
    assert data["timer"][-1] == pytest.approx(40.0)
    assert (data["ntacts"] > 0).all()
