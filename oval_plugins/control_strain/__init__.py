"""Deformation-rate control only: every icontr digit 0 (manual §8.2.1).

The rates ``defrat`` are components of Ḟ; the cell follows them exactly.
A scene that asks for a stress-rate digit with this plugin is refused —
select ``control.servo`` for mixed control.
"""

from oval_core.api import ControlPlugin, InputError


class StrainControl(ControlPlugin):
    name = "strain"
    kernel_module = "oval_plugins.control_strain.kernels"

    def check(self, run) -> None:
        for segment in run.scene.segments:
            if "1" in segment.icontr:
                raise InputError(
                    f"icontr {segment.icontr} asks for stress control, but the scene "
                    "selects control.strain (deformation rates only); select control.servo",
                    file=run.scene.runfile or None,
                    line=segment.line,
                    field="icontr",
                )

    def check_stress_control(self, run, segment) -> None:  # pragma: no cover - refused above
        raise InputError("control.strain cannot hold a stress", field="icontr")


plugin = StrainControl()
