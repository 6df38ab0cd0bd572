"""Ellipse particles (manual §9.2.3): mass properties, input checks, D-file rows."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ellipse_helpers import ellipses, outline, scene

from oval_core.api import InputError, Run
from oval_core.testing.outline import polygon_area_and_polar
from oval_plugins.shape_ellipse import Ellipse


@pytest.mark.parametrize("ratio", [0.2, 0.5, 0.8, 1.0])
def test_area_and_polar_moment_against_numerical_integration(ratio):
    """π a b and m (a² + b²)/4 against polygons of N and 2N vertices,
    Richardson-extrapolated."""
    a = 0.8
    data = Ellipse().build(ellipses([a], [ratio], [[0, 0]], [25.0]))
    coarse = polygon_area_and_polar(outline(a, ratio * a, 0.3, 20000))
    fine = polygon_area_and_polar(outline(a, ratio * a, 0.3, 40000))
    area = (4 * fine[0] - coarse[0]) / 3
    polar = (4 * fine[1] - coarse[1]) / 3
    assert data.volume[0] == pytest.approx(area, rel=1e-12)
    assert data.inertia_per_mass[0, 2] == pytest.approx(polar / area, rel=1e-12)


def test_build_gives_sizes_and_radians():
    data = Ellipse().build(ellipses([0.5, 0.4], [0.6, 1.0], [[1, 1], [3, 3]], [30.0, -100.0]))
    assert data.bound_radius == pytest.approx([0.5, 0.4])
    assert data.mean_radius == pytest.approx([(0.5 + 0.3) / 2, 0.4])
    assert data.orient[:, 0] == pytest.approx(np.radians([30.0, -100.0]))
    assert data.volume == pytest.approx([math.pi * 0.5 * 0.3, math.pi * 0.16])


BAD = [(1, 1.2, "ratio"), (1, 0.0, "ratio"), (0, -1.0, "major radius")]


@pytest.mark.parametrize(("column", "value", "field"), BAD)
def test_bad_particles_are_refused_with_their_line(column, value, field):
    assembly = ellipses([0.5, 0.5, 0.5], [0.5, 0.5, 0.5], [[1, 1], [3, 3], [5, 5]], 0.0)
    assembly.shape_params[1, column] = value
    assembly.lines = np.array([4, 5, 6])
    assembly.source = "Dtest"
    with pytest.raises(InputError) as error:
        Ellipse().validate(assembly)
    assert (error.value.file, error.value.line, error.value.field) == ("Dtest", 5, field)
    assert "particle 2" in str(error.value)


def test_dfile_rows_and_fb_columns():
    run = Run(scene(ellipses([0.5, 0.4], [0.6, 0.9], [[1, 1], [3, 3]], [30.0, -100.0],
                             cell=10.0)))  # fmt: skip
    assembly = run.current_assembly()
    assert np.array_equal(assembly.shape_params, [[0.5, 0.6], [0.4, 0.9]])
    assert np.allclose(assembly.positions[:, :2], [[1, 1], [3, 3]], rtol=0, atol=1e-15)
    assert assembly.orientations[:, 0] == pytest.approx([30.0, -100.0], abs=1e-12)
    assert np.array_equal(run.shape.fb_columns(run.shape_data), [[0.5, 0.6], [0.4, 0.9]])
    assert run.summary_start["shape_label"] == "Elliptical, 2D particles"
    assert Ellipse.solver_counts(run.shape_data) == {"deep": 0, "capped": 0}
