"""Rigid-flat walls (manual §7.3) and gravity (body.gravity): the analytic
checks of issue 12 — a disk at rest on a floor, a column of disks whose
contact forces grow linearly with depth, a held wall stress equal to the
wall force over the wall area — the energy balance with walls and gravity,
and the refusals of bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import disks, fixed, scene, spheres

from oval_core.errors import InputError
from oval_core.run import Run
from oval_core.scene import Segment, implied_boundary

G = 1.0e-3  # gravity in the tests' units (kn = 1, rho = 1, radius 0.5)


@pytest.fixture(autouse=True)
def _own_folder(tmp_path, monkeypatch):
    """Each run writes (and locks) its own output folder."""
    monkeypatch.chdir(tmp_path)


def walled(assembly, segments, gravity=None, **params):
    sc = scene(assembly, segments, **params)
    if gravity is not None:
        sc.plugins["body"] = "gravity"
        sc.plugin_params["body.gravity"] = {"g": list(gravity)}
    return sc


def column(n, steps, **params):
    """n disks of radius 0.5 stacked on the floor of a 4-wide periodic strip."""
    positions = [[2.0, 0.5 + k] for k in range(n)]
    sc = walled(disks([0.5] * n, positions, [[4.0, 0.0], [0.0, n + 3.0]]),
                [fixed(steps, 1.0, ipts=steps, iflexc=90)], gravity=(0.0, -G),
                pcrit=(0.3, 0.3, 0.0), **params)  # fmt: skip
    return sc


def test_iflexc_chooses_the_rigid_flat_walls():
    sc = column(1, 10)
    assert implied_boundary(sc) == "rigid_flat"
    run = Run(sc)
    assert run.boundary.name == "rigid_flat"
    # the x2 faces are walls (no images there); x1 stays periodic
    assert run.periodic.tolist() == [1, 0, 1]
    assert run.walls.plane.shape == (2, 6)


def advance(run, steps):
    """Run ``steps`` more steps in the kernel, rebuilding the neighbours when asked."""
    left = steps
    while left > 0:
        status, done = run.advance(left)
        left -= done
        if status == run.kernel.REBUILD:
            run._rebuild()
        else:
            assert status in (run.kernel.DONE, run.kernel.GOAL), status


def test_a_disk_at_rest_on_the_floor_carries_its_weight_without_drift():
    run = Run(column(1, 10))
    run.hold_for(10**6)
    advance(run, 50_000)
    settled = run.pos[0].copy()
    advance(run, 50_000)
    weight = run.mass[0] * G
    floor, ceiling = run.walls.force
    assert floor[1] == pytest.approx(weight, rel=1e-9)
    assert abs(floor[0]) < 1e-15 and not ceiling.any()
    # no drift over the second 50 000 steps, and the indentation is the weight
    # over the wall's spring (OVAL's kn on the indentation: kn/2 on the overlap)
    assert abs(run.pos[0, 1] - settled[1]) < 1e-12
    assert run.pos[0, 1] == pytest.approx(0.5 - weight / 0.5, rel=1e-9)
    assert run.pos[0, 0] == 2.0


def test_column_contact_forces_grow_linearly_with_depth():
    n = 6
    run = Run(column(n, 300_000))
    run.run()
    weight = run.mass[0] * G
    i, j = run.contact_pairs()
    touching = run.contacts()
    assert touching.size == n - 1
    # the contact between the k-th and (k+1)-th disk from the top carries k weights
    upper = np.maximum(i[touching], j[touching])
    from_top = n - upper
    forces = run.cfn[touching]
    assert forces == pytest.approx(from_top * weight, rel=1e-6)
    assert run.walls.force[0, 1] == pytest.approx(n * weight, rel=1e-6)
    # energy balance with walls and gravity: at the periodic runs' level
    assert run.last_record["energy_residual"] < 1e-6


def test_a_held_wall_stress_is_the_wall_force_over_the_wall_area():
    """A column of three disks squeezed between floor and ceiling; the servo
    holds sigma_22 through the walls: each wall's force over its area equals
    the held stress."""
    n = 3
    positions = [[2.0, 0.5 + 0.999 * k] for k in range(n)]
    assembly = disks([0.5] * n, positions, [[4.0, 0.0], [0.0, 0.999 * n]])
    target_rate = -2.0e-8
    sc = walled(assembly, [Segment(icontr="010000", defrat=(0, target_rate, 0, 0, 0, 0),
                                   igoal=70, finalv=20000.0, ipts=20000, iflexc=90),
                           Segment(icontr="010000", igoal=70, finalv=40000.0, ipts=40000,
                                   iflexc=90)],
                pcrit=(0.3, 0.3, 0.0))  # fmt: skip
    run = Run(sc)
    run.run()
    area = run.cell_matrix()[0, 0]
    held = run.stress[1, 1]
    assert held < 0.0
    # the servo brought the walls to its target (the start's stress plus the
    # rate's ramp, then held) ...
    assert held == pytest.approx(run.target[1], rel=1e-4)
    # ... and each wall, not only their mean, carries it: force = stress × area
    floor, ceiling = run.walls.force
    assert floor[1] / area == pytest.approx(-held, rel=1e-6)
    assert -ceiling[1] / area == pytest.approx(-held, rel=1e-6)
    # in equilibrium the box's average stress from the contact moments agrees
    assert run.walls.work_stress[1, 1] == pytest.approx(held, rel=1e-6)


def test_gravity_in_a_fully_periodic_cell_is_refused():
    sc = walled(disks([0.5], [[2.0, 2.0]], [[4.0, 0.0], [0.0, 4.0]]),
                [fixed(10, 1.0, ipts=10)], gravity=(0.0, -G))  # fmt: skip
    sc.runfile = "RunGravity"
    sc.segments[0].line = 31
    with pytest.raises(InputError) as info:
        Run(sc)
    message = str(info.value)
    assert "RunGravity" in message and "31" in message and "iflexc" in message
    assert "periodic on every side" in message


def test_gravity_needs_a_vector_of_the_dimension():
    sc = column(1, 10)
    sc.plugin_params["body.gravity"] = {"g": [0.0, -1.0, 0.0]}
    with pytest.raises(InputError, match="'g'.*2 finite numbers"):
        Run(sc)


def test_tight_fitting_digits_are_refused_in_3d():
    sc = walled(spheres([0.5], [[2.0, 2.0, 2.0]], np.diag([4.0, 4.0, 4.0])),
                [fixed(10, 1.0, ipts=10, iflexc=10, line=30)])  # fmt: skip
    sc.runfile = "Run3D"
    with pytest.raises(InputError) as info:
        Run(sc)
    message = str(info.value)
    assert "Run3D" in message and "30" in message and "iflexc" in message and "2D only" in message


@pytest.mark.parametrize("iflexc, why", [(19, "mixes"), (9, "other walls")])
def test_rigid_flat_refuses_mixed_or_changing_walls(iflexc, why):
    sc = column(1, 10)
    sc.segments.append(fixed(10, 1.0, ipts=10, iflexc=iflexc, line=32))
    sc.runfile = "RunWalls"
    with pytest.raises(InputError) as info:
        Run(sc)
    message = str(info.value)
    assert why in message and "RunWalls" in message and "32" in message and "iflexc" in message


def test_a_shape_without_wall_contact_is_refused_by_name(tmp_path, monkeypatch):
    import sys

    from oval_core.errors import PluginError

    package = tmp_path / "nowallshape"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "kernels.py").write_text(
        "from oval_plugins.shape_circle.kernels import pair_contact  # noqa: F401\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    run_scene = column(1, 10)
    run = Run.__new__(Run)  # only what the boundary's check reads
    run.scene = run_scene
    from oval_plugins.shape_circle import plugin as circle

    class NoWalls(type(circle)):
        name = "nowalls"
        kernel_module = "nowallshape.kernels"

    run.shape = NoWalls()
    from oval_plugins.boundary_rigid_flat import plugin as rigid

    with pytest.raises(PluginError, match="shape.nowalls gives no wall_contact"):
        rigid.check(run)
    sys.modules.pop("nowallshape.kernels", None)
    sys.modules.pop("nowallshape", None)


def test_a_sphere_rests_on_the_floor_of_a_closed_3d_box():
    """iflexc = 99 in 3D: six walls; the floor carries the weight, the
    other walls nothing, and the sphere stays where it was put in x1, x2."""
    sc = walled(spheres([0.5], [[1.2, 1.7, 0.6]], np.diag([3.0, 3.0, 3.0])),
                [fixed(10, 1.0, ipts=10, iflexc=99)], gravity=(0.0, 0.0, -G),
                pcrit=(0.3, 0.3, 0.0))  # fmt: skip
    run = Run(sc)
    assert run.periodic.tolist() == [0, 0, 0] and run.walls.plane.shape == (6, 6)
    run.hold_for(10**6)
    advance(run, 40_000)
    weight = run.mass[0] * G
    floor = run.walls.force[4]  # x3 faces are walls 4 (through the origin) and 5
    assert floor[2] == pytest.approx(weight, rel=1e-9)
    assert np.abs(np.delete(run.walls.force, 4, axis=0)).max() == 0.0
    assert run.pos[0, :2].tolist() == [1.2, 1.7]
    assert run.pos[0, 2] == pytest.approx(0.5 - weight / 0.5, rel=1e-9)


def test_energy_balance_closes_when_a_wall_compresses_a_column_under_gravity():
    """The top wall comes down at a fixed rate on a column resting on the
    floor: the walls' work (V σ:L), gravity's and the stored, kinetic and
    dissipated energies balance to the periodic runs' level."""
    n = 4
    positions = [[2.0, 0.5 + k] for k in range(n)]
    # the ceiling touches the column from the start: the mean field moves the
    # particles with the walls, so a gap would never close
    assembly = disks([0.5] * n, positions, [[4.0, 0.0], [0.0, n - 0.002]])
    sc = walled(assembly, [fixed(20_000, 1.0, ipts=20_000, iflexc=90),
                           Segment(icontr="000000", defrat=(0, -2.0e-7, 0, 0, 0, 0), igoal=70,
                                   finalv=40_000.0, ipts=4000)],
                gravity=(0.0, -G), pcrit=(0.2, 0.2, 0.1), frictw=0.3)  # fmt: skip
    run = Run(sc)
    run.run()
    record = run.last_record
    assert record["work1t"] > 0.0 and record["work_body"] != 0.0
    assert run.walls.force[1, 1] < 0.0  # the ceiling pushes down on the column
    assert record["energy_residual"] < 1e-3


def test_the_a_file_carries_each_wall_position_and_stress(tmp_path):
    sc = column(2, 20_000)
    sc.plugins["writers"] = ["afile"]
    run = Run(sc, out_dir=tmp_path)
    run.run()
    (afile,) = tmp_path.glob("A*")
    lines = [line.split("\t") for line in afile.read_text().splitlines()]
    labels = next(row for row in lines if "wall_x2lo_stress" in row)
    extra = {label: float(value) for label, value in zip(labels, lines[-1], strict=True)
             if label.startswith("wall_")}  # fmt: skip
    area = run.cell_matrix()[0, 0]
    weight = 2 * run.mass[0] * G
    assert extra["wall_x2lo_pos"] == 0.0
    assert extra["wall_x2hi_pos"] == pytest.approx(run.cell_matrix()[1, 1])
    assert extra["wall_x2lo_stress"] == pytest.approx(-weight / area, rel=1e-6)
    assert extra["wall_x2hi_stress"] == 0.0


def test_a_periodic_scene_imports_and_composes_none_of_the_walls(tmp_path):
    """A periodic run, in a fresh process, imports neither the wall nor the
    gravity plugin (its modules are listed: the registry loads plugins with
    importlib, which ``-X importtime`` does not show), and its kernel
    composes the empty wall stage."""
    import subprocess
    import sys
    from pathlib import Path

    code = (
        "import sys; sys.path.insert(0, 'tests')\n"
        "from conftest import disks, fixed, scene\n"
        "from oval_core.run import Run\n"
        "run = Run(scene(disks([0.5, 0.5], [[3.0, 5.0], [7.0, 5.0]], [[20, 0], [0, 20]]),"
        f" [fixed(2, 0.01, ipts=2)], dt=0.01), out_dir={str(tmp_path)!r})\n"
        "run.run()\n"
        "print(run.kernel.HAS_WALLS, run.kernel.wall_contact.py_func.__module__)\n"
        "print(*sorted(m for m in sys.modules if m.startswith('oval_plugins.')))\n"
    )
    root = Path(__file__).resolve().parent.parent
    done = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True,
                          text=True, check=True)  # fmt: skip
    composed, modules = done.stdout.splitlines()[-2:]
    assert composed.split() == ["False", "oval_core.kernels.null_stages"]
    assert "oval_plugins.shape_circle.kernels" in modules.split()  # the listing is complete
    assert "rigid_flat" not in modules and "gravity" not in modules


def test_walls_survive_oval_convert_to_a_toml_scene(tmp_path):
    """The RunFile's iflexc goes into the TOML scene's segments, and the scene
    read back chooses the walls again; the TOML's own faces option is read."""
    from pathlib import Path

    from oval_core.formats.legacy import scene_from_legacy
    from oval_core.formats.toml_scene import read_scene_toml, write_scene_toml

    samples = Path(__file__).resolve().parent.parent / "samples"
    legacy = scene_from_legacy(samples / "runfiles" / "WallBiaxial",
                               samples / "startfiles" / "Dcircles_1000")  # fmt: skip
    assert implied_boundary(legacy) == "rigid_flat"
    write_scene_toml(legacy, tmp_path / "WallBiaxial.toml")
    back = read_scene_toml(tmp_path / "WallBiaxial.toml")
    assert [s.iflexc for s in back.segments] == [90, 90, 90]
    assert implied_boundary(back) == "rigid_flat"
    settle = read_scene_toml(samples / "scenes" / "SettleGravity.toml")
    assert implied_boundary(settle) == "rigid_flat"
    assert settle.plugins["body"] == "gravity"
    assert settle.plugin_params["body.gravity"]["g"] == [0.0, -1.5e-7]


def test_toml_faces_choose_the_walls():
    sc = column(1, 10)
    sc.segments[0].iflexc = 0
    sc.plugins["boundary"] = "rigid_flat"
    sc.plugin_params["boundary.rigid_flat"] = {"faces": ["x1", "x2"]}
    run = Run(sc)
    assert run.periodic.tolist() == [0, 0, 1] and run.walls.plane.shape == (4, 6)
    sc.plugin_params["boundary.rigid_flat"] = {"faces": ["x3"]}
    with pytest.raises(InputError, match="'faces'.*x1.*x2"):
        Run(sc)


@pytest.mark.parametrize("kshape, beta", [(3, None), (2, 45.0)])
def test_a_tilted_elongated_particle_falls_flat_on_the_floor(kshape, beta):
    """An ellipse or an oval put down at 30° on a frictional floor under
    gravity turns onto its flat side: the wall's torque through the shape's
    wall_contact has the right arm. At rest the centre is the half-height
    above the floor less the indentation, and the axis is level."""
    from oval_core.api import Assembly

    a, ratio, tilt = 0.5, 0.6, math.radians(30.0)
    lowest = math.sqrt((a * math.sin(tilt)) ** 2 + (a * ratio * math.cos(tilt)) ** 2)
    assembly = Assembly(kshape=kshape, dim=2, xcell=np.diag([4.0, 4.0, 1.0]),
                        shape_params=np.array([[a, ratio]]),
                        positions=np.array([[2.0, lowest + 0.01, 0.0]]),
                        orientations=np.array([[30.0]]), beta=beta, source="<test>")  # fmt: skip
    sc = walled(assembly, [fixed(10, 1.0, ipts=10, iflexc=90)], gravity=(0.0, -G),
                pcrit=(0.3, 0.3, 0.0), frictw=0.5)  # fmt: skip
    sc.plugins["shape"] = {3: "ellipse", 2: "oval"}[kshape]
    run = Run(sc)
    run.hold_for(10**6)
    advance(run, 150_000)
    weight = run.mass[0] * G
    half_height = a * ratio if kshape == 3 else float(run.params_block[0, 9])  # P_HALF_HEIGHT
    level = math.remainder(float(run.orient[0, 0]), math.pi)
    assert abs(level) < 1e-6
    assert run.walls.force[0, 1] == pytest.approx(weight, rel=1e-6)
    assert run.pos[0, 1] == pytest.approx(half_height - weight / 0.5, rel=1e-6)
