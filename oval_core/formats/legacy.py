"""The legacy front end: OVAL's RunFile (manual §8) and D-file StartFile (§9).

:func:`scene_from_legacy` turns the pair into a :class:`~oval_core.scene.Scene`;
:mod:`.runfile` and :mod:`.dfile` read and write each file on its own.
"""

from __future__ import annotations

from pathlib import Path

from oval_core.errors import InputError
from oval_core.formats.dfile import format_dfile, read_dfile, write_dfile
from oval_core.formats.runfile import GENERAL_LINES, read_runfile, write_runfile
from oval_core.scene import IMODEL_PLUGINS, KSHAPE_PLUGINS, Assembly, Scene

__all__ = [
    "scene_from_legacy",
    "read_runfile",
    "write_runfile",
    "read_dfile",
    "write_dfile",
    "format_dfile",
    "default_plugins",
]

#: What OVAL itself does, when a scene does not say otherwise.
DEFAULT_BOUNDARY = "periodic"
DEFAULT_CONTROL = "servo"
DEFAULT_WRITERS = ("afile", "bfile", "screen")

#: what each istart reads (manual §8.1.7)
ISTART_KINDS = {1: "D", 2: "E", 3: "C"}


def default_plugins(shape, imodel: int) -> dict:
    """The plugins OVAL's own choices imply: the shape the StartFile names
    (``shape``: an :class:`Assembly`, its registered name, or OVAL's kshape
    1–5), the contact model from imodel."""
    file, kshape = None, shape
    if isinstance(shape, Assembly):
        name, file, kshape = shape.shape, shape.source or None, shape.kshape
    elif isinstance(shape, str):
        name = shape
    else:
        name = KSHAPE_PLUGINS.get(shape, "")
    if not name:
        raise InputError(f"kshape {kshape!r} names no shape: expected 1 (circle), 2 (oval), "
                         "3 (ellipse), 4 (sphere), 5 (ovoid), or a file that names its shape "
                         "plugin", file=file, field="kshape")  # fmt: skip
    return {
        "shape": name,
        "contact": IMODEL_PLUGINS[imodel],
        "boundary": DEFAULT_BOUNDARY,
        "control": DEFAULT_CONTROL,
        "writers": list(DEFAULT_WRITERS),
    }


def check_istart(istart: int, file: str, line: int | None) -> None:
    """Raise InputError for an istart that names no StartFile type."""
    if istart not in ISTART_KINDS:
        raise InputError(f"istart must be 1 (D-file), 2 (E-file) or 3 (C-file), got {istart}",
                         file=file, line=line, field="istart")  # fmt: skip


def read_startfile(startfile, istart: int, runfile: str, line: int | None):
    """The assembly (and, for a C-file, the run state) of a StartFile.

    ``istart`` says which kind the file is (1 D, 2 E, 3 C); an HDF5 file
    given with the wrong istart is refused with the istart it needs.
    """
    from oval_core.formats.restart import read_cfile, read_efile

    path = Path(startfile)
    is_hdf5 = path.exists() and path.read_bytes()[:8] == b"\x89HDF\r\n\x1a\n"
    if istart == 1:
        if is_hdf5:
            raise InputError(
                f"{path} is a binary (HDF5) start file; set istart = 2 (E-file) or 3 (C-file)",
                file=runfile, line=line, field="istart",
            )  # fmt: skip
        return read_dfile(path), None
    if not is_hdf5 and path.is_file() and b"\0" in path.read_bytes()[:4096]:
        from oval_core.formats.dfile import BINARY_STARTFILE

        raise InputError(BINARY_STARTFILE.replace("not a text D-file", "not oval's HDF5 "
                         f"{ISTART_KINDS[istart]}-file"), file=str(path))  # fmt: skip
    if not is_hdf5 and path.exists():
        raise InputError(
            f"istart = {istart} reads a binary {ISTART_KINDS[istart]}-file, but {path} is text; "
            "set istart = 1 for a D-file", file=runfile, line=line, field="istart",
        )  # fmt: skip
    if istart == 2:
        return read_efile(path), None
    restart = read_cfile(path)
    return restart["assembly"], restart


def scene_from_legacy(runfile: str | Path, startfile: str | Path) -> Scene:
    """The scene of a RunFile and its D-file StartFile.

    The scene's ``name`` (the core of the output file names) is the
    RunFile's file name. Plugins follow OVAL: the shape the StartFile names
    (its ``kshape``, or oval's ``shape.<name>``),
    the contact model from ``imodel``, periodic boundaries, the servo
    control and the A-, B-file and screen writers.

    Raises
    ------
    InputError
        For any error in either file, or a StartFile of another kind than
        ``istart`` says.
    """
    runfile = Path(runfile)
    params, segments = read_runfile(runfile)
    check_istart(params.istart, str(runfile), GENERAL_LINES["istart"])
    assembly, restart = read_startfile(startfile, params.istart, str(runfile),
                                       GENERAL_LINES["istart"])  # fmt: skip
    return Scene(
        name=runfile.name,
        params=params,
        segments=segments,
        assembly=assembly,
        plugins=default_plugins(assembly, params.imodel),
        runfile=str(runfile),
        startfile=str(startfile),
        restart=restart,
    )
