"""Conformance checks of plot plugins: drawn from the G-files of a tiny run
(writer.gfile), the SVG is well formed, draws something per data item it
claims, and refused option combinations raise the core's InputError.

The plot object is rendered the way :func:`oval_core.plotting.framework.make_plot`
renders a registered type (option checks, states, the plugin's ``check`` and
``draw``, the frame), so a plot under test needs no entry point.
"""

from __future__ import annotations

import atexit
import shutil
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from oval_core.api import InputError
from oval_core.testing.base import Spec, check, check_plugin

__all__ = ["PlotSpec", "tiny_gfiles", "render_plot", "layer_counts", "check_plot_plugin"]

SVG = "{http://www.w3.org/2000/svg}"

#: a value for each Table 7 option (build_options keywords)
OPTION_VALUES = {
    "ilabel": 1,
    "idef": "relative",
    "inorm": "tangential",
    "ifiltr": 3,
    "ialin": "alignment",
    "ielast": "inelastic",
    "sign": "positive",
    "motion": "rolling",
    "threshold": 1.5,
}


@dataclass
class PlotSpec(Spec):
    """A plot plugin and what it claims to draw.

    ``counts`` maps a layer name (``canvas.layer(name)``) to a function of the
    loaded states (:class:`oval_core.plotting.data.State`, the reference
    first) giving how many data items the layer draws: it must hold at least
    that many elements. ``refused``: option combinations (build_options
    keywords) the plot must refuse with InputError, beyond the Table 7
    options it does not take (always checked). ``options``: build_options
    keywords of the plain rendering. ``gfiles``: G-files to draw from
    (default: :func:`tiny_gfiles`).
    """

    counts: dict[str, Callable] = field(default_factory=dict)
    refused: list[dict] = field(default_factory=list)
    options: dict = field(default_factory=lambda: {"istran": 2})
    gfiles: list | None = None


_CACHE: dict[str, list[Path]] = {}


def tiny_gfiles(folder: str | Path | None = None) -> list[Path]:
    """Three G-files (segments 1–3, in order) of a tiny compression of 36
    circles; made once per process (or once in ``folder``)."""
    from oval_core.api import Run
    from oval_core.testing.writers import tiny_scene

    if folder is None:
        key = "<process>"
        if key in _CACHE:
            return _CACHE[key]
        folder = Path(tempfile.mkdtemp(prefix="oval-kit-gfiles-"))
        atexit.register(shutil.rmtree, folder, True)
    else:
        key = str(folder)
    folder = Path(folder)
    paths = [folder / f"G{k:03d}Kit.h5" for k in (1, 2, 3)]
    if not all(p.exists() for p in paths):
        scene = tiny_scene(segments=4, steps=40, side=6, writers=["gfile"], iplot=1)
        Run(scene, out_dir=folder).run()
    _CACHE[key] = paths
    return paths


def render_plot(plugin, gfiles, opts, out: str | Path) -> Path:
    """Draw ``plugin`` from ``gfiles`` with PlotOptions ``opts`` into the SVG ``out``."""
    from oval_core.plotting.framework import draw_svg

    out = Path(out)
    out.write_text(draw_svg(plugin, gfiles, opts), encoding="utf-8")
    return out


def layer_counts(root) -> dict[str, int]:
    """Elements drawn in each ``layer-<name>`` group of a parsed SVG (periodic
    images included)."""
    counts: dict[str, int] = {}
    for group in root.iter(f"{SVG}g"):
        name = group.get("id") or ""
        if name.startswith("layer-"):
            counts[name[6:]] = counts.get(name[6:], 0) + len(list(group))
    return counts


def _files(spec: PlotSpec) -> list[Path]:
    gfiles = spec.gfiles if spec.gfiles is not None else tiny_gfiles()
    return list(gfiles)[: int(spec.plugin.n_gfiles)]


def _render(spec: PlotSpec, folder, files=None, **options):
    from oval_core.plotting.framework import build_options

    opts = build_options(**{**spec.options, **options})
    return render_plot(
        spec.plugin,
        _files(spec) if files is None else files,
        opts,
        Path(folder) / f"{spec.plugin.name}.svg",
    )


@check("plot")
def check_draws_well_formed_svg(spec: PlotSpec) -> None:
    """The plot renders from a tiny run's G-files to SVG that parses, has a
    size and view box, and draws elements in the layers it makes — at least
    one per data item for the layers the spec counts."""
    from oval_core.plotting import data as pd

    prop = "well-formed SVG"
    with tempfile.TemporaryDirectory() as folder:
        try:
            path = _render(spec, folder)
        except Exception as exc:  # noqa: BLE001
            raise spec.fail(prop, f"rendering failed: {type(exc).__name__}: {exc}") from exc
        try:
            root = ET.parse(path).getroot()
        except ET.ParseError as exc:
            raise spec.fail(prop, f"the SVG does not parse: {exc}") from exc
        if root.tag != f"{SVG}svg" or not root.get("viewBox") or not root.get("width"):
            raise spec.fail(prop, "the root is not an <svg> with a width and a viewBox")
        counts = layer_counts(root)
        if not counts or not any(counts.values()):
            raise spec.fail(prop, f"draws nothing (layers: {counts or 'none'})")
        states = [pd.load_state(p) for p in _files(spec)]
        for name, items in spec.counts.items():
            want = int(items(states))
            got = counts.get(name, 0)
            if got < want:
                raise spec.fail(prop, f"layer {name!r} draws {got} elements for {want} data items")


@check("plot")
def check_refuses_with_input_error(spec: PlotSpec) -> None:
    """The Table 7 options the plot does not take, a wrong number of G-files
    and the spec's refused combinations each raise InputError."""
    prop = "refused options raise InputError"
    from oval_core.plotting.framework import OPTION_FLAGS

    cases = [
        ({name: OPTION_VALUES[name]}, f"{OPTION_FLAGS[name]} (not applicable)")
        for name in OPTION_FLAGS
        if name not in spec.plugin.options and name in OPTION_VALUES
    ]
    cases += [(dict(options), f"the combination {options}") for options in spec.refused]
    with tempfile.TemporaryDirectory() as folder:
        for options, what in cases:
            try:
                _render(spec, folder, **options)
            except InputError:
                continue
            except Exception as exc:  # noqa: BLE001
                raise spec.fail(prop, f"{what} raised {type(exc).__name__}: {exc}") from exc
            raise spec.fail(prop, f"{what} was drawn, not refused")
        # no G-file at all, and one too many (unless a third is --ielast's)
        many = tiny_gfiles() if spec.gfiles is None else list(spec.gfiles)
        need = int(spec.plugin.n_gfiles)
        wrong = [[]]
        if len(many) > need and "ielast" not in spec.plugin.options:
            wrong.append(many[: need + 1])
        for files in wrong:
            try:
                _render(spec, folder, files=files)
            except InputError:
                continue
            except Exception as exc:  # noqa: BLE001
                raise spec.fail(
                    prop, f"{len(files)} G-files raised {type(exc).__name__}: {exc}"
                ) from exc
            raise spec.fail(prop, f"drawn from {len(files)} G-files (it needs {need})")


def check_plot_plugin(plugin, **spec) -> None:
    """Run every plot check on ``plugin`` (keywords: those of :class:`PlotSpec`).
    Raises AssertionError naming the plugin and each property it lacks."""
    check_plugin(plugin, PlotSpec, spec)
