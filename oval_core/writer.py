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

__all__ = ["WriterPlugin", "whole_rows"]


class WriterPlugin:
    """Base for writer plugins: set ``name`` (the ``writer.<name>`` of the
    entry point) and implement the hooks the writer needs with ``@hookimpl``.
    The base implements no hook, so a writer is called only where it says."""

    kind = "writer"
    name = ""


def whole_rows(handle, text: str, record: dict) -> None:
    """Write ``text`` (whole rows or records of a text output file) and flush
    it, or, when the disk is full or the file cannot grow, cut the file back
    to the rows before and stop the run with a SimulationError: a file never
    ends in half a row its reader cannot read. ``record`` (the output record
    being written) names the time in the message."""
    import os

    from oval_core.errors import SimulationError

    fd = handle.fileno()
    size = os.lseek(fd, 0, os.SEEK_END)
    data = memoryview(text.encode("utf-8"))
    try:
        handle.flush()  # what the text layer holds goes first (the head, the labels)
        size = os.lseek(fd, 0, os.SEEK_END)
        while data:  # straight to the file: nothing is left in a buffer to
            data = data[os.write(fd, data) :]  # come out half later
    except OSError as exc:
        try:
            os.ftruncate(fd, size)
        except OSError:
            pass
        raise SimulationError(
            f"{handle.name}: {exc.strerror or exc}; the file keeps every whole record "
            f"before time {record.get('timer', 0.0):.6g}"
        ) from None

