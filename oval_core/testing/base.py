"""What every part of the kit shares: the failure a check reports, the table
of checks per plugin kind, and running them.

A *check* is a function ``check_<property>(spec)`` registered with
:func:`check` for a plugin kind; it raises :class:`CheckFailure` naming the
plugin and the property when the plugin lacks it. A *spec* wraps the plugin
with what the kit cannot guess (how to make sample bodies, which files a
writer leaves): :class:`oval_core.testing.ShapeSpec` and its siblings.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

__all__ = [
    "CheckFailure",
    "Spec",
    "check",
    "checks_for",
    "run_checks",
    "check_plugin",
    "plugin_key",
]


class CheckFailure(AssertionError):
    """A plugin lacks a property the kit checks; the message names both."""

    def __init__(self, plugin: str, prop: str, detail: str) -> None:
        self.plugin = plugin
        self.property = prop
        self.detail = detail
        super().__init__(f"{plugin}: {prop}: {detail}")


def plugin_key(plugin) -> str:
    """``kind.name`` of a plugin object (``shape.circle``)."""
    return f"{getattr(plugin, 'kind', '?')}.{getattr(plugin, 'name', type(plugin).__name__)}"


@dataclass
class Spec:
    """A plugin and what its checks need. ``expected_failures`` maps a check's
    name to the documented limitation that makes it fail: that check is then
    expected to fail (pytest's strict xfail), so fixing the plugin shows."""

    plugin: object
    expected_failures: dict[str, str] = field(default_factory=dict, kw_only=True)

    @property
    def key(self) -> str:
        return plugin_key(self.plugin)

    def fail(self, prop: str, detail: str) -> CheckFailure:
        return CheckFailure(self.key, prop, detail)


#: kind → the registered checks, in the order they run
CHECKS: dict[str, list[Callable]] = {}


def check(kind: str) -> Callable:
    """Register a check function for plugins of ``kind``."""

    def register(func: Callable) -> Callable:
        CHECKS.setdefault(kind, []).append(func)
        return func

    return register


def checks_for(kind: str) -> list[Callable]:
    """The checks of a plugin kind (imports the module that holds them)."""
    from oval_core.testing import contacts, plots, shapes, stages, writers  # noqa: F401

    return list(CHECKS.get(kind, []))


def run_checks(spec: Spec, only=None) -> None:
    """Run every check of the spec's kind (or those named in ``only``); raise
    one AssertionError listing every failure, each naming plugin and property.
    Checks listed in ``expected_failures`` are skipped."""
    failures = []
    for func in checks_for(getattr(spec.plugin, "kind", "")):
        if only is not None and func.__name__ not in only:
            continue
        if func.__name__ in spec.expected_failures:
            continue
        try:
            func(spec)
        except CheckFailure as failure:
            failures.append(failure)
    if len(failures) == 1:
        raise failures[0]
    if failures:
        raise AssertionError("\n".join(str(f) for f in failures))


def check_plugin(plugin, spec_class: type, spec: dict) -> None:
    """:func:`run_checks` on ``plugin`` (a spec already, or wrapped in
    ``spec_class`` with the keywords ``spec``)."""
    run_checks(plugin if isinstance(plugin, spec_class) else spec_class(plugin, **spec))
