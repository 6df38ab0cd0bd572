"""Shapes are recorded by their registered name (issue 17): a third-party
shape's D-file carries ``shape.<name>`` on line 1 and its HDF5 start files a
``shape`` attribute, so it round-trips through D-, E-, C-files and TOML
scenes without borrowing OVAL's kshape 1–5; a file whose shape plugin is not
installed names the plugin to install; OVAL's own files stay byte for byte."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest
from click.testing import CliRunner
from conftest import REPO, reference_startfile

from oval_core.cli import main
from oval_core.contracts import ShapePlugin
from oval_core.errors import InputError, PluginError
from oval_core.formats.dfile import (
    check_dfile_shape,
    check_shape_matches,
    format_dfile,
    read_dfile,
    write_dfile,
)
from oval_core.formats.legacy import scene_from_legacy
from oval_core.formats.restart import read_cfile, read_efile, write_efile
from oval_core.formats.runfile import read_runfile, write_runfile
from oval_core.formats.toml_scene import read_scene_toml, write_scene_toml
from oval_core.scene import Assembly

#: a disk with a turning mark: one shape number, the centre, one orientation
#: number; no legacy kshape. Its kernels are the circle's (a test plugin may).
TOKEN = '''\
"""shape.token: a disk with a mark, for oval's tests."""
OVAL_PLUGIN = "shape.token"

import numpy as np

from oval_core.api import ShapeData, ShapePlugin


class Token(ShapePlugin):
    name = "token"
    dim = 2
    kernel_module = "oval_plugins.shape_circle.kernels"
    rotation = "planar"
    dfile_columns = 4
    orientation_columns = 1
    dfile_fields = ("radius", "x1", "x2", "mark")

    def build(self, assembly):
        radius = np.ascontiguousarray(assembly.shape_params[:, 0], dtype=float)
        n = radius.size
        orient = np.zeros((n, 4))
        orient[:, 0] = np.radians(assembly.orientations[:, 0])
        inertia = np.zeros((n, 3))
        inertia[:, 2] = 0.5 * radius**2
        return ShapeData(params=radius.reshape(n, 1).copy(), orient=orient,
                         bound_radius=radius.copy(), volume=np.pi * radius**2,
                         inertia_per_mass=inertia, mean_radius=radius.copy())

    def dfile_rows(self, data, positions, orient):
        return np.column_stack([data.params[:, 0], positions[:, 0], positions[:, 1],
                                np.degrees(orient[:, 0])])


plugin = Token()
'''


def numbers(*values: float) -> str:
    """Reals as oval writes them in D-files (1pe25.17)."""
    return "".join(f"{value:.17E}".rjust(25) for value in values)


def dfile_text(first: str, *particles: tuple) -> str:
    """A D-file of a 4 × 4 cell: line 1 ``first``, then one particle per line."""
    lines = [first, f"{len(particles):6d}" + numbers(4.0, 4.0, 1.0), " " * 6 + numbers(0, 0, 0)]
    return "\n".join(lines + [numbers(*p) for p in particles]) + "\n"


#: two tokens (radius, x1, x2, mark), just touching
DTOKEN = dfile_text("shape.token", (0.5, 1.0, 1.0, 30.0), (0.5, 1.95, 1.0, 45.0))


@pytest.fixture
def token(tmp_path, monkeypatch):
    """shape.token installed as a drop-in, and a D-file of two tokens."""
    folder = tmp_path / "plugins"
    folder.mkdir()
    (folder / "shape_token.py").write_text(TOKEN)
    monkeypatch.setenv("OVAL_PLUGINS_PATH", str(folder))
    dfile = tmp_path / "Dtoken"
    dfile.write_text(DTOKEN)
    return dfile


def runfile(folder: Path, name: str = "Tok", istart: int = 1, iend: int = 0) -> Path:
    """The shipped LoadComp, cut to a 5-time-unit settling segment."""
    params, segments = read_runfile(REPO / "samples" / "runfiles" / "LoadComp")
    params.istart, params.iend = istart, iend
    segments = segments[:1]
    segments[0].finalv = 5.0
    path = folder / name
    write_runfile(path, params, segments)
    return path


# ------------------------------------------------------------------ D-file


def test_a_named_dfile_reads_with_the_plugins_layout_and_writes_back_byte_for_byte(token):
    assembly = read_dfile(token)
    assert (assembly.shape, assembly.kshape, assembly.dim) == ("token", 0, 2)
    assert assembly.shape_params.tolist() == [[0.5], [0.5]]
    assert assembly.positions[:, :2].tolist() == [[1.0, 1.0], [1.95, 1.0]]
    assert assembly.orientations.tolist() == [[30.0], [45.0]]
    assert not assembly.legacy
    assert format_dfile(assembly) == DTOKEN


def test_a_named_assembly_built_in_code_is_written_by_name_and_reads_back(token, tmp_path):
    assembly = read_dfile(token)
    fresh = Assembly(kshape=0, shape="token", dim=2, xcell=assembly.xcell.copy(),
                     shape_params=assembly.shape_params * 1.1, positions=assembly.positions,
                     orientations=assembly.orientations + 0.1)  # fmt: skip
    write_dfile(tmp_path / "D2", fresh)
    text = (tmp_path / "D2").read_text()
    assert text.splitlines()[0] == "shape.token"
    back = read_dfile(tmp_path / "D2")
    assert back.shape == "token"
    assert np.array_equal(back.shape_params, fresh.shape_params)
    assert np.array_equal(back.orientations, fresh.orientations)


def test_a_shape_borrowing_a_kshape_is_still_written_by_its_name(token):
    """A plugin that kept kshape 3 but is not the ellipse: its files say what it is."""
    borrowed = Assembly(kshape=3, shape="capsule", dim=2, xcell=np.eye(3) * 4,
                        shape_params=np.array([[0.5, 0.5]]), positions=np.ones((1, 3)),
                        orientations=np.zeros((1, 1)))  # fmt: skip
    assert format_dfile(borrowed).splitlines()[0] == "shape.capsule"


def test_a_dfile_whose_shape_plugin_is_missing_names_the_plugin_to_install(tmp_path):
    path = tmp_path / "Dtoken"
    path.write_text(DTOKEN)
    with pytest.raises(InputError) as caught:
        read_dfile(path)
    message = str(caught.value)
    assert message.startswith(f"{path}, line 1, field 'shape': ")
    assert "shape.token" in message and "install" in message
    assert "\n" not in message


@pytest.mark.parametrize(
    "first, field, expected",
    [
        ("6", "kshape", "or shape.<name> for a shape of a plugin, got '6'"),
        ("shape.", "kshape", "got 'shape.'"),
        ("capsule", "kshape", "got 'capsule'"),
        ("shape.token circles", "shape", "expected shape.token alone on line 1"),
    ],
)
def test_line_one_is_a_kshape_or_shape_dot_name_and_nothing_else(token, first, field, expected):
    token.write_text(first + "\n" + DTOKEN.split("\n", 1)[1])
    with pytest.raises(InputError) as caught:
        read_dfile(token)
    assert (caught.value.line, caught.value.field) == (1, field)
    assert expected in str(caught.value)


def test_an_ovals_name_on_line_one_reads_as_its_kshape(tmp_path):
    text = reference_startfile("Dcircls_1002_2").read_text()
    path = tmp_path / "Dnamed"
    path.write_text("shape.circle\n" + text.split("\n", 1)[1])
    assembly = read_dfile(path)
    assert (assembly.kshape, assembly.shape, assembly.legacy) == (1, "circle", True)
    assert format_dfile(assembly) == text  # written back with OVAL's number


# ------------------------------------------------------------------ legacy files unchanged

ELLIPSES = dfile_text("3", (0.5, 0.5, 1.0, 1.0, 30.0), (0.5, 0.75, 2.5, 1.0, 45.0))


@pytest.mark.parametrize("name", ["Dcircls_1002_2", "Dovals_1002_1d", "Dsphere_1800",
                                  "DOblate_1800"])  # fmt: skip
def test_ovals_own_dfiles_are_written_back_byte_for_byte(name, tmp_path):
    path = reference_startfile(name)
    assembly = read_dfile(path)
    assert assembly.legacy
    write_dfile(tmp_path / name, assembly)
    assert (tmp_path / name).read_bytes() == path.read_bytes()


def test_an_ellipse_dfile_keeps_kshape_3(tmp_path):
    path = tmp_path / "Dellipses"
    path.write_text(ELLIPSES)
    assembly = read_dfile(path)
    assert (assembly.kshape, assembly.shape) == (3, "ellipse")
    assert format_dfile(assembly) == ELLIPSES
    code = Assembly(kshape=3, dim=2, xcell=assembly.xcell, shape_params=assembly.shape_params,
                    positions=assembly.positions, orientations=assembly.orientations)  # fmt: skip
    assert code.shape == "ellipse"
    assert format_dfile(code).splitlines()[0] == "3"


# ------------------------------------------------------------------ HDF5 start files


def test_an_efile_records_the_shape_by_name_and_a_legacy_scene_selects_it(token, tmp_path):
    write_efile(tmp_path / "Etoken", read_dfile(token))
    with h5py.File(tmp_path / "Etoken") as h5:
        assert h5["assembly"].attrs["shape"] == "token"
    back = read_efile(tmp_path / "Etoken")
    assert (back.shape, back.kshape) == ("token", 0)
    scene = scene_from_legacy(runfile(tmp_path, istart=2), tmp_path / "Etoken")
    assert scene.plugins["shape"] == "token"


def test_an_efile_whose_shape_plugin_is_missing_names_the_plugin(token, tmp_path, monkeypatch):
    write_efile(tmp_path / "Etoken", read_dfile(token))
    monkeypatch.delenv("OVAL_PLUGINS_PATH")
    with pytest.raises(InputError, match=r"Etoken, field 'shape': .*shape\.token.*install"):
        read_efile(tmp_path / "Etoken")


def test_an_efile_of_an_unknown_kshape_is_refused_not_a_key_error(tmp_path):
    """Before shapes had names, an HDF5 start file of kshape 6 crashed with KeyError: 6."""
    assembly = read_dfile(reference_startfile("Dcircls_1002_2"))
    write_efile(tmp_path / "E6", assembly)
    with h5py.File(tmp_path / "E6", "r+") as h5:
        h5["assembly"].attrs["kshape"] = 6
        del h5["assembly"].attrs["shape"]
    with pytest.raises(InputError, match="kshape 6 is none of OVAL's"):
        scene_from_legacy(runfile(tmp_path, istart=2), tmp_path / "E6")


def test_files_written_before_the_shape_attribute_read_by_kshape(tmp_path):
    assembly = read_dfile(reference_startfile("Dcircls_1002_2"))
    write_efile(tmp_path / "Eold", assembly)
    with h5py.File(tmp_path / "Eold", "r+") as h5:
        del h5["assembly"].attrs["shape"]
    assert read_efile(tmp_path / "Eold").shape == "circle"


# ------------------------------------------------------------------ TOML scenes and convert


def test_convert_writes_the_true_shape_name_and_the_toml_scene_reads_it_back(token, tmp_path):
    run = runfile(tmp_path)
    result = CliRunner().invoke(main, ["convert", str(run), str(token), "-o",
                                       str(tmp_path / "tok.toml")])  # fmt: skip
    assert result.exit_code == 0, result.output
    assert 'shape = "token"' in (tmp_path / "tok.toml").read_text()
    scene = read_scene_toml(tmp_path / "tok.toml")
    assert (scene.plugins["shape"], scene.assembly.shape) == ("token", "token")
    write_scene_toml(scene, tmp_path / "again.toml")
    assert read_scene_toml(tmp_path / "again.toml").plugins == scene.plugins


# ------------------------------------------------------------------ a run, end to end


def test_a_run_of_a_named_shape_writes_named_d_e_and_c_files(token, tmp_path):
    """Through the command line: D-file in, the end D-, E- and C-files out, each
    naming shape.token, and each starting a further run of the same shape."""
    for iend, kind in ((1, "D"), (2, "E"), (3, "C")):
        run = runfile(tmp_path, name=f"Tok{iend}", iend=iend)
        result = CliRunner().invoke(main, ["run", str(run), str(token), "--out",
                                           str(tmp_path / "out")])  # fmt: skip
        assert result.exit_code == 0, result.output
        written = tmp_path / "out" / f"{kind}Tok{iend}"
        if kind == "D":
            assert written.read_text().splitlines()[0] == "shape.token"
            assert read_dfile(written).shape == "token"
        elif kind == "E":
            assert read_efile(written).shape == "token"
        else:
            restart = read_cfile(written)
            assert (restart["shape"], restart["assembly"].shape) == ("token", "token")
        again = runfile(tmp_path, name=f"Again{iend}", istart=iend)
        result = CliRunner().invoke(main, ["run", str(again), str(written), "--out",
                                           str(tmp_path / "again")])  # fmt: skip
        assert result.exit_code == 0, result.output


# ------------------------------------------------------------------ check_dfile_shape (oval pack)


def test_check_dfile_shape_gives_the_layout_of_ovals_and_third_party_shapes(token):
    from oval_plugins.shape_ovoid import plugin as ovoid

    layout = check_dfile_shape(ovoid)
    assert (layout.kshape, layout.legacy, layout.splice_angle, layout.columns) == (5, True, True, 7)
    assert layout.fields[0] == "half-width"  # Table 5's names, not the plugin's
    token_layout = check_dfile_shape("shape.token")
    assert (token_layout.legacy, token_layout.shape_columns, token_layout.fields) == (
        False, 1, ("radius", "x1", "x2", "mark"))  # fmt: skip


class _Bad(ShapePlugin):
    name = "flat"
    dim = 2
    dfile_columns = 2  # no shape number before the centre
    orientation_columns = 0


def test_check_dfile_shape_refuses_what_a_dfile_cannot_hold(tmp_path, monkeypatch):
    with pytest.raises(PluginError, match="shape.flat: dfile_columns = 2 leaves no shape column"):
        check_dfile_shape(_Bad())
    spaced = _Bad()
    spaced.name, spaced.dfile_columns = "two words", 3
    with pytest.raises(PluginError, match="must be one word"):
        check_dfile_shape(spaced)
    monkeypatch.setenv("OVAL_PLUGINS_PATH", str(tmp_path))
    with pytest.raises(InputError, match="shape.nothing, which no installed plugin provides"):
        check_dfile_shape("nothing")


# ------------------------------------------------------------------ which plugin may run a file


def test_a_named_file_runs_only_with_its_own_plugin(token):
    from oval_core.registry import Registry

    assembly = read_dfile(token)
    check_shape_matches(assembly, Registry().load("shape", "token"))
    other = _Bad()  # kshape 0 too, but not the file's shape
    with pytest.raises(InputError) as caught:
        check_shape_matches(assembly, other)
    assert (caught.value.line, caught.value.field) == (1, "shape")
    assert "the particles are of shape.token; this run selects shape.flat" in str(caught.value)


def test_ovals_kshape_files_may_still_be_read_by_a_plugin_of_that_kshape(tmp_path):
    from oval_plugins.shape_circle import Circle
    from oval_plugins.shape_ellipse import plugin as ellipse

    path = tmp_path / "Dellipses"
    path.write_text(ELLIPSES)
    assembly = read_dfile(path)
    borrower = Circle()
    borrower.name, borrower.kshape = "capsule", 3
    check_shape_matches(assembly, borrower)  # as before shapes had names
    check_shape_matches(assembly, ellipse)
    with pytest.raises(InputError, match=r"kshape 3 \(ellipse\) does not match shape plugin"):
        check_shape_matches(assembly, Circle())


def test_a_run_refuses_a_named_file_with_another_named_shape(token, tmp_path):
    """Both shapes have no kshape: the file's name decides, not the number."""
    folder = tmp_path / "plugins"
    (folder / "shape_coin.py").write_text(
        TOKEN.replace('"shape.token"', '"shape.coin"').replace('name = "token"', 'name = "coin"'))
    result = CliRunner().invoke(main, ["run", str(runfile(tmp_path)), str(token), "--with",
                                       "shape.coin", "--out", str(tmp_path / "out")])  # fmt: skip
    assert result.exit_code == 2, result.output
    assert "the particles are of shape.token; this run selects shape.coin" in result.output
    assert not (tmp_path / "out" / "BTok").exists()


def test_a_plugin_borrowing_a_kshape_writes_its_own_name_in_the_end_file(tmp_path, monkeypatch):
    """A disk plugin reading OVAL's circle files (kshape 1) ends the run with a
    D-file that names it, so the next run cannot fall back to shape.circle."""
    folder = tmp_path / "plugins"
    folder.mkdir()
    (folder / "shape_coin.py").write_text(
        TOKEN.replace('"shape.token"', '"shape.coin"').replace('name = "token"', 'name = "coin"')
        .replace("    dfile_columns = 4\n    orientation_columns = 1\n"
                 '    dfile_fields = ("radius", "x1", "x2", "mark")\n',
                 "    kshape = 1\n    dfile_columns = 3\n    orientation_columns = 0\n")
        .replace("np.radians(assembly.orientations[:, 0])", "0.0")
        .replace(",\n                                np.degrees(orient[:, 0])", ""))  # fmt: skip
    monkeypatch.setenv("OVAL_PLUGINS_PATH", str(folder))
    start = tmp_path / "Dcoins"
    start.write_text(dfile_text("1", (0.5, 1.0, 1.0), (0.5, 1.95, 1.0)))
    result = CliRunner().invoke(main, ["run", str(runfile(tmp_path, iend=1)), str(start), "--with",
                                       "shape.coin", "--out", str(tmp_path / "out")])  # fmt: skip
    assert result.exit_code == 0, result.output
    end = tmp_path / "out" / "DTok"
    assert end.read_text().splitlines()[0] == "shape.coin"
    assert read_dfile(end).shape == "coin"
