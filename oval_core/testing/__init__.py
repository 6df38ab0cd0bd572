"""oval's conformance kit: the properties every plugin of a kind must have.

Like scikit-learn's ``check_estimator``: a plugin's tests (built-in or
third-party) call the kit, and it runs one suite of checks against the
plugin's kernels and methods::

    from oval_core.testing import ContactSpec, check_contact_plugin, parametrize_with_checks

    check_contact_plugin(my_plugin)           # every check; one AssertionError listing failures

    @parametrize_with_checks([ContactSpec(my_plugin)])
    def test_conformance(spec, check):        # one pytest test per (plugin, check)
        check(spec)

Shapes need a spec saying how to make sample bodies and where their outline
is (:class:`ShapeSpec`); contact models may say how to set their
parameters (:class:`ContactSpec`); writers and plots which files they write
and how to read them back (:class:`WriterSpec`, :class:`PlotSpec`);
control and boundary plugins are checked through their stage kernels
(:class:`ControlSpec`, :class:`BoundarySpec`). Each
failure is a :class:`CheckFailure` naming the plugin and the property.
:mod:`oval_core.testing.outline` is the reference geometry (sampled
outlines, support functions) the shape checks use, for plugins' own tests too.
"""

from oval_core.testing import outline
from oval_core.testing.base import CheckFailure, Spec, checks_for, run_checks
from oval_core.testing.contacts import ContactSpec, TwoBodies, check_contact_plugin
from oval_core.testing.parametrize import as_spec, parametrize_with_checks
from oval_core.testing.plots import PlotSpec, check_plot_plugin, render_plot, tiny_gfiles
from oval_core.testing.shapes import (
    Pose,
    ShapeSpec,
    assembly,
    check_shape_plugin,
    compare_with_reference,
    shape_poses,
)
from oval_core.testing.stages import (
    BoundarySpec,
    ControlSpec,
    check_boundary_plugin,
    check_control_plugin,
)
from oval_core.testing.writers import WriterSpec, check_writer_plugin, run_with_writer, tiny_scene

__all__ = [
    "CheckFailure",
    "Spec",
    "checks_for",
    "run_checks",
    "outline",
    "ContactSpec",
    "TwoBodies",
    "check_contact_plugin",
    "as_spec",
    "parametrize_with_checks",
    "PlotSpec",
    "check_plot_plugin",
    "render_plot",
    "tiny_gfiles",
    "Pose",
    "ShapeSpec",
    "assembly",
    "check_shape_plugin",
    "compare_with_reference",
    "shape_poses",
    "BoundarySpec",
    "ControlSpec",
    "check_boundary_plugin",
    "check_control_plugin",
    "WriterSpec",
    "check_writer_plugin",
    "run_with_writer",
    "tiny_scene",
]
