"""boundary.tight_fitting (manual §7.2, §8.1.4, §8.2.8): the strings found
on a hand-built hex lattice are exactly its outer columns; displacement
modes follow F to round-off (mode 3 also the cell's spin); the membrane
holds its stress on the branch vectors and keeps the other components at
their values at the break; the frictw limit; ncownt re-finds the strings;
the energy balance stays at the periodic level; a 3D scene and a bad
iflexc are refused naming file, line and field."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from oval_core.api import Assembly, InputError, RunParameters, hookimpl
from oval_core.scene import Scene, Segment
from oval_core.testing import BoundarySpec, parametrize_with_checks
from oval_plugins.boundary_tight_fitting import plugin
from oval_plugins.boundary_tight_fitting.kernels import (
    B_ACTIVE,
    B_AXIS,
    B_FORCE,
    B_FRICTW,
    B_HEADER,
    B_MODE,
    B_NHIGH,
    B_NLOW,
    B_NSLIDE,
    B_SIGMA,
    P_MODE,
    P_NORMAL,
    P_POS,
    P_SIGN,
    P_SIZE,
)
from oval_plugins.boundary_tight_fitting.strings import find_strings, membrane_area

REPO = Path(__file__).resolve().parents[3]
COLUMNS, ROWS = 8, 8
GAP = 0.999  # centre distance over diameter: every neighbour overlaps a little


@parametrize_with_checks([BoundarySpec(plugin)])
def test_conformance(spec, check):
    check(spec)


def lattice(columns=COLUMNS, rows=ROWS, gap=GAP, transpose=False):
    """A hex lattice of disks of radius 0.5 in a periodic cell: rows along
    x1, odd rows shifted by half a spacing; (positions, cell). With
    ``transpose`` the columns run along x2 instead."""
    d = gap
    h = d * math.sqrt(3.0) / 2.0
    pos = np.zeros((columns * rows, 3))
    for r in range(rows):
        for c in range(columns):
            pos[r * columns + c, :2] = ((c + 0.25 + 0.5 * (r % 2)) * d, (r + 0.5) * h)
    cell = np.diag([columns * d, rows * h, 1.0])
    if transpose:
        pos[:, [0, 1]] = pos[:, [1, 0]]
        cell = np.diag([rows * h, columns * d, 1.0])
    return pos, cell


def scene(segments, *, transpose=False, ncownt=0, frictw=0.5, pcrit=(0.3, 0.3, 0.0), **extra):
    pos, cell = lattice(transpose=transpose)
    n = pos.shape[0]
    assembly = Assembly(kshape=1, dim=2, xcell=cell, shape_params=np.full((n, 1), 0.5),
                        positions=pos, orientations=np.zeros((n, 0)),
                        source="<lattice>")  # fmt: skip
    params = RunParameters(algori=1, kn=1.0, kratio=1.0, frict=0.5, frictw=frictw, sep=0.4,
                           pcrit=pcrit, rho=1.0, dt=0.0, iupdtm=200, ncownt=ncownt)  # fmt: skip
    return Scene(name="lattice", params=params, segments=segments, assembly=assembly,
                 plugins={"shape": "circle", "contact": "linear", "control": "servo",
                          "writers": extra.pop("writers", [])})  # fmt: skip


def hold(steps, iflexc=0, icontr="000000", rate=(0, 0, 0, 0, 0, 0), **kw):
    return Segment(icontr=icontr, defrat=rate, igoal=70, finalv=float(steps), ipts=int(steps),
                   iflexc=iflexc, **kw)  # fmt: skip


def expected_strings(transpose=False):
    """The lattice's outer columns, row by row: (low, high)."""
    low = np.array([r * COLUMNS for r in range(ROWS)])
    return low, low + COLUMNS - 1


# ------------------------------------------------------------------ the strings
def lattice_contacts(pos, cell):
    """Every touching pair of the lattice with its image shift (i < j)."""
    inverse = np.linalg.inv(cell)
    rows = []
    for i in range(len(pos)):
        for j in range(i + 1, len(pos)):
            for kx in (-1, 0, 1):
                for ky in (-1, 0, 1):
                    branch = pos[j] - pos[i] + cell @ np.array([kx, ky, 0])
                    if np.linalg.norm(branch[:2]) < 1.0:
                        rows.append((i, j, kx, ky, *branch[:2]))
    rows = np.array(rows)
    s = (pos @ inverse.T)[:, :2]
    return s, rows[:, 0].astype(int), rows[:, 1].astype(int), rows[:, 2:4].astype(int), rows[:, 4:]


@pytest.mark.parametrize("transpose", [False, True])
def test_the_strings_of_a_hex_lattice_are_its_outer_columns(transpose):
    pos, cell = lattice(transpose=transpose)
    s, a, b, shift, branch = lattice_contacts(pos, cell)
    assert a.size == 3 * COLUMNS * ROWS  # six neighbours each
    axis = 1 if transpose else 0
    strings = find_strings(s, a, b, shift, branch, axis)
    low, high = expected_strings()
    # in order along the periodic direction, each next to the one before
    assert strings.low.tolist() == low.tolist() and strings.high.tolist() == high.tolist()
    assert strings.outside == 0 and strings.offset == 0.0
    # the contacts across the seam: one along each row and two diagonals per odd row... every
    # row's outer pair touches through the seam once horizontally and twice diagonally
    assert strings.cut == ROWS + ROWS
    assert strings.low_shift.tolist() == [0] * (ROWS - 1) + [1]
    # the membrane's area: the band between the outer columns' zigzags
    d, h = GAP, GAP * math.sqrt(3.0) / 2.0
    period = cell[:2, 1 - axis]
    area = membrane_area(pos, strings.low, strings.low_shift, strings.high, strings.high_shift,
                         period)  # fmt: skip
    assert area == pytest.approx((COLUMNS - 1) * d * ROWS * h, rel=1e-12)


def test_a_shifted_seam_is_chosen_where_the_strings_are_cleanest():
    """Moved by a third of a spacing, the lattice is cut at another offset
    and the strings are still two whole columns, no particle outside."""
    pos, cell = lattice()
    pos[:, 0] += 0.37 * cell[0, 0]
    s, a, b, shift, branch = lattice_contacts(pos, cell)
    strings = find_strings(s, a, b, shift, branch, 0)
    assert strings.outside == 0
    assert strings.low.size == ROWS and strings.high.size == ROWS
    columns = np.round((pos[:, 0] - strings.wrap * cell[0, 0]) / GAP, 6)
    assert np.unique(columns[strings.low]).size <= 2  # one zigzag column
    assert np.ptp(columns[strings.high] - columns[strings.low]) == 0.0


# ------------------------------------------------------------------ the break
def test_the_break_cuts_the_seam_and_fits_the_cell_to_the_membrane():
    from oval_core.run import Run

    run = Run(scene([hold(2), hold(2, iflexc=2)]))
    assert run.boundary.name == "tight_fitting"
    contacts_before = run.n_contacts
    run.run()
    assert run.bparams[B_ACTIVE] == 1.0 and run.bparams[B_MODE] == 2
    assert run.periodic.tolist()[:2] == [0, 1]
    low, high = expected_strings()
    assert run.tight_strings.low.tolist() == low.tolist()
    assert run.tight_strings.high.tolist() == high.tolist()
    assert run.n_contacts == contacts_before - 2 * ROWS  # the seam's contacts are gone
    # the cell's width is the membrane's: the distance between the outer columns
    assert run.cell_volume() == pytest.approx((COLUMNS - 1) * GAP * run.H0[1, 1], rel=1e-9)
    flags = run.boundary.boundary_particles(run)
    assert np.flatnonzero(flags).tolist() == sorted([*low, *high])


# ------------------------------------------------------------------ the modes
class Mark:
    """Keeps the state at the start of segment ``index``."""

    def __init__(self, index):
        self.index, self.state = index, {}

    @hookimpl
    def oval_segment_start(self, run, segment, index):
        if index == self.index:
            self.state = {"pos": run.pos.copy(), "F": run.F.copy(), "stress": run.stress.copy(),
                          "bparams": run.bparams.copy()}  # fmt: skip


def run_marked(sc, index):
    from oval_core.run import Run

    run = Run(sc)
    mark = Mark(index)
    run.registry.manager.register(mark, name="mark")
    run.run()
    return run, mark.state


def string_particles(run):
    return np.concatenate([run.tight_strings.low, run.tight_strings.high])


@pytest.mark.parametrize("mode", [2, 3])
def test_displacement_modes_carry_the_centres_with_f_to_round_off(mode):
    rate = (2.0e-5, -3.0e-5, 0.0, 1.0e-5, 0.0, 0.0)
    run, start = run_marked(scene([hold(2), hold(20, iflexc=mode), hold(300, rate=rate)]), 3)
    strings = string_particles(run)
    assert run.F[0, 1] > 2e-3 and run.F[1, 1] < 1.0 - 5e-3
    relative = run.F @ np.linalg.inv(start["F"])
    expected = start["pos"][strings] @ relative.T
    assert np.allclose(run.pos[strings], expected, rtol=0, atol=1e-12)
    assert np.max(np.abs(run.vel[strings, :2])) < 1e-15  # no motion beyond the mean field
    interior = np.setdiff1d(np.arange(run.n), strings)
    assert np.max(np.abs(run.vel[interior, :2])) > 1e-12  # which the interior has
    L = run.Fdot @ np.linalg.inv(run.F)  # the output snapshot set the spin last
    spin = 0.5 * (L[1, 0] - L[0, 1])
    if mode == 3:  # the cell's spin, ½ of the F12 rate
        assert np.allclose(run.omega[strings, 2], spin, rtol=1e-9, atol=0)
        assert spin == pytest.approx(-0.5e-5, rel=1e-2)
    else:
        assert not np.allclose(run.omega[strings, 2], spin, rtol=1e-3, atol=0)


@pytest.mark.parametrize("transpose", [False, True])
def test_the_membrane_holds_its_stress_on_the_branch_vectors(transpose):
    """Mode 1 in equilibrium: the contacts' Σ f⊗l over the membrane's area
    is the applied stress (to 1e-6), and so is each string's net force
    normal to it over the face."""
    iflexc = 10 if transpose else 1
    axis = 1 if transpose else 0
    run, start = run_marked(scene([hold(2), hold(3000, iflexc=iflexc)], transpose=transpose), 2)
    applied = run.bparams[B_SIGMA : B_SIGMA + 3]
    creation = start["stress"]
    assert applied.tolist() == [creation[0, 0], creation[1, 1], creation[0, 1]]
    run._snapshot()
    record = run.macro(extra=False)
    assert record["chi1"] < 1e-6
    moments = run.stress * run.cell_volume()  # Σ f⊗l, the contacts'
    area = record["extra"]["tight_area"]
    assert moments[axis, axis] / area == pytest.approx(applied[axis], rel=1e-6)
    for side in ("low", "high"):
        assert record["extra"][f"tight_{side}_stress"] == pytest.approx(applied[axis], rel=1e-6)


def test_the_membrane_keeps_the_other_components_at_their_values_at_the_break():
    """No hydrofracturing: compressed along the strings, the membrane's σ22
    and σ12 stay those of the break while the assembly's σ22 grows; σ11 is
    the servo's target (icontr digit 1)."""
    rate = (0.0, -2.0e-5, 0.0, 0.0, 0.0, 0.0)
    segments = [hold(2), hold(100, iflexc=1), hold(400, icontr="100000", rate=rate)]
    run, start = run_marked(scene(segments), 3)
    applied = run.bparams[B_SIGMA : B_SIGMA + 3]
    broken = start["bparams"][B_SIGMA : B_SIGMA + 3]
    assert applied[1] == broken[1] and applied[2] == broken[2]
    assert run.stress[1, 1] < 1.5 * broken[1]  # compression negative: σ22 grew
    assert applied[0] == run.target[0]
    assert run.stress[0, 0] == pytest.approx(run.target[0], rel=2e-2)


# ------------------------------------------------------------------ frictw
def stage_call(mode, contact_force, frictw=0.5, velocity=(0.0, 0.0)):
    """The stage on one string particle (the low string of the x1 faces;
    the high string is another particle) with the given contact force."""
    from oval_core.kernels.state import Cell, Particles
    from oval_plugins.boundary_tight_fitting.kernels import boundary_interactions

    n = 2
    z = np.zeros((n, 3))
    force = z.copy()
    force[0, :2] = contact_force
    vel = z.copy()
    vel[0, :2] = velocity
    coef = np.zeros((n, 6))
    coef[:, 0], coef[:, 1] = 0.9, 0.5  # u' = 0.9 u + 0.5 F
    pos = np.array([[0.0, 0.0, 0.0], [5.0, 0.0, 0.0]])
    particles = Particles(pos, vel, z.copy(), np.zeros((n, 4)), force, z.copy(), np.ones(n),
                          np.ones((n, 3)), coef, np.full(n, 0.5), np.full((n, 1), 0.5),
                          z.copy())  # fmt: skip
    eye = np.eye(3)
    cell = Cell(np.diag([6.0, 1.0, 1.0]), eye.copy(), np.zeros((3, 3)), eye.copy(),
                np.zeros((3, 3)), np.zeros((3, 3)))  # fmt: skip
    bparams = np.zeros(B_HEADER + 2 * P_SIZE)
    bparams[B_ACTIVE], bparams[B_MODE], bparams[B_AXIS] = 1.0, mode, 0.0
    bparams[B_NLOW] = bparams[B_NHIGH] = 1.0
    bparams[B_FRICTW] = frictw
    blocks = bparams[B_HEADER:].reshape(-1, P_SIZE)
    blocks[:, 0] = (0, 1)
    blocks[:, 1] = 1.0
    blocks[:, P_POS] = np.nan
    blocks[:, P_MODE], blocks[:, P_NORMAL], blocks[:, P_SIGN] = mode, 0.0, (1.0, -1.0)
    boundary_interactions(particles, cell, bparams, 1.0, True)
    return force[0, :2].copy(), bparams


@pytest.mark.parametrize("mode", [4, 5])
def test_the_frictw_limit_holds_or_lets_a_string_particle_slide(mode):
    # pressed against the boundary (normal reaction 1), pulled along it by 0.3: held
    force, bparams = stage_call(mode, (-1.0, 0.3))
    assert force.tolist() == [0.0, 0.0] and bparams[B_NSLIDE] == 0
    # a pull of 0.8 beats frictw·|normal| = 0.5: it slides, the boundary takes 0.5
    force, bparams = stage_call(mode, (-1.0, 0.8))
    assert force[0] == 0.0 and force[1] == pytest.approx(0.3, abs=1e-15)
    assert bparams[B_NSLIDE] == 1 and bparams[B_FORCE + 1] == pytest.approx(-0.5, abs=1e-15)
    # moving along the boundary: friction stops it within the limit, or brakes it at the limit
    force, _ = stage_call(mode, (-1.0, 0.0), velocity=(0.0, 0.1))
    assert force[1] == pytest.approx(-0.18, abs=1e-15)  # 0.9·0.1/0.5: the stopping force
    force, _ = stage_call(mode, (-1.0, 0.0), velocity=(0.0, 1.0))
    assert force[1] == pytest.approx(-0.5, abs=1e-15)
    # modes 2/3 hold it whatever the pull
    force, _ = stage_call(mode - 2, (-1.0, 0.8))
    assert force.tolist() == [0.0, 0.0]


def test_frictionless_sides_let_the_strings_slide_in_a_run():
    rate = (0.0, -2.0e-5, 0.0, 3.0e-5, 0.0, 0.0)
    drift = {}
    for frictw in (0.0, 100.0):
        sc = scene([hold(2), hold(5, iflexc=4), hold(200, rate=rate)], frictw=frictw)
        run, start = run_marked(sc, 3)
        strings = string_particles(run)
        relative = run.F @ np.linalg.inv(start["F"])
        expected = start["pos"][strings] @ relative.T
        # normal to the strings they move with the mean field whatever frictw
        assert np.max(np.abs(run.vel[strings, 0])) < 1e-15
        drift[frictw] = np.max(np.abs(run.pos[strings, 1] - expected[:, 1]))
        if frictw == 0.0:
            assert run.macro(extra=False)["extra"]["tight_nslide"] > 0
    assert drift[100.0] < 1e-12
    assert drift[0.0] > 1e-6


# ------------------------------------------------------------------ ncownt
def test_ncownt_finds_the_strings_again_every_ncownt_steps(monkeypatch):
    from oval_core.run import Run

    calls = []
    original = type(plugin).refind

    def counting(self, run):
        calls.append(run.step_count)
        original(self, run)

    monkeypatch.setattr(type(plugin), "refind", counting)
    run = Run(scene([hold(2), hold(2, iflexc=2), hold(50)], ncownt=7))
    run.run()
    assert len(calls) >= 3 and np.all(np.diff(calls) == 7), calls
    # the lattice's topology has not changed: the same strings
    low, high = expected_strings()
    assert run.tight_strings.low.tolist() == low.tolist()
    assert run.tight_strings.high.tolist() == high.tolist()


def test_ncownt_zero_never_finds_them_again(monkeypatch):
    from oval_core.run import Run

    calls = []
    monkeypatch.setattr(type(plugin), "refind", lambda self, run: calls.append(1))
    Run(scene([hold(2), hold(2, iflexc=2), hold(50)], ncownt=0)).run()
    assert calls == []


def test_a_string_found_again_goes_round_a_particle_that_left():
    """The topology changes (a particle of the low string is taken out):
    the string found again goes through the next column there."""
    from oval_core.run import Run

    run = Run(scene([hold(2), hold(2, iflexc=2)], ncownt=10**6))
    run.run()
    gone = int(run.tight_strings.low[3])
    run.pos[gone, 0] -= 3.0  # out of the assembly
    run._rebuild()
    run._snapshot()
    plugin.refind(run)
    new = run.tight_strings.low.tolist()
    assert gone not in new and gone + 1 in new  # its neighbour in the next column
    assert run.bparams[B_NLOW] == len(new)
    assert run.boundary.boundary_particles(run)[gone + 1]


# ------------------------------------------------------------------ energy
def circles_scene(iflexc, load):
    from oval_core.api import read_dfile

    assembly = read_dfile(REPO / "samples/startfiles/Dcircles_1000")
    params = RunParameters(algori=1, kn=1.0, kratio=1.0, frict=0.5, frictw=0.5, sep=0.4,
                           pcrit=(0.05, 0.05, 0.0), rho=0.0, dt=0.0, iupdtm=200)  # fmt: skip
    segments = [hold(10), hold(200, iflexc=iflexc), *load]
    return Scene(name="circles", params=params, segments=segments, assembly=assembly,
                 plugins={"shape": "circle", "contact": "linear", "control": "servo",
                          "writers": []})  # fmt: skip


@pytest.mark.parametrize("iflexc", [1, 2, 3, 4, 5, 10, 11, 22, 12])
def test_the_energy_balance_stays_at_the_periodic_level(iflexc):
    from oval_core.run import Run

    load = [hold(800, icontr="100000", rate=(0.0, -2.0e-5, 0.0, 0.0, 0.0, 0.0))]
    periodic = Run(circles_scene(0, load))
    periodic.run()
    tight = Run(circles_scene(iflexc, load))
    tight.run()
    assert tight.boundary.name == "tight_fitting" and periodic.boundary.name == "periodic"
    base = periodic.last_record["energy_residual"]
    residual = tight.last_record["energy_residual"]
    print(f"iflexc {iflexc}: residual {residual:.3e}, periodic {base:.3e}")
    assert residual < max(3.0 * base, 1e-5), (residual, base)


# ------------------------------------------------------------------ refusals
def runfile_with(tmp_path, iflexc, line=36):
    """The sample TightBiaxial with ``iflexc`` on its break segment (line 36)."""
    lines = (REPO / "samples/runfiles/TightBiaxial").read_text().splitlines()
    fields = lines[line - 1].split()
    fields[12] = str(iflexc)  # icontr, six rates, igoal, krotat, finalv, ipts, idump, iflexc
    lines[line - 1] = "  ".join(fields)
    path = tmp_path / "Tight"
    path.write_text("\n".join(lines) + "\n")
    return path


def oval(args):
    from oval_core.cli import main

    return CliRunner().invoke(main, args)


def test_the_sample_runfile_reads_as_the_manual_lays_it_out():
    from oval_core.api import read_runfile

    params, segments = read_runfile(REPO / "samples/runfiles/TightBiaxial")[:2]
    assert [s.iflexc for s in segments] == [0, 1, 0, 0]
    assert [s.icontr for s in segments] == ["000000", "000000", "110000", "100000"]


def test_a_3d_scene_is_refused_naming_the_line(tmp_path):
    path = runfile_with(tmp_path, 1)
    result = oval(["run", str(path), str(REPO / "samples/startfiles/Dspheres_1800"), "--out",
                   str(tmp_path / "out")])  # fmt: skip
    assert result.exit_code == 2
    assert "line 36" in result.output and "iflexc" in result.output
    assert "2D only" in result.output and str(path) in result.output


@pytest.mark.parametrize("iflexc, words", [(16, "each 0-5 or 9"),
                                           (19, "mixes rigid-flat walls")])  # fmt: skip
def test_a_bad_iflexc_is_a_one_line_error(tmp_path, iflexc, words):
    path = runfile_with(tmp_path, iflexc)
    result = oval(["run", str(path), str(REPO / "samples/startfiles/Dcircles_1000"), "--out",
                   str(tmp_path / "out")])  # fmt: skip
    assert result.exit_code == 2, result.output
    message = result.output.strip().splitlines()[-1]
    assert str(path) in message and "line 36" in message and "iflexc" in message
    assert words in message


def test_other_sides_on_a_later_segment_are_refused(tmp_path):
    from oval_core.run import Run

    with pytest.raises(InputError, match="x2 faces") as error:
        Run(scene([hold(2), hold(2, iflexc=2), hold(2, iflexc=20)]))
    assert error.value.field == "iflexc"


# ------------------------------------------------------------------ outputs
def test_g_files_and_part_posn_mark_the_string_particles(tmp_path, monkeypatch):
    from oval_core.plotting.data import load_state
    from oval_core.run import Run

    sc = scene([hold(2), hold(2, iflexc=2), hold(2, iplot=1)], writers=["gfile", "afile"])
    Run(sc, out_dir=tmp_path).run()
    gfile = sorted(tmp_path.glob("G*lattice*"))[-1]
    state = load_state(gfile)
    low, high = expected_strings()
    assert np.flatnonzero(state.boundary).tolist() == sorted([*low, *high])
    assert state.closed == (0,)
    monkeypatch.chdir(tmp_path)
    result = oval(["plot", "--type", "part_posn", str(gfile), "-o", "pp"])
    assert result.exit_code == 0, result.output
    afile = (tmp_path / "Alattice.txt").read_text()
    assert "tight_low_stress" in afile and "tight_area" in afile


def test_g_files_archives_and_plots_carry_the_membrane(tmp_path, monkeypatch):
    import h5py

    from oval_core.plotting.data import load_state
    from oval_core.run import Run

    sc = scene([hold(2), hold(2, iflexc=1), hold(2, iplot=1)], writers=["gfile", "hdf5"])
    run = Run(sc, out_dir=tmp_path)
    run.run()
    state = load_state(sorted(tmp_path.glob("G*lattice*"))[-1])
    # one segment per string particle, to the next (the last to the first's image)
    assert state.membrane.shape == (2 * ROWS, 2, 2)
    low, _ = expected_strings()
    assert np.allclose(state.membrane[:ROWS, 0], state.pos[low])
    period = run.cell_matrix()[:2, 1]
    assert np.allclose(state.membrane[:ROWS, 1].sum(axis=0), period)
    assert np.allclose(state.membrane[ROWS:, 1].sum(axis=0), period)
    with h5py.File(tmp_path / "lattice.h5") as archive:
        snaps = archive["snapshots"]
        last = snaps[sorted(snaps)[-1]]["boundary"]
        assert last["membrane_branch"].shape == (2 * ROWS, 3)
    monkeypatch.chdir(tmp_path)
    gfile = sorted(tmp_path.glob("G*lattice*"))[-1]
    for kind in ("part_posn", "contact_forc"):
        result = oval(["plot", "--type", kind, str(gfile), "-o", "pp"])
        assert result.exit_code == 0, result.output
        assert 'class="membrane"' in (tmp_path / f"pp_{kind}.svg").read_text()
    # displacement-controlled sides have no membrane
    run = Run(scene([hold(2), hold(2, iflexc=2)]))
    run.run()
    assert run.boundary.membrane_segments(run)[0].shape == (0, 3)


def test_a_periodic_scene_does_not_import_the_plugin():
    import subprocess
    import sys

    code = ("import sys; from oval_core.run import Run; import oval_core.api as api; "
            "sys.exit('oval_plugins.boundary_tight_fitting' in sys.modules)")  # fmt: skip
    assert subprocess.run([sys.executable, "-c", code], cwd=REPO).returncode == 0


def test_f_files_after_the_break_carry_the_strip_s_graph(tmp_path):
    from oval_core.api import particle_graph
    from oval_core.run import Run

    run = Run(scene([hold(2), hold(2, iflexc=2), hold(2, imicro=1)], writers=["afile"]),
              out_dir=tmp_path)  # fmt: skip
    run.run()
    assert {"Fa003lattice", "Fb003lattice", "Fc003lattice", "Fd003lattice"} <= {
        p.name for p in tmp_path.iterdir()}  # fmt: skip
    graph = particle_graph(run)
    # the strip's graph: every particle a vertex, the seam's contacts gone, the
    # faces beyond the strings dropped
    assert graph.n_vertices == run.n and graph.n_edges == 3 * run.n - 2 * ROWS
    assert graph.euler_characteristic() == 0


def test_the_fb_file_after_the_break_marks_the_string_particles(tmp_path):
    from oval_core.run import Run
    from oval_plugins.writer_ffiles import read_fb

    run = Run(scene([hold(2), hold(2, iflexc=2), hold(2, imicro=1)], writers=["ffiles"]),
              out_dir=tmp_path)  # fmt: skip
    run.run()
    low, high = expected_strings()
    expected = np.zeros(run.n, dtype=np.int64)
    expected[low] = expected[high] = 1
    assert read_fb(tmp_path / "Fb003lattice")["bset"].tolist() == expected.tolist()


# ------------------------------------------------------------------ scenes
def test_the_sample_toml_scene_selects_the_plugin_and_converts_back(tmp_path):
    from oval_core.api import read_runfile, read_scene_toml
    from oval_core.run import Run

    toml = REPO / "samples/scenes/TightBiaxial.toml"
    sc = read_scene_toml(toml)
    assert sc.plugins["boundary"] == "tight_fitting"
    assert Run(sc).boundary.name == "tight_fitting"
    result = oval(["convert", str(toml), "-o", str(tmp_path / "Back")])
    assert result.exit_code == 0, result.output
    back = (tmp_path / "Back").read_text().splitlines()
    sample = (REPO / "samples/runfiles/TightBiaxial").read_text().splitlines()
    assert back[29:] == sample[29:]  # the path, to the letter
    assert [s.iflexc for s in read_runfile(tmp_path / "Back")[1]] == [0, 1, 0, 0]
    # and the RunFile to a scene again
    result = oval(
        [
            "convert",
            str(REPO / "samples/runfiles/TightBiaxial"),
            str(REPO / "samples/startfiles/Dcircles_1000"),
            "-o",
            str(tmp_path / "t.toml"),
        ]
    )
    assert result.exit_code == 0, result.output
    again = read_scene_toml(tmp_path / "t.toml")
    assert [s.iflexc for s in again.segments] == [0, 1, 0, 0]
    assert Run(again).boundary.name == "tight_fitting"  # chosen by iflexc


# ------------------------------------------------------------------ restarts
def restart_scene(sc, path, segments):
    """``sc`` continued from the C-file ``path`` (istart = 3) on ``segments``."""
    from oval_core.formats.restart import read_cfile

    restart = read_cfile(path)
    return Scene(name=sc.name + "Rest", params=sc.params, segments=segments,
                 assembly=restart["assembly"], plugins=dict(sc.plugins),
                 restart=restart)  # fmt: skip


def whole_state(run) -> dict:
    from oval_core.formats.restart import STATE_ARRAYS

    return {name: getattr(run, name).copy() for name in STATE_ARRAYS + ("bparams", "H0")}


@pytest.mark.parametrize("mode", [1, 4])
def test_a_c_file_restarts_a_broken_cell_bit_for_bit(tmp_path, mode):
    """Break, C-file, restart on the loading segment == one run, every state
    array to the bit; the restart is periodic only where the C-file's was."""
    from oval_core.run import Run

    def path(iflexc=0):
        rate = (0.0, -2.0e-5, 0.0, 1.0e-5, 0.0, 0.0)
        return [hold(2), hold(20, iflexc=mode, idump=1),
                hold(100, icontr="100000", rate=rate, iflexc=iflexc)]  # fmt: skip

    sc = scene(path(), ncownt=30)
    whole = Run(sc, out_dir=tmp_path / "whole")
    whole.run()
    dumped = tmp_path / "whole" / "C002-lattice"
    # the restart's path says which boundary goes on (iflexc repeated, as for walls)
    with pytest.raises(InputError, match="boundary.tight_fitting"):
        Run(restart_scene(sc, dumped, path()[2:]))
    rest = Run(restart_scene(sc, dumped, path(iflexc=mode)[2:]), out_dir=tmp_path / "rest")
    assert rest.periodic.tolist()[:2] == [0, 1]
    assert rest.tight_strings.low.tolist() == whole.tight_strings.low.tolist()
    rest.run()
    a, b = whole_state(whole), whole_state(rest)
    for name in a:
        assert np.array_equal(a[name], b[name]), name
    assert rest.last_record["extra"] == whole.last_record["extra"]


def test_a_periodic_c_file_breaks_later_as_the_restart_s_path_says(tmp_path):
    from oval_core.run import Run

    sc = scene([hold(2, idump=1), hold(2, iflexc=2)])
    Run(sc, out_dir=tmp_path / "whole").run()
    rest = Run(restart_scene(sc, tmp_path / "whole" / "C001-lattice", [hold(2, iflexc=2)]),
               out_dir=tmp_path / "rest")  # fmt: skip
    assert rest.periodic.tolist()[:2] == [1, 1]
    rest.run()
    assert rest.periodic.tolist()[:2] == [0, 1] and rest.bparams[B_MODE] == 2


class Stop:
    """Stops the run at output record ``at`` as Ctrl-C does."""

    def __init__(self, at):
        self.at = at

    @hookimpl(trylast=True)
    def oval_output(self, run, record):
        if record["iout"] == self.at:
            run._interrupted = "SIGINT"


def test_a_broken_run_stopped_mid_segment_resumes_bit_for_bit(tmp_path, monkeypatch):
    from oval_core.cli import load_scene, resume_scene
    from oval_core.formats.dfile import write_dfile
    from oval_core.formats.runfile import write_runfile
    from oval_core.run import Run

    monkeypatch.chdir(tmp_path)
    rate = (0.0, -2.0e-5, 0.0, 0.0, 0.0, 0.0)
    segments = [hold(2), hold(20, iflexc=1), Segment(icontr="100000", defrat=rate, igoal=70,
                                                      finalv=100.0, ipts=10)]  # fmt: skip
    sc = scene(segments, ncownt=15)
    write_runfile(tmp_path / "RunTight", sc.params, sc.segments)
    write_dfile(tmp_path / "Dlattice", sc.assembly)

    def legacy():
        loaded = load_scene("RunTight", "Dlattice")
        loaded.plugins["writers"] = ["afile", "bfile"]
        return loaded

    whole = Run(legacy(), out_dir=tmp_path / "whole")
    whole.run()
    first = Run(legacy(), out_dir=tmp_path / "stopped")
    first.registry.manager.register(Stop(at=12))
    assert first.run()["stopped"].startswith("interrupted")
    assert first.istep == 3 and first.bparams[B_ACTIVE] == 1.0  # inside the loading
    resumed, folder = resume_scene("stopped")
    again = Run(resumed, out_dir=folder)
    assert again.run()["stopped"] is None
    a, b = whole_state(whole), whole_state(again)
    for name in a:
        assert np.array_equal(a[name], b[name]), name
    for entry in ("ARunTight.txt", "BRunTight"):
        assert (tmp_path / "stopped" / entry).read_text() == (
            tmp_path / "whole" / entry).read_text(), entry  # fmt: skip


# ------------------------------------------------------------------ four sides
def perimeter():
    """The lattice's outer particles, counter-clockwise from particle 0."""
    bottom = list(range(COLUMNS))
    right = [r * COLUMNS + COLUMNS - 1 for r in range(1, ROWS)]
    top = [(ROWS - 1) * COLUMNS + c for c in range(COLUMNS - 2, -1, -1)]
    left = [r * COLUMNS for r in range(ROWS - 2, 0, -1)]
    return bottom + right + top + left


def test_the_ring_of_a_hex_lattice_is_its_perimeter():
    from oval_plugins.boundary_tight_fitting.strings import find_ring, ring_area

    pos, cell = lattice()
    s, a, b, shift, branch = lattice_contacts(pos, cell)
    ring = find_ring(s, a, b, shift, branch)
    assert ring.axis == 2 and ring.low.tolist() == perimeter() and ring.high.size == 0
    assert ring.outside == 0 and ring.offset == (0.0, 0.0)
    d, h = GAP, GAP * math.sqrt(3.0) / 2.0
    assert ring_area(pos, ring.low) == pytest.approx((COLUMNS - 1) * d * (ROWS - 1) * h,
                                                     rel=1e-12)  # fmt: skip


def test_four_displacement_sides_follow_f_to_round_off():
    rate = (2.0e-5, -3.0e-5, 0.0, 1.0e-5, 0.0, 0.0)
    run, start = run_marked(scene([hold(2), hold(20, iflexc=22), hold(300, rate=rate)]), 3)
    assert run.periodic.tolist()[:2] == [0, 0] and run.bparams[B_AXIS] == 2
    ring = run.tight_strings.low
    assert ring.tolist() == perimeter()
    expected = start["pos"][ring] @ (run.F @ np.linalg.inv(start["F"])).T
    assert np.allclose(run.pos[ring], expected, rtol=0, atol=1e-12)
    # the cell's area is the ring's
    assert run.cell_volume() == pytest.approx((COLUMNS - 1) * (ROWS - 1) * GAP**2
                                              * math.sqrt(3.0) / 2.0 * run.F[0, 0] * run.F[1, 1],
                                              rel=1e-9)  # fmt: skip


def test_four_membrane_sides_hold_both_normal_stresses():
    run, start = run_marked(scene([hold(2), hold(3000, iflexc=11)]), 2)
    applied = run.bparams[B_SIGMA : B_SIGMA + 3]
    creation = start["stress"]
    assert applied.tolist() == [creation[0, 0], creation[1, 1], creation[0, 1]]
    run._snapshot()
    record = run.macro(extra=False)
    assert record["chi1"] < 1e-6
    moments = run.stress * run.cell_volume()
    area = record["extra"]["tight_area"]
    for d in (0, 1):
        assert moments[d, d] / area == pytest.approx(applied[d], rel=1e-6)
    for face in ("x1lo", "x1hi", "x2lo", "x2hi"):
        assert record["extra"][f"tight_{face}_stress"] < 0.0  # compression on every face


def test_mixed_digits_give_each_face_its_own_mode():
    from oval_plugins.boundary_tight_fitting.kernels import P_MODE as MODE
    from oval_plugins.boundary_tight_fitting.kernels import P_NORMAL as NORMAL

    run, _ = run_marked(scene([hold(2), hold(20, iflexc=12)]), 2)
    blocks = run.bparams[B_HEADER:].reshape(-1, P_SIZE)
    # units digit 2: the x1 faces; tens digit 1: the x2 faces
    assert set(blocks[blocks[:, NORMAL] == 0, MODE]) == {2.0}
    assert set(blocks[blocks[:, NORMAL] == 1, MODE]) == {1.0}
    assert np.count_nonzero(blocks[:, NORMAL] == 1) >= 2 * (COLUMNS - 2)
