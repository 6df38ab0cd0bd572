"""Every hook of oval, in the order a run calls them.

This module is the table of contents of the framework. A run goes:

1. ``oval_run_start`` once, after the scene is loaded, the state built and
   the first neighbour list made; writers open their files here.
2. For each segment of the deformation-stress path:
   ``oval_segment_start`` → (steps in compiled code; every ``ipts`` steps
   ``oval_output``) → ``oval_segment_end``.
3. ``oval_run_end`` once, with the run summary (wall time, throughput,
   accuracy indicators), also when the run stopped on an error.

Nothing per contact or per particle crosses into Python: the time step runs
in one composed numba kernel (:mod:`oval_core.compose`), a fixed sequence of
stages — pair contacts, boundary interactions, body forces, control,
integration, accounting — each of which the manual documents variants of
filled by the numba functions of the plugin the scene selected (their
contracts: :mod:`oval_core.contracts`; the tour: ``docs/architecture.md``). ``oval_after_step``
is the one exception a plugin can opt into; when any loaded plugin implements
it, the loop hands control back to Python after every step, which is slow and
meant for debugging and teaching.

Plugins are plain modules or objects whose methods carry ``@hookimpl``;
they are registered with the run's ``pluggy.PluginManager("oval")`` only when
the scene selects them (:mod:`oval_core.registry`).
"""

from __future__ import annotations

import pluggy

hookspec = pluggy.HookspecMarker("oval")
hookimpl = pluggy.HookimplMarker("oval")


@hookspec
def oval_run_start(run) -> None:
    """Called once before the first step.

    ``run`` is the :class:`oval_core.run.Run`: ``run.scene``, ``run.state``,
    ``run.out_dir`` and ``run.macro()`` (the record of the initial state) are
    ready. Writers create their files here.
    """


@hookspec
def oval_segment_start(run, segment, index: int) -> None:
    """Called at the start of segment ``index`` (1-based, as OVAL numbers
    them in file names), after the control targets of that segment are set.
    F-files (``imicro``) and G-files (``iplot``) are written here."""


@hookspec
def oval_output(run, record: dict) -> None:
    """Called every ``ipts`` steps (and at the start of the run) with the
    macro record: a dict of the quantities of manual §10.3–10.4 (``timer``,
    ``defout`` (3×3, F − I), ``stress`` (3×3, compression negative),
    ``knrgy``, ``pnrgy``, ``ntacts``, ``chi1``–``chi4``, ``psi``,
    ``viscbt``, ``viscct``, ``slidet``, ``work1t``, ``xloops``, ``iout``,
    ``istep``, ``nupd``, ``ipt2``, ``sweep``) plus anything plugins add."""


@hookspec
def oval_after_step(run) -> None:
    """Called after every time step, in Python. Implementing it makes the run
    slow (one return to Python per step); use it only when nothing else will
    do."""


@hookspec
def oval_segment_end(run, segment, index: int) -> None:
    """Called when segment ``index`` ends (its ``igoal``/``finalv`` reached);
    restart files of ``idump=1`` are written here."""


@hookspec
def oval_run_end(run, summary: dict) -> None:
    """Called once at the end of the run, also after an error stopped it.

    ``summary`` holds ``wall_time`` (s), ``steps``, ``particle_steps_per_s``,
    ``chi1``, ``chi2``, ``psi``, ``energy_residual`` (relative energy-balance
    residual), ``stopped`` (None or the error message). Writers flush and
    close their files here."""
