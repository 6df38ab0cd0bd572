"""Gravity for scenes with walls (beyond OVAL: its "Things to do", §3.3.1).

A uniform field ``g`` (a vector of the scene's dimension, in the run's
units) pulls every particle with its weight m·g. Given in a TOML scene as
``[plugin_params."body.gravity"] g = [0.0, -1.0]`` and selected with
``[plugins] body = "gravity"`` (or ``--with body.gravity`` with the same
table). Refused in a cell that is periodic on every side: nothing would
carry the weight, and the assembly would fall for ever. Its work enters the
energy balance as ``work_body`` (the work at the particles' velocities
relative to the mean field, which is what the kinetic-energy term holds)
and the runaway-energy guard's budget.
"""

from __future__ import annotations

import numpy as np

from oval_core.api import BodyForcePlugin, InputError


class Gravity(BodyForcePlugin):
    name = "gravity"
    kernel_module = "oval_plugins.body_gravity.kernels"

    def _g(self, run) -> np.ndarray:
        scene = run.scene
        dim = scene.assembly.dim
        options = scene.plugin_params.get("body.gravity", {})
        where = scene.runfile or scene.startfile or None
        g = options.get("g")
        if g is None:
            raise InputError(
                "body.gravity needs its field: g = [g1, g2" + (", g3" if dim == 3 else "")
                + '] in [plugin_params."body.gravity"]',
                file=where, field="g",
            )  # fmt: skip
        try:
            values = [float(x) for x in g]
        except (TypeError, ValueError):
            values = []
        if len(values) != dim or not all(np.isfinite(values)):
            raise InputError(
                f"g must be {dim} finite numbers (one per direction of a {dim}D assembly), "
                f"got {g!r}",
                file=where, field="g",
            )  # fmt: skip
        return np.array([*values, 0.0][:3] if dim == 2 else values, dtype=np.float64)

    def check(self, run) -> None:
        scene = run.scene
        self._g(run)
        periodic = np.asarray(run.boundary.periodic_axes(run))[: scene.assembly.dim]
        if periodic.all():
            segment = scene.segments[0] if scene.segments else None
            raise InputError(
                f"gravity in a cell periodic on every side (boundary.{run.boundary.name}, "
                f"iflexc = {segment.iflexc if segment else 0}): nothing carries the weight and the "
                "assembly falls for ever; give walls (iflexc = 9, 90 or 99) or drop body.gravity",
                file=scene.runfile or None, line=segment.line if segment else None,
                field="iflexc",
            )  # fmt: skip

    def parameters(self, run) -> np.ndarray:
        return self._g(run)


plugin = Gravity()
