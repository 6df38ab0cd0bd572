"""``oval run --param kind.name.key=value`` (issue 17): a selected plugin's
parameters from the command line, as TOML values, merged into the scene's
plugin_params and checked against what the plugin declares; anything else
is one line and exit status 2."""

from __future__ import annotations

import pytest
from click.testing import CliRunner
from conftest import REPO

import oval
from oval_core.cli import main, parse_param_value
from oval_core.result import Result

RUNFILE = REPO / "samples" / "runfiles" / "LoadComp"
DISKS = REPO / "samples" / "startfiles" / "Dcircles_1000"


@pytest.fixture
def spy(monkeypatch, tmp_path):
    """The scenes ``oval run`` hands to ``oval.run`` (which does not run)."""
    import oval_core.actions

    scenes = []

    def run(scene, out=None, progress=True, **options):
        scenes.append(scene)
        return Result(name=scene.name, out=tmp_path, records={}, summary={"stopped": None})

    monkeypatch.setattr(oval_core.actions, "run", run)
    return scenes


def invoke(tmp_path, *options):
    args = ["run", str(RUNFILE), str(DISKS), "--out", str(tmp_path / "out"), *options]
    return CliRunner().invoke(main, args)


@pytest.mark.parametrize(
    "text, value",
    [("3e-5", 3e-5), ("2", 2), ("true", True), ('"fast"', "fast"), ("fast", "fast"),
     ("[1, 2.5]", [1, 2.5]), ("-0.5", -0.5), ("1_000", 1000)],
)  # fmt: skip
def test_values_are_read_as_toml(text, value):
    assert parse_param_value(text) == value


def test_param_reaches_the_scenes_plugin_params(spy, tmp_path):
    result = invoke(tmp_path, "--param", "control.servo.gain=0.5",
                    "--param", "control.servo.max_rate=2e-4")  # fmt: skip
    assert result.exit_code == 0, result.output
    assert spy[0].plugin_params["control.servo"] == {"gain": 0.5, "max_rate": 2e-4}


def test_param_of_a_plugin_selected_with_with(spy, tmp_path):
    result = invoke(tmp_path, "--with", "writer.hdf5", "--param",
                    "writer.hdf5.snapshot_every=5")  # fmt: skip
    assert result.exit_code == 0, result.output
    assert spy[0].plugin_params["writer.hdf5"] == {"snapshot_every": 5}


def test_a_toml_scenes_table_is_overridden_key_by_key(spy, tmp_path):
    from oval_core.formats.legacy import scene_from_legacy
    from oval_core.formats.toml_scene import write_scene_toml

    scene = scene_from_legacy(RUNFILE, DISKS)
    scene.plugin_params["control.servo"] = {"gain": 0.2, "integral_gain": 0.01}
    write_scene_toml(scene, tmp_path / "s.toml")
    result = CliRunner().invoke(main, ["run", str(tmp_path / "s.toml"), "--out",
                                       str(tmp_path / "out"), "--param",
                                       "control.servo.gain=0.4"])  # fmt: skip
    assert result.exit_code == 0, result.output
    assert spy[0].plugin_params["control.servo"] == {"gain": 0.4, "integral_gain": 0.01}


@pytest.mark.parametrize(
    "options, expected",
    [
        (["--param", "control.servo.gian=0.5"],
         "field '--param control.servo.gian': control.servo has no parameter 'gian'; did you "
         "mean gain? it takes gain, integral_gain, max_rate"),
        (["--param", "control.servo.gain=5"],
         "field '--param control.servo.gain': expected a real number in (0, 1]"),
        (["--param", "control.servo.gain=0.5e"],
         "field '--param control.servo.gain': expected a TOML value"),
        (["--param", "contact.linaer.kn=1"],
         "no plugin contact.linaer is installed; did you mean contact.linear?"),
        (["--param", "writer.hdf5.snapshot_every=5"],
         "this run does not select writer.hdf5 (it selects"),
        (["--param", "gain=0.5"], "field '--param': expected KIND.NAME.KEY=VALUE"),
        (["--param", "control.servo.gain"], "field '--param': expected KIND.NAME.KEY=VALUE"),
    ],
)  # fmt: skip
def test_what_cannot_be_set_is_one_line_and_exit_2(spy, tmp_path, options, expected):
    result = invoke(tmp_path, *options)
    assert result.exit_code == 2, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("oval: error: "), result.output
    assert expected in lines[0]
    assert not spy  # refused before the run


def test_resume_takes_no_param(tmp_path):
    result = CliRunner().invoke(main, ["run", "--resume", str(tmp_path), "--param",
                                       "control.servo.gain=0.5"])  # fmt: skip
    assert result.exit_code == 2
    assert "--param" in result.output


def test_the_python_api_takes_parameters_with_use():
    scene = oval.Scene.from_legacy(RUNFILE, DISKS)
    scene.use("control.servo", gain=0.5).use("writer.hdf5", snapshot_every=5)
    assert scene.plugin_params == {"control.servo": {"gain": 0.5},
                                   "writer.hdf5": {"snapshot_every": 5}}  # fmt: skip


NAMES = (lambda v: bool(v) and all(isinstance(x, str) and x for x in v),
         "a non-empty list of names", list)  # fmt: skip


def test_a_declared_typed_parameter_takes_values_of_its_type_only():
    from oval_core.contracts import declared_value_fits

    number = (lambda v: v > 0, "a positive number")
    assert declared_value_fits(number, 2.5) and declared_value_fits(number, 3)
    for bad in (True, "2", [2], float("nan"), -1.0):
        assert not declared_value_fits(number, bad), bad
    assert declared_value_fits(NAMES, ["a", "b"])
    for bad in ([], ["a", 1], "a", 3.0, True):
        assert not declared_value_fits(NAMES, bad), bad
    flag = (lambda v: True, "true or false", bool)
    assert declared_value_fits(flag, False) and not declared_value_fits(flag, 0)


def test_a_list_parameter_from_the_command_line_and_its_refusal(spy, tmp_path, monkeypatch):
    from oval_plugins.control_servo import plugin as servo

    monkeypatch.setitem(servo.declared_parameters, "labels", NAMES)
    result = invoke(tmp_path, "--param", 'control.servo.labels=["top", "bottom"]')
    assert result.exit_code == 0, result.output
    assert spy[0].plugin_params["control.servo"] == {"labels": ["top", "bottom"]}
    result = invoke(tmp_path, "--param", "control.servo.labels=3")
    assert result.exit_code == 2
    assert "expected a non-empty list of names, got '3'" in result.output
    assert len(result.output.strip().splitlines()) == 1
