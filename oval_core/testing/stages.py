"""Conformance checks of control and boundary plugins, driven through their
numba stage functions (:mod:`oval_core.contracts`):

* control — ``cell_rate(stress, stiff, F, Fdot, mask, rate, target,
  cparams, dt, dim)``: deformation-rate components follow defrat exactly;
  a held stress component is driven towards its target, reports psi, and
  settles on it in a model assembly whose stress grows linearly with the
  strain (the kit's stand-in for the affine stiffness the kernel estimates);
* boundary — ``branch_vector(dx, dy, dz, kx, ky, kz, hcell, dim)`` and
  ``boundary_interactions(particles, cell, bparams, dt, record)``: a pair
  without image shift has the plain difference of centres as its branch,
  swapping the pair reverses it, and a particle far from every boundary
  feels nothing.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from oval_core.kernels.state import Cell, Particles
from oval_core.testing.base import Spec, check, check_plugin

__all__ = ["ControlSpec", "BoundarySpec", "check_control_plugin", "check_boundary_plugin"]

#: (row, column) of the six icontr/defrat components
COMPONENTS = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))


@dataclass
class ControlSpec(Spec):
    """A control plugin and what its checks need.

    ``parameters`` gives ``cparams`` (default: the plugin's ``parameters``
    of a stand-in run with algori = 2 and no plugin parameters);
    ``holds_stress`` says whether the plugin holds stress components (a
    deformation-only control skips those checks); ``settle_steps`` bounds
    the deformation steps a held component may take to settle in the model
    assembly.
    """

    parameters: Callable | None = None
    holds_stress: bool = True
    settle_steps: int = 400

    @property
    def kernels(self):
        return importlib.import_module(self.plugin.kernel_module)

    def cparams(self) -> np.ndarray:
        if self.parameters is not None:
            return np.ascontiguousarray(self.parameters(), dtype=np.float64)
        return np.ascontiguousarray(self.plugin.parameters(_StandInRun()), dtype=np.float64)


class _StandInRun:
    """What a control plugin's ``parameters(run)`` may read."""

    class _Scene:
        plugin_params: dict = {}

    class _Params:
        algori = 2

    scene = _Scene()
    params = _Params()


def _cell_rate(spec: ControlSpec, stress, stiff, F, mask, rate, target, dim, dt=1.0):
    Fdot = np.full((3, 3), np.nan)  # every entry must be set by the plugin
    psi = spec.kernels.cell_rate(stress, stiff, F, Fdot, mask, rate, target, spec.cparams(),
                                 dt, dim)  # fmt: skip
    return Fdot, float(psi)


@check("control")
def check_rates_followed(spec: ControlSpec) -> None:
    """With no component held, Ḟ is defrat in every component the dimension
    has and zero elsewhere, and psi is 0."""
    rng = np.random.default_rng(3)
    for dim in (2, 3):
        rate = rng.uniform(-1e-4, 1e-4, 6)
        Fdot, psi = _cell_rate(spec, -np.eye(3), np.eye(3), np.eye(3), np.zeros(6, np.int64),
                               rate, np.zeros(12), dim)  # fmt: skip
        expected = np.zeros((3, 3))
        for c, (r, s) in enumerate(COMPONENTS):
            if r < dim and s < dim:
                expected[r, s] = rate[c]
        if not np.array_equal(Fdot, expected):
            raise spec.fail("rates followed", f"{dim}D: Ḟ = {Fdot.tolist()}, defrat asks "
                            f"{expected.tolist()}")  # fmt: skip
        if psi != 0.0:
            raise spec.fail("rates followed", f"psi = {psi} with no stress held")


@check("control")
def check_held_component_pushed_towards_target(spec: ControlSpec) -> None:
    """A held component whose stress is off target gets a rate that moves
    the stress towards it (compression negative: more tension needs
    extension), the other components keep defrat, and psi is positive."""
    if not spec.holds_stress:
        return
    for c in (0, 1, 3):
        r, s = COMPONENTS[c]
        for error in (1e-3, -1e-3):
            mask = np.zeros(6, np.int64)
            mask[c] = 1
            stress = -np.eye(3)
            target = np.zeros(12)
            target[c] = stress[r, s] + error
            stiff = np.full((3, 3), 10.0)
            Fdot, psi = _cell_rate(spec, stress, stiff, np.eye(3), mask, np.zeros(6), target, 2)
            if not np.sign(Fdot[r, s]) == np.sign(error):
                raise spec.fail("held component pushed towards target",
                                f"component {c}: stress {stress[r, s]}, target {target[c]}, "
                                f"Ḟ = {Fdot[r, s]}")  # fmt: skip
            if not psi > 0.0:
                raise spec.fail("held component pushed towards target",
                                f"psi = {psi} with an error of {error}")  # fmt: skip
            others = [Fdot[a, b] for k, (a, b) in enumerate(COMPONENTS)
                      if k != c and a < 2 and b < 2]  # fmt: skip
            if any(v != 0.0 for v in others):
                raise spec.fail("held component pushed towards target",
                                f"components with zero defrat moved: {others}")  # fmt: skip


@check("control")
def check_psi_without_stress(spec: ControlSpec) -> None:
    """An assembly that carries no stress (it lost its contacts) while a
    component is held at a non-zero target reports a stress-control error,
    never a perfect servo (psi = 0)."""
    if not spec.holds_stress:
        return
    mask = np.array([1, 0, 0, 0, 0, 0], np.int64)
    target = np.zeros(12)
    target[0] = -1e-3
    _Fdot, psi = _cell_rate(spec, np.zeros((3, 3)), np.zeros((3, 3)), np.eye(3), mask,
                            np.zeros(6), target, 2)  # fmt: skip
    if not psi > 0.0:
        raise spec.fail("psi without stress", f"psi = {psi} with σ = 0 against a target of -1e-3")


@check("control")
def check_held_component_settles(spec: ControlSpec) -> None:
    """In a model assembly, σ11 = σ0 + M (F11 − 1) with M the stiffness the
    kernel is given, a held σ11 reaches its target within ``settle_steps``
    deformation steps and stays there while σ22 is compressed at a rate."""
    if not spec.holds_stress:
        return
    modulus, sigma0, goal = 50.0, -1.0, -1.2
    mask = np.array([1, 0, 0, 0, 0, 0], np.int64)
    rate = np.array([0.0, -1e-5, 0.0, 0.0, 0.0, 0.0])
    target = np.zeros(12)
    target[0] = goal
    F = np.eye(3)
    stiff = np.full((3, 3), modulus)
    history = []
    for _ in range(spec.settle_steps):
        stress = np.diag([sigma0 + modulus * (F[0, 0] - 1.0), -1.0, 0.0])
        Fdot, _psi = _cell_rate(spec, stress, stiff, F, mask, rate, target, 2)
        F = F + Fdot
        history.append(stress[0, 0])
    settled = np.abs(np.array(history[-20:]) - goal) <= 1e-3 * abs(goal)
    if not settled.all():
        raise spec.fail("held component settles",
                        f"σ11 {history[-1]:.6g} after {spec.settle_steps} steps, "
                        f"target {goal}")  # fmt: skip
    if not np.isclose(F[1, 1], 1.0 - 1e-5 * spec.settle_steps, rtol=0, atol=1e-12):
        raise spec.fail("held component settles", f"F22 = {F[1, 1]} did not follow defrat")


def check_control_plugin(plugin, **spec) -> None:
    """Every control check; ``plugin`` may be a :class:`ControlSpec`."""
    check_plugin(plugin, ControlSpec, spec)


@dataclass
class BoundarySpec(Spec):
    """A boundary plugin and what its checks need: ``parameters`` gives
    ``bparams`` (default: one zero), ``cell`` the (3, 3) reference cell of
    the checks (columns are edges)."""

    parameters: Callable | None = None
    cell: tuple = ((10.0, 1.0, 0.5), (0.0, 8.0, 0.7), (0.0, 0.0, 9.0))

    @property
    def kernels(self):
        return importlib.import_module(self.plugin.kernel_module)

    def bparams(self) -> np.ndarray:
        if self.parameters is not None:
            return np.ascontiguousarray(self.parameters(), dtype=np.float64)
        return np.zeros(1)

    def hcell(self) -> tuple:
        return tuple(float(v) for v in np.asarray(self.cell, dtype=float).ravel())


def _branch(spec: BoundarySpec, d, k, dim) -> np.ndarray:
    return np.array(spec.kernels.branch_vector(d[0], d[1], d[2], int(k[0]), int(k[1]), int(k[2]),
                                               spec.hcell(), dim))  # fmt: skip


@check("boundary")
def check_branch_without_image(spec: BoundarySpec) -> None:
    """A pair with no image shift has x_j − x_i as its branch."""
    rng = np.random.default_rng(5)
    for dim in (2, 3):
        for _ in range(20):
            d = rng.uniform(-3.0, 3.0, 3)
            if dim == 2:
                d[2] = 0.0
            branch = _branch(spec, d, (0, 0, 0), dim)
            if not np.allclose(branch, d, rtol=0, atol=1e-12):
                raise spec.fail("branch without image", f"{dim}D: d = {d}, branch {branch}")


@check("boundary")
def check_branch_swap(spec: BoundarySpec) -> None:
    """Swapping the pair (d → −d, k → −k) reverses the branch vector."""
    rng = np.random.default_rng(6)
    for dim in (2, 3):
        for _ in range(20):
            d = rng.uniform(-3.0, 3.0, 3)
            k = rng.integers(-1, 2, 3)
            if dim == 2:
                d[2], k[2] = 0.0, 0
            forward = _branch(spec, d, k, dim)
            backward = _branch(spec, -d, -k, dim)
            if not np.allclose(forward, -backward, rtol=0, atol=1e-12):
                raise spec.fail("branch swap", f"{dim}D: d {d}, k {k}: {forward} vs {backward}")


@check("boundary")
def check_no_force_far_from_boundaries(spec: BoundarySpec) -> None:
    """A small particle at rest in the middle of the cell gets no boundary
    force or torque, and the stress is not changed."""
    H0 = np.asarray(spec.cell, dtype=float)
    centre = H0 @ np.full(3, 0.5)
    n = 1
    particles = Particles(
        pos=centre.reshape(1, 3).copy(), vel=np.zeros((n, 3)), omega=np.zeros((n, 3)),
        orient=np.array([[1.0, 0.0, 0.0, 0.0]]), force=np.zeros((n, 3)), torque=np.zeros((n, 3)),
        mass=np.ones(n), inertia=np.full((n, 3), 0.1), coef=np.zeros((n, 6)),
        radius=np.full(n, 0.01), params=np.full((n, 1), 0.01), body=np.zeros((n, 3)),
    )  # fmt: skip
    cell = Cell(H0=H0, F=np.eye(3), Fdot=np.zeros((3, 3)), F_build=np.eye(3),
                stress=np.zeros((3, 3)), stiff=np.zeros((3, 3)))  # fmt: skip
    count = spec.kernels.boundary_interactions(particles, cell, spec.bparams(), 1e-3, True)
    if int(count) != 0 or particles.force.any() or particles.torque.any() or cell.stress.any():
        raise spec.fail("no force far from boundaries",
                        f"{int(count)} boundary contacts, force {particles.force.tolist()}, "
                        f"stress {cell.stress.tolist()}")  # fmt: skip


def check_boundary_plugin(plugin, **spec) -> None:
    """Every boundary check; ``plugin`` may be a :class:`BoundarySpec`."""
    check_plugin(plugin, BoundarySpec, spec)
