"""contact.linear_viscoelastic: contact.linear plus a Kelvin–Voigt normal dashpot.

The normal force is ``kn·overlap + eta·(closing speed)`` with
``eta = 2·zeta·sqrt(m_eff·kn)``: a fraction ``zeta`` of the critical damping
of the two-particle contact, so a head-on impact has the restitution
coefficient ``exp(-pi·zeta / sqrt(1 - zeta²))`` (0.53 for zeta = 0.2; a bit
more, because the contact lets go when the force reaches zero). Everything
else is what contact.linear does with the RunFile's ``kn``, ``kratio``,
``frict`` and ``pcrit(3)`` (manual §8.1.14–16, §8.1.22).

Parameters, TOML ``[plugin_params."contact.linear_viscoelastic"]``:
``zeta`` (default 0.2, >= 0), and optionally ``kn``, ``kratio``, ``frict``
to override the RunFile's values.
"""

from __future__ import annotations

import math
from numbers import Real

import numpy as np
from oval_core.api import ContactPlugin, PluginError

__version__ = "0.1.0"

KEY = "contact.linear_viscoelastic"
DEFAULT_ZETA = 0.2
#: OVAL's advised step for linear springs is 0.4·sqrt(m_min / kn) (contact.linear)
ADVISED_FACTOR = 0.4


def _real(extra: dict, name: str, default: float) -> float:
    value = extra.get(name, default)
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value):
        raise PluginError(f'[plugin_params."{KEY}"] {name} = {value!r}: expected a finite number')
    return float(value)


class LinearViscoelastic(ContactPlugin):
    name = "linear_viscoelastic"
    #: reads the linear model's RunFile parameters; a scene picks it by name
    #: (TOML ``contact = "linear_viscoelastic"`` or ``--with``), not by imodel
    imodel = 0
    kernel_module = "oval_contact_viscoelastic.kernels"
    history_size = 3

    def parameters(self, run_params, extra: dict) -> np.ndarray:
        unknown = sorted(set(extra) - {"zeta", "kn", "kratio", "frict"})
        if unknown:
            raise PluginError(
                f'[plugin_params."{KEY}"]: unknown parameter(s) {", ".join(unknown)}; '
                "known: zeta, kn, kratio, frict"
            )
        zeta = _real(extra, "zeta", DEFAULT_ZETA)
        kn = _real(extra, "kn", run_params.kn)
        kratio = _real(extra, "kratio", run_params.kratio)
        mu = _real(extra, "frict", run_params.frict)
        for name, value in (("zeta", zeta), ("kratio", kratio), ("frict", mu)):
            if value < 0.0:
                raise PluginError(f'[plugin_params."{KEY}"] {name} = {value!r}: must be >= 0')
        if kn <= 0.0:
            raise PluginError(f'[plugin_params."{KEY}"] kn = {kn!r}: must be > 0')
        pcrit3 = float(run_params.pcrit[2])
        half_kn = 0.5 * kn  # OVAL's kn multiplies the indentation, half the overlap
        kt = half_kn * kratio
        return np.array([half_kn, kt, mu, zeta + pcrit3, pcrit3, 1.0 / kt if kt > 0 else 0.0])

    @staticmethod
    def damping_factor(mparams) -> float:
        """How much the normal dashpot shrinks the stable step of the leapfrog:
        ``sqrt(1 + zeta²) - zeta`` (1 without damping)."""
        zeta = float(mparams[3])
        return math.sqrt(1.0 + zeta * zeta) - zeta

    def critical_time_step(self, mass_min, radius_min, mparams) -> float:
        input_kn = 2.0 * float(mparams[0])
        return ADVISED_FACTOR * math.sqrt(mass_min / input_kn) * self.damping_factor(mparams)

    def mass_for_time_step(self, dt, radius_min, mparams) -> float:
        input_kn = 2.0 * float(mparams[0])
        return input_kn * (dt / (0.8 * ADVISED_FACTOR * self.damping_factor(mparams))) ** 2

    def stiffness(self, mparams, overlap=0.0, rcurv=1.0) -> float:
        return float(mparams[0])


plugin = LinearViscoelastic()
