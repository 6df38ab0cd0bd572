"""Exceptions a user can act on.

Every error raised for bad input names the file, the line and the field,
and what was expected. The command line prints ``str(error)`` on one line
and exits with status 2.
"""

from __future__ import annotations


class OvalError(Exception):
    """Base class of every error oval reports to a user."""

    exit_code = 2


class InputError(OvalError):
    """Bad input: a file, a line in it, a field of that line, and what was expected."""

    def __init__(
        self,
        message: str,
        *,
        file: str | None = None,
        line: int | None = None,
        field: str | None = None,
    ) -> None:
        self.file = file
        self.line = line
        self.field = field
        self.detail = message
        where = []
        if file is not None:
            where.append(str(file))
        if line is not None:
            where.append(f"line {line}")
        if field is not None:
            where.append(f"field '{field}'")
        prefix = ", ".join(where)
        super().__init__(f"{prefix}: {message}" if prefix else message)


class PluginError(OvalError):
    """A plugin is unknown, cannot be imported, or does not fit the scene."""


class SimulationError(OvalError):
    """The run was stopped: the numbers became untrustworthy (NaN, runaway
    overlap or energy) or a request cannot be met (a stress held in a gas)."""

    exit_code = 3

    def __init__(self, message: str, *, restart_file: str | None = None) -> None:
        self.restart_file = restart_file
        if restart_file:
            message = f"{message} (emergency restart file written: {restart_file})"
        super().__init__(message)


def user_errors(func):
    """Decorate a click command: an :class:`OvalError` becomes one line on
    stderr (``oval: error: …``) and the error's exit code. The one place the
    command line turns errors into exit codes; ``oval``'s own commands and
    applications' commands use it alike."""
    import functools
    import sys

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except OvalError as exc:
            import click

            click.echo(f"oval: error: {exc}", err=True)
            sys.exit(exc.exit_code)

    return wrapper
