"""contact.bond: contact.linear with cohesive contact bonds that act across a gap.

A linear normal spring and a tangential spring with a Coulomb slider, as
``contact.linear`` (manual §8.1.14–16), and a *contact bond* between the
pairs chosen by ``bonding``: a bonded pair's springs work in tension too —
across a gap, up to the reach — and in shear without the slider, until the
tension exceeds ``strength`` or the shear force exceeds ``shear_strength``;
the bond then breaks for good and the pair is an ordinary contact (the
linear-contact-bond model of Potyondy & Cundall 2004, §2.2, without the
parallel bond).

Parameters, TOML ``[plugin_params."contact.bond"]`` or
``--param contact.bond.KEY=VALUE`` (the core refuses other keys and values
outside the ranges of :data:`DECLARED_PARAMETERS`):

``strength``        the tensile force that breaks a bond (default 1e-3)
``shear_strength``  the shear force that breaks a bond (default: ``strength``)
``reach``           the largest gap the model acts across; more than the gap
                    at which a bond breaks, ``strength / (kn/2)`` (default
                    1.5 times that gap)
``bonding``         1: a pair bonds when its surfaces first meet (default);
                    2: only the pairs touching at the start of the run;
                    0: no bonds (contact.linear with this plugin's slider)
``kn``, ``kratio``, ``frict``  override the RunFile's values
"""

from __future__ import annotations

import math

import numpy as np
from oval_core.api import ContactPlugin, PluginError, hookimpl

from oval_contact_bond.kernels import (
    BONDED,
    H_BOND,
    N_PARAMS,
    P_BONDING,
    P_DAMP,
    P_INV_KT,
    P_KN,
    P_KT,
    P_MU,
    P_REACH,
    P_SHEAR,
    P_STRENGTH,
)

__version__ = "0.1.0"

KEY = "contact.bond"
DEFAULT_STRENGTH = 1e-3
#: the default reach, in gaps at which a bond breaks in tension
DEFAULT_REACH_FACTOR = 1.5
#: OVAL's advised step for linear springs is 0.4·sqrt(m_min / kn) (contact.linear)
ADVISED_FACTOR = 0.4
#: ``bonding`` codes
NO_BONDS, AT_TOUCH, AT_START = 0, 1, 2


def _positive(value: float) -> bool:
    return value > 0.0


def _non_negative(value: float) -> bool:
    return value >= 0.0


#: the parameters a scene may give, each with its check and what it allows;
#: the core checks them in TOML scenes and in ``--param``, :meth:`parameters`
#: when the plugin is called directly
DECLARED_PARAMETERS = {
    "strength": (_positive, "a force > 0: the tension that breaks a bond"),
    "shear_strength": (_positive, "a force > 0: the shear force that breaks a bond"),
    "reach": (_positive, "a gap > 0, more than strength / (kn/2)"),
    "bonding": (lambda v: v in (0, 1, 2), "0 (no bonds), 1 (bond where surfaces first meet) "
                "or 2 (bond the pairs touching at the start of the run)"),
    "kn": (_positive, "a stiffness > 0 (OVAL's kn, on the indentation)"),
    "kratio": (_non_negative, "a ratio >= 0"),
    "frict": (_non_negative, "a friction coefficient >= 0"),
}  # fmt: skip


def _value(extra: dict, name: str, default: float) -> float:
    if name not in extra:
        return float(default)
    value = extra[name]
    check, allowed = DECLARED_PARAMETERS[name]
    number = isinstance(value, int | float) and not isinstance(value, bool)
    if not number or not math.isfinite(value) or not check(value):
        raise PluginError(f'[plugin_params."{KEY}"] {name} = {value!r}: expected {allowed}')
    return float(value)


class BondContact(ContactPlugin):
    name = "bond"
    #: reads the linear model's RunFile parameters; a scene picks it by name
    #: (TOML ``contact = "bond"`` or ``--with contact.bond``), not by imodel
    imodel = 0
    kernel_module = "oval_contact_bond.kernels"
    history_size = 4  # the tangential spring force (3), the bond state
    bond_column = H_BOND  # > 0 while bonded: a bonded pair apart is a contact
    persistent_history = True  # a broken bond stays broken while within the reach
    declared_parameters = DECLARED_PARAMETERS

    def parameters(self, run_params, extra: dict) -> np.ndarray:
        """``mparams`` in the slots of :mod:`oval_contact_bond.kernels`."""
        unknown = sorted(set(extra) - set(DECLARED_PARAMETERS))
        if unknown:
            known = ", ".join(DECLARED_PARAMETERS)
            raise PluginError(f'[plugin_params."{KEY}"]: unknown parameter(s) '
                              f"{', '.join(unknown)}; known: {known}")  # fmt: skip
        half_kn = 0.5 * _value(extra, "kn", run_params.kn)  # OVAL's kn acts on the indentation
        kt = half_kn * _value(extra, "kratio", run_params.kratio)
        strength = _value(extra, "strength", DEFAULT_STRENGTH)
        break_gap = strength / half_kn
        reach = _value(extra, "reach", DEFAULT_REACH_FACTOR * break_gap)
        if not reach > break_gap:
            # the core forgets a pair beyond the reach: its bond would vanish
            # in tension, with energy no account holds
            raise PluginError(f'[plugin_params."{KEY}"] reach = {reach!r}: a bond must break '
                              f"within the reach, so it must exceed strength / (kn/2) = "
                              f"{break_gap!r}")  # fmt: skip
        mparams = np.zeros(N_PARAMS)
        mparams[P_KN] = half_kn
        mparams[P_KT] = kt
        mparams[P_MU] = _value(extra, "frict", run_params.frict)
        mparams[P_DAMP] = float(run_params.pcrit[2])
        mparams[P_STRENGTH] = strength
        mparams[P_SHEAR] = _value(extra, "shear_strength", strength)
        mparams[P_BONDING] = _value(extra, "bonding", AT_TOUCH)
        mparams[P_INV_KT] = 1.0 / kt if kt > 0.0 else 0.0
        mparams[P_REACH] = reach
        return mparams

    def reach(self, mparams) -> float:
        return float(mparams[P_REACH])

    def critical_time_step(self, mass_min, radius_min, mparams) -> float:
        input_kn = 2.0 * float(mparams[P_KN])
        return ADVISED_FACTOR * math.sqrt(mass_min / input_kn)

    def mass_for_time_step(self, dt, radius_min, mparams) -> float:
        input_kn = 2.0 * float(mparams[P_KN])
        return input_kn * (dt / (0.8 * ADVISED_FACTOR)) ** 2

    def stiffness(self, mparams, overlap=0.0, rcurv=1.0) -> float:
        return float(mparams[P_KN])

    @hookimpl
    def oval_run_start(self, run):
        """``bonding = 2``: bond the pairs in contact at the start of the run.
        A run that starts from a restart file, or resumes, keeps the bonds its
        history carries and forms none."""
        if run.contact is not self or int(run.mparams[P_BONDING]) != AT_START:
            return
        if run.scene.restart is not None or run.resume_point is not None:
            return
        run.hist[run.contacts(), H_BOND] = BONDED


plugin = BondContact()
