"""Drop-in plugins: the shipped plugins.d/writer_energy.py, a drop-in found
through $OVAL_PLUGINS_PATH by a .toml manifest, and broken drop-ins."""

from __future__ import annotations

import csv
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from oval_core.errors import PluginError
from oval_core.registry import Registry, find_plugins
from oval_core.run import Run
from oval_core.scene import Assembly, RunParameters, Scene, Segment
from oval_plugins.writer_bfile import read_bfile

REPO = Path(__file__).resolve().parents[1]
ENERGY = REPO / "plugins.d" / "writer_energy.py"
COLUMNS = ["timer", "work1t", "pnrgy", "knrgy", "slidet", "viscbt", "viscct",
           "energy_residual"]  # fmt: skip

COUNTER = '''\
"""A writer that counts the hook calls of each run and writes the counts."""

from pathlib import Path

from oval_core.hookspecs import hookimpl


class Counter:
    kind = "writer"
    name = "{name}"

    def __init__(self):
        self.calls = {{"oval_run_start": 0, "oval_output": 0, "oval_segment_start": 0,
                       "oval_run_end": 0}}

    @hookimpl
    def oval_run_start(self, run):
        self.calls["oval_run_start"] += 1

    @hookimpl
    def oval_segment_start(self, run, segment, index):
        self.calls["oval_segment_start"] += 1

    @hookimpl
    def oval_output(self, run, record):
        self.calls["oval_output"] += 1

    @hookimpl
    def oval_run_end(self, run, summary):
        self.calls["oval_run_end"] += 1
        Path(run.out_dir, "counts.txt").write_text(str(self.calls["oval_output"]))


counter = Counter()
'''


def lattice(per_side: int = 4, radius: float = 0.5, spacing: float = 0.98) -> Assembly:
    """A periodic square lattice of equal, just-overlapping circles, each moved
    a little off its site (so the forces are out of balance and the particles move)."""
    n = per_side * per_side
    grid = (np.arange(per_side) + 0.5) * spacing
    x, y = np.meshgrid(grid, grid)
    positions = np.zeros((n, 3))
    positions[:, 0] = x.ravel()
    positions[:, 1] = y.ravel()
    positions[:, :2] += np.random.default_rng(7).uniform(-0.005, 0.005, (n, 2))
    width = per_side * spacing
    return Assembly(kshape=1, dim=2, xcell=np.diag([width, width, 1.0]),
                    shape_params=np.full((n, 1), radius), positions=positions,
                    orientations=np.zeros((n, 0)), source="<square lattice>")  # fmt: skip


def lattice_scene(writers, name="energy_test") -> Scene:
    """Rest, then compression under deformation control: work, stored and
    damped energy all change."""
    params = RunParameters(algori=1, kn=1.0, kratio=1.0, frict=0.5, rho=0.0, dt=0.0,
                           pcrit=(0.05, 0.05, 0.0), sep=0.4)  # fmt: skip
    segments = [
        Segment(icontr="000000", igoal=70, finalv=6.0, ipts=2),
        Segment(
            icontr="000000",
            defrat=(-2e-4, -1e-4, 0.0, 0.0, 0.0, 0.0),
            igoal=70,
            finalv=20.0,
            ipts=5,
        ),  # fmt: skip
    ]
    return Scene(name=name, params=params, segments=segments, assembly=lattice(),
                 plugins={"shape": "circle", "contact": "linear", "boundary": "periodic",
                          "control": "servo", "writers": list(writers)})  # fmt: skip


def python(code: str, cwd: Path, env_path: str | None = None) -> str:
    env = None if env_path is None else dict(os.environ, OVAL_PLUGINS_PATH=env_path)
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            cwd=cwd, env=env, timeout=120)  # fmt: skip
    assert result.returncode == 0, result.stderr
    return result.stdout.strip().splitlines()[-1]


# ------------------------------------------------------- plugins.d/writer_energy.py


def test_energy_writer_is_listed_as_drop_in_without_import(tmp_path):
    out = python(
        "import sys\n"
        "from oval_core.registry import find_plugins\n"
        "info = find_plugins()['writer.energy']\n"
        "loaded = [m for m in sys.modules if 'writer_energy' in m]\n"
        "print(info.origin, info.source, info.target, info.version, loaded, sep='|')\n",
        cwd=tmp_path,
    )
    origin, source, target, version, loaded = out.split("|")
    assert origin == "drop-in"
    assert Path(source) == ENERGY
    assert target == f"{ENERGY}:plugin"
    assert version == "0.1.0"
    assert loaded == "[]", "listing must not import the drop-in"


def test_energy_csv_matches_the_bfile(tmp_path):
    run = Run(lattice_scene(["bfile", "energy"]), out_dir=tmp_path)
    summary = run.run()
    assert summary["stopped"] is None
    assert run.registry.found["writer.energy"].origin == "drop-in"

    with open(tmp_path / "energy_test.energy.csv", newline="", encoding="utf-8") as handle:
        rows = list(csv.reader(handle))
    assert rows[0] == COLUMNS
    table = np.array(rows[1:], dtype=float)
    bfile = read_bfile(tmp_path / "Benergy_test")
    # one row per output record: the start, 6/2 in segment 1, 20/5 in segment 2
    assert run.dt == 1.0
    assert len(table) == len(bfile["timer"]) == 1 + 3 + 4
    csv_columns = dict(zip(COLUMNS, table.T, strict=True))
    # the B-file holds 7 significant digits (1pe14.6; timer 1pe14.7)
    for name in ("timer", "work1t", "pnrgy", "knrgy", "slidet", "viscbt"):
        scale = max(np.abs(bfile[name]).max(), 1e-300)
        np.testing.assert_allclose(csv_columns[name], bfile[name], rtol=1e-6,
                                   atol=1e-6 * scale, err_msg=name)  # fmt: skip
    # the path did work and the energies moved, so the comparison means something
    assert csv_columns["work1t"][-1] > 0.0
    assert csv_columns["pnrgy"][-1] > csv_columns["pnrgy"][0]
    assert csv_columns["viscbt"][-1] > 0.0
    # the last row is the run's final state; its residual is the summary's
    assert csv_columns["energy_residual"][-1] == pytest.approx(summary["energy_residual"])
    # the columns obey the balance they report (pnrgy relative to the first row)
    c = csv_columns
    potential = c["pnrgy"] - c["pnrgy"][0]
    kinetic = c["knrgy"]  # the run starts at rest
    lost = c["slidet"] + c["viscbt"] + c["viscct"]
    flows = np.abs(potential) + np.abs(kinetic) + lost
    start = c["pnrgy"][0]  # the energy the run started with (at rest)
    scale = np.maximum(np.maximum(np.abs(c["work1t"]), flows), max(start, 1e-300))
    np.testing.assert_allclose(np.abs(c["work1t"] - potential - kinetic - lost) / scale,
                               c["energy_residual"], rtol=1e-9, atol=1e-15)  # fmt: skip


def test_energy_writer_through_the_cli(tmp_path):
    from oval_core.formats.dfile import write_dfile
    from oval_core.formats.runfile import read_runfile, write_runfile

    params, segments = read_runfile(REPO / "samples" / "runfiles" / "LoadComp")
    segments[0].finalv, segments[0].ipts = 4.0, 2
    segments[1].finalv, segments[1].ipts = 10.0, 5
    write_runfile(tmp_path / "Small", params, segments)
    write_dfile(tmp_path / "Dlattice", lattice())
    result = subprocess.run(
        [sys.executable, "-m", "oval_core.cli", "run", "Small", "Dlattice",
         "--with", "writer.energy", "--out", "out"],
        capture_output=True, text=True, cwd=tmp_path, timeout=300,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr[-2000:]
    rows = (tmp_path / "out" / "Small.energy.csv").read_text().splitlines()
    assert rows[0].split(",") == COLUMNS
    assert len(rows) - 1 == len(read_bfile(tmp_path / "out" / "BSmall")["timer"])


# ---------------------------------------------------------- $OVAL_PLUGINS_PATH


def test_manifest_on_plugins_path_is_found_loaded_and_called(tmp_path, monkeypatch):
    folder = tmp_path / "my_plugins"
    folder.mkdir()
    # a stem no other test uses: drop-in modules are cached by file stem
    code = folder / "hook_counter_impl.py"
    code.write_text(COUNTER.format(name="hook_counter"), encoding="utf-8")
    manifest = folder / "hook_counter.toml"
    manifest.write_text(
        '[plugin]\nname = "writer.hook_counter"\ntarget = "hook_counter_impl.py:counter"\n'
        'version = "0.3"\n',
        encoding="utf-8",
    )
    monkeypatch.setenv("OVAL_PLUGINS_PATH", str(folder))

    # listed from the manifest, in a fresh process, without running its code
    out = python(
        "import sys\n"
        "from oval_core.registry import find_plugins\n"
        "info = find_plugins()['writer.hook_counter']\n"
        "print(info.origin, info.source, info.target, info.version,\n"
        "      any('hook_counter' in m for m in sys.modules), sep='|')\n",
        cwd=tmp_path,
        env_path=str(folder),
    )
    assert out.split("|") == ["drop-in", str(manifest), f"{code.resolve()}:counter", "0.3",
                              "False"]  # fmt: skip

    run = Run(lattice_scene(["hook_counter"]), out_dir=tmp_path / "out")
    run.run()
    counter = run.registry.loaded["writer.hook_counter"]
    assert type(counter).__name__ == "Counter"
    outputs = 1 + 3 + 4  # the start, 6/2 in segment 1, 20/5 in segment 2
    assert counter.calls == {"oval_run_start": 1, "oval_output": outputs,
                             "oval_segment_start": 2, "oval_run_end": 1}  # fmt: skip
    assert (tmp_path / "out" / "counts.txt").read_text() == str(outputs)


# ------------------------------------------------------------------ broken ones


def test_manifest_target_with_syntax_error_names_the_files(tmp_path, monkeypatch):
    folder = tmp_path / "broken"
    folder.mkdir()
    (folder / "broken_syntax_impl.py").write_text(
        "from oval_core.hookspecs import hookimpl\n\ndef oops(:\n    pass\n", encoding="utf-8"
    )
    manifest = folder / "broken_syntax.toml"
    manifest.write_text(
        '[plugin]\nname = "writer.broken_syntax"\ntarget = "broken_syntax_impl.py:plugin"\n',
        encoding="utf-8",
    )
    monkeypatch.setenv("OVAL_PLUGINS_PATH", str(folder))

    found = find_plugins()  # listing does not run the broken code
    assert found["writer.broken_syntax"].origin == "drop-in"
    assert found["contact.linear"].origin == "built-in"  # the others are still there
    assert found["writer.energy"].origin == "drop-in"

    with pytest.raises(PluginError) as excinfo:
        Registry().load("writer", "broken_syntax")
    message = str(excinfo.value)
    assert "writer.broken_syntax" in message
    assert str(manifest) in message
    assert "SyntaxError" in message and "broken_syntax_impl.py" in message

    # a run that selects it stops with the same error, before any output
    with pytest.raises(PluginError, match="broken_syntax"):
        Run(lattice_scene(["broken_syntax"]), out_dir=tmp_path / "out")
    assert not (tmp_path / "out").exists()

    # and the CLI reports it on one line with exit code 2
    from oval_core.formats.dfile import write_dfile
    from oval_core.formats.runfile import read_runfile, write_runfile

    params, segments = read_runfile(REPO / "samples" / "runfiles" / "LoadComp")
    write_runfile(tmp_path / "Small", params, segments[:1])
    write_dfile(tmp_path / "Dlattice", lattice())
    result = subprocess.run(
        [sys.executable, "-m", "oval_core.cli", "run", "Small", "Dlattice",
         "--with", "writer.broken_syntax", "--out", "out"],
        capture_output=True, text=True, cwd=tmp_path, timeout=120,
    )  # fmt: skip
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("oval: error: ")
    assert str(manifest) in lines[0]


def test_py_dropin_raising_on_import_names_the_file(tmp_path, monkeypatch):
    folder = tmp_path / "raising"
    folder.mkdir()
    path = folder / "raising_writer_impl.py"
    path.write_text(
        'OVAL_PLUGIN = "writer.raising"\n\nimport no_such_module_for_oval_tests  # noqa\n',
        encoding="utf-8",
    )
    monkeypatch.setenv("OVAL_PLUGINS_PATH", str(folder))
    info = find_plugins()["writer.raising"]
    assert (info.origin, info.source) == ("drop-in", str(path))
    with pytest.raises(PluginError) as excinfo:
        Registry().load("writer", "raising")
    assert str(path) in str(excinfo.value)
    assert "no_such_module_for_oval_tests" in str(excinfo.value)


def test_py_dropin_with_syntax_error_is_not_listed(tmp_path, monkeypatch):
    """Today a .py drop-in whose source does not parse is skipped while listing
    (its OVAL_PLUGIN cannot be read): the others stay listed, and selecting it
    is a PluginError, but one that says 'unknown plugin' (see the next test)."""
    folder = tmp_path / "unparsable"
    folder.mkdir()
    (folder / "unparsable_impl.py").write_text(
        'OVAL_PLUGIN = "writer.unparsable"\n\ndef oops(:\n', encoding="utf-8"
    )
    monkeypatch.setenv("OVAL_PLUGINS_PATH", str(folder))
    found = find_plugins()
    assert "writer.unparsable" not in found
    assert "contact.linear" in found and "writer.energy" in found
    with pytest.raises(PluginError, match="writer.unparsable"):
        Registry().load("writer", "unparsable")


def test_py_dropin_with_syntax_error_is_named_when_selected(tmp_path, monkeypatch):
    folder = tmp_path / "unparsable"
    folder.mkdir()
    path = folder / "unparsable_named_impl.py"
    path.write_text('OVAL_PLUGIN = "writer.unparsable_named"\n\ndef oops(:\n', encoding="utf-8")
    monkeypatch.setenv("OVAL_PLUGINS_PATH", str(folder))
    with pytest.raises(PluginError) as excinfo:
        Registry().load("writer", "unparsable_named")
    assert str(path) in str(excinfo.value)


def test_manifest_without_target_names_the_file(tmp_path, monkeypatch):
    """A manifest without 'target' does not break the listing of the others;
    selecting it gives a PluginError naming the manifest."""
    folder = tmp_path / "no_target"
    folder.mkdir()
    manifest = folder / "no_target.toml"
    manifest.write_text('[plugin]\nname = "writer.no_target"\n', encoding="utf-8")
    monkeypatch.setenv("OVAL_PLUGINS_PATH", str(folder))
    found = find_plugins()
    assert "writer.energy" in found and "writer.no_target" not in found
    with pytest.raises(PluginError, match="no_target.toml.*target"):
        Registry().load("writer", "no_target")
    # with the manifest gone, everything is listed again
    manifest.unlink()
    assert "writer.energy" in find_plugins()
