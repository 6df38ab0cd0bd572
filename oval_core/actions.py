"""The things a user does — run, pack, plot — as functions, one implementation for
the command line and for Python.

``oval run`` calls ``run``; ``oval pack`` and ``oval plot`` call the
same functions of ``oval_core.apps.pack`` and
``oval_core.plotting.framework`` that ``pack`` and ``plot`` call,
with the same options and defaults.
"""

from __future__ import annotations

import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from oval_core.errors import InputError, PluginError, SimulationError
from oval_core.hookspecs import hookimpl
from oval_core.result import Result, Snapshot, stack_records

__all__ = ["Packed", "pack", "plot", "run"]


class _Collector:
    """Keeps a copy of every output record of a run (a writer in all but name)."""

    def __init__(self) -> None:
        self.records: list[dict] = []

    @hookimpl
    def oval_output(self, run, record: dict) -> None:
        copied = {k: (v.copy() if hasattr(v, "copy") else v) for k, v in record.items()}
        copied["extra"] = dict(record.get("extra") or {})
        self.records.append(copied)


def run(
    scene,
    out: str | Path | None = None,
    progress: bool = True,
    extra_plugins: Sequence[str] = (),
    checkpoint_every: int | float | None = None,
    threads: int | None = None,
) -> Result:
    """Run ``scene`` and return its ``Result``.

    Parameters
    ----------
    scene : Scene
        From ``Scene.from_legacy``, ``Scene.from_toml`` or built in
        code. It is not changed.
    out : folder or None
        Where the scene's writers put their files (A-, B-file …); None: a
        new temporary folder (``result.out`` says which).
    progress : bool
        Show OVAL's screen table while the run goes (``writer.screen``);
        False runs without it. The files written are the same either way.
    extra_plugins : sequence of "kind.name"
        Plugins loaded besides the scene's own (hooks only).
    checkpoint_every : int, float or None
        Write the restart file ``C<name>.checkpoint`` every so many
        deformation steps (int) or seconds of wall-clock time (float), as
        ``oval run --checkpoint-every`` does; None: never.
    threads : int or None
        Threads of the kernel (``oval run --threads``); None: ``$OVAL_THREADS``,
        else every core (one for fewer than 2000 particles). Results with a
        given count are the same bits run after run; counts differ by round-off.

    Returns
    -------
    Result
        The records of every output, the summary, the final state.

    Raises
    ------
    InputError, PluginError
        For a scene that cannot run (a plugin error names the scene file).
    SimulationError
        When a guard stops the run, or a file cannot be written (the files
        written so far stay).
    """
    from dataclasses import replace

    from oval_core.analysis import snapshot
    from oval_core.run import Run

    plugins = dict(scene.plugins)
    if not progress:
        from oval_core.formats.legacy import DEFAULT_WRITERS

        writers = plugins.get("writers", list(DEFAULT_WRITERS))
        plugins["writers"] = [w for w in writers if w != "screen"]
    scene_run = replace(scene, plugins=plugins) if plugins != scene.plugins else scene
    folder = Path(out) if out is not None else Path(tempfile.mkdtemp(prefix=f"oval-{scene.name}-"))
    try:
        simulation = Run(scene_run, out_dir=folder, extra_plugins=extra_plugins,
                         threads=threads)  # fmt: skip
    except PluginError as exc:  # name the scene file that chose the plugin
        if scene.runfile and str(scene.runfile) not in str(exc):
            raise PluginError(f"{scene.runfile}: {exc}") from None
        raise
    if checkpoint_every is not None:
        simulation.checkpoint_every = checkpoint_every
    collector = _Collector()
    simulation.registry.manager.register(collector, name="api.records")
    try:
        summary = simulation.run()
    except OSError as exc:  # the folder or the disk, not the scene: one line, exit 3
        raise SimulationError(f"could not write {exc.filename or folder}: "
                              f"{exc.strerror or exc}") from None  # fmt: skip
    archive = folder / f"{scene.name}.h5"  # writer.hdf5's: its snapshots before the G-files'
    return Result(
        name=scene.name,
        out=folder,
        records=stack_records(collector.records),
        summary=dict(summary),
        final_assembly=simulation.current_assembly(),
        dim=simulation.dim,
        archive=archive if "hdf5" in plugins.get("writers", ()) and archive.is_file() else None,
        _final_from=lambda: Snapshot(snapshot(simulation), "end of run"),
    )


# ------------------------------------------------------------------ pack


@dataclass
class Packed:
    """One assembly made by ``pack``: the assembly, the report of Table 5's
    attributes (void ratio, coordination, mean overlap … see docs/pack.md)
    and the D-file written (None when no ``output`` was given)."""

    assembly: object
    report: dict
    path: Path | None = None


def pack(
    shape: str,
    n: int,
    *,
    output: str | Path | None = None,
    series: int | None = None,
    size_dist=None,
    d50: float = 1.0,
    aspect=None,
    beta: float | None = None,
    dim_ratio=None,
    target_void_ratio: float | None = None,
    target_pressure: float | None = None,
    target_overlap: float | None = None,
    friction: float | None = None,
    rmsvel: float = 0.0,
    chi1_tol: float | None = None,
    seed: int = 0,
    fix_rotation: bool = False,
    progress=False,
) -> Packed | list[Packed]:
    """A dense periodic assembly, as ``oval pack`` makes it (docs/pack.md).

    The options are the command's (``--size-dist`` is ``size_dist``, ``-o``
    is ``output``, ``--series K`` is ``series=K``, ``--quiet`` is
    ``progress=False``; ``progress=True`` prints the compaction's stages,
    a callable receives each line); ``d50=0`` keeps the sizes as given. With
    ``output`` the D-file is written (``OUTPUT_001`` … for a series).

    Returns
    -------
    Packed, or a list of ``series`` Packed
    """
    from oval_core.apps import pack as packing

    if series is not None and series < 1:
        raise InputError(f"series must be >= 1, got {series}", field="series")
    options = dict(
        sizes=size_dist,
        aspect=aspect,
        beta=beta,
        dim_ratio=dim_ratio,
        target_void_ratio=target_void_ratio,
        target_pressure=target_pressure,
        target_overlap=target_overlap,
        friction=friction,
        rmsvel=rmsvel,
        chi1_tol=packing.DEFAULT_CHI1_TOL if chi1_tol is None else chi1_tol,
        fix_rotation=fix_rotation,
        d50=d50 if d50 and d50 > 0 else None,
        progress=progress if callable(progress) else (print if progress else None),
    )
    if series is None:
        assembly, report = packing.pack(shape, n, seed=seed, **options)
        path = packing.write_pack(output, assembly) if output is not None else None
        return Packed(assembly, report, Path(path) if path else None)
    made = packing.series(shape, n, series, seed=seed, **options)
    paths = packing.series_paths(output, series) if output is not None else [None] * series
    return [
        Packed(a, r, Path(packing.write_pack(p, a)) if p is not None else None)
        for p, (a, r) in zip(paths, made, strict=True)
    ]


# ------------------------------------------------------------------ plot

#: the options of ``oval plot`` by their parameter names (Table 7 and the layout)
PLOT_OPTIONS = ("idef", "inorm", "ifiltr", "beta", "phi", "ialin", "ielast", "sign", "motion",
                "threshold", "ilabel", "paper", "mwidth", "mheight", "iheadr", "iscal1",
                "iscal2", "sclwid", "icircl", "iarrow", "ifont", "jfont", "istran", "ncopy",
                "subset", "vivid")  # fmt: skip


def plot(
    gfiles,
    type: str,  # noqa: A002  (the command's --type)
    *,
    out: str | Path | None = None,
    format: str = "svg",  # noqa: A002  (the command's --format)
    config: str | Path | None = None,
    **options,
) -> Path:
    """Draw an OVALPLOT plot of one to three G-files, as ``oval plot`` does (docs/plots.md).

    ``gfiles``: a path or a list of paths (``result.gfiles[:2]``). ``type``:
    the Table 7 stem (``contact_forc``) or its ktype. ``out``: the output
    prefix (``-o``); ``format``: svg, png or pdf; ``config``: a legacy
    ConfigFile. ``options``: the command's Table 7 and layout options by
    their parameter names — ``idef``, ``inorm``, ``ifiltr``, ``beta``,
    ``phi``, ``ialin``, ``ielast``, ``sign``, ``motion``, ``threshold``,
    ``ilabel``, ``paper``, ``mwidth``, ``mheight``, ``iheadr``, ``iscal1``,
    ``iscal2``, ``sclwid``, ``icircl``, ``iarrow``, ``ifont``, ``jfont``,
    ``istran``, ``ncopy``, ``subset``, ``vivid``.

    Returns the path of the file written.
    """
    from oval_core.plotting.framework import build_options, make_plot

    if format not in ("svg", "png", "pdf"):
        raise InputError(f"format {format!r}: expected svg, png or pdf", field="format")
    unknown = sorted(set(options) - set(PLOT_OPTIONS))
    if unknown:
        raise InputError(f"unknown plot option(s) {', '.join(unknown)}; expected "
                         + ", ".join(PLOT_OPTIONS), field=unknown[0])  # fmt: skip
    if isinstance(gfiles, str | Path):
        gfiles = [gfiles]
    given = {k: (tuple(v) if isinstance(v, list) else v) for k, v in options.items()}
    opts = build_options(config_path=config, **given)
    return make_plot(str(type), [str(g) for g in gfiles], opts,
                     None if out is None else str(out), format)  # fmt: skip
