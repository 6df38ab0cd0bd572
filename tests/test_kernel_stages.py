"""The time step's stages come from the plugins a scene selects.

A boundary, a body force and a control plugin written outside the core
(here in a temporary package) fill their stages of the composed kernel;
a scene that selects no body force composes the core's empty stage; and
the kernel's cache key follows every module the kernel imports.
"""

from __future__ import annotations

import sys
import textwrap

import numpy as np
import pytest
from conftest import disks, fixed, scene

from oval_core.compose import KernelPlan, compose, kernel_dependencies, kernel_source
from oval_core.errors import PluginError
from oval_core.run import Run

STAGES = '''
"""Test stages: a uniform body force, a fixed stretch rate, a marked boundary."""
from numba import njit


@njit(cache=True)
def body_forces(particles, cell, fparams, dt):
    for i in range(particles.pos.shape[0]):
        particles.body[i, 0] = particles.mass[i] * fparams[0]
    return 0.0


@njit(cache=True)
def cell_rate(stress, stiff, F, Fdot, mask, rate, target, cparams, dt, dim):
    for a in range(3):
        for b in range(3):
            Fdot[a, b] = 0.0
    Fdot[0, 0] = cparams[0]
    return 0.125


@njit(cache=True, inline="always")
def branch_vector(dx, dy, dz, kx, ky, kz, hcell, dim):
    return dx + hcell[0] * kx + hcell[1] * ky, dy + hcell[3] * kx + hcell[4] * ky, 0.0


@njit(cache=True)
def boundary_interactions(particles, cell, bparams, dt, record):
    return 7
'''

PLUGINS = """
import numpy as np
from oval_core.api import BodyForcePlugin, BoundaryPlugin, ControlPlugin


class Push(BodyForcePlugin):
    name = "push"
    kernel_module = "stagepkg.kernels"

    def parameters(self, run):
        return np.array([2.0e-3])


class Stretch(ControlPlugin):
    name = "stretch"
    kernel_module = "stagepkg.kernels"

    def parameters(self, run):
        return np.array([1.0e-3])


class Marked(BoundaryPlugin):
    name = "marked"
    kernel_module = "stagepkg.kernels"


push = Push()
stretch = Stretch()
marked = Marked()
"""


@pytest.fixture
def stage_plugins(tmp_path, monkeypatch):
    package = tmp_path / "stagepkg"
    package.mkdir()
    (package / "__init__.py").write_text(textwrap.dedent(PLUGINS))
    (package / "kernels.py").write_text(textwrap.dedent(STAGES))
    folder = tmp_path / "plugins.d"
    folder.mkdir()
    for key, obj in (("body.push", "push"), ("control.stretch", "stretch"),
                     ("boundary.marked", "marked")):  # fmt: skip
        (folder / f"{obj}.toml").write_text(
            f'[plugin]\nname = "{key}"\ntarget = "stagepkg:{obj}"\n'
        )
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("OVAL_PLUGINS_PATH", str(folder))
    yield
    for name in [m for m in sys.modules if m.startswith("stagepkg")]:
        del sys.modules[name]


def two_disks():
    return disks([0.5, 0.5], [[3.0, 5.0], [7.0, 5.0]], [[20, 0], [0, 20]])


def test_boundary_body_and_control_stages_come_from_plugins(stage_plugins):
    steps, dt = 200, 0.01
    sc = scene(two_disks(), [fixed(steps, dt, ipts=steps)], dt=dt, control="stretch")
    sc.plugins.update(boundary="marked", body="push")
    run = Run(sc)
    run.run()
    # the body force accelerated both particles: v = g t, x = x0 + g t² / 2 (leapfrog)
    assert run.vel[:, 0] == pytest.approx(2.0e-3 * steps * dt, rel=1e-12)
    # the control plugin's rate stretched the cell, its psi is reported
    assert run.F[0, 0] == pytest.approx(1.0 + 1.0e-3 * steps * dt, rel=1e-12)
    assert run.F[1, 1] == 1.0
    assert run.last_record["psi"] == 0.125
    # the boundary stage ran (its count of boundary contacts)
    assert run.n_boundary_contacts == 7
    # the body force's work at mid-step velocities equals the kinetic energy gained
    assert run.body_work == pytest.approx(0.5 * run.mass.sum() * (2.0e-3 * steps * dt) ** 2,
                                          rel=1e-9)  # fmt: skip
    # and the energy balance counts it: the kinetic energy came from somewhere
    assert run.last_record["work_body"] == pytest.approx(run.body_work / run.V0)
    assert run.last_record["energy_residual"] < 1e-2


PERIODIC = dict(
    shape="oval_plugins.shape_circle.kernels",
    contact="oval_plugins.contact_linear.kernels",
    boundary="oval_plugins.boundary_periodic.kernels",
    rotation="planar",
    dim=2,
)


def test_unselected_stages_compose_to_the_empty_ones():
    source = kernel_source(KernelPlan(control="oval_plugins.control_strain.kernels", **PERIODIC))
    assert "from oval_core.kernels.null_stages import body_forces" in source
    assert "from oval_plugins.control_strain.kernels import cell_rate" in source
    assert "control_servo" not in source


def test_strain_control_scene_composes_no_servo():
    run = Run(scene(two_disks(), [fixed(2, 0.01, ipts=2)], dt=0.01, control="strain"))
    assert run.kernel.cell_rate.py_func.__module__ == "oval_plugins.control_strain.kernels"
    assert run.kernel.body_forces.py_func.__module__ == "oval_core.kernels.null_stages"


def test_kernel_key_covers_every_imported_helper():
    plan = KernelPlan(control="oval_plugins.control_servo.kernels", **PERIODIC)
    found = kernel_dependencies(kernel_source(plan), {"oval_core", "oval_plugins"})
    for helper in ("oval_core.kernels.mat3", "oval_core.kernels.tangential",
                   "oval_core.kernels.damping", "oval_core.kernels.slots"):  # fmt: skip
        assert helper in found


def test_editing_a_helper_of_a_plugin_kernel_makes_a_new_kernel(tmp_path, monkeypatch):
    """A helper two imports away from the composed module changes its name."""
    package = tmp_path / "helperpkg"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "helper.py").write_text("SCALE = 1.0\n")
    (package / "shape.py").write_text(
        "from helperpkg.helper import SCALE\n"
        "from oval_plugins.shape_circle.kernels import pair_contact\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("OVAL_CACHE_DIR", str(tmp_path / "cache"))
    plan = KernelPlan(control="oval_plugins.control_servo.kernels",
                      **{**PERIODIC, "shape": "helperpkg.shape"})  # fmt: skip
    first = compose(plan).__name__
    (package / "helper.py").write_text("SCALE = 2.0\n")
    second = compose(plan).__name__
    assert first != second
    for name in [m for m in sys.modules if m.startswith("helperpkg")]:
        del sys.modules[name]


def test_kernel_state_lists_each_array_once():
    run = Run(scene(two_disks(), [fixed(2, 0.01, ipts=2)], dt=0.01))
    state = run.kernel_state()
    arrays = [a for group in state for a in (group if isinstance(group, tuple) else (group,))]
    assert all(isinstance(a, np.ndarray) for a in arrays)
    assert len({id(a) for a in arrays}) == len(arrays)
    assert state.particles.pos is run.pos and state.contacts.hist is run.hist


def test_a_body_force_is_selected_by_toml_and_by_with(tmp_path):
    from oval_core.cli import apply_with
    from oval_core.formats.dfile import write_dfile
    from oval_core.formats.toml_scene import read_scene_toml, write_scene_toml

    write_dfile(tmp_path / "Dtwo", two_disks())
    sc = scene(two_disks(), [fixed(2, 0.01, ipts=2)], dt=0.01)
    sc.startfile = str(tmp_path / "Dtwo")
    sc.plugins["body"] = "push"
    write_scene_toml(sc, tmp_path / "scene.toml")
    assert 'body = "push"' in (tmp_path / "scene.toml").read_text()
    assert read_scene_toml(tmp_path / "scene.toml").plugins["body"] == "push"
    del sc.plugins["body"]
    apply_with(sc, ["body.gravity"])
    assert sc.plugins["body"] == "gravity"


def test_a_stage_plugin_without_kernel_module_is_named(stage_plugins):
    """A control plugin written before the stages (no kernel_module) is refused
    with a message naming it, not a traceback from the import system."""
    import stagepkg

    sc = scene(two_disks(), [fixed(2, 0.01, ipts=2)], dt=0.01, control="stretch")
    stagepkg.stretch.kernel_module = ""
    with pytest.raises(PluginError, match="'control.stretch' names no kernel_module"):
        Run(sc)
    stagepkg.stretch.kernel_module = "stagepkg.no_such_module"
    with pytest.raises(PluginError, match="'control.stretch'.*cannot be imported"):
        Run(sc)
