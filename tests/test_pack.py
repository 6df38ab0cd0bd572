"""``oval pack`` (oval_core.apps.pack): small packs reach their targets, do not
overlap, are reproducible, and bad requests are refused clearly."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import REPO

from oval_core.apps.pack import (
    VOID_RATIO_FRICTION,
    VOID_RATIO_TOL,
    pack,
    pack_command,
    parse_aspect,
    parse_dim_ratio,
    parse_size_dist,
    series,
)
from oval_core.errors import InputError, PluginError
from oval_core.formats.dfile import format_dfile, read_dfile
from oval_core.run import Run
from oval_core.scene import RunParameters, Scene, Segment
from oval_plugins.shape_oval import ratio_bounds as eq2_ratio_bounds


def fresh_run(assembly, shape=None):
    """A run of the assembly at time 0, as a user's first segment starts it."""
    from oval_core.scene import KSHAPE_PLUGINS

    params = RunParameters(kn=1.0, kratio=1.0, frict=0.0, rho=0.0, dt=0.0, sep=0.4)
    scene = Scene(
        name="check",
        params=params,
        segments=[Segment(igoal=70, finalv=1.0)],
        assembly=assembly,
        plugins={
            "shape": shape or KSHAPE_PLUGINS[assembly.kshape],
            "contact": "linear",
            "boundary": "periodic",
            "control": "servo",
            "writers": [],
        },
    )
    return Run(scene, out_dir=".")


def circle_overlaps(assembly) -> np.ndarray:
    """Every pair overlap r_i + r_j − |minimum-image distance| > 0 (independent of the kernels)."""
    r = assembly.shape_params[:, 0]
    side = np.diag(assembly.xcell)[: assembly.dim]
    x = assembly.positions[:, : assembly.dim]
    d = x[:, None, :] - x[None, :, :]
    d -= side * np.round(d / side)
    gap = np.sqrt((d**2).sum(axis=2)) - (r[:, None] + r[None, :])
    iu = np.triu_indices(r.size, 1)
    overlap = -gap[iu]
    return overlap[overlap > 0]


@pytest.fixture(scope="module")
def circles(tmp_path_factory):
    """A default pack of 100 circles, written as a D-file."""
    assembly, report = pack("circle", 100, seed=1)
    path = tmp_path_factory.mktemp("pack") / "Dcircles"
    path.write_text(format_dfile(assembly), encoding="ascii")
    return assembly, report, path


# ------------------------------------------------------------------ targets
def test_default_target_overlap_is_reached_in_equilibrium(circles):
    assembly, report, _ = circles
    assert report["target"] == {"kind": "overlap", "value": 3e-4}
    assert report["overlap_d50"] == pytest.approx(3e-4, rel=0.03)
    assert report["d50"] == pytest.approx(1.0, rel=1e-12)
    assert report["chi1"] < 1e-3 and report["converged"] and not report["warnings"]
    assert 0.15 < report["void_ratio"] < 0.21  # dense: Table 5's circles have 0.18
    assert report["coordination"] == pytest.approx(2 * report["contacts"] / 100)
    stress = report["stress"]
    assert np.all(stress < 0) and np.ptp(stress) < 0.01 * abs(report["mean_stress"])


def test_no_overlap_above_one_percent_of_d50(circles):
    assembly, report, _ = circles
    overlap = circle_overlaps(assembly)
    assert overlap.size == report["contacts"]
    assert overlap.max() < 0.01 * report["d50"]
    assert report["max_overlap_d50"] == pytest.approx(overlap.max(), rel=1e-6)
    assert overlap.mean() == pytest.approx(report["overlap_d50"], rel=1e-6)


def test_report_agrees_with_a_fresh_run_of_the_written_file(circles):
    _, report, path = circles
    run = fresh_run(read_dfile(path))
    s = run.summary_start
    assert s["void_ratio"] == pytest.approx(report["void_ratio"], rel=1e-12)
    assert s["solids_fraction"] == pytest.approx(report["solids_fraction"], rel=1e-12)
    assert s["contacts"] == report["contacts"]
    assert s["coordination"] == pytest.approx(report["coordination"])
    assert run.d50() == pytest.approx(report["d50"], rel=1e-12)
    assert run.mean_overlap / run.d50() == pytest.approx(report["overlap_d50"], rel=1e-9)
    stress = np.diag(run.macro()["stress"])[:2]
    assert stress.mean() == pytest.approx(report["mean_stress"], rel=1e-9)


def test_target_pressure_is_held():
    _, report = pack("circle", 100, seed=2, target_pressure=5e-4)
    assert report["mean_stress"] == pytest.approx(-5e-4, rel=0.01)
    assert report["chi1"] < 1e-3


@pytest.mark.parametrize("friction", [None, 0.3])
def test_a_void_ratio_looser_than_frictionless_jamming_is_reached_with_small_overlaps(friction):
    """Issue 18 item 9: e = 0.20 died on a false runaway alarm in an unjammed
    frictionless gas, and with friction 0.3 ended at mean overlap / D50
    9.2e-3 (the cell squeezed to the volume). Now the friction is lowered
    under Table 5's small overlap until the void ratio is met."""
    _, report = pack("circle", 400, seed=7, target_void_ratio=0.20, friction=friction)
    assert report["void_ratio"] == pytest.approx(0.20, abs=VOID_RATIO_TOL)
    assert report["overlap_d50"] == pytest.approx(3e-4, rel=0.1)  # Table 5's: 3.1e-4 / Dmv
    assert report["max_overlap_d50"] < 5e-3
    # lowered to let it pack denser, then put back so it stays there
    start = VOID_RATIO_FRICTION if friction is None else friction
    assert 0.0 < report["friction_lowered_to"] < report["friction"] == start
    assert report["chi1_compaction"] < 1e-3 and report["coordination"] > 3.0


@pytest.mark.parametrize(
    "e, friction, words",
    [
        (0.15, None, "0.173 <= e <= 0.278"),  # denser than frictionless jamming
        (0.40, None, "a larger --friction"),  # looser than random loose packing at 0.5
        (0.20, 0.0, "0.173 <= e <= 0.193"),  # frictionless: jamming's void ratio only
    ],
)
def test_an_unreachable_void_ratio_is_refused_before_compacting(e, friction, words):
    progress = []
    with pytest.raises(InputError, match="--target-void-ratio") as info:
        pack("circle", 400, target_void_ratio=e, friction=friction, progress=progress.append)
    assert words in str(info.value) and progress == []  # nothing was compacted


def test_cli_refuses_an_unreachable_void_ratio_in_one_line(tmp_path):
    command = [sys.executable, "-m", "oval_core.cli", "pack", "--shape", "circle", "-n", "400",
               "--target-void-ratio", "0.5", "-o", str(tmp_path / "D")]  # fmt: skip
    result = subprocess.run(command, capture_output=True, text=True, timeout=120)
    assert result.returncode == 2, result.stderr
    assert result.stderr.count("\n") == 1 and "out of reach" in result.stderr
    assert "gas of solids fraction" not in result.stderr and not (tmp_path / "D").exists()


def test_spheres():
    assembly, report = pack("sphere", 80, seed=3)
    assert assembly.kshape == 4 and assembly.shape_params.shape == (80, 1)
    assert report["overlap_d50"] == pytest.approx(3e-4, rel=0.03)
    assert report["chi1"] < 1e-3
    assert circle_overlaps(assembly).max() < 0.01


def test_rotations_can_be_prevented_while_compacting():
    _, report = pack("circle", 60, seed=2, fix_rotation=True)
    assert report["fix_rotation"]
    assert report["overlap_d50"] == pytest.approx(3e-4, rel=0.03) and report["chi1"] < 1e-3


# ------------------------------------------------------------------ reproducible
def test_same_seed_same_bytes_other_seed_other_arrangement():
    a, _ = pack("circle", 50, seed=7, friction=0.5)
    b, _ = pack("circle", 50, seed=7, friction=0.5)
    c, _ = pack("circle", 50, seed=8, friction=0.5)
    assert format_dfile(a) == format_dfile(b)
    assert format_dfile(a) != format_dfile(c)


def test_series_same_radii_different_arrangements():
    members = series("circle", 60, 2, seed=5, friction=0.5)
    assert [report["member"] for _, report in members] == [1, 2]
    (a, _), (b, _) = members
    assert np.array_equal(np.sort(a.shape_params[:, 0]), np.sort(b.shape_params[:, 0]))
    assert not np.array_equal(a.shape_params[:, 0], b.shape_params[:, 0])  # shuffled
    assert not np.allclose(np.sort(a.positions[:, 0]), np.sort(b.positions[:, 0]))


# ------------------------------------------------------------------ refused
@pytest.mark.parametrize("e, words", [(0.05, "e > 0.1"), (1.5, "out of reach")])
def test_impossible_void_ratio_is_refused(e, words):
    with pytest.raises(InputError, match="--target-void-ratio") as info:
        pack("circle", 100, target_void_ratio=e)
    assert words in str(info.value)


def test_a_void_ratio_beyond_the_gas_is_refused_for_any_sizes():
    with pytest.raises(InputError, match="the gas that pack compacts has"):
        pack("circle", 100, sizes="uniform:0.5,1", target_void_ratio=1.5)


def test_impossible_void_ratio_for_spheres():
    with pytest.raises(InputError, match="e > 0.35"):
        pack("sphere", 100, target_void_ratio=0.3)


def test_unknown_shape_is_refused():
    with pytest.raises(PluginError, match="unknown plugin 'shape.blob'.*circle"):
        pack("blob", 100)


@pytest.mark.parametrize(
    "text, words",
    [
        ("weird:1", "expected 'default'"),
        ("uniform:2,1", "0 < MIN <= MAX"),
        ("lognormal:-1", "SIGMA > 0"),
        ("uniform:a,b", "uniform:MIN,MAX"),
    ],
)
def test_bad_size_dist_is_refused(text, words):
    with pytest.raises(InputError, match="--size-dist") as info:
        parse_size_dist(text)
    assert words in str(info.value)


@pytest.mark.parametrize(
    "kwargs, option",
    [
        (dict(target_pressure=-1e-4), "--target-pressure"),
        (dict(target_pressure=1.0), "--target-pressure"),
        (dict(target_pressure=1e-4, target_void_ratio=0.2), "--target"),
        (dict(friction=-0.1), "--friction"),
        (dict(aspect="uniform:1.1,1.2"), "--aspect"),
        (dict(dim_ratio="1,2,3"), "--dim-ratio"),
    ],
)
def test_bad_options_are_refused(kwargs, option):
    with pytest.raises(InputError, match=option):
        pack("circle", 100, **kwargs)


def test_too_few_particles_is_refused():
    with pytest.raises(InputError, match="-n"):
        pack("circle", 5)


def test_cli_error_is_one_line_and_exit_2(tmp_path):
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "oval_core.cli",
            "pack",
            "--shape",
            "circle",
            "-n",
            "100",
            "--target-void-ratio",
            "0.01",
            "-o",
            str(tmp_path / "D"),
        ],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and "--target-void-ratio" in result.stderr
    assert not (tmp_path / "D").exists()


# ------------------------------------------------------------------ parsing
def test_parsers(tmp_path):
    radii = tmp_path / "radii.txt"
    radii.write_text("# radii\n0.3 0.4\n0.5\n")
    assert parse_size_dist(str(radii)).values == (0.3, 0.4, 0.5)
    assert parse_size_dist("lognormal:0.3").values == (0.3, -2.5, 2.5)
    assert parse_size_dist(None).kind == "default"
    aspect = parse_aspect("uniform:1.05,1.40")
    assert (aspect.low, aspect.high) == (1.05, 1.40)
    assert parse_aspect("1.2").low == parse_aspect("1.2").high == 1.2
    with pytest.raises(InputError, match="--aspect"):
        parse_aspect("gauss:1,2")
    assert parse_dim_ratio("2:1", 2) == (2.0, 1.0)
    lower, upper = eq2_ratio_bounds(45.0)
    assert lower == pytest.approx(np.tan(np.radians(22.5)))
    assert upper == pytest.approx(np.tan(np.radians(67.5)))


def test_a_file_of_radii_with_the_sizes_kept(tmp_path):
    rng = np.random.default_rng(3)
    radii = 0.3 + 0.3 * rng.random(60)
    path = tmp_path / "radii.txt"
    path.write_text("\n".join(repr(float(r)) for r in radii))
    assembly, report = pack("circle", 60, sizes=str(path), d50=None, friction=0.5)
    assert np.array_equal(np.sort(assembly.shape_params[:, 0]), np.sort(radii))
    with pytest.raises(InputError, match="60 radii, but -n asks for 70"):
        pack("circle", 70, sizes=str(path))


def test_dim_ratio_makes_an_oblong_cell():
    assembly, _ = pack("circle", 100, seed=4, dim_ratio=(2, 1), friction=0.5)
    sides = np.diag(assembly.xcell)[:2]
    # each axis is held at the stress on its own, so the sides drift a little
    assert sides[0] / sides[1] == pytest.approx(2.0, rel=0.02)


def test_module_import_is_light():
    code = "import sys, oval_core.apps.pack; sys.exit('numba' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


def test_cli_writes_the_file_and_reports(tmp_path):
    out = tmp_path / "Dcli"
    result = CliRunner().invoke(
        pack_command,
        [
            "--shape",
            "circle",
            "-n",
            "50",
            "--seed",
            "3",
            "--friction",
            "0.5",
            "-o",
            str(out),
        ],
    )
    assert result.exit_code == 0, result.output
    assert "void ratio            0.2" in result.stdout  # frictional packs jam loose
    assert "fast compression" in result.stderr  # progress: stage names
    assert read_dfile(out).n == 50


def test_cli_series_files(tmp_path):
    out = tmp_path / "Dser"
    result = CliRunner().invoke(
        pack_command,
        [
            "--shape",
            "circle",
            "-n",
            "50",
            "--series",
            "2",
            "--friction",
            "0.5",
            "-o",
            str(out),
            "--quiet",
        ],
    )
    assert result.exit_code == 0, result.output
    assert (tmp_path / "Dser_001").exists() and (tmp_path / "Dser_002").exists()
    assert result.stderr == ""


# ------------------------------------------------------------------ other shapes
def usable_shape(name):
    """The shape plugin, checked to run two touching particles first (so that a
    broken plugin fails here, naming what broke, not somewhere in the pack)."""
    from oval_core.registry import Registry
    from oval_core.scene import Assembly

    plugin = Registry().load("shape", name)
    pos = np.array([[2.0, 2.0, 0.0], [2.9, 2.0, 0.0]])
    a = Assembly(
        kshape=plugin.kshape,
        dim=2,
        xcell=np.diag([10.0, 10.0, 1.0]),
        shape_params=np.array([[0.5, 0.8], [0.5, 0.8]]),
        positions=pos,
        orientations=np.zeros((2, 1)),
        beta=45.0 if plugin.kshape == 2 else None,
        source="<probe>",
    )
    run = fresh_run(a, name)
    assert run.summary_start["contacts"] == 1, f"two touching {name}s give no contact"
    return plugin


def test_ovals():
    usable_shape("oval")
    assembly, report = pack("oval", 80, seed=1)
    assert assembly.kshape == 2 and assembly.beta == 45.0
    half_width, ratio = assembly.shape_params.T
    assert np.all((ratio >= 1 / 1.40 - 1e-12) & (ratio <= 1 / 1.05 + 1e-12))  # 1/aspect
    theta = assembly.orientations[:, 0]
    assert np.all((theta >= 0) & (theta < 180))
    text = format_dfile(assembly).splitlines()
    assert text[3].strip() == "4.50000000000000000E+01" and len(text[4].split()) == 5
    assert report["d50"] == pytest.approx(1.0, rel=1e-12)
    assert report["overlap_d50"] == pytest.approx(3e-4, rel=0.03)
    assert report["max_overlap_d50"] < 0.01 and report["chi1"] < 1e-3
    assert report["void_ratio"] < 0.17  # ovals pack denser than circles


def test_oval_ratio_bounds_of_eq2_are_checked():
    usable_shape("oval")
    with pytest.raises(InputError, match="eq. \\(2\\)"):
        pack("oval", 80, beta=80.0)  # eq. (2) allows 0.839 < ratio < 11.4 at 80°


def test_ellipses():
    usable_shape("ellipse")
    assembly, report = pack("ellipse", 60, seed=2, aspect="uniform:1.05,1.40")
    major, ratio = assembly.shape_params.T
    assert np.all((ratio <= 1 / 1.05 + 1e-12) & (ratio >= 1 / 1.40 - 1e-12))
    assert report["d50"] == pytest.approx(1.0, rel=1e-12)
    assert report["overlap_d50"] == pytest.approx(3e-4, rel=0.03)
    assert report["max_overlap_d50"] < 0.01 and report["chi1"] < 1e-3


THIRD_PARTY = '''
OVAL_PLUGIN = "shape.coin"
import numpy as np
from oval_core.api import ShapePlugin
from oval_core.registry import Registry

_circle = Registry().load("shape", "circle")


class Coin(ShapePlugin):
    """A circle under another name that makes its own pack columns."""
    name = "coin"
    kshape = 1
    dim = 2
    kernel_module = _circle.kernel_module
    rotation = "planar"
    dfile_columns = 3
    calls = 0

    def build(self, assembly):
        return _circle.build(assembly)

    def dfile_rows(self, data, positions, orient):
        return _circle.dfile_rows(data, positions, orient)

    def pack_columns(self, rng, mean_radius, aspect):
        Coin.calls += 1
        return mean_radius.reshape(-1, 1), np.zeros((mean_radius.size, 0))


plugin = Coin()
'''

ODD = """
OVAL_PLUGIN = "shape.odd"
from oval_core.api import ShapePlugin


class Odd(ShapePlugin):
    name = "odd"
    kshape = 9
    dim = 2

    def build(self, assembly):
        raise NotImplementedError


plugin = Odd()
"""


def test_third_party_shapes(tmp_path, monkeypatch):
    (tmp_path / "coin.py").write_text(textwrap.dedent(THIRD_PARTY))
    (tmp_path / "odd.py").write_text(textwrap.dedent(ODD))
    monkeypatch.setenv("OVAL_PLUGINS_PATH", str(tmp_path))
    assembly, report = pack("coin", 60, seed=1, friction=0.5)
    assert report["shape"] == "coin" and assembly.kshape == 1
    from oval_core.registry import Registry

    assert Registry().load("shape", "coin").calls >= 1
    with pytest.raises(PluginError, match="pack_columns"):
        pack("odd", 60)


def test_make_startfiles_is_a_thin_wrapper():
    text = (REPO / "samples" / "make_startfiles.py").read_text()
    assert "from oval_core.apps.pack import" in text and "njit" not in text


def test_a_named_shape_is_packed_into_a_dfile_that_names_it(tmp_path, monkeypatch):
    """A shape with no OVAL kshape: its pack is written with shape.<name> on
    line 1, and a shape whose D-file cannot hold it is refused before any
    compaction (its pack_columns never called)."""
    named = textwrap.dedent(THIRD_PARTY).replace('"shape.coin"', '"shape.token"')
    named = named.replace('name = "coin"', 'name = "token"').replace("kshape = 1", "kshape = 0")
    (tmp_path / "token.py").write_text(named)
    flat = named.replace('"shape.token"', '"shape.flat"').replace('name = "token"', 'name = "flat"')
    (tmp_path / "flat.py").write_text(flat.replace("dfile_columns = 3", "dfile_columns = 2"))
    monkeypatch.setenv("OVAL_PLUGINS_PATH", str(tmp_path))
    assembly, report = pack("token", 60, seed=1, friction=0.5)
    assert assembly.shape == "token" and report["shape"] == "token"
    out = tmp_path / "Dtoken"
    CliRunner().invoke(pack_command, ["--shape", "token", "-n", "60", "--seed", "1",
                                      "--friction", "0.5", "-o", str(out)])  # fmt: skip
    assert out.read_text().splitlines()[0] == "shape.token"
    from oval_core.registry import Registry

    assert read_dfile(out).shape == "token"
    flat_plugin = Registry().load("shape", "flat")
    with pytest.raises(PluginError, match="shape.flat: dfile_columns = 2 leaves no shape column"):
        pack("flat", 60, friction=0.5)
    assert flat_plugin.calls == 0
