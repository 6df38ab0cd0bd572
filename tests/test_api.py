"""The Python API a notebook uses: Scene, Segment, oval.run → Result, oval.read,
oval.pack, oval.plot — the same numbers as the command line, bit for bit."""

from __future__ import annotations

import subprocess
import sys

import h5py
import numpy as np
import pytest
from click.testing import CliRunner
from conftest import REPO

import oval
from oval_core import scene as core_scene
from oval_core.cli import main
from oval_core.errors import InputError, OvalError, PluginError
from oval_core.formats.runfile import read_runfile, write_runfile
from oval_core.result import Result

SAMPLES = REPO / "samples"
DISKS = SAMPLES / "startfiles" / "Dcircles_1000"


@pytest.fixture(scope="module")
def short_biaxial(tmp_path_factory):
    """The shipped Biaxial RunFile cut short (a few hundred steps on 1000 disks),
    with a G-file at the start of each segment."""
    folder = tmp_path_factory.mktemp("biaxial")
    params, segments = read_runfile(SAMPLES / "runfiles" / "Biaxial")
    segments[0].finalv, segments[0].ipts = 4.0, 1
    segments[1].finalv, segments[1].ipts = 120.0, 10
    for segment in segments:
        segment.iplot = 1
    write_runfile(folder / "Biax", params, segments)
    return folder / "Biax"


@pytest.fixture(scope="module")
def api_run(short_biaxial, tmp_path_factory):
    out = tmp_path_factory.mktemp("api")
    scene = oval.Scene.from_legacy(short_biaxial, DISKS)
    return oval.run(scene, out=out, progress=False)


# ------------------------------------------------------------------ one implementation


def test_oval_run_writes_the_same_b_file_as_the_command_bit_for_bit(api_run, short_biaxial,
                                                                    tmp_path):  # fmt: skip
    cli_out = tmp_path / "cli"
    result = CliRunner().invoke(main, ["run", str(short_biaxial), str(DISKS), "--out",
                                       str(cli_out)])  # fmt: skip
    assert result.exit_code == 0, result.output
    api_bytes = (api_run.out / "BBiax").read_bytes()
    assert api_bytes == (cli_out / "BBiax").read_bytes()
    assert len(api_bytes.splitlines()) == 1 + 3 * len(api_run.records["timer"])
    # the A-file and the G-files hold the same numbers too
    assert (api_run.out / "ABiax.txt").read_bytes() == (cli_out / "ABiax.txt").read_bytes()
    assert [p.name for p in api_run.gfiles] == ["G001Biax.h5", "G002Biax.h5"]


def test_the_run_command_is_a_thin_layer_over_oval_run(short_biaxial, tmp_path, monkeypatch):
    """``oval run`` hands its scene, folder, checkpoint setting and thread count to
    ``oval.run``."""
    import oval_core.actions

    calls = []

    def spy(scene, out=None, progress=True, extra_plugins=(), checkpoint_every=None,
            threads=None):  # fmt: skip
        calls.append((scene.name, str(out), progress, checkpoint_every, threads))
        return Result(name=scene.name, out=tmp_path, records={}, summary={"stopped": None})

    monkeypatch.setattr(oval_core.actions, "run", spy)
    args = ["run", str(short_biaxial), str(DISKS), "--out", str(tmp_path / "o"),
            "--checkpoint-every", "500"]  # fmt: skip
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 0, result.output
    assert calls == [("Biax", str(tmp_path / "o"), True, 500, None)]
    result = CliRunner().invoke(main, [*args, "--threads", "2"])
    assert result.exit_code == 0, result.output
    assert calls[-1][-1] == 2


def test_progress_false_shows_no_table_and_changes_no_number(short_biaxial, api_run, tmp_path,
                                                              capsys):  # fmt: skip
    scene = oval.Scene.from_legacy(short_biaxial, DISKS)
    shown = oval.run(scene, out=tmp_path, progress=True)
    assert "Run finished" in capsys.readouterr().out
    assert (tmp_path / "BBiax").read_bytes() == (api_run.out / "BBiax").read_bytes()
    assert scene.plugins["writers"] == ["afile", "bfile", "screen"]  # the scene is not changed
    quiet = oval.run(scene, out=tmp_path / "quiet", progress=False)
    assert "Run finished" not in capsys.readouterr().out
    assert np.array_equal(quiet.records["stress"], shown.records["stress"])


# ------------------------------------------------------------------ Result


def test_the_macro_dataset_holds_every_record_with_meaning_and_units(api_run):
    pytest.importorskip("xarray", reason="Result.macro needs the extra oval[notebook]")
    macro = api_run.macro
    count = len(api_run.records["timer"])
    assert macro.sizes["record"] == count > 10
    assert macro["stress"].dims == ("record", "row", "col")
    assert np.array_equal(macro["stress"].sel(row=2, col=2), api_run.records["stress"][:, 1, 1])
    assert np.array_equal(macro["timer"], api_run.records["timer"])
    for name in ("timer", "stress", "defout", "F", "chi1", "psi", "ntacts", "work1t",
                 "energy_residual", "nslide"):  # fmt: skip
        assert macro[name].attrs["description"] and macro[name].attrs["units"], name
    assert macro["stress"].attrs["units"] == "stress"
    assert "compression negative" in macro["stress"].attrs["description"]
    # the fabric columns of the A-file come along, marked as extras
    assert macro["F(1,1)"].attrs["group"] == "extra"
    assert macro.attrs["name"] == "Biax" and macro.attrs["dim"] == 2


def test_the_summary_says_time_throughput_and_accuracy(api_run):
    summary = api_run.summary
    for key in ("wall_time", "steps", "particle_steps_per_s", "chi1", "psi", "energy_residual"):
        assert np.isfinite(summary[key]) and summary[key] >= 0, key
    assert summary["stopped"] is None
    assert summary["chi1"] == api_run.records["chi1"][-1]


def test_the_final_state_is_the_state_of_the_last_record(api_run):
    final = api_run.final
    assert final.record["timer"] == api_run.records["timer"][-1]
    assert len(final.contacts["fn"]) == api_run.records["ntacts"][-1]
    assert final.particles["pos"].shape == (1000, 3)
    assert api_run.final_assembly.n == 1000
    assert np.allclose(final.cell["F"], api_run.records["F"][-1])


def test_snapshots_come_from_the_g_files_with_contacts_forces_and_graph(api_run):
    first, last = api_run.snapshot(0), api_run.snapshot(-1)
    assert first.attrs["segment"] == 1 and last.attrs["segment"] == 2
    timers = list(api_run.records["timer"])
    assert last.attrs["timer"] in timers
    k = timers.index(last.attrs["timer"])
    assert len(last.contacts["fn"]) == api_run.records["ntacts"][k]
    assert np.all(last.contacts["fn"] > 0)
    assert last.graph.n_vertices > 0
    with pytest.raises(OvalError, match="snapshot 2 out of range; the run has 2"):
        api_run.snapshot(2)


def test_read_a_folder_gives_the_b_file_numbers_back(api_run):
    back = oval.read(api_run.out)
    assert back.name == "Biax" and back.dim == 2
    records = api_run.records
    assert np.array_equal(back.records["ntacts"], records["ntacts"])
    assert np.allclose(back.records["timer"], records["timer"], rtol=1e-7)
    for r, c in ((0, 0), (1, 1), (0, 1)):  # what a 2D B-file holds
        assert np.allclose(back.records["stress"][:, r, c], records["stress"][:, r, c],
                           rtol=1e-6, atol=0)  # fmt: skip
    assert back.snapshot(-1).attrs["timer"] == api_run.snapshot(-1).attrs["timer"]


def test_read_an_archive_gives_every_key_back_exactly(short_biaxial, tmp_path):
    scene = oval.Scene.from_legacy(short_biaxial, DISKS).use("writer.hdf5")
    result = oval.run(scene, out=tmp_path, progress=False)
    assert result.archive == tmp_path / "Biax.h5" and result.n_snapshots == 2
    for back in (oval.read(tmp_path / "Biax.h5"), oval.read(tmp_path)):
        assert back.archive is not None
        for key, values in result.records.items():
            if key != "extra":
                assert np.array_equal(back.records[key], values), key
        assert back.records["extra"].keys() == result.records["extra"].keys()
        assert back.summary["steps"] == result.summary["steps"]
        assert back.n_snapshots == 2
        with h5py.File(result.gfiles[1], "r") as gfile:  # the same state, in its G-file
            assert np.array_equal(back.snapshot(1).contacts["fn"],
                                  oval.read_snapshot(gfile)["contacts"]["fn"])  # fmt: skip


def test_read_refuses_what_is_no_run(tmp_path):
    with pytest.raises(InputError, match="no such file or folder"):
        oval.read(tmp_path / "missing")
    with pytest.raises(InputError, match="expected one run .* found none"):
        oval.read(tmp_path)


# ------------------------------------------------------------------ Scene and Segment


def test_segments_take_readable_names_and_the_legacy_codes_alike():
    readable = oval.Segment(control={"11": "stress"}, rates={"22": -1e-6}, goal="time",
                            final=200.0, output_every=20, rotation="no_rotation",
                            plot_file=True)  # fmt: skip
    legacy = core_scene.Segment(icontr="100000", defrat=(0.0, -1e-6, 0.0, 0.0, 0.0, 0.0),
                                igoal=70, finalv=200.0, ipts=20, krotat=1, iplot=1)  # fmt: skip
    assert readable == legacy
    assert oval.Segment(icontr="100000", igoal=21, finalv=-2e-3) == oval.Segment(
        control=["stress", "strain", "strain", "strain", "strain", "strain"], goal="stress22",
        final=-2e-3)  # fmt: skip
    assert oval.Segment(goal="F22", final=0.95).igoal == 20
    assert readable.goal == "time" and readable.control["11"] == "stress"
    assert oval.Segment(igoal=41).goal == "stress12"


@pytest.mark.parametrize("given, message", [
    ({"goal": "F44"}, r"field 'goal \(igoal\)': unknown goal 'F44'"),
    ({"output_every": 0}, r"field 'output_every \(ipts\)': expected an integer >= 1"),
    ({"control": {"44": "stress"}}, r"field 'control \(icontr\)': unknown component '44'"),
    ({"control": ["stress"]}, r"field 'control \(icontr\)': expected six values"),
    ({"rates": {"22": "fast"}}, r"field 'rates \(defrat\)': cannot read"),
    ({"rotation": "spin"}, r"field 'rotation \(krotat\)': unknown rotation 'spin'"),
    ({"goal": 70, "igoal": 70}, r"given twice \(as igoal and as igoal\)|given twice"),
    ({"speed": 1}, r"unknown segment field\(s\) speed"),
])  # fmt: skip
def test_a_bad_segment_value_is_one_line_naming_the_field(given, message):
    with pytest.raises(InputError, match=message):
        oval.Segment(**given)


def test_use_selects_a_plugin_with_its_parameters(short_biaxial):
    scene = oval.Scene.from_legacy(short_biaxial, DISKS)
    assert scene.use("contact.hertz_mindlin", G=100.0, nu=0.2) is scene
    assert scene.plugins["contact"] == "hertz_mindlin"
    assert scene.plugin_params["contact.hertz_mindlin"] == {"G": 100.0, "nu": 0.2}
    scene.use("writer.vtk", every=5)
    assert scene.plugins["writers"][-1] == "vtk"
    with pytest.raises(PluginError, match="unknown plugin 'contact.rubber'; contact plugins "
                                          "available: .*hertz_mindlin"):  # fmt: skip
        scene.use("contact.rubber")
    with pytest.raises(PluginError, match="expected 'kind.name'"):
        scene.use("linear")


def test_a_scene_built_in_code_writes_a_toml_scene_that_reads_back(tmp_path):
    assembly = oval.read_dfile(DISKS)
    path = [
        oval.Segment(goal="time", final=10.0, output_every=2),
        oval.Segment(control={"11": "stress"}, rates={"22": -2e-6}, goal="F22", final=0.99),
    ]
    scene = oval.Scene.new(assembly, path, name="Mine", algori=2, frict=0.4,
                           pcrit=[0.05, 0.05, 0.0])  # fmt: skip
    assert scene.plugins["shape"] == "circle" and scene.plugins["contact"] == "linear"
    assert scene.path is scene.segments and scene.params.pcrit == (0.05, 0.05, 0.0)
    with pytest.raises(InputError, match="give to_toml a path"):
        scene.to_toml()
    text = scene.to_toml(tmp_path / "mine.toml")
    assert (tmp_path / "DMine").is_file()  # its assembly had no file: written beside it
    assert (tmp_path / "mine.toml").read_text() == text and 'startfile = "DMine"' in text
    assert "[[segment]]" in scene.to_toml()  # now it has one, the text alone
    back = oval.Scene.from_toml(tmp_path / "mine.toml")
    assert back.segments == scene.segments and back.params == scene.params
    assert back.plugins == scene.plugins and back.name == "Mine"
    assert np.allclose(back.assembly.positions, assembly.positions)
    with pytest.raises(InputError, match="unknown RunFile parameter.* friction"):
        oval.Scene.new(assembly, path, friction=0.4)
    with pytest.raises(InputError, match="field 'algori'"):
        oval.Scene.new(assembly, path, algori=7)


# ------------------------------------------------------------------ pack and plot


def test_pack_is_the_command_s_implementation(tmp_path):
    made = oval.pack("circle", 40, seed=3, output=tmp_path / "D40")
    result = CliRunner().invoke(main, ["pack", "--shape", "circle", "-n", "40", "--seed", "3",
                                       "-o", str(tmp_path / "Dcli"), "--quiet"])  # fmt: skip
    assert result.exit_code == 0, result.output
    assert (tmp_path / "D40").read_bytes() == (tmp_path / "Dcli").read_bytes()
    assert made.path == tmp_path / "D40" and made.assembly.n == 40
    assert made.report["void_ratio"] > 0
    series = oval.pack("circle", 40, seed=3, series=2)
    assert len(series) == 2 and all(p.path is None for p in series)


def test_pack_s_defaults_are_the_command_s():
    """A default that differs sends the API down another path (a friction of 0
    refused the void-ratio target the command reaches with its own default)."""
    import inspect

    import click

    from oval_core.apps.pack import DEFAULT_CHI1_TOL, pack_command

    api = inspect.signature(oval.pack).parameters
    shared = [p for p in pack_command.params if p.name in api and p.required is False]
    context = click.Context(pack_command)
    assert {p.name for p in shared} >= {"friction", "rmsvel", "seed", "d50", "target_void_ratio"}
    for option in shared:
        given = api[option.name].default
        # the API says None for "the command's default" where it names the constant
        expected = DEFAULT_CHI1_TOL if option.name == "chi1_tol" and given is None else given
        if option.name != "output":
            assert option.get_default(context) == expected, option.name


def test_plot_is_the_command_s_implementation(api_run, tmp_path):
    gfile = api_run.gfiles[-1]
    svg = oval.plot(gfile, "contact_forc", out=tmp_path / "api", inorm="normal")
    result = CliRunner().invoke(main, ["plot", str(gfile), "--type", "contact_forc", "-o",
                                       str(tmp_path / "cli"), "--inorm", "normal"])  # fmt: skip
    assert result.exit_code == 0, result.output
    assert svg == tmp_path / "api_contact_forc.svg"
    assert svg.read_bytes() == (tmp_path / "cli_contact_forc.svg").read_bytes()
    with pytest.raises(InputError, match="unknown plot option.* colour"):
        oval.plot(gfile, "contact_forc", colour="red")


# ------------------------------------------------------------------ the oval package


def test_import_oval_is_light_and_offers_the_api():
    code = ("import sys, oval; assert oval.run.__module__ == 'oval_core.actions'; "
            "heavy = [m for m in ('numba', 'h5py', 'xarray', 'oval_core.apps.sweep') "
            "if m in sys.modules]; print(heavy)")  # fmt: skip
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"
    from oval_core import api

    for name in ("Scene", "Segment", "run", "read", "pack", "plot", "Result", "Snapshot"):
        assert getattr(oval, name) is getattr(api, name)


def test_oval_sweep_is_the_sweep_application_s_run(monkeypatch):
    import types

    fake = types.ModuleType("oval_core.apps.sweep")
    fake.run = lambda spec, client=None: ("swept", spec, client)
    monkeypatch.setitem(sys.modules, "oval_core.apps.sweep", fake)
    assert oval.sweep is fake.run
    with pytest.raises(AttributeError, match="has no attribute 'nothing'"):
        oval.nothing  # noqa: B018
