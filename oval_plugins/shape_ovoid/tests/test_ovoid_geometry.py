"""Ovoid geometry: the revolved four-arc meridian, exact volume and inertia,
eq. (2) refused per particle line, and the ratio-1 limit."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ovoid_helpers import BETAS, meridian_points

from oval_core.api import InputError, read_dfile
from oval_core.testing import assembly
from oval_plugins.shape_ovoid import meridian, plugin, ratio_bounds, volume_and_inertia


@pytest.mark.parametrize("beta", BETAS)
def test_meridian_is_c1_and_meets_both_axes(beta):
    """Cap and torus meet at the splice with the same point (and, by
    construction, normal); the meridian reaches (w, 0) and (0, h)."""
    lower, upper = ratio_bounds(beta)
    for ratio in np.linspace(lower * 1.02, min(upper, 3.0) * 0.98, 9):
        geo = {k: float(v[0]) for k, v in meridian(0.7, ratio, beta).items()}
        b = math.radians(beta)
        cap = (geo["r_cap"] * math.sin(b), geo["y_cap"] + geo["r_cap"] * math.cos(b))
        torus = (geo["x_torus"] + geo["r_torus"] * math.sin(b), geo["r_torus"] * math.cos(b))
        assert cap == pytest.approx(torus, abs=1e-12)
        assert geo["x_torus"] + geo["r_torus"] == pytest.approx(0.7, abs=1e-12)
        assert geo["y_cap"] + geo["r_cap"] == pytest.approx(0.7 * ratio, abs=1e-12)
        assert geo["r_cap"] > 0 and geo["r_torus"] > 0


@pytest.mark.parametrize(("beta", "ratio"), [(45.0, 0.65), (45.0, 1.6), (10.0, 0.5),
                                             (80.0, 3.0), (60.0, 1.0)])  # fmt: skip
def test_volume_and_inertia_against_the_sampled_meridian(beta, ratio):
    """The closed-form integrals agree with a trapezoid sum over a dense
    sampling of ρ(z) (disc by disc: V = ∫πρ², I_a = ∫πρ⁴/2,
    I_t = ∫(πρ⁴/4 + πρ²z²))."""
    points = meridian_points(0.8, ratio, beta, count=200001)
    rho, z = points[:, 0], points[:, 1]
    order = np.argsort(z)
    rho, z = rho[order], z[order]
    volume = 2 * np.trapezoid(math.pi * rho**2, z)
    axial = 2 * np.trapezoid(0.5 * math.pi * rho**4, z)
    transverse = 2 * np.trapezoid(0.25 * math.pi * rho**4 + math.pi * rho**2 * z**2, z)
    v, it, ia = volume_and_inertia(0.8, ratio, beta)
    assert v[0] == pytest.approx(volume, rel=1e-7)
    assert ia[0] == pytest.approx(axial / volume, rel=1e-7)
    assert it[0] == pytest.approx(transverse / volume, rel=1e-7)


def test_ratio_one_is_a_sphere():
    for beta in BETAS:
        data = plugin.build(assembly(plugin, [[0.5, 1.0], [2.0, 1.0]], np.zeros((2, 2)), beta))
        assert data.volume == pytest.approx([math.pi / 6.0, 32.0 * math.pi / 3.0], rel=1e-13)
        assert data.inertia_per_mass == pytest.approx(np.array([[0.1] * 3, [1.6] * 3]),
                                                      rel=1e-13)  # fmt: skip


def test_oblate_and_prolate_inertia_order_and_mean_radius():
    data = plugin.build(assembly(plugin, [[1.0, 0.6], [1.0, 1.6]], np.zeros((2, 2)), 45.0))
    inertia = data.inertia_per_mass
    assert inertia[0, 2] > inertia[0, 0] == inertia[0, 1]  # oblate: the axial moment is largest
    assert inertia[1, 2] < inertia[1, 0] == inertia[1, 1]
    assert data.mean_radius == pytest.approx([(0.6 + 2.0) / 3.0, (1.6 + 2.0) / 3.0])
    assert data.bound_radius == pytest.approx([1.0, 1.6])


def test_axis_from_gamma_in_degrees():
    """γ1 is the axis's angle from x3, γ2 its azimuth from x1 (Fig. 6),
    in degrees as OVAL's samples and Fb-files hold them."""
    from oval_plugins.shape_ovoid.kernels import axis_of

    data = plugin.build(assembly(plugin, [[1.0, 0.8]] * 3, [[0.0, 0.0], [90.0, 0.0],
                                                          [60.0, 30.0]], 45.0))  # fmt: skip
    axes = [axis_of(data.orient, k) for k in range(3)]
    assert axes[0] == pytest.approx((0.0, 0.0, 1.0), abs=1e-15)
    assert axes[1] == pytest.approx((1.0, 0.0, 0.0), abs=1e-15)
    s, c = math.sin(math.radians(60)), math.cos(math.radians(60))
    expected = (s * math.cos(math.radians(30)), s * math.sin(math.radians(30)), c)
    assert axes[2] == pytest.approx(expected, abs=1e-15)


def _dfile(tmp_path, rows, beta="4.5E+01"):
    lines = ["5", "     2  1.0E+01  1.0E+01  1.0E+01", "        0.0  0.0  0.0", f"  {beta}"]
    lines += ["  " + "  ".join(row.split()[:4]) + "\n  " + "  ".join(row.split()[4:])
              for row in rows]  # fmt: skip
    path = tmp_path / "Dtest"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_ratio_outside_eq2_is_refused_naming_the_line(tmp_path):
    path = _dfile(tmp_path, ["0.5 0.8 1 1 1 10 20", "0.5 2.5 3 3 3 10 20"])
    with pytest.raises(InputError) as info:
        plugin.build(read_dfile(path))
    message = str(info.value)
    assert "particle 2" in message and "ratio" in message and "eq. (2)" in message
    assert info.value.line == 7  # the second particle's first line


def test_splice_angle_of_90_is_refused(tmp_path):
    path = _dfile(tmp_path, ["0.5 1.2 1 1 1 10 20", "0.5 1.2 3 3 3 10 20"], beta="9.0E+01")
    with pytest.raises(InputError, match="beta"):
        plugin.build(read_dfile(path))


def test_dfile_rows_round_trip_gamma():
    body = assembly(plugin, [[1.0, 0.8], [0.7, 1.3]], [[12.5, -170.0], [179.0, 45.0]], 45.0)
    data = plugin.build(body)
    rows = plugin.dfile_rows(data, np.zeros((2, 3)), data.orient)
    assert rows[:, 5:] == pytest.approx(body.orientations, abs=1e-12)
