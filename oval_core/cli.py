"""The ``oval`` command line.

Errors a user can act on (:class:`~oval_core.errors.OvalError`) are printed
on one line to stderr and end the command with their exit code (2 for bad
input and plugin problems, 3 for a run stopped by its guards).
"""

from __future__ import annotations

import sys
from pathlib import Path

import click

from oval_core import __version__
from oval_core.errors import InputError, PluginError, user_errors

#: kinds a --with option replaces (the others add to the scene's list)
SINGLE_KINDS = ("shape", "contact", "boundary", "control", "body")


@click.group()
@click.version_option(__version__, prog_name="oval")
def main() -> None:
    """oval: DEM element tests of dense granular assemblies (OVAL re-created)."""


def load_scene(first: str | None, second: str | None):
    """A scene from a TOML file, or from a RunFile + StartFile pair."""
    from oval_core.formats.legacy import scene_from_legacy
    from oval_core.formats.toml_scene import read_scene_toml

    if first is None:
        first = click.prompt("Name of the RunFile", prompt_suffix=":\n").strip()
    path = Path(first)
    if path.suffix == ".toml":
        if second is not None:
            raise InputError("a TOML scene names its own StartFile; give only the .toml file",
                             file=str(second))  # fmt: skip
        return read_scene_toml(path)
    if second is None:
        second = click.prompt("Name of the StartFile", prompt_suffix=":\n").strip()
    return scene_from_legacy(first, second)


def apply_with(scene, selections) -> None:
    """``--with kind.name``: select a plugin (replacing the scene's choice for
    shape, contact, boundary and control; adding a writer)."""
    for key in selections:
        kind, sep, name = key.partition(".")
        if not sep or not name:
            raise PluginError(f"--with {key}: expected 'kind.name', e.g. --with contact.linear")
        if kind in SINGLE_KINDS:
            scene.plugins[kind] = name
        elif kind == "writer":
            writers = list(scene.plugins.get("writers", []))
            if name not in writers:
                writers.append(name)
            scene.plugins["writers"] = writers
        else:
            raise PluginError(f"--with {key}: a run selects shape, contact, boundary, control "
                              "or writer plugins")  # fmt: skip


def parse_param_value(text: str):
    """A ``--param`` value as TOML reads it (``3e-5``, ``true``, ``"text"``,
    ``[1, 2]``); a bare word that is no TOML value (``fast``) is a string."""
    import re
    import tomllib

    raw = text.strip()
    if "\n" in raw or "\r" in raw or not raw:
        raise ValueError("expected a value after '='")
    try:
        return tomllib.loads(f"value = {raw}")["value"]
    except tomllib.TOMLDecodeError:
        if re.fullmatch(r"[A-Za-z_][A-Za-z0-9_.-]*", raw):
            return raw
        expected = 'expected a TOML value (3e-5, true, "text", [1, 2])'
        raise ValueError(f"{expected}, got {raw!r}") from None


def _selected_plugins(scene) -> set[str]:
    """The ``kind.name`` of every plugin a run of ``scene`` loads: its choices
    with the run's defaults, the boundary its iflexc or nplatn implies, the
    F- and G-file writers its imicro and iplot ask for."""
    from oval_core.registry import find_plugins
    from oval_core.scene import implied_boundary

    plugins = scene.plugins
    chosen = {"shape": plugins.get("shape"), "contact": plugins.get("contact", "linear"),
              "boundary": plugins.get("boundary", "periodic"),
              "control": plugins.get("control", "servo"), "body": plugins.get("body")}  # fmt: skip
    if chosen["boundary"] == "periodic":
        try:
            implied = implied_boundary(scene)
        except InputError:
            implied = "periodic"  # the run itself says what is wrong
        if f"boundary.{implied}" in find_plugins():
            chosen["boundary"] = implied
    writers = list(plugins.get("writers", ["afile", "bfile", "screen"]))
    if any(segment.imicro for segment in scene.segments):
        writers.append("ffiles")
    if any(segment.iplot for segment in scene.segments):
        writers.append("gfile")
    selected = {f"{kind}.{name}" for kind, name in chosen.items() if name}
    return selected | {f"writer.{name}" for name in writers}


def apply_params(scene, settings) -> None:
    """``--param kind.name.key=value``: set a parameter of a plugin the run
    selects, in ``scene.plugin_params`` (as a TOML scene's
    ``[plugin_params."kind.name"]`` does, and over it). The plugin must be
    selected; a name the plugin does not declare (``declared_parameters``),
    or a value outside what it allows, is refused naming the closest
    spelling; a plugin that declares none checks its own parameters."""
    import difflib

    from oval_core.contracts import declared_value_fits
    from oval_core.registry import Registry

    registry = Registry()
    selected = _selected_plugins(scene) if settings else set()
    for text in settings:
        head, equals, raw = text.partition("=")
        kind, _, rest = head.strip().partition(".")
        name, _, key = rest.partition(".")
        if not equals or not kind or not name or not key:
            raise InputError(f"expected KIND.NAME.KEY=VALUE, e.g. "
                             f"contact.linear_viscoelastic.zeta=0.3, got {text!r}",
                             field="--param")  # fmt: skip
        plugin = f"{kind}.{name}"
        where = f"--param {head.strip()}"
        try:
            value = parse_param_value(raw)
        except ValueError as exc:
            raise InputError(str(exc), field=where) from None
        if plugin not in registry.found:
            close = difflib.get_close_matches(plugin, sorted(registry.found), n=1)
            hint = f"; did you mean {close[0]}?" if close else "; 'oval plugins' lists them"
            raise InputError(f"no plugin {plugin} is installed{hint}", field=where)
        if plugin not in selected:
            raise InputError(f"this run does not select {plugin} (it selects "
                             f"{', '.join(sorted(selected))}); add --with {plugin}",
                             field=where)  # fmt: skip
        declared = getattr(registry.load(kind, name), "declared_parameters", None)
        if declared:
            if key not in declared:
                close = difflib.get_close_matches(key, list(declared), n=1)
                hint = f"did you mean {close[0]}? " if close else ""
                raise InputError(f"{plugin} has no parameter {key!r}; {hint}it takes "
                                 f"{', '.join(declared)}", field=where)  # fmt: skip
            if not declared_value_fits(declared[key], value):
                raise InputError(f"expected {declared[key][1]}, got {raw.strip()!r}",
                                 field=where)  # fmt: skip
        scene.plugin_params.setdefault(plugin, {})[key] = value


def apply_platens(scene, names) -> None:
    """``--platen FILE``: the platen files of external-particle boundaries
    (manual §7.4), in the order OVAL would ask for them, as the scene's
    ``[plugin_params."boundary.external_particles"] files`` (over it)."""
    if names:
        table = scene.plugin_params.setdefault("boundary.external_particles", {})
        table["files"] = [str(Path(name).resolve()) for name in names]


@main.command("run")
@click.argument("runfile", required=False)
@click.argument("startfile", required=False)
@click.option("--out", "out_dir", default=".", show_default=True, type=click.Path(file_okay=False),
              help="Folder for the output files.")  # fmt: skip
@click.option("--with", "with_plugins", multiple=True, metavar="KIND.NAME",
              help="Select a plugin (repeatable), e.g. --with contact.linear.")  # fmt: skip
@click.option("--param", "param_values", multiple=True, metavar="KIND.NAME.KEY=VALUE",
              help="Set a parameter of a selected plugin (repeatable; the value as in TOML), "
                   "e.g. --param control.servo.gain=0.5.")  # fmt: skip
@click.option("--overwrite", is_flag=True,
              help="Replace the output of an earlier run of the same name in --out.")  # fmt: skip
@click.option("--resume", "resume", metavar="DIR|CFILE", default=None,
              help="Continue a stopped run from the newest restart file in DIR (its --out), "
                   "at the segment and step it stopped at.")  # fmt: skip
@click.option("--checkpoint-every", "checkpoint", metavar="N|Ns|Nmin|Nh", default=None,
              help="Write the restart file C<name>.checkpoint every N deformation steps, or "
                   "every N seconds/minutes/hours of wall-clock time.")  # fmt: skip
@click.option("--threads", "threads", metavar="N", default=None,
              help="Threads of the kernel (default: $OVAL_THREADS, else every core; one "
                   "below 2000 particles). A given N gives the same bits every run.")  # fmt: skip
@click.option("--platen", "platen_files", multiple=True, metavar="FILE",
              help="A platen file of external-particle boundaries (repeatable: one per "
                   "nplatn file, in order; manual §7.4).")  # fmt: skip
@user_errors
def run_command(runfile, startfile, out_dir, with_plugins, param_values, overwrite, resume,
                checkpoint, threads, platen_files) -> None:  # fmt: skip
    """Run RUNFILE with STARTFILE (OVAL's legacy pair), or a TOML scene.

    With no arguments, asks for the names like OVAL does. With --resume DIR,
    continues the run that stopped there (Ctrl-C, SIGTERM, a kill after a
    checkpoint) on the path it came from.
    """
    from oval_core import actions  # the one implementation: oval.run
    from oval_core.run import parse_threads

    if threads is not None:
        threads = parse_threads(threads, "--threads")
    every = checkpoint_interval(checkpoint)
    if resume is not None:
        if runfile or startfile or with_plugins or param_values or platen_files:
            raise click.UsageError("--resume continues a run as it was: give no RUNFILE, "
                                   "STARTFILE, --with, --param or --platen")  # fmt: skip
        scene, out_dir = resume_scene(resume)
    else:
        scene = load_scene(runfile, startfile)
        apply_with(scene, with_plugins)
        apply_params(scene, param_values)
        apply_platens(scene, platen_files)
        guard_out_dir(scene, Path(out_dir), overwrite)
    summary = actions.run(scene, out=out_dir, checkpoint_every=every, threads=threads).summary
    if summary.get("stopped"):
        sys.exit(143 if str(summary["stopped"]).startswith("terminated") else 130)


def checkpoint_interval(text: str | None) -> int | float | None:
    """``--checkpoint-every``: an int of deformation steps, or a float of
    seconds from ``30s``, ``10min``, ``2h``."""
    import re

    if text is None:
        return None
    match = re.fullmatch(r"\s*([0-9]+(?:\.[0-9]*)?)\s*(s|min|m|h)?\s*", text, re.ASCII)
    if match is None or float(match.group(1)) <= 0:
        raise InputError(f"expected a positive number of steps (500) or a time (90s, 10min, "
                         f"2h), got {text!r}", field="--checkpoint-every")  # fmt: skip
    value, unit = match.groups()
    if unit is None:
        if "." in value:
            raise InputError(f"a number of steps is a whole number, got {text!r}",
                             field="--checkpoint-every")  # fmt: skip
        return int(value)
    return float(value) * {"s": 1.0, "m": 60.0, "min": 60.0, "h": 3600.0}[unit]


def output_paths(scene, out_dir: Path) -> list[Path]:
    """Every file a run of ``scene`` may write into ``out_dir``."""
    name = scene.name
    names = [f"A{name}.txt", f"B{name}", f"C{name}", f"D{name}", f"E{name}", f"{name}.h5",
             f"C{name}.emergency", f"C{name}.checkpoint", f"G{name}"]  # fmt: skip
    names += [f"C{index:03d}-{name}" for index in range(1, len(scene.segments) + 1)]
    return [out_dir / entry for entry in names]


def guard_out_dir(scene, out_dir: Path, overwrite: bool) -> None:
    """Refuse an output folder where the run would destroy what it should not:
    a file it starts from (always), or the output of an earlier run of the same
    name (unless ``overwrite``); and a scene name that is not a plain file name."""
    name = str(scene.name)
    if not name or Path(name).name != name or name in (".", "..") or "\\" in name:
        raise InputError(f"the scene's name {name!r} must be a plain file name (no folders): "
                         "the output files are named after it",
                         file=scene.runfile or None, field="name")  # fmt: skip
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        what = "is a file, not a folder" if out_dir.is_file() else "cannot be made"
        raise InputError(f"{what} ({exc.strerror})", file=str(out_dir), field="--out") from None
    paths = output_paths(scene, out_dir)
    inputs = {Path(p).resolve(): p for p in (scene.runfile, scene.startfile) if p}
    for path in paths:
        if path.resolve() in inputs:
            raise InputError(
                f"the run would overwrite its own input {inputs[path.resolve()]} in --out; "
                "give another --out (or rename the input file)", file=str(path), field="--out",
            )  # fmt: skip
    held = [p.name for p in paths[:2] + paths[5:6] if p.exists()]
    if held and not overwrite:
        raise InputError(
            f"holds the output of an earlier run named {name!r} ({', '.join(held)}); give "
            "another --out, --overwrite to replace it, or --resume to continue it",
            file=str(out_dir), field="--out",
        )  # fmt: skip


def find_restart(where: Path):
    """The restart file ``--resume`` continues: ``where`` itself, or the
    resumable C-file in the folder ``where`` whose state is furthest along."""
    from oval_core.formats.restart import read_cfile

    if where.is_file():
        candidates = [where]
    elif where.is_dir():
        candidates = sorted(set(where.glob("C*.checkpoint")) | set(where.glob("C*.emergency"))
                            | set(where.glob("C[0-9][0-9][0-9]-*")))  # fmt: skip
    else:
        raise InputError("no such folder or restart file", file=str(where), field="--resume")
    found = []
    for path in candidates:
        restart = read_cfile(path)
        if restart["source"].get("name") and restart["scalars"]["resumable"]:
            found.append(restart)
    if not found:
        raise InputError(
            "holds no restart file a run can resume (C<name>.checkpoint, C<name>.emergency "
            "after Ctrl-C or SIGTERM, or C<iii>-<name> of idump); a file kept when the numbers "
            "went bad starts a new run with istart = 3 instead",
            file=str(where), field="--resume",
        )  # fmt: skip
    names = sorted({r["source"]["name"] for r in found})
    if len(names) > 1:
        raise InputError(f"holds restart files of several runs ({', '.join(names)}); give "
                         "the restart file itself to --resume", file=str(where),
                         field="--resume")  # fmt: skip
    return max(found, key=lambda r: (r["scalars"]["step_count"], r["path"].endswith("point")))


def resume_scene(where: str):
    """The scene of a stopped run and its output folder, from ``--resume``."""
    import json

    from oval_core.formats.restart import scene_digest
    from oval_core.formats.runfile import read_runfile
    from oval_core.scene import Scene

    restart = find_restart(Path(where))
    source = restart["source"]
    runfile = source.get("runfile", "")
    if not runfile or not Path(runfile).is_file():
        raise InputError(f"the run's RunFile or scene {runfile or '?'} is gone; resume needs "
                         "the path it came from", file=restart["path"],
                         field="--resume")  # fmt: skip
    if Path(runfile).suffix == ".toml":
        scene = load_scene(runfile, None)
    else:
        params, segments = read_runfile(runfile)
        scene = Scene(name=source["name"], params=params, segments=segments,
                      assembly=restart["assembly"], runfile=runfile,
                      startfile=source.get("startfile", ""))  # fmt: skip
    if scene_digest(scene) != source.get("scene_digest"):
        raise InputError(
            f"{runfile} changed since the restart file was written, so it no longer describes "
            "the path to continue; to follow a new path from this state, start a run with "
            "istart = 3 and this C-file as the StartFile", file=restart["path"], field="--resume",
        )  # fmt: skip
    scene.name = source["name"]
    scene.plugins = json.loads(source["plugins"])
    scene.assembly = restart["assembly"]
    restart["resume"] = True
    scene.restart = restart
    click.echo(
        f"resuming {scene.name} from {restart['path']} (segment "
        f"{restart['scalars']['istep']}, {restart['scalars']['step_count']} steps done)"
    )
    return scene, str(Path(restart["path"]).parent)


@main.command("plugins")
def plugins_command() -> None:
    """List the plugins that can be had (reads metadata only, imports none)."""
    from oval_core.registry import find_plugins

    found = find_plugins()
    rows = [("kind", "name", "origin", "version", "loaded", "source")]
    for key in sorted(found):
        info = found[key]
        module = info.target.rpartition(":")[0]
        loaded = "yes" if module in sys.modules else "no"
        rows.append((info.kind, info.name, info.origin, info.version, loaded, info.source))
    widths = [max(len(str(r[c])) for r in rows) for c in range(len(rows[0]))]
    for row in rows:
        click.echo("  ".join(str(v).ljust(w) for v, w in zip(row, widths, strict=True)).rstrip())
    from oval_core.registry import BROKEN

    for message in BROKEN.values():
        click.echo(f"broken drop-in: {message}", err=True)


@main.command("convert")
@click.argument("runfile")
@click.argument("startfile", required=False)
@click.option("-o", "--output", required=True,
              help="The TOML scene to write (from a TOML scene: the RunFile).")  # fmt: skip
@click.option("--with", "with_plugins", multiple=True, metavar="KIND.NAME",
              help="Select a plugin for the scene (repeatable), as in oval run.")  # fmt: skip
@click.option("--platen", "platen_files", multiple=True, metavar="FILE",
              help="A platen file (repeatable: one per nplatn file, in order; manual §7.4), "
                   "written into the scene relative to it.")  # fmt: skip
@user_errors
def convert_command(runfile, startfile, output, with_plugins, platen_files) -> None:
    """Turn a legacy RunFile + StartFile pair into a TOML scene, or a TOML
    scene (RUNFILE ending .toml, no STARTFILE) into a RunFile.

    The scene's shape is the one the StartFile names: its kshape, or the
    shape.<name> line of a D-file of a plugin's shape. From a TOML scene,
    prints the oval run command that runs the RunFile as the scene runs
    (its StartFile, --platen files, --with plugins and --param values).
    """
    import shlex

    from oval_core.formats.convert import put_platen_files, write_runfile_of

    if not Path(output).resolve().parent.is_dir():
        raise InputError("its folder does not exist", file=str(output), field="--output")
    if Path(runfile).suffix == ".toml":
        if startfile or with_plugins or platen_files:
            raise click.UsageError("a TOML scene names its StartFile and plugins: give only "
                                   "the .toml file and -o RUNFILE")  # fmt: skip
        command, note = write_runfile_of(runfile, output)
        click.echo(f"wrote {output}; run it with:\n  {shlex.join(command)}")
        if note:
            click.echo(note, err=True)
        return
    from oval_core.formats.legacy import scene_from_legacy
    from oval_core.formats.toml_scene import write_scene_toml

    if startfile is None:
        raise click.UsageError("give the RunFile's STARTFILE (or a .toml scene to write a RunFile)")
    scene = scene_from_legacy(runfile, startfile)
    apply_with(scene, with_plugins)
    note = put_platen_files(scene, platen_files, output)
    write_scene_toml(scene, output)
    click.echo(f"wrote {output}")
    if note:
        click.echo(note, err=True)


@main.command("bench")
@click.argument("what", type=click.Choice(["throughput", "accuracy", "stability"]))
@click.argument("args", nargs=-1)
@click.option("--steps", default=2000, show_default=True, help="throughput: time steps per run.")
@click.option("--repeat", default=3, show_default=True,
              help="throughput: runs per file (median reported).")  # fmt: skip
@click.option("--dt-fractions", default="0.2,0.4,0.8", show_default=True,
              help="accuracy: time steps, as fractions of the advised maximum.")  # fmt: skip
@click.option("--rates", default="1,3,10", show_default=True,
              help="accuracy: loading rates, as multiples of the scene's.")  # fmt: skip
@click.option("--algori", "algoris", default="1,2", show_default=True,
              help="accuracy: the algorithms to compare.")  # fmt: skip
@click.option("--duration", default=1.0, show_default=True,
              help="accuracy: scale of the loading segments' durations.")  # fmt: skip
@click.option("--out", "out_dir", default=".", show_default=True,
              type=click.Path(file_okay=False),
              help="accuracy: folder for accuracy.csv and work_precision.svg.")  # fmt: skip
@click.option("--slow", is_flag=True, help="stability: include the slow cases.")
@click.option("--peer", type=click.Choice(["lammps"]), default=None,
              help="throughput: also run the peer code on the same work and print the ratio.")
@click.option("--peer-ranks", type=int, default=None,
              help="throughput: MPI ranks for the peer (mpirun -np); default: as many as "
                   "oval's row has threads.")  # fmt: skip
@click.option("--threads", "threads", metavar="N[,N...]", default=None,
              help="throughput: oval's kernel threads, one row per count (e.g. 1,2); "
                   "default as oval run's.")  # fmt: skip
@user_errors
def bench_command(what, args, steps, repeat, dt_fractions, rates, algoris, duration, out_dir,
                  slow, peer, peer_ranks, threads) -> None:  # fmt: skip
    """Measurements and studies.

    \b
    oval bench throughput STARTFILE...   particle-steps per second on D-files
                                         (--peer lammps: LAMMPS beside it, and the ratio)
    oval bench accuracy SCENE            work-precision study: CSV + SVG in --out
    oval bench stability [CASE...]       the stability matrix, as a table

    A SCENE is a TOML scene, a RunFile and its StartFile (two arguments, or
    one quoted "RUNFILE STARTFILE"), or a built-in two-particle impact with
    an analytic solution: impact-linear, impact-hertz.
    """

    def numbers(text: str, kind=float) -> tuple:
        try:
            return tuple(kind(v) for v in text.replace(",", " ").split())
        except ValueError as exc:
            raise click.BadParameter(f"expected comma-separated numbers, got {text!r}") from exc

    if what == "throughput":
        from oval_core.apps.bench import side_by_side, throughput

        if not args:
            raise click.UsageError("bench throughput needs one or more STARTFILEs")
        from oval_core.apps.peer_lammps import resolve_dfile
        from oval_core.run import parse_threads

        counts = [None]
        if threads is not None:
            counts = [parse_threads(t, "--threads") for t in threads.replace(",", " ").split()]
            if not counts:
                parse_threads(threads, "--threads")  # an empty list: the one-line error
        for name in args:
            # a bare name is also looked up among OVAL's samples (../shared)
            path = str(resolve_dfile(name))
            for count in counts:
                if peer:
                    result = side_by_side(path, peer, steps=steps, repeat=repeat,
                                          ranks=peer_ranks, threads=count)  # fmt: skip
                else:
                    result = throughput(path, steps=steps, repeat=repeat, threads=count)
                click.echo(
                    f"{Path(path).name}: n={result['n']} steps={result['steps']} "
                    f"threads={result['threads']} "
                    f"particle-steps/s={result['particle_steps_per_s']:.3e} "
                    f"(median of {repeat}; contacts {result['contacts']})"
                )
                if "ratio" in result:
                    ranks = result["peer_ranks"]
                    click.echo(
                        f"  {peer} ({ranks} rank{'s' if ranks > 1 else ''}): "
                        f"particle-steps/s={result['peer_particle_steps_per_s']:.3e}  "
                        f"oval/{peer} = {result['ratio']:.2f}"
                    )
                elif peer:
                    why = result.get("peer_skipped") or result.get("peer_error")
                    click.echo(f"  {peer}: no figure ({why})")
        return
    import tempfile

    from oval_core.apps import studies

    if what == "accuracy":
        if not 1 <= len(args) <= 2:
            raise click.UsageError("bench accuracy needs a SCENE (or a RUNFILE and a STARTFILE)")
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)

        def show(point):
            error = f"{point.error:.3e}" if point.status == "ok" else point.status
            click.echo(f"  {point.kind:<15} algori={point.algori} dt={point.dt_fraction:<5g} "
                       f"rate={point.rate:<5g} wall={point.wall_s:8.3f}s error={error} "
                       f"residual={point.energy_residual:.1e} chi1={point.chi1:.3g}"
                       + (f"  {point.message}" if point.message else ""))  # fmt: skip

        with tempfile.TemporaryDirectory() as scratch:
            points = studies.accuracy_study(
                args[0], args[1] if len(args) > 1 else None, fractions=numbers(dt_fractions),
                rates=numbers(rates), algoris=numbers(algoris, int), duration=duration,
                out_dir=scratch, progress=show,
            )  # fmt: skip
        label = points[0].scene if points else ""
        csv_path = studies.write_csv(points, out / "accuracy.csv")
        svg_path = studies.write_svg(points, out / "work_precision.svg",
                                     f"work-precision: {label}")  # fmt: skip
        click.echo(f"wrote {csv_path} and {svg_path}")
        return
    known = {case.name for case in studies.STABILITY_CASES}
    unknown = [name for name in args if name not in known]
    if unknown:
        raise click.UsageError(f"unknown stability case(s): {', '.join(unknown)}; known: "
                               + "; ".join(sorted(known)))  # fmt: skip
    with tempfile.TemporaryDirectory() as scratch:
        results = studies.run_stability(names=list(args) or None, include_slow=slow,
                                        out_dir=scratch)  # fmt: skip
    click.echo(studies.stability_table(results))
    if any(not r.agrees and r.outcome != "skipped" for r in results):
        sys.exit(1)


def _register_optional_commands() -> None:
    """Commands that live beside the modules they drive (light to import)."""
    import importlib

    for module, name in (
        ("oval_core.apps.pack", "pack"),
        ("oval_core.plotting.framework", "plot"),
        ("oval_core.apps.sweep", "sweep"),
        ("oval_core.apps.plugin_new", "plugin"),
        ("oval_core.apps.tile", "tile"),
    ):
        try:
            command = getattr(importlib.import_module(module), f"{name}_command")
        except ModuleNotFoundError as exc:
            if exc.name != module:
                raise
            continue
        main.add_command(command, name)


_register_optional_commands()

if __name__ == "__main__":  # pragma: no cover
    main()
