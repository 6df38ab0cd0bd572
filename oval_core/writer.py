"""The base of writer plugins (kind ``writer``).

A writer is a pluggy plugin: an object whose methods carry ``@hookimpl`` for
the hooks of :mod:`oval_core.hookspecs` it needs — typically
``oval_run_start`` (open its files in ``run.out_dir``), ``oval_output``
(one record every ``ipts`` steps), ``oval_segment_end`` and ``oval_run_end``
(close them). Nothing per contact or per particle crosses into Python: a
writer reads the run's arrays and :mod:`oval_core.api`'s analysis functions
(``contact_table``, ``snapshot`` …) when it is called.
"""

from __future__ import annotations

__all__ = ["WriterPlugin"]


class WriterPlugin:
    """Base for writer plugins: set ``name`` (the ``writer.<name>`` of the
    entry point) and implement the hooks the writer needs with ``@hookimpl``.
    The base implements no hook, so a writer is called only where it says."""

    kind = "writer"
    name = ""
