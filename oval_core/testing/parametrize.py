"""``parametrize_with_checks``: one pytest test per (plugin, check), as
scikit-learn's ``parametrize_with_checks`` does for estimators."""

from __future__ import annotations

from oval_core.testing.base import Spec, checks_for

__all__ = ["parametrize_with_checks", "as_spec"]


def as_spec(plugin) -> Spec:
    """A spec for ``plugin``: itself when it is one, else the default spec of
    its kind (shapes need a :class:`ShapeSpec` with ``sample`` and ``outline``)."""
    if isinstance(plugin, Spec):
        return plugin
    from oval_core.testing.contacts import ContactSpec
    from oval_core.testing.plots import PlotSpec
    from oval_core.testing.stages import BoundarySpec, ControlSpec
    from oval_core.testing.writers import WriterSpec

    kinds = {"contact": ContactSpec, "writer": WriterSpec, "plot": PlotSpec,
             "control": ControlSpec, "boundary": BoundarySpec}  # fmt: skip
    kind = getattr(plugin, "kind", None)
    if kind not in kinds:
        raise TypeError(
            f"{plugin!r}: give a spec for a {kind} plugin (e.g. ShapeSpec(plugin, "
            "sample=..., outline=...))"
        )
    return kinds[kind](plugin)


def parametrize_with_checks(plugins):
    """A pytest decorator running every check of each plugin (or spec) as its
    own test, with ids ``<kind>.<name>-<check>``::

        @parametrize_with_checks([ShapeSpec(plugin, sample=..., outline=...)])
        def test_conformance(spec, check):
            check(spec)

    A check named in the spec's ``expected_failures`` is a strict xfail with
    the reason given.
    """
    import pytest

    params = []
    for plugin in plugins:
        spec = as_spec(plugin)
        for func in checks_for(spec.plugin.kind):
            marks = ()
            reason = spec.expected_failures.get(func.__name__)
            if reason:
                marks = (pytest.mark.xfail(reason=reason, strict=True),)
            name = func.__name__.removeprefix("check_")
            params.append(pytest.param(spec, func, id=f"{spec.key}-{name}", marks=marks))
    return pytest.mark.parametrize(("spec", "check"), params)
