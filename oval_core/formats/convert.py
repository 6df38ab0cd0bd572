"""``oval convert``: a legacy RunFile + StartFile pair to a TOML scene, and a
TOML scene back to a RunFile (its StartFile stays as it is).

What a RunFile cannot hold goes on the command line of the run: the platen
files of external-particle boundaries (manual §7.4; OVAL asks for them, oval
takes ``--platen FILE``), plugins other than OVAL's own choices (``--with``)
and plugin parameters (``--param``). Converting back prints that command.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

from oval_core.errors import InputError

#: the plugin whose ``files`` are the platen files
PLATENS = "boundary.external_particles"


def _relative(target: Path, folder: Path) -> str:
    try:
        return Path(os.path.relpath(target.resolve(), folder.resolve())).as_posix()
    except ValueError:  # another drive (Windows)
        return str(target.resolve())


def put_platen_files(scene, names, output) -> str | None:
    """``--platen FILE`` of ``oval convert``: the platen files as the scene's
    ``[plugin_params."boundary.external_particles"] files``, relative to the
    TOML scene ``output``'s folder; their count must be the RunFile's
    ``nplatn``. Returns a note for the user when nplatn asks for files and
    none were given (the scene's run will ask for them), else None."""
    nplatn = int(scene.params.nplatn)
    if not names:
        if nplatn:
            return (f"note: nplatn = {nplatn} and no --platen FILE was given: the scene names "
                    "no platen files, so its run asks for them (or give them to oval run "
                    "--platen)")  # fmt: skip
        return None
    if len(names) != nplatn:
        raise InputError(
            f"nplatn = {nplatn} asks for {nplatn} platen file(s), but --platen gives "
            f"{len(names)}", file=scene.runfile or None, field="nplatn",
        )  # fmt: skip
    for name in names:
        if not Path(name).is_file():
            raise InputError("platen file not found", file=str(name), field="--platen")
    folder = Path(output).resolve().parent
    scene.plugin_params.setdefault(PLATENS, {})["files"] = [_relative(Path(n), folder)
                                                             for n in names]  # fmt: skip
    return None


def write_runfile_of(scene_path, output) -> tuple[list[str], str | None]:
    """Write the RunFile ``output`` of the TOML scene ``scene_path``
    (``nplatn`` = the number of its platen files). Returns the ``oval run``
    command that runs it as the scene runs — the StartFile, the ``--platen``
    files, the plugins (``--with``) and their parameters (``--param``) the
    RunFile cannot hold, paths relative to the present folder — and a note
    when the scene leaves out writers a RunFile's run always has (or None)."""
    from oval_core.formats.legacy import DEFAULT_WRITERS, default_plugins
    from oval_core.formats.runfile import write_runfile
    from oval_core.formats.toml_scene import _toml_value, read_scene_toml

    scene = read_scene_toml(scene_path)
    here, folder = Path.cwd(), Path(scene_path).resolve().parent
    params = dataclasses.replace(scene.params)
    options = dict(scene.plugin_params.get(PLATENS, {}))
    files = options.pop("files", None) or []
    if isinstance(files, str):
        files = [files]
    if files:
        params.nplatn = len(files)
    write_runfile(output, params, scene.segments)
    command = ["oval", "run", _relative(Path(output), here), _relative(Path(scene.startfile), here)]
    for name in files:
        command += ["--platen", _relative(folder / name, here)]
    implied = default_plugins(scene.assembly, params.imodel)
    for kind in ("shape", "contact", "boundary", "control", "body"):
        chosen = scene.plugins.get(kind)
        if chosen and chosen != implied.get(kind):
            command += ["--with", f"{kind}.{chosen}"]
    for writer in scene.plugins.get("writers", []):
        if writer not in implied["writers"]:
            command += ["--with", f"writer.{writer}"]
    tables = dict(scene.plugin_params)
    tables.pop(PLATENS, None)
    if options:
        tables[PLATENS] = options
    for plugin, table in tables.items():
        for key, value in table.items():
            command += ["--param", f"{plugin}.{key}={_toml_value(value)}"]
    writers = scene.plugins.get("writers", list(DEFAULT_WRITERS))
    dropped = [w for w in DEFAULT_WRITERS if w not in writers]
    note = None
    if dropped:
        note = (f"note: the scene leaves out the writer(s) {', '.join(dropped)}, which a "
                "RunFile's run always has")  # fmt: skip
    return command, note
