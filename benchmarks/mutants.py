#!/usr/bin/env python3
"""Mutation testing of the suite: does it catch the bugs that matter?

Each mutant below is one realistic bug (a flipped sign, a dropped factor, a
swapped column), written as the exact text it replaces in one file, with the
tests expected to kill it. The harness exports a revision (``HEAD`` by
default; ``--worktree`` copies the working tree instead) into a temporary
folder, runs the union of those tests once on the clean copy (they must
pass: a mutant "killed" by a test that fails anyway proves nothing), then
for each mutant edits the copy, runs its tests, and restores the file. A
mutant is killed when its tests fail. The score is killed / all.

    python benchmarks/mutants.py                 # every mutant, HEAD
    python benchmarks/mutants.py no_turn kn_half # some of them
    python benchmarks/mutants.py --list          # names, files and tests
    python benchmarks/mutants.py --worktree --json score.json

Caches. numba keeps compiled kernels beside each source file (keyed by the
file's mtime and size) and oval keeps its composed kernels under
``$OVAL_CACHE_DIR`` (keyed by a hash of the composed source and every module
it imports). The copy has its own of both, so nothing of the real tree is
touched; they start as copies of the real tree's entries for the sources
that are identical (``--cold``: empty), which numba and the hash then hold
to the same rules as anywhere. A mutated file gets a distinct mtime, and the numba caches
of every module that imports it (directly or not) are deleted before and
after the mutant runs: numba does not notice when a function a cached one
calls was changed in another file. For a mutant of a kernel module the
harness also checks that a new composed kernel appeared (the hash saw the
change); a mutant that reused a stale kernel is reported as such, never as
killed or survived.

Run by ``pytest -m slow tests/test_mutants.py`` too (the whole list, about
ten minutes on two cores); the default suite checks only that every
mutant's text is still found in its file and its tests still exist.
"""

from __future__ import annotations

import argparse
import ast
import importlib.util
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PHYS = "tests/test_physics_closed_forms.py"
KIT = "oval_core/testing"


@dataclass(frozen=True)
class Mutant:
    """One bug: in ``path``, the text ``old`` (found exactly once) becomes ``new``.
    ``tests`` are pytest node ids (or files) expected to fail with it."""

    name: str
    path: str
    old: str
    new: str
    tests: tuple[str, ...]
    why: str = ""

    def apply(self, text: str) -> str:
        count = text.count(self.old)
        if count != 1:
            raise ValueError(
                f"mutant {self.name}: its text is found {count} times in {self.path}, not once"
            )
        return text.replace(self.old, self.new)


LINEAR = "oval_plugins/contact_linear/kernels.py"
LINEAR_PLUGIN = "oval_plugins/contact_linear/__init__.py"
HERTZ = "oval_plugins/contact_hertz_mindlin/kernels.py"
TEMPLATE = "oval_core/kernels/step_template.py"
PLOTDATA = "oval_core/plotting/data.py"

MUTANTS: tuple[Mutant, ...] = (
    Mutant(
        "no_turn",
        "oval_core/kernels/tangential.py",
        "    tn = tx * nx + ty * ny + tz * nz\n",
        "    tn = 0.0\n",
        (
            "oval_plugins/contact_linear/tests/test_linear.py::test_conformance",
            f"{PHYS}::test_tangential_force_stays_in_the_plane_of_a_turning_contact",
        ),
        "the stored tangential spring is never turned into the present contact plane",
    ),
    Mutant(
        "tangential_sign",
        LINEAR,
        "    tx -= kt * vtx * dt\n    ty -= kt * vty * dt\n    tz -= kt * vtz * dt\n",
        "    tx += kt * vtx * dt\n    ty += kt * vty * dt\n    tz += kt * vtz * dt\n",
        (
            "oval_plugins/contact_linear/tests/test_linear.py::test_conformance",
            f"{PHYS}::test_oblique_sliding_impact_against_its_closed_form",
        ),
        "the tangential spring pushes along the slip",
    ),
    Mutant(
        "coulomb_without_mu",
        LINEAR,
        "    limit = mu * fn_elastic\n",
        "    limit = fn_elastic\n",
        (
            "oval_plugins/contact_linear/tests/test_linear.py::test_conformance",
            f"{PHYS}::test_oblique_sliding_impact_against_its_closed_form",
        ),
        "the Coulomb limit is fn, not mu fn",
    ),
    Mutant(
        "kn_half",
        LINEAR_PLUGIN,
        "return np.array([0.5 * kn, kt,",
        "return np.array([kn, kt,",
        (
            "oval_plugins/contact_linear/tests/test_linear.py::test_kn_multiplies_the_indentation",
            f"{PHYS}::test_peak_overlap_of_a_damped_impact_follows_the_damped_oscillator",
            "tests/test_periodic.py::test_stress_of_the_lattice_matches_the_formula",
        ),
        "OVAL's kn multiplies the overlap, not the indentation (half of it)",
    ),
    Mutant(
        "advised_dt",
        LINEAR_PLUGIN,
        "    advised_factor = 0.4\n",
        "    advised_factor = 0.5\n",
        (
            "oval_plugins/contact_linear/tests/test_linear.py::test_advised_step_is_ovals",
            "tests/test_table5.py::test_sphere_sample_reports_oval_screen_figures",
        ),
        "the advised time step 0.5 sqrt(m/kn) instead of OVAL's 0.4",
    ),
    Mutant(
        "damping_not_critical",
        "oval_core/kernels/damping.py",
        "    fvn = -damping * 2.0 * math.sqrt(meff * kn) * vn\n",
        "    fvn = -damping * math.sqrt(meff * kn) * vn\n",
        (
            "oval_plugins/contact_linear/tests/test_linear.py::test_conformance",
            f"{PHYS}::test_peak_overlap_of_a_damped_impact_follows_the_damped_oscillator",
            "tests/test_dynamics.py::test_contact_damping_reduces_restitution",
        ),
        "contact damping a fraction of sqrt(m k), not of the critical 2 sqrt(m k)",
    ),
    Mutant(
        "hertz_exponent",
        HERTZ,
        "    fn_elastic = (4.0 / 3.0) * estar * radius * overlap",
        "    fn_elastic = (4.0 / 3.0) * estar * rcurv * overlap",
        (
            "oval_plugins/contact_hertz_mindlin/tests/test_hertz_mindlin.py::test_conformance",
            "oval_plugins/contact_hertz_mindlin/tests/test_hertz_mindlin.py::test_static_overlap_gives_the_hertz_force_energy_and_stress",
        ),
        "Hertz's force grows as the overlap, not its 3/2 power",
    ),
    Mutant(
        "mindlin_4g",
        HERTZ,
        "    k0 = 8.0 * gstar * radius",
        "    k0 = 4.0 * gstar * radius",
        (
            "oval_plugins/contact_hertz_mindlin/tests/test_hertz_mindlin.py::test_mindlin_stiffness_at_small_tangential_displacement",
            "oval_plugins/contact_hertz_mindlin/tests/test_hertz_mindlin.py::test_tangential_loading_unloading_follows_mindlin_deresiewicz",
        ),
        "Mindlin's tangential stiffness 4 G* a instead of 8 G* a",
    ),
    Mutant(
        "mean_field_dropped",
        TEMPLATE,
        "    vx = vel[j, 0] - vel[i, 0] + lg[0] * bx + lg[1] * by - wj2 * ajy + wi2 * aiy\n"
        "    vy = vel[j, 1] - vel[i, 1] + lg[3] * bx + lg[4] * by + wj2 * ajx - wi2 * aix\n",
        "    vx = vel[j, 0] - vel[i, 0] - wj2 * ajy + wi2 * aiy\n"
        "    vy = vel[j, 1] - vel[i, 1] + wj2 * ajx - wi2 * aix\n",
        (
            f"{PHYS}::test_frozen_lattice_in_simple_shear_loads_every_contact_by_the_mean_field",
            "tests/test_control.py::test_energy_balance_closes_on_a_frictional_biaxial_test",
        ),
        "2D contacts do not see the mean-field velocity L.b across their branch",
    ),
    Mutant(
        "stress_sign",
        TEMPLATE,
        "            stress[a, b] *= inv_volume\n",
        "            stress[a, b] *= -inv_volume\n",
        (
            "tests/test_periodic.py::test_stress_of_the_lattice_matches_the_formula",
            "tests/test_periodic.py::test_sphere_cell_contacts_across_every_face",
        ),
        "stress positive in compression",
    ),
    Mutant(
        "work_half",
        TEMPLATE,
        "    acc[A_WORK] += 0.5 * volume * work * dt\n",
        "    acc[A_WORK] += 0.25 * volume * work * dt\n",
        (
            "tests/test_control.py::test_energy_balance_closes_on_a_frictional_biaxial_test",
            "oval_plugins/contact_hertz_mindlin/tests/test_hertz_mindlin.py::test_frictional_disk_assembly_balances_its_energy",
        ),
        "the boundary work integral loses half of its first half-step",
    ),
    Mutant(
        "no_image_shift",
        "oval_core/kernels/images.py",
        "    bx = dx + hcell[0] * kx + hcell[1] * ky\n"
        "    by = dy + hcell[3] * kx + hcell[4] * ky\n",
        "    bx = dx\n    by = dy\n",
        (
            "oval_plugins/boundary_periodic/tests",
            "tests/test_periodic.py::test_four_particle_cell_has_two_contacts_per_pair",
        ),
        "periodic images without their shift H.k",
    ),
    Mutant(
        "disk_inertia_ring",
        "oval_plugins/shape_circle/__init__.py",
        "inertia[:, 2] = 0.5 * radius**2",
        "inertia[:, 2] = radius**2",
        (
            "oval_plugins/shape_circle/tests/test_circle.py::test_mass_properties_in_closed_form",
            f"{PHYS}::test_oblique_sliding_impact_against_its_closed_form",
        ),
        "a disk's moment of inertia m r^2 (a ring's), not m r^2 / 2",
    ),
    Mutant(
        "oval_arc_radius",
        "oval_plugins/shape_oval/__init__.py",
        "        r_end = a - d * s\n",
        "        r_end = a - d * c\n",
        (
            "oval_plugins/shape_oval/tests/test_oval_geometry.py::test_arcs_meet_with_a_common_tangent_at_the_splice",
            "oval_plugins/shape_oval/tests/test_oval_geometry.py::test_area_and_polar_moment_against_numerical_integration",
        ),
        "the end arcs' radius with cos beta instead of sin beta",
    ),
    Mutant(
        "oval_angles_radians",
        "oval_plugins/shape_oval/__init__.py",
        "orient[:, 0] = np.radians(np.asarray(assembly.orientations, dtype=np.float64)[:, 0])",
        "orient[:, 0] = np.asarray(assembly.orientations, dtype=np.float64)[:, 0]",
        (
            "oval_plugins/shape_oval/tests/test_oval_geometry.py::test_build_gives_mass_properties_sizes_and_radians",
            "oval_plugins/shape_oval/tests/test_oval_geometry.py::test_dfile_rows_and_fb_columns",
        ),
        "the D-file's oval angles read as radians",
    ),
    Mutant(
        "restart_without_history",
        "oval_core/formats/restart.py",
        "arrays = {name: np.array(getattr(run, name), copy=True) for name in names}",
        'arrays = {name: np.array(getattr(run, name), copy=True) * (name != "hist")'
        " for name in names}",
        (
            f"{PHYS}::test_restart_file_carries_the_tangential_springs",
            "tests/test_restart.py::test_restart_continues_bit_for_bit",
        ),
        "a C-file without the contacts' tangential history",
    ),
    Mutant(
        "bfile_columns_swapped",
        "oval_plugins/writer_bfile/bfile.py",
        '        ("defout22", "1pe14.6"),\n        ("defout12", "1pe14.6"),\n',
        '        ("defout12", "1pe14.6"),\n        ("defout22", "1pe14.6"),\n',
        (
            "tests/test_legacy_layouts.py::test_bfile_2d_columns_hold_what_the_manual_says",
            "oval_plugins/writer_bfile/tests/test_writer_bfile.py::test_record_matches_manual_example",
        ),
        "the B-file's 2D strains 22 and 12 in each other's columns",
    ),
    Mutant(
        "dcel_faces_swapped",
        "oval_core/analysis/graph.py",
        "        out[rows[edge], 2] = self.f1[edge] + 1\n"
        "        out[rows[edge], 3] = self.f2[edge] + 1\n",
        "        out[rows[edge], 2] = self.f2[edge] + 1\n"
        "        out[rows[edge], 3] = self.f1[edge] + 1\n",
        (
            "tests/test_legacy_layouts.py::test_fc_face_f1_lies_on_the_left_of_v1_to_v2",
            "oval_plugins/writer_ffiles/tests",
        ),
        "the Fc-file's F1 (face on the left of V1->V2) and F2 swapped",
    ),
    Mutant(
        "fabric_counts_rattlers",
        "oval_core/analysis/fabric.py",
        "    counted = (degree[i] >= MIN_CONTACTS[dim]) & (degree[j] >= MIN_CONTACTS[dim])\n",
        "    counted = np.ones(i.size, dtype=bool)\n",
        (
            "tests/test_micro.py::test_fabric_by_hand_from_the_candidate_list",
            "tests/test_micro.py::test_fabric_3d_counts_particles_with_three_contacts",
        ),
        "the fabric counts contacts of particles with fewer than 2 (3D: 3) contacts",
    ),
    Mutant(
        "plot_force_sign",
        PLOTDATA,
        "    return -np.sum(contacts.ft * contacts.tangent, axis=1)\n",
        "    return np.sum(contacts.ft * contacts.tangent, axis=1)\n",
        (
            "tests/test_plot_values.py::test_tangential_force_values_follow_fig14_from_the_raw_arrays",
            "tests/test_plot_values.py::test_tangential_force_signs_of_a_sheared_lattice_follow_fig14",
        ),
        "the plots' tangential force with the sign opposite to Fig. 14",
    ),
    Mutant(
        "plot_mean_stress_3d",
        PLOTDATA,
        "        return -0.5 * float(np.trace(self.stress))\n",
        "        return -float(np.trace(self.stress)) / 3.0\n",
        ("tests/test_plot_values.py",),
        "the plots' mean stress p with the 3D formula -tr(sigma)/3 on a 2D state",
    ),
    Mutant(
        "pack_d50_by_count",
        "oval_core/apps/pack.py",
        "    cumulative = np.cumsum(volume[order])\n",
        "    cumulative = np.cumsum(np.ones_like(volume[order]))\n",
        (
            "tests/test_pack.py::test_report_agrees_with_a_fresh_run_of_the_written_file",
            "tests/test_pack.py::test_spheres",
        ),
        "D50 the median by count, not by mass",
    ),
)


# ------------------------------------------------------------------ the copy
def export(revision: str | None, dest: Path) -> None:
    """The tree to mutate: ``revision`` by ``git archive``, or the working tree
    (tracked and untracked files git does not ignore) when it is None."""
    dest.mkdir(parents=True)
    if revision is not None:
        archive = subprocess.run(["git", "archive", revision], cwd=ROOT, check=True,
                                 capture_output=True).stdout  # fmt: skip
        subprocess.run(["tar", "-x", "-C", str(dest)], input=archive, check=True)
        return
    listed = subprocess.run(["git", "ls-files", "-co", "--exclude-standard", "-z"], cwd=ROOT,
                            check=True, capture_output=True, text=True).stdout  # fmt: skip
    for name in filter(None, listed.split("\0")):
        source = ROOT / name
        if source.is_file():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, dest / name)


def user_kernel_cache() -> Path:
    """Where this machine's oval keeps its composed kernels (as oval_core.compose)."""
    if os.environ.get("OVAL_CACHE_DIR"):
        return Path(os.environ["OVAL_CACHE_DIR"]) / "kernels"
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "oval" / "kernels"


def seed_caches(tree: Path, cache: Path) -> int:
    """Start the copy warm: for every source file identical to the real tree's,
    take the real file's mtime and numba's cached code beside it, and copy the
    composed kernels. numba checks each entry against its source's mtime and
    size, and a composed kernel's name is the hash of all it imports, so only
    what still matches the copy's sources is ever used. Returns the files seeded."""
    seeded = 0
    for path in tree.rglob("*.py"):
        real = ROOT / path.relative_to(tree)
        if not real.is_file() or real.read_bytes() != path.read_bytes():
            continue
        stat = real.stat()
        os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns))
        for cached in real.parent.glob(f"__pycache__/{real.stem}.*.nb[ic]"):
            (path.parent / "__pycache__").mkdir(exist_ok=True)
            shutil.copy2(cached, path.parent / "__pycache__" / cached.name)
            seeded += 1
    kernels = user_kernel_cache()
    if kernels.is_dir():
        shutil.copytree(kernels, cache / "kernels", dirs_exist_ok=True)
    return seeded


def module_name(tree: Path, path: Path) -> str:
    parts = list(path.relative_to(tree).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def importers(tree: Path) -> dict[str, set[str]]:
    """module -> the modules of the copy that import it, directly or not."""
    files = {module_name(tree, p): p for top in ("oval_core", "oval_plugins")
             for p in (tree / top).rglob("*.py")}  # fmt: skip
    direct: dict[str, set[str]] = {name: set() for name in files}
    for name, path in files.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        try:
            tree_ = ast.parse(path.read_text())
        except SyntaxError:
            continue
        for node in ast.walk(tree_):
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    base = importlib.util.resolve_name("." * node.level + base, package)
                targets = [base] + [f"{base}.{a.name}" for a in node.names]
            for target in targets:
                if target in direct:
                    direct[target].add(name)
    closure: dict[str, set[str]] = {}
    for name in files:
        seen, todo = set(), [name]
        while todo:
            for user in direct[todo.pop()]:
                if user not in seen:
                    seen.add(user)
                    todo.append(user)
        closure[name] = seen
    return closure


def forget_numba_caches(tree: Path, modules) -> int:
    """Delete numba's cached machine code of these modules of the copy."""
    gone = 0
    for name in modules:
        path = tree.joinpath(*name.split("."))
        path = path / "__init__.py" if path.is_dir() else path.with_suffix(".py")
        stem = path.stem
        for cached in path.parent.glob(f"__pycache__/{stem}.*.nb[ic]"):
            cached.unlink()
            gone += 1
    return gone


@dataclass
class Outcome:
    name: str
    status: str  # killed, survived, stale, broken
    seconds: float
    detail: str = ""
    failed: list[str] = field(default_factory=list)


class Harness:
    def __init__(self, tree: Path, cache: Path, timeout: float, verbose: bool,
                 every: bool = False) -> None:  # fmt: skip
        self.tree, self.cache, self.timeout, self.verbose = tree, cache, timeout, verbose
        self.every = every
        self.env = dict(os.environ, PYTHONPATH=str(tree), OVAL_CACHE_DIR=str(cache),
                        PYTHONDONTWRITEBYTECODE="1")  # fmt: skip
        for name in ("NUMBA_CACHE_DIR", "NUMBA_DISABLE_JIT", "PYTEST_ADDOPTS"):
            self.env.pop(name, None)
        self.importers = importers(tree)

    def check_import(self) -> None:
        out = subprocess.run([sys.executable, "-c", "import oval_core; print(oval_core.__file__)"],
                             cwd=self.tree, env=self.env, capture_output=True, text=True,
                             check=True).stdout.strip()  # fmt: skip
        if not Path(out).resolve().is_relative_to(self.tree.resolve()):
            raise SystemExit(f"the copy imports oval_core from {out}, not from {self.tree}")

    def pytest(self, tests, timeout: float | None = None) -> tuple[int, str, list[str]]:
        first = [] if self.every else ["-x"]  # -x: the first failure kills the mutant
        command = [sys.executable, "-m", "pytest", "-q", *first, "-p", "no:cacheprovider",
                   "--no-header", "-rf", *tests]  # fmt: skip
        try:
            done = subprocess.run(command, cwd=self.tree, env=self.env, capture_output=True,
                                  text=True, timeout=timeout or self.timeout)  # fmt: skip
        except subprocess.TimeoutExpired:
            return -1, "timeout", []
        failed = [line.split()[1] for line in done.stdout.splitlines()
                  if line.startswith(("FAILED ", "ERROR "))]  # fmt: skip
        return done.returncode, done.stdout[-3000:] + done.stderr[-2000:], failed

    def kernels(self) -> set[str]:
        return {p.name for p in (self.cache / "kernels").glob("oval_kernel_*.py")}

    def run(self, mutant: Mutant) -> Outcome:
        path = self.tree / mutant.path
        original = path.read_text()
        stat = path.stat()
        started = time.perf_counter()
        try:
            mutated = mutant.apply(original)
        except ValueError as err:
            return Outcome(mutant.name, "broken", 0.0, str(err))
        module = module_name(self.tree, path)
        users = self.importers.get(module, set())
        compiled = "/kernels/" in mutant.path or mutant.path.endswith("/kernels.py")
        before = self.kernels()
        forget_numba_caches(self.tree, users)
        try:
            path.write_text(mutated)
            os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns + 7_000_000_000))
            rc, log, failed = self.pytest(mutant.tests)
        finally:
            path.write_text(original)
            os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns))
            forget_numba_caches(self.tree, users)
        seconds = time.perf_counter() - started
        if rc in (4, 5):
            return Outcome(mutant.name, "broken", seconds, f"pytest exit {rc}: {log[-800:]}")
        if rc == 0:
            if compiled and not (self.kernels() - before):
                return Outcome(
                    mutant.name,
                    "stale",
                    seconds,
                    "no new composed kernel: the cache hash missed the change",
                )
            return Outcome(mutant.name, "survived", seconds, log[-800:] if self.verbose else "")
        return Outcome(mutant.name, "killed", seconds, "timeout" if rc == -1 else "", failed)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("names", nargs="*", help="mutants to run (default: all)")
    parser.add_argument("--revision", default="HEAD", help="git revision to mutate (HEAD)")
    parser.add_argument("--worktree", action="store_true", help="mutate the working tree")
    parser.add_argument("--list", action="store_true", help="list the mutants and exit")
    parser.add_argument("--json", type=Path, help="write the outcomes here")
    parser.add_argument("--keep", action="store_true", help="keep the temporary copy")
    parser.add_argument(
        "--cold",
        action="store_true",
        help="start with empty caches (compile everything in the copy)",
    )
    parser.add_argument("--timeout", type=float, default=400.0, help="seconds per pytest run")
    parser.add_argument("-v", "--verbose", action="store_true")
    parser.add_argument("--every", action="store_true",
                        help="run all of each mutant's tests (not up to the first failure) "
                        "and list every test that fails: which tests kill it")  # fmt: skip
    args = parser.parse_args(argv)
    chosen = [m for m in MUTANTS if not args.names or m.name in args.names]
    unknown = set(args.names) - {m.name for m in MUTANTS}
    if unknown:
        parser.error(f"unknown mutants: {', '.join(sorted(unknown))}")
    if args.list:
        for m in chosen:
            print(f"{m.name:26s} {m.path}\n{'':26s} {m.why}\n{'':26s} tests: {', '.join(m.tests)}")
        return 0
    folder = Path(tempfile.mkdtemp(prefix="oval-mutants-"))
    tree = folder / "main"
    export(None if args.worktree else args.revision, tree)
    shared = ROOT.parent / "shared"
    if shared.exists():
        (folder / "shared").symlink_to(shared)
    if not args.cold:
        seed_caches(tree, folder / "cache")
    harness = Harness(tree, folder / "cache", args.timeout, args.verbose, args.every)
    started = time.perf_counter()
    try:
        harness.check_import()
        tests = sorted({t for m in chosen for t in m.tests})
        rc, log, failed = harness.pytest(tests, timeout=4 * args.timeout)
        print(f"baseline: {len(tests)} test selections, {time.perf_counter() - started:.0f} s, "
              f"{'pass' if rc == 0 else 'FAIL'}", flush=True)  # fmt: skip
        if rc != 0:
            print(log)
            return 2
        outcomes = []
        for mutant in chosen:
            outcome = harness.run(mutant)
            outcomes.append(outcome)
            print(
                f"{outcome.status:9s} {mutant.name:26s} {outcome.seconds:6.1f} s  "
                f"{' '.join(outcome.failed)[: 4000 if args.every else 120]}{outcome.detail[:300]}",
                flush=True,
            )
    finally:
        if not args.keep:
            shutil.rmtree(folder, ignore_errors=True)
    killed = sum(o.status == "killed" for o in outcomes)
    total = time.perf_counter() - started
    # CPU time of the test processes: about the wall time on an idle machine
    used = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (used.ru_utime + used.ru_stime) / 60
    print(f"score: {killed}/{len(outcomes)} killed ({100.0 * killed / len(outcomes):.0f} %), "
          f"{total / 60:.1f} min wall, {cpu:.1f} min CPU")  # fmt: skip
    if args.json:
        args.json.write_text(json.dumps({
            "revision": "worktree" if args.worktree else args.revision,
            "killed": killed, "total": len(outcomes), "minutes": round(total / 60, 1),
            "cpu_minutes": round(cpu, 1),
            "outcomes": [o.__dict__ for o in outcomes]}, indent=1))  # fmt: skip
    return 0 if killed == len(outcomes) else 1


if __name__ == "__main__":
    sys.exit(main())
