"""The four-arc construction (manual §9.1.4, Fig. 4), eq. (2), the exact area
and polar moment, the checks on input, and OVAL's own samples (Table 5)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from oval_helpers import boundary, ovals, reference_startfile, scene

from oval_core.api import InputError, Run, read_dfile
from oval_core.testing.outline import polygon_area_and_polar
from oval_plugins.shape_oval import Oval, arc_geometry, area_and_polar_moment, ratio_bounds

CASES = [(30.0, 0.7), (30.0, 1.5), (10.0, 0.3), (45.0, 1.0), (60.0, 2.5), (80.0, 0.9),
         (89.0, 3.0), (1.0, 0.5), (90.0, 2.0)]  # fmt: skip


def geometry(a, ratio, beta):
    return {key: float(value[0]) for key, value in arc_geometry([a], [ratio], beta).items()}


@pytest.mark.parametrize(("beta", "ratio"), [c for c in CASES if c[0] < 90.0])
def test_arcs_meet_with_a_common_tangent_at_the_splice(beta, ratio):
    """C¹: at the normal angle 90° − β (β from the height axis) both circles
    give the same point; the end arc reaches (a, 0), the side arc (0, h)."""
    a = 0.8
    geo = geometry(a, ratio, beta)
    phi = math.radians(90.0 - beta)
    end = (geo["x_end"] + geo["r_end"] * math.cos(phi), geo["r_end"] * math.sin(phi))
    side = (geo["r_side"] * math.cos(phi), geo["y_side"] + geo["r_side"] * math.sin(phi))
    assert end == pytest.approx(side, abs=1e-14 * max(geo["r_end"], geo["r_side"]))
    # (to the rounding of the larger of centre offset and radius)
    assert geo["x_end"] + geo["r_end"] == pytest.approx(a, abs=1e-15 * geo["r_end"])
    assert geo["y_side"] + geo["r_side"] == pytest.approx(ratio * a, abs=1e-15 * geo["r_side"])
    assert geo["r_end"] > 0 and geo["r_side"] > 0


@pytest.mark.parametrize("beta", [5.0, 30.0, 45.0, 70.0, 89.5])
def test_eq2_bounds_are_where_an_arc_radius_vanishes(beta):
    """The admissible ratios of eq. (2) are exactly those with both radii positive."""
    lower, upper = ratio_bounds(beta)
    b = math.radians(beta)
    assert lower == pytest.approx((1 - math.cos(b)) / math.sin(b), rel=1e-14)
    assert upper == pytest.approx(math.cos(b) / (1 - math.sin(b)), rel=1e-9)
    for ratio, radius, sign in [(lower * (1 + 1e-9), "r_end", 1), (lower * (1 - 1e-9), "r_end", -1),
                                (upper * (1 - 1e-9), "r_side", 1),
                                (upper * (1 + 1e-9), "r_side", -1)]:  # fmt: skip
        r = geometry(1.0, ratio, beta)[radius]
        assert sign * r > 0
        assert abs(r) < 1e-6 * ratio  # the sharp arc shrinks to a point at the bound


def test_beta_90_is_a_stadium():
    """β = 90°: semicircles of radius a on the height axis joined by flat sides."""
    geo = geometry(0.5, 3.0, 90.0)
    assert geo["flat"] == 1.0
    assert geo["r_side"] == 0.5
    assert geo["y_side"] == pytest.approx(1.0)
    assert geo["flat_half"] == pytest.approx(1.0)
    area, polar = area_and_polar_moment([0.5], [3.0], 90.0)
    assert area[0] == pytest.approx(math.pi * 0.25 + 1.0 * 2.0, rel=1e-14)


def _outline(a, ratio, beta, per_arc):
    """Vertices uniform in angle on each arc, ``per_arc`` per arc (flat sides: their ends)."""
    geo = geometry(a, ratio, beta)
    phi = math.radians(90.0 - beta)
    arcs = [((geo["x_end"], 0.0), -phi, phi, geo["r_end"]),
            ((0.0, geo["y_side"]), phi, math.pi - phi, geo["r_side"]),
            ((-geo["x_end"], 0.0), math.pi - phi, math.pi + phi, geo["r_end"]),
            ((0.0, -geo["y_side"]), math.pi + phi, 2 * math.pi - phi, geo["r_side"])]  # fmt: skip
    pieces = []
    for (cx, cy), t0, t1, r in arcs:
        if not math.isfinite(r):
            continue  # a flat side is the polygon edge between its splice points
        t = np.linspace(t0, t1, per_arc + 1)
        pieces.append(np.column_stack([cx + r * np.cos(t), cy + r * np.sin(t)]))
    return np.vstack(pieces)


@pytest.mark.parametrize(("beta", "ratio"), CASES)
def test_area_and_polar_moment_against_numerical_integration(beta, ratio):
    """Polygons of N and 2N vertices per arc, Richardson-extrapolated (error ∝ N⁻²)."""
    a = 0.7
    area, polar = area_and_polar_moment([a], [ratio], beta)
    coarse = polygon_area_and_polar(_outline(a, ratio, beta, 20000))
    fine = polygon_area_and_polar(_outline(a, ratio, beta, 40000))
    area_ref = (4 * fine[0] - coarse[0]) / 3
    polar_ref = (4 * fine[1] - coarse[1]) / 3
    assert area[0] == pytest.approx(area_ref, rel=1e-12)
    assert polar[0] == pytest.approx(polar_ref, rel=1e-12)


def test_build_gives_mass_properties_sizes_and_radians():
    data = Oval().build(ovals([0.5, 0.4], [0.7, 1.3], [[1, 1], [3, 3]], [30.0, -100.0]))
    area, polar = area_and_polar_moment([0.5, 0.4], [0.7, 1.3], 30.0)
    assert np.array_equal(data.volume, area)
    assert data.inertia_per_mass[:, 2] == pytest.approx(polar / area, rel=1e-15)
    assert data.mean_radius == pytest.approx([(0.5 + 0.35) / 2, (0.4 + 0.52) / 2])
    assert data.bound_radius == pytest.approx([0.5, 0.52])
    assert data.orient[:, 0] == pytest.approx(np.radians([30.0, -100.0]))


@pytest.mark.parametrize(("beta", "ratio"), CASES)
def test_bound_radius_is_the_farthest_point_of_the_outline(beta, ratio):
    data = Oval().build(ovals([0.6], [ratio], [[0, 0]], [0.0], beta))
    points, _ = boundary(0.6, ratio, beta, 0.0)
    farthest = np.sqrt((points**2).sum(axis=1)).max()
    assert farthest <= data.bound_radius[0] * (1 + 1e-14)
    assert farthest == pytest.approx(data.bound_radius[0], rel=1e-8)


def test_ratio_outside_eq2_is_refused_with_its_line(tmp_path):
    path = tmp_path / "Dbad"
    path.write_text(
        "2\n     3  1.0E+01  1.0E+01  1.0E+00\n      0.0 0.0 0.0\n  3.0E+01\n"
        "  0.5 0.8 2.0 2.0 0.0\n  0.5 1.8 5.0 5.0 0.0\n  0.5 0.8 8.0 8.0 0.0\n"
    )
    assembly = read_dfile(path)
    with pytest.raises(InputError) as error:
        Run(scene(assembly))
    assert error.value.line == 6
    assert error.value.field == "ratio"
    assert error.value.file == str(path)
    message = str(error.value)
    assert "0.267949 < ratio < 1.73205" in message and "particle 2" in message


@pytest.mark.parametrize("beta", [0.0, -5.0, 90.5, None])
def test_beta_outside_0_90_is_refused(beta):
    assembly = ovals([0.5], [1.0], [[1, 1]], [0.0], beta=30.0)
    assembly.beta = beta
    with pytest.raises(InputError) as error:
        Oval().validate(assembly)
    assert error.value.line == 4 and error.value.field == "beta"


def test_beta_90_accepts_only_tall_ovals():
    Oval().validate(ovals([0.5], [1.5], [[1, 1]], [0.0], beta=90.0))
    with pytest.raises(InputError):
        Oval().validate(ovals([0.5], [1.0], [[1, 1]], [0.0], beta=90.0))


def test_dfile_rows_and_fb_columns():
    run = Run(scene(ovals([0.5, 0.4], [0.7, 1.3], [[1, 1], [3, 3]], [30.0, -100.0], cell=10.0)))
    assembly = run.current_assembly()
    assert np.array_equal(assembly.shape_params, [[0.5, 0.7], [0.4, 1.3]])
    assert np.allclose(assembly.positions[:, :2], [[1, 1], [3, 3]], rtol=0, atol=1e-15)
    assert assembly.orientations[:, 0] == pytest.approx([30.0, -100.0], abs=1e-12)
    assert np.array_equal(run.shape.fb_columns(run.shape_data), [[0.5, 0.7], [0.4, 1.3]])


# file: (void ratio, coordination number, dimensionless overlap) as Table 5 prints them
TABLE5 = {
    "Dovals_1002_1d": (0.18382, 3.784, 2.32e-4),
    "Dovals_1002_2d": (0.12890, 4.880, 1.58e-4),
    "Dovals_4008_1d": (0.18479, 3.777, 2.10e-4),
    "Dovals_4008_2d": (0.12788, 4.733, 1.72e-4),
}


@pytest.mark.parametrize("name", sorted(TABLE5))
def test_oval_samples_reproduce_table5(name):
    """Void ratio (exact areas), coordination number (contact detection) and
    mean overlap (its depth) of OVAL's four oval samples, to Table 5's digits."""
    run = Run(scene(read_dfile(reference_startfile(name))))
    void_ratio, coordination, overlap = TABLE5[name]
    assert run.summary_start["shape_label"] == "Oval, 2D particles"
    assert round(run.summary_start["void_ratio"], 5) == void_ratio
    assert round(run.summary_start["coordination"], 3) == coordination
    assert run.summary_start["overlap_ratio"] == pytest.approx(overlap, abs=0.005e-4)
