"""The ovoids' rotation integrator (rotation.py): torque-free precession of
prolate and oblate bodies conserves energy and angular momentum and follows
the analytic regular precession; with a torque it is second order; damping
and the mean-field spin behave as the core's integrators."""

from __future__ import annotations

import math

import numpy as np
import pytest

from oval_core.testing import assembly
from oval_core.testing.outline import quaternion_matrix
from oval_plugins.shape_ovoid import axis_quaternion, plugin
from oval_plugins.shape_ovoid.rotation import rotate_ovoid


def bodies():
    """A prolate (ratio 1.6) and an oblate (0.65) ovoid of unit mass, axes
    tilted, spinning about a direction off every principal axis."""
    data = plugin.build(assembly(plugin, [[0.5, 1.6], [0.5, 0.65]], [[30.0, 20.0], [70.0, -40.0]],
                                 45.0))  # fmt: skip
    orient = np.ascontiguousarray(data.orient.copy())
    inertia = np.ascontiguousarray(data.inertia_per_mass.copy())
    omega = np.array([[0.3, -0.2, 0.5], [-0.4, 0.1, 0.25]])
    return orient, omega, inertia


def invariants(orient, omega, inertia):
    """Rotational energy and world angular momentum of each body."""
    energy, momentum = [], []
    for q, w, moments in zip(orient, omega, inertia, strict=True):
        r = quaternion_matrix(q)
        body = r.T @ w
        energy.append(0.5 * float(moments @ body**2))
        momentum.append(r @ (moments * body))
    return np.array(energy), np.array(momentum)


def spin(orient, omega, inertia, steps, dt, torque=None):
    coef = np.zeros((orient.shape[0], 6))
    zero = np.zeros_like(omega) if torque is None else torque
    for _ in range(steps):
        rotate_ovoid(orient, omega, zero, inertia, coef, dt, 0.0, 0.0, 0.0, False)


def _precession(steps, dt):
    orient, omega, inertia = bodies()
    energy0, momentum0 = invariants(orient, omega, inertia)
    axis0 = np.array([quaternion_matrix(q)[:, 2] for q in orient])
    spin(orient, omega, inertia, steps, dt)
    energy, momentum = invariants(orient, omega, inertia)
    de = np.abs(energy / energy0 - 1.0).max()
    dl = (np.linalg.norm(momentum - momentum0, axis=1) / np.linalg.norm(momentum0, axis=1)).max()
    # regular precession: the axis turns about L at |L|/I_t
    time = steps * dt
    for k in range(2):
        el = momentum0[k] / np.linalg.norm(momentum0[k])
        angle = np.linalg.norm(momentum0[k]) / inertia[k, 0] * time
        a = axis0[k]
        expected = (a * math.cos(angle) + np.cross(el, a) * math.sin(angle)
                    + el * (el @ a) * (1.0 - math.cos(angle)))  # fmt: skip
        axis = quaternion_matrix(orient[k])[:, 2]
        assert np.linalg.norm(axis - expected) < 1e-9 * max(1.0, angle)
    return de, dl


def test_torque_free_precession_conserves_energy_and_momentum():
    """1e4 steps of dt = 0.05 (a twentieth of a turn's radian per step):
    energy and angular momentum to 1e-10 (round-off), the axis on the
    analytic cone."""
    de, dl = _precession(10_000, 0.05)
    assert de < 1e-10 and dl < 1e-10


@pytest.mark.slow
def test_torque_free_precession_over_1e5_steps():
    de, dl = _precession(100_000, 0.05)
    assert de < 1e-8 and dl < 1e-8


def test_the_isotropic_integrator_fails_the_same_check():
    """The core's sphere integrator (ω constant in the world frame) on the
    same bodies does not conserve their angular momentum: the check above
    can fail."""
    from oval_core.kernels.rotation import rotate_isotropic

    orient, omega, inertia = bodies()
    _, momentum0 = invariants(orient, omega, inertia)
    coef = np.zeros((2, 6))
    for _ in range(2000):
        rotate_isotropic(orient, omega, np.zeros_like(omega), inertia, coef, 0.05, 0.0, 0.0, 0.0,
                         False)  # fmt: skip
    _, momentum = invariants(orient, omega, inertia)
    assert np.linalg.norm(momentum - momentum0, axis=1).max() > 1e-2 * np.linalg.norm(momentum0)


def _aligning_torque(orient, strength=0.8):
    """Torque of U = −(k/2)(a·e)², e = (0, 0, 1): τ = k (a·e)(a × e)."""
    out = np.zeros((orient.shape[0], 3))
    e = np.array([0.0, 0.0, 1.0])
    for k, q in enumerate(orient):
        a = quaternion_matrix(q)[:, 2]
        out[k] = strength * (a @ e) * np.cross(a, e)
    return out


def _orbit(dt, time=6.0):
    """Axes after ``time`` under the aligning torque, leapfrog started with
    the half kick (ω(−dt/2) from ω(0))."""
    orient, omega, inertia = bodies()
    coef = np.zeros((2, 6))
    torque = _aligning_torque(orient)
    for k in range(2):
        r = quaternion_matrix(orient[k])
        body = r.T @ omega[k] - 0.5 * dt * (r.T @ torque[k]) / inertia[k]
        omega[k] = r @ body
    for _ in range(int(round(time / dt))):
        torque = _aligning_torque(orient)
        rotate_ovoid(orient, omega, torque, inertia, coef, dt, 0.0, 0.0, 0.0, False)
    return np.array([quaternion_matrix(q)[:, 2] for q in orient])


def test_second_order_with_a_torque():
    """Under an aligning torque the error of the axes at t = 6 falls 4× per
    halving of dt: the measured order is 2 (± 0.15)."""
    reference = _orbit(0.05 / 64)
    errors = [np.abs(_orbit(dt) - reference).max() for dt in (0.05, 0.025, 0.0125)]
    orders = [math.log2(errors[k] / errors[k + 1]) for k in range(2)]
    assert all(abs(order - 2.0) < 0.15 for order in orders), orders


def test_damping_takes_energy_towards_the_mean_field_spin():
    """With body damping, the relative spin decays and the energy taken is
    booked; with ``fixed`` the bodies turn with the mean field exactly."""
    orient, omega, inertia = bodies()
    coef = np.zeros((2, 6))
    coef[:, 5] = 0.2  # eta
    taken = 0.0
    energy0, _ = invariants(orient, omega, inertia)
    for _ in range(4000):
        dissipated, _kinetic = rotate_ovoid(orient, omega, np.zeros((2, 3)), inertia, coef, 0.05,
                                            0.0, 0.0, 0.0, False)  # fmt: skip
        taken += dissipated
    assert np.abs(omega).max() < 1e-8
    # the damping is taken at the mid-step velocity: what it takes is the energy lost
    assert taken == pytest.approx(energy0.sum(), rel=1e-3)
    spin_field = (0.0, 0.0, 0.1)
    before = orient.copy()
    rotate_ovoid(orient, omega, np.zeros((2, 3)), inertia, coef, 0.5, *spin_field, True)
    assert np.array_equal(omega, np.tile(spin_field, (2, 1)))
    turn = axis_quaternion(np.array([0.0]), np.array([0.05]))[0]  # 0.05 rad about z
    for k in range(2):
        expected = quaternion_matrix(turn) @ quaternion_matrix(before[k])
        assert quaternion_matrix(orient[k]) == pytest.approx(expected, abs=1e-14)
