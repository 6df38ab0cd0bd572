"""Rigid-flat walls (manual §7.3) and gravity (body.gravity): the analytic
checks of issue 12 — a disk at rest on a floor, a column of disks whose
contact forces grow linearly with depth, a held wall stress equal to the
wall force over the wall area — the energy balance with walls and gravity,
and the refusals of bad input."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import disks, fixed, scene, spheres

from oval_core.errors import InputError
from oval_core.run import Run
from oval_core.scene import Segment, implied_boundary

G = 1.0e-3  # gravity in the tests' units (kn = 1, rho = 1, radius 0.5)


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
    floor, ceiling = run.walls.force
    assert floor[1] / area == pytest.approx(-held, rel=1e-6)
    assert -ceiling[1] / area == pytest.approx(-held, rel=1e-6)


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
