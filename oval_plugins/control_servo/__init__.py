"""Mixed stress/deformation control per component (manual §8.2.1–2).

A digit 1 of ``icontr`` holds that stress component on a target that starts
at the stress when the segment begins and moves at ``defrat`` per unit
time. Each deformation step the servo changes the matching Ḟ component by
``gain × (target − σ) / M``, where M is the assembly's affine stiffness for
that component, re-estimated every step from the contacts
(Σ k (n_a l_b)² + k_t (1 − n_a²) l_b², over the volume). The affine estimate
is an upper bound of the true stiffness, so the correction never overshoots,
and it follows the assembly when it stiffens by orders of magnitude. The
change per step is also capped (``max_rate``), which bounds the strain rate
while the assembly has few contacts.

An integral term (the accumulated relative error times ``integral_gain``)
removes the steady lag that a proportional servo leaves when the held
component must keep moving, as σ11 does while a biaxial sample dilates.

Parameters (TOML ``[plugin_params."control.servo"]``): ``gain`` (default
0.5 with algori=2, 0.05 with algori=1), ``integral_gain`` (default 0.1 ×
gain) and ``max_rate`` (largest |ΔF| per deformation step, default 1e-4).
"""

import numpy as np

from oval_core.api import ControlPlugin


def _fraction(value: float) -> bool:
    return 0.0 < value <= 1.0


class ServoControl(ControlPlugin):
    name = "servo"
    kernel_module = "oval_plugins.control_servo.kernels"
    needs_stiffness = True
    #: the parameters a scene may give, each with its check and what it allows
    #: (the run refuses any other key, and values outside these ranges: a gain
    #: above 1 overshoots the affine-stiffness estimate and the servo diverges)
    declared_parameters = {
        "gain": (_fraction, "a real number in (0, 1]: the fraction of the stress error "
                 "corrected per deformation step"),
        "integral_gain": (lambda v: 0.0 <= v <= 1.0, "a real number in [0, 1]"),
        "max_rate": (lambda v: 0.0 < v <= 0.01, "a real number in (0, 0.01]: the largest "
                     "strain change per deformation step"),
    }  # fmt: skip

    def parameters(self, run) -> np.ndarray:
        """(gain, max_rate, integral_gain), the order of the kernel's P_* slots."""
        extra = run.scene.plugin_params.get("control.servo", {})
        default_gain = 0.5 if run.params.algori == 2 else 0.05
        gain = float(extra.get("gain", default_gain))
        integral = float(extra.get("integral_gain", 0.1 * gain))
        return np.array([gain, float(extra.get("max_rate", 1e-4)), integral])


plugin = ServoControl()
