"""The conformance kit can fail: each of its checks, fed a plugin broken in
the one way the check looks for, reports it with a message naming the
plugin and the property."""

from __future__ import annotations

import sys
import types

import numpy as np
import pytest
from numba import njit

from oval_core.api import InputError, PlotType, hookimpl
from oval_core.testing import (
    BoundarySpec,
    CheckFailure,
    ContactSpec,
    ControlSpec,
    PlotSpec,
    ShapeSpec,
    WriterSpec,
    assembly,
    checks_for,
    parametrize_with_checks,
    run_checks,
)
from oval_core.testing import contacts as kit_contacts
from oval_core.testing import plots as kit_plots
from oval_core.testing import shapes as kit_shapes
from oval_core.testing import stages as kit_stages
from oval_core.testing import writers as kit_writers
from oval_core.testing.outline import outline_from_curve
from oval_plugins.contact_linear import Linear
from oval_plugins.contact_linear.kernels import contact_force as linear_force
from oval_plugins.contact_linear.kernels import reset_history as linear_reset
from oval_plugins.shape_circle import Circle
from oval_plugins.shape_circle.kernels import pair_contact as circle_contact
from oval_plugins.writer_bfile import BFileWriter, read_bfile


def kernel_module(name: str, **functions) -> str:
    """A kernel module made in memory (importable by name, as the kit imports one)."""
    module = types.ModuleType(name)
    module.__dict__.update(functions)
    sys.modules[name] = module
    return name


def expect_failure(check, spec, prop: str) -> CheckFailure:
    with pytest.raises(CheckFailure) as info:
        check(spec)
    failure = info.value
    assert failure.plugin == spec.key and failure.property == prop
    assert spec.key in str(failure) and prop in str(failure)
    return failure


# ------------------------------------------------------------------ shapes
@njit
def _circle(params, i, j, bx, by, sign=1.0, bias=0.0, arm_shift=0.0):
    """The real circle kernel, with its normal's sign, its overlap and its arms
    (moved by ``arm_shift`` along n) changed."""
    r = circle_contact(params, params[:, :0], i, j, bx, by, 0.0)
    n = (sign * r[2], sign * r[3])
    a_i = (r[5] + arm_shift * r[2], r[6] + arm_shift * r[3])
    return (r[0], r[1] + bias, n[0], n[1], 0.0, a_i[0], a_i[1], 0.0, r[8], r[9], 0.0, r[11])


@njit
def _wrong_sign(params, orient, i, j, bx, by, bz):
    return _circle(params, i, j, bx, by, sign=-1.0)


@njit
def _order_dependent(params, orient, i, j, bx, by, bz):
    return _circle(params, i, j, bx, by, bias=1e-3 * (params[i, 0] - params[j, 0]))


@njit
def _frame_dependent(params, orient, i, j, bx, by, bz):
    return _circle(params, i, j, bx, by, bias=1e-3 * bx * bx / (bx * bx + by * by + 1e-300))


@njit
def _row_dependent(params, orient, i, j, bx, by, bz):
    return _circle(params, i, j, bx, by, bias=1e-6 * (i + j))


@njit
def _wrong_arms(params, orient, i, j, bx, by, bz):
    return _circle(params, i, j, bx, by, arm_shift=0.5 * params[i, 0])


@njit
def _real_circle(params, orient, i, j, bx, by, bz):
    return _circle(params, i, j, bx, by)


@njit
def _second_point_off(params, orient, i, j, bx, by, bz, point):
    """Two contact points, the second with its arm moved off the contact point."""
    return _circle(params, i, j, bx, by, arm_shift=0.5 * params[i, 0] if point == 1 else 0.0)


def circle_outline(body, k):
    r = float(body.shape_params[k, 0])
    return outline_from_curve(lambda t: np.column_stack([r * np.cos(t), r * np.sin(t)]))


def circle_spec(plugin) -> ShapeSpec:
    return ShapeSpec(plugin, sample=lambda rng: assembly(plugin, rng.uniform(0.5, 1.5, (2, 1))),
                     outline=circle_outline, pairs=4, per_pair=25)  # fmt: skip


def broken_circle(name: str, kernel=None, **methods) -> Circle:
    attrs = dict(methods, name=name)
    if kernel is not None:
        attrs["kernel_module"] = kernel_module(f"oval_kit_broken_{name}", pair_contact=kernel)
    return type(f"Broken_{name}", (Circle,), attrs)()


def _swapped_rows(self, data, positions, orient):
    return np.column_stack([data.params[:, 0], positions[:, 1], positions[:, 0]])


def _square_area(self, body):
    data = Circle.build(self, body)
    data.volume = data.params[:, 0] ** 2
    return data


SHAPE_CASES = [
    ("check_swap_symmetry", "swap symmetry", dict(kernel=_order_dependent)),
    ("check_rigid_motion_invariance", "rigid-motion invariance", dict(kernel=_frame_dependent)),
    ("check_periodic_image_invariance", "periodic-image invariance", dict(kernel=_row_dependent)),
    ("check_arms_and_normal", "arms consistent with the normal and the overlap",
     dict(kernel=_wrong_arms)),
    ("check_outline_agreement", "brute-force outline agreement", dict(kernel=_wrong_sign)),
    ("check_dfile_round_trip", "D-file round trip", dict(dfile_rows=_swapped_rows)),
    ("check_mass_properties", "mass/inertia sanity", dict(build=_square_area)),
    ("check_contact_points", "contact points",
     dict(contact_points=2, kernel_module=kernel_module(
         "oval_kit_broken_contact_points", pair_contact=_real_circle,
         pair_contact_point=_second_point_off))),
]  # fmt: skip


@pytest.mark.parametrize(("check", "prop", "broken"), SHAPE_CASES, ids=[c[0] for c in SHAPE_CASES])
def test_shape_checks_catch_a_broken_circle(check, prop, broken):
    spec = circle_spec(broken_circle(check.removeprefix("check_"), **broken))
    expect_failure(getattr(kit_shapes, check), spec, prop)


def test_the_real_circle_passes_what_the_broken_ones_fail():
    run_checks(circle_spec(Circle()))


def test_a_wrong_normal_sign_is_named_in_the_message():
    spec = circle_spec(broken_circle("normal_sign", kernel=_wrong_sign))
    failure = expect_failure(kit_shapes.check_outline_agreement, spec,
                             "brute-force outline agreement")  # fmt: skip
    assert "normal" in failure.detail


# ---------------------------------------------------------------- contacts
@njit
def _creates_energy(overlap, rcurv, mass_i, mass_j, vn, vtx, vty, vtz, nx, ny, nz, hist, e, dt,
                    mparams):  # fmt: skip
    r = linear_force(overlap, rcurv, mass_i, mass_j, vn, vtx, vty, vtz, nx, ny, nz, hist, e, dt,
                     mparams)  # fmt: skip
    push = 1.2 if vn > 0.0 else 1.0  # pushes harder while the bodies part
    return (r[0] * push, r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8], r[9], r[10])


@njit
def _ignores_damping(overlap, rcurv, mass_i, mass_j, vn, vtx, vty, vtz, nx, ny, nz, hist, e, dt,
                     mparams):  # fmt: skip
    undamped = mparams.copy()
    undamped[3] = 0.0
    return linear_force(overlap, rcurv, mass_i, mass_j, vn, vtx, vty, vtz, nx, ny, nz, hist, e,
                        dt, undamped)  # fmt: skip


@njit
def _ignores_coulomb(overlap, rcurv, mass_i, mass_j, vn, vtx, vty, vtz, nx, ny, nz, hist, e, dt,
                     mparams):  # fmt: skip
    sticky = mparams.copy()
    sticky[2] = 100.0 * mparams[2]
    return linear_force(overlap, rcurv, mass_i, mass_j, vn, vtx, vty, vtz, nx, ny, nz, hist, e,
                        dt, sticky)  # fmt: skip


@njit
def _jumps(overlap, rcurv, mass_i, mass_j, vn, vtx, vty, vtz, nx, ny, nz, hist, e, dt, mparams):
    r = linear_force(overlap, rcurv, mass_i, mass_j, vn, vtx, vty, vtz, nx, ny, nz, hist, e, dt,
                     mparams)  # fmt: skip
    return (r[0] + 1e-6, r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8], r[9], r[10])


@njit
def _wrong_kn(overlap, rcurv, mass_i, mass_j, vn, vtx, vty, vtz, nx, ny, nz, hist, e, dt, mparams):
    r = linear_force(overlap, rcurv, mass_i, mass_j, vn, vtx, vty, vtz, nx, ny, nz, hist, e, dt,
                     mparams)  # fmt: skip
    return (r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], 2.0 * r[8], r[9], r[10])


@njit
def _forgets_nothing(hist, e):
    pass


@njit
def _never_turned(overlap, rcurv, mass_i, mass_j, vn, vtx, vty, vtz, nx, ny, nz, hist, e, dt,
                  mparams):  # fmt: skip
    # keeps the spring in the plane of the first normal it saw (history columns 3–5)
    if hist[e, 3] == 0.0 and hist[e, 4] == 0.0 and hist[e, 5] == 0.0:
        hist[e, 3], hist[e, 4], hist[e, 5] = nx, ny, nz
    r = linear_force(overlap, rcurv, mass_i, mass_j, vn, vtx, vty, vtz, hist[e, 3], hist[e, 4],
                     hist[e, 5], hist, e, dt, mparams)  # fmt: skip
    return r


def broken_contact(name: str, force=linear_force, reset=linear_reset, **methods) -> Linear:
    module = kernel_module(f"oval_kit_broken_{name}", contact_force=force, reset_history=reset)
    return type(f"Broken_{name}", (Linear,), dict(methods, name=name, kernel_module=module))()


def _wrong_mass(self, dt, radius_min, mparams):
    return 2.0 * Linear.mass_for_time_step(self, dt, radius_min, mparams)


CONTACT_CASES = [
    ("check_elastic_collision_conserves_energy", "energy conservation without damping",
     dict(force=_creates_energy)),
    ("check_damping_dissipates", "energy lost with damping", dict(force=_ignores_damping)),
    ("check_coulomb_limit", "Coulomb limit", dict(force=_ignores_coulomb)),
    ("check_history_reset", "history reset", dict(reset=_forgets_nothing)),
    ("check_force_continuity", "force continuity at zero overlap", dict(force=_jumps)),
    ("check_stiffness", "stiffness", dict(force=_wrong_kn)),
    ("check_time_step", "time-step consistency", dict(mass_for_time_step=_wrong_mass)),
    ("check_rotating_contact", "tangential force turns with the contact",
     dict(force=_never_turned, history_size=6)),
]  # fmt: skip


@pytest.mark.parametrize(("check", "prop", "broken"), CONTACT_CASES,
                         ids=[c[0] for c in CONTACT_CASES])  # fmt: skip
def test_contact_checks_catch_a_broken_linear_model(check, prop, broken):
    spec = ContactSpec(broken_contact(check.removeprefix("check_"), **broken))
    expect_failure(getattr(kit_contacts, check), spec, prop)


# ----------------------------------------------------------------- writers
class WritesNothing:
    kind = "writer"
    name = "nothing"

    @hookimpl
    def oval_run_start(self, run):
        pass


class WrongTimer(BFileWriter):
    """Writes the B-file with every time doubled."""

    name = "wrong_timer"

    @hookimpl
    def oval_output(self, run, record):
        BFileWriter.oval_output(self, run, dict(record, timer=2.0 * record["timer"] + 1.0))


class FailsWhenStopped(BFileWriter):
    """Assumes a run always finishes."""

    name = "fails_when_stopped"

    @hookimpl
    def oval_run_end(self, run, summary):
        BFileWriter.oval_run_end(self, run, summary)
        if summary["stopped"]:
            raise RuntimeError("the run did not finish")


WRITER_CASES = [
    ("check_writes_files", "writes its files", WriterSpec(WritesNothing())),
    ("check_round_trip", "round trip",
     WriterSpec(WrongTimer(), files=("B*",), read=read_bfile, records=True)),
    ("check_survives_error_stop", "survives a run stopped by an error",
     WriterSpec(FailsWhenStopped(), files=("B*",), read=read_bfile)),
]  # fmt: skip


@pytest.mark.parametrize(("check", "prop", "spec"), WRITER_CASES, ids=[c[0] for c in WRITER_CASES])
def test_writer_checks_catch_a_broken_writer(check, prop, spec):
    expect_failure(getattr(kit_writers, check), spec, prop)


# ------------------------------------------------------------------- plots
class DrawsNothing(PlotType):
    name = "draws_nothing"
    ktype = 90

    def draw(self, ctx):
        pass


class DrawsOneParticle(PlotType):
    name = "draws_one"
    ktype = 91

    def draw(self, ctx):
        group = ctx.canvas.layer("particles")
        ctx.canvas.particles(
            group, ctx.ref, np.arange(1), fill="#d9d9d9", stroke="black", width=0.5
        )


class RefusesWithValueError(PlotType):
    name = "value_error"
    ktype = 92
    options = frozenset({"sign"})

    def check(self, ctx):
        if ctx.opts.sign == "negative":
            raise ValueError("negative is not drawn")

    def draw(self, ctx):
        DrawsOneParticle.draw(self, ctx)


class NeverRefuses(RefusesWithValueError):
    name = "never_refuses"

    def check(self, ctx):
        pass


PLOT_CASES = [
    ("check_draws_well_formed_svg", "well-formed SVG", PlotSpec(DrawsNothing())),
    ("check_draws_well_formed_svg", "well-formed SVG",
     PlotSpec(DrawsOneParticle(), counts={"particles": lambda states: states[0].n})),
    ("check_refuses_with_input_error", "refused options raise InputError",
     PlotSpec(RefusesWithValueError(), refused=[{"sign": "negative"}])),
    ("check_refuses_with_input_error", "refused options raise InputError",
     PlotSpec(NeverRefuses(), refused=[{"sign": "negative"}])),
]  # fmt: skip


@pytest.mark.parametrize(("check", "prop", "spec"), PLOT_CASES,
                         ids=["nothing", "too_few", "value_error", "never_refuses"])  # fmt: skip
def test_plot_checks_catch_a_broken_plot(check, prop, spec):
    expect_failure(getattr(kit_plots, check), spec, prop)


def test_a_plot_that_takes_no_options_refuses_them_all():
    spec = PlotSpec(DrawsOneParticle())
    kit_plots.check_refuses_with_input_error(spec)
    with pytest.raises(InputError):
        kit_plots._render(spec, ".", sign="positive")


# ---------------------------------------------------- control and boundary
@njit
def _servo_like(stress, stiff, F, Fdot, mask, rate, target, cparams, dt, dim, sign, gain, skip,
                silent):  # fmt: skip
    """A proportional servo with its sign, gain and the defrat of component
    ``skip`` (not followed) as given; ``silent`` reports no error when the
    assembly carries no stress (the defect of issue 18)."""
    for a in range(3):
        for b in range(3):
            Fdot[a, b] = 0.0
    psi = 0.0
    rows = (0, 1, 2, 0, 0, 1)
    cols = (0, 1, 2, 1, 2, 2)
    for c in range(6):
        r, s = rows[c], cols[c]
        if r >= dim or s >= dim:
            continue
        if mask[c] == 0:
            Fdot[r, s] = 0.0 if c == skip else rate[c]
            continue
        error = target[c] - stress[r, s]
        if not (silent and stress[0, 0] + stress[1, 1] == 0.0):
            psi += abs(error)
        Fdot[r, s] = sign * gain * error / stiff[r, s] / dt if stiff[r, s] > 0.0 else 0.0
    return psi


def _control(name, sign=1.0, gain=0.5, skip=-1, silent=False):
    @njit
    def cell_rate(stress, stiff, F, Fdot, mask, rate, target, cparams, dt, dim):
        return _servo_like(stress, stiff, F, Fdot, mask, rate, target, cparams, dt, dim,
                           sign, gain, skip, silent)  # fmt: skip

    plugin = types.SimpleNamespace(kind="control", name=name, needs_stiffness=True,
                                   kernel_module=kernel_module(f"kit_control_{name}",
                                                               cell_rate=cell_rate))  # fmt: skip
    return ControlSpec(plugin, parameters=lambda: [0.0])


@njit
def _periodic(dx, dy, dz, kx, ky, kz, hcell, dim, offset, absolute):
    if absolute:
        kx, ky, kz = abs(kx), abs(ky), abs(kz)
    bx = dx + hcell[0] * kx + hcell[1] * ky + offset
    by = dy + hcell[3] * kx + hcell[4] * ky
    bz = dz + hcell[6] * kx + hcell[7] * ky + hcell[8] * kz if dim == 3 else 0.0
    if dim == 3:
        bx += hcell[2] * kz
        by += hcell[5] * kz
    return bx, by, bz


def _boundary(name, offset=0.0, absolute=False, push=0.0):
    @njit
    def branch_vector(dx, dy, dz, kx, ky, kz, hcell, dim):
        return _periodic(dx, dy, dz, kx, ky, kz, hcell, dim, offset, absolute)

    @njit
    def boundary_interactions(particles, cell, bparams, dt, record):
        if push == 0.0:
            return 0
        for i in range(particles.pos.shape[0]):
            particles.force[i, 0] += push
        return 1

    module = kernel_module(f"kit_boundary_{name}", branch_vector=branch_vector,
                           boundary_interactions=boundary_interactions)  # fmt: skip
    return BoundarySpec(types.SimpleNamespace(kind="boundary", name=name, kernel_module=module))


CONTROL_CASES = [
    ("check_rates_followed", "rates followed", _control("ignores_defrat", skip=1)),
    ("check_held_component_pushed_towards_target", "held component pushed towards target",
     _control("wrong_sign", sign=-1.0)),
    ("check_held_component_settles", "held component settles", _control("timid", gain=1e-4)),
    ("check_psi_without_stress", "psi without stress", _control("silent", silent=True)),
]  # fmt: skip
BOUNDARY_CASES = [
    ("check_branch_without_image", "branch without image", _boundary("offset", offset=0.25)),
    ("check_branch_swap", "branch swap", _boundary("absolute", absolute=True)),
    ("check_no_force_far_from_boundaries", "no force far from boundaries",
     _boundary("pushes", push=1.0)),
]  # fmt: skip


@pytest.mark.parametrize(("check", "prop", "spec"), CONTROL_CASES + BOUNDARY_CASES,
                         ids=[c[0] for c in CONTROL_CASES + BOUNDARY_CASES])  # fmt: skip
def test_stage_checks_catch_a_broken_stage(check, prop, spec):
    expect_failure(getattr(kit_stages, check), spec, prop)


def test_a_right_servo_and_boundary_pass_what_the_broken_ones_fail():
    run_checks(_control("plain"))
    run_checks(_boundary("plain"))


# ---------------------------------------------------------- the machinery
def test_every_check_has_a_test_that_makes_it_fail():
    cases = SHAPE_CASES + CONTACT_CASES + WRITER_CASES + PLOT_CASES + CONTROL_CASES
    tested = {c[0] for c in cases + BOUNDARY_CASES}
    kinds = ("shape", "contact", "writer", "plot", "control", "boundary")
    every = {f.__name__ for kind in kinds for f in checks_for(kind)}
    assert every == tested


def test_run_checks_lists_every_failure():
    spec = ContactSpec(broken_contact("two_faults", force=_jumps, reset=_forgets_nothing))
    with pytest.raises(AssertionError) as info:
        run_checks(spec)
    text = str(info.value)
    assert "contact.two_faults: history reset" in text
    assert "contact.two_faults: force continuity at zero overlap" in text


SKIPPED = ContactSpec(
    broken_contact("known_limit", reset=_forgets_nothing),
    expected_failures={"check_history_reset": "forgets nothing, on purpose"},
)


@parametrize_with_checks([SKIPPED])
def test_parametrize_gives_one_test_per_check_and_honours_expected_failures(spec, check):
    check(spec)


def test_parametrize_ids_and_marks():
    mark = parametrize_with_checks([SKIPPED]).mark
    ids = [param.id for param in mark.args[1]]
    assert ids[0] == "contact.known_limit-elastic_collision_conserves_energy"
    assert len(ids) == len(checks_for("contact"))
    xfails = [param for param in mark.args[1] if param.marks]
    assert [p.id for p in xfails] == ["contact.known_limit-history_reset"]
    assert xfails[0].marks[0].kwargs == {"reason": "forgets nothing, on purpose", "strict": True}
    run_checks(SKIPPED)  # the expected failure is not run


def test_a_shape_needs_a_spec():
    with pytest.raises(TypeError, match="ShapeSpec"):
        parametrize_with_checks([Circle()])


def test_the_one_call_checks_pass_real_plugins():
    from oval_core.testing import check_contact_plugin, check_shape_plugin, check_writer_plugin

    check_contact_plugin(Linear())
    check_writer_plugin(BFileWriter(), files=("B*",), read=read_bfile)
    spec = circle_spec(Circle())
    check_shape_plugin(Circle(), sample=spec.sample, outline=spec.outline, pairs=2)
