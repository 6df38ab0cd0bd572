"""``oval plot``: the command, its refusals, the legacy ConfigFile, output formats,
third-party plot types, and rendering in a browser (manual §15–21)."""

from __future__ import annotations

import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from oval_core.cli import main
from oval_core.errors import InputError
from oval_core.plotting.framework import (
    BUILTIN_TYPES,
    OPTION_FLAGS,
    ConfigFile,
    build_options,
    format_config,
    make_plot,
    plot_command,
    read_config,
    resolve_type,
)

REPO = Path(__file__).resolve().parents[1]
SAMPLE_CONFIG = REPO / "samples" / "plot" / "ConfigFile"
SVG = "{http://www.w3.org/2000/svg}"
STATUS = ("part_posn", "graph", "contact_forc", "contact_stress")

#: a value for each option flag of Table 7 (as the command line spells them)
OPTION_ARGS = {
    "ilabel": ["--labels"],
    "idef": ["--idef", "1"],
    "inorm": ["--inorm", "2"],
    "ifiltr": ["--ifiltr", "3"],
    "ialin": ["--ialin", "1"],
    "ielast": ["--ielast", "2", "--istran", "2"],
    "sign": ["--sign", "positive"],
    "motion": ["--motion", "rolling"],
    "threshold": ["--threshold", "1.5"],
}


@pytest.fixture(scope="session")
def gfiles(tmp_path_factory):
    from oval_plugins.plot_types.sample import sample_gfiles

    return sample_gfiles(tmp_path_factory.getbasetemp() / "plot-gfiles")


def files(name, gfiles, n=None):
    n = n or (1 if name in STATUS else 2)
    return [str(gfiles[k]) for k in ("A", "B", "C")[:n]]


def invoke(*args):
    return CliRunner().invoke(main, ["plot", *map(str, args)])


# ------------------------------------------------------------------ the command
def test_command_writes_prefix_name_svg(gfiles, tmp_path):
    result = invoke("--type", "cell_def", *files("cell_def", gfiles), "-o", tmp_path / "run")
    assert result.exit_code == 0, result.output
    out = tmp_path / "run_cell_def.svg"
    assert f"Output file: {out}" in result.output
    assert ET.parse(out).getroot().tag == f"{SVG}svg"
    # by ktype number; the default prefix is the first G-file's stem, in the current folder
    result = CliRunner().invoke(plot_command, ["--type", "13", *files("cell_def", gfiles)])
    assert result.exit_code == 0, result.output
    assert Path(f"{Path(gfiles['A']).stem}_cell_def.svg").exists()


def test_unknown_type_is_refused(gfiles):
    for name in ("no_such_plot", "14", "99"):
        result = invoke("--type", name, gfiles["A"])
        assert result.exit_code == 2
        assert "plot type" in result.output and "part_posn (1)" in result.output or (
            "ktype" in result.output)  # fmt: skip


@pytest.mark.parametrize("name", list(BUILTIN_TYPES.values()))
def test_wrong_number_of_gfiles_is_refused(gfiles, name):
    plugin = resolve_type(name)
    wrong = [1, 2, 3]
    wrong.remove(plugin.n_gfiles)
    for n in wrong:
        result = invoke("--type", name, *files(name, gfiles, n))
        assert result.exit_code == 2, (n, result.output)
        line = result.output.strip()
        assert "\n" not in line and f"plot type {name} (ktype {plugin.ktype}) needs" in line
        assert ("1 G-file" in line) == (plugin.n_gfiles == 1)
    if "ielast" in plugin.options:
        result = invoke("--type", name, *files(name, gfiles, 2), "--ielast", "1", "--istran", "2")
        assert result.exit_code == 2 and "3 G-files" in result.output


@pytest.mark.parametrize("name", list(BUILTIN_TYPES.values()))
def test_options_not_applicable_are_refused(gfiles, name):
    """Table 7: NA (and –) options are refused with the type's own options listed."""
    plugin = resolve_type(name)
    for option, args in OPTION_ARGS.items():
        if option in plugin.options:
            continue
        n = 3 if option == "ielast" else None
        result = invoke("--type", name, *files(name, gfiles, n), *args)
        assert result.exit_code == 2, (option, result.output)
        assert f"does not take {OPTION_FLAGS[option]}" in result.output, result.output


def test_table7_options(gfiles):
    """The options each type takes are Table 7's (✓ and ○), plus oval's additions."""
    expected = {
        "part_posn": {"ilabel"}, "graph": {"ilabel"}, "contact_forc": {"inorm"},
        "contact_stress": {"inorm", "ifiltr", "ialin"}, "part_move": {"idef", "ielast"},
        "part_rotat": {"ilabel", "idef", "ielast", "sign"}, "move_rotat": {"idef", "ielast"},
        "cell_def": {"ilabel", "idef", "inorm", "ifiltr", "ialin", "ielast", "sign"},
        "contact_move": {"idef", "inorm", "ielast", "motion"},
        "contact_def": {"idef", "inorm", "ifiltr", "ialin"},
        "contact_dforc": {"idef", "inorm"}, "contact_dstres": {"inorm", "ifiltr", "ialin"},
        "contact_slip": {"inorm"}, "contact_dis": {"inorm"},
        "cell_rotat": {"ilabel", "ielast", "sign"}, "cell_rotgrad": {"ilabel", "ielast"},
        "contact_disloc": {"idef", "ielast", "threshold"},
    }  # fmt: skip
    for name, options in expected.items():
        assert set(resolve_type(name).options) == options, name


@pytest.mark.parametrize("args,message", [
    (["--type", "contact_stress", "--ifiltr", "8"], "--ifiltr is 1..7"),
    (["--type", "contact_dstres", "--ifiltr", "9"], "--ifiltr is 1..7"),
    (["--type", "cell_def", "--ifiltr", "10"], "--ifiltr is 1..9"),
    (["--type", "cell_def", "--ifiltr", "4"], "needs the slip angle: --beta"),
    (["--type", "contact_def", "--ifiltr", "right-slip"], "--beta"),
    (["--type", "cell_def", "--ifiltr", "7"], "--phi"),
    (["--type", "cell_def", "--beta", "30"], "--beta is the slip angle"),
    (["--type", "cell_def", "--ifiltr", "3", "--phi", "1", "0", "0", "1"], "--phi gives"),
    (["--type", "cell_def", "--ifiltr", "sideways"], "--ifiltr sideways"),
    (["--type", "cell_def", "--idef", "2"], "--idef 2"),
    (["--type", "cell_def", "--inorm", "sideways"], "--inorm"),
    (["--type", "contact_dis", "--inorm", "1"], "tangential direction only"),
    (["--type", "contact_move", "--motion", "rolling", "--inorm", "normal"], "no normal part"),
    (["--type", "part_move", "--ncopy", "2", "1", "--subset", "0", ".5", "0", ".5"],
     "cannot be tiled"),
    (["--type", "part_move", "--subset", "0.5", "0.2", "0", "1"], "--subset"),
    (["--type", "part_move", "--vivid", "0"], "--vivid must be > 0"),
    (["--type", "contact_disloc", "--threshold", "-1"], "--threshold"),
])  # fmt: skip
def test_refused_combinations(gfiles, args, message):
    name = args[1]
    result = invoke(*args, *files(name, gfiles))
    assert result.exit_code == 2, result.output
    assert message in result.output
    assert result.output.startswith("oval: error:") and result.output.count("\n") == 1


def test_ielast_needs_istran_and_three_files(gfiles, tmp_path):
    result = invoke("--type", "part_move", *files("part_move", gfiles, 3), "--ielast", "1")
    assert result.exit_code == 2 and "--istran" in result.output
    result = invoke("--type", "part_move", *files("part_move", gfiles, 3), "--ielast", "inelastic",
                    "--istran", "2", "-o", tmp_path / "x")  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "inelastic" in (tmp_path / "x_part_move.svg").read_text()


def test_bad_gfiles_are_refused(gfiles, tmp_path):
    text = tmp_path / "notes.txt"
    text.write_text("not hdf5")
    for path, message in ((text, "not a readable G-file"), (tmp_path / "nope.h5", "not found")):
        result = invoke("--type", "part_posn", path)
        assert result.exit_code == 2 and message in result.output
    result = invoke("--type", "part_move", gfiles["B"], gfiles["A"])
    assert result.exit_code == 2 and "time order" in result.output


# ------------------------------------------------------------------ ConfigFile
def test_sample_configfile_parses():
    cfg = read_config(SAMPLE_CONFIG)
    assert cfg.title.startswith("Prototype ConfigFile")
    assert (cfg.path, cfg.iform, cfg.ipaper, cfg.iheadr, cfg.iscal1, cfg.iscal2) == (
        "results", 1, 1, 1, 1, 1)  # fmt: skip
    assert (cfg.icircl, cfg.iarrow, cfg.ilabel, cfg.ifont, cfg.jfont, cfg.istran) == (
        0, 1, 0, 10, 0, 2)  # fmt: skip
    assert (cfg.ncopy1, cfg.ncopy2, cfg.iplast, cfg.isub) == (1, 1, 0, 0)
    assert (cfg.vivid, cfg.mheight, cfg.mwidth, cfg.sclwid) == (1.0, 1000.0, 1000.0, 0.0)
    assert (cfg.x1min, cfg.x1max, cfg.x2min, cfg.x2max) == (0.0, 1.0, 0.0, 1.0)
    assert len(SAMPLE_CONFIG.read_text().splitlines()) == 25


def test_configfile_round_trip(tmp_path):
    cfg = ConfigFile(title="t", path="out", ipaper=2, istran=3, ncopy1=2, vivid=1.5, isub=1,
                     x1min=0.1, x1max=0.4, sclwid=2.5)  # fmt: skip
    path = tmp_path / "ConfigFile"
    path.write_text(format_config(cfg))
    again = read_config(path)
    again.source = None
    assert again == cfg


@pytest.mark.parametrize("line,text,field,message", [
    (4, "7               : ipaper", "ipaper", "0 (special), 1 (US letter) or 2 (A4)"),
    (11, "13              : ifont", "ifont", "10, 11 or 12"),
    (12, "x               : jfont", "jfont", "expected an integer"),
    (14, "                : ncopy(1)", "ncopy(1)", "blank field"),
    (18, "0.              : vivid", "vivid", "a number > 0"),
    (18, "fast            : vivid", "vivid", "expected a real number"),
    (3, "0               : iform", "iform", "1 or 2 (graphics"),
    (2, "  results       : apath", "path", "column 1"),
    (25, "-1.             : sclwid", "sclwid", ">= 0"),
])  # fmt: skip
def test_malformed_configfile_is_refused_naming_line_and_field(tmp_path, line, text, field,
                                                               message):  # fmt: skip
    lines = SAMPLE_CONFIG.read_text().splitlines()
    lines[line - 1] = text
    path = tmp_path / "ConfigFile"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError) as error:
        read_config(path)
    assert (error.value.line, error.value.field) == (line, field)
    assert message in str(error.value) and str(path) in str(error.value)


def test_short_configfile_and_subset_window(tmp_path):
    lines = SAMPLE_CONFIG.read_text().splitlines()
    path = tmp_path / "ConfigFile"
    path.write_text("\n".join(lines[:10]) + "\n")
    with pytest.raises(InputError, match="25 lines") as error:
        read_config(path)
    assert error.value.line == 11
    path.write_text("\n".join(lines[:24]) + "\n")  # before OVALPLOT 0.4: no sclwid
    assert read_config(path).sclwid == 0.0
    lines[16] = "1               : isub"
    lines[20] = "0.6             : x1min"
    lines[21] = "0.4             : x1max"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match="x1min < x1max") as error:
        read_config(path)
    assert error.value.line == 21


def test_config_sets_the_layout_and_flags_override(gfiles, tmp_path):
    lines = SAMPLE_CONFIG.read_text().splitlines()
    lines[1] = f"{tmp_path / 'results'}     : apath"
    lines[13] = "2               : ncopy(1)"
    path = tmp_path / "ConfigFile"
    path.write_text("\n".join(lines) + "\n")
    result = invoke("--type", "graph", "--config", path, gfiles["A"], "-o", "dummy")
    assert result.exit_code == 0, result.output
    out = tmp_path / "results" / "dummy_graph.svg"  # the ConfigFile's path (§16.2)
    root = ET.parse(out).getroot()
    assert root.get("width") == "612.0pt"  # ipaper = 1
    assert "strain 22" in out.read_text()  # istran = 2
    assert len([u for u in root.iter(f"{SVG}use")]) > 0
    result = invoke("--type", "graph", "--config", path, gfiles["A"], "-o", tmp_path / "flag",
                    "--paper", "a4", "--no-headers")  # fmt: skip
    root = ET.parse(tmp_path / "flag_graph.svg").getroot()
    assert root.get("width") == "595.28pt"
    assert "header-left" not in {e.get("id") for e in root.iter()}
    # iplast = 1 in the ConfigFile asks for three G-files where ielast applies
    lines[15] = "1               : iplast"
    path.write_text("\n".join(lines) + "\n")
    result = invoke("--type", "part_move", "--config", path, *files("part_move", gfiles))
    assert result.exit_code == 2 and "3 G-files" in result.output
    result = invoke("--type", "graph", "--config", path, gfiles["A"], "-o", tmp_path / "g")
    assert result.exit_code == 0  # ignored where it does not apply


def test_fonts_and_labels(gfiles, tmp_path):
    opts = build_options(ilabel=True, ifont=12, jfont=2)
    out = make_plot("part_posn", files("part_posn", gfiles), opts, prefix=str(tmp_path / "f"))
    root = ET.parse(out).getroot()
    labels = next(g for g in root.iter(f"{SVG}g") if g.get("id") == "layer-particle-labels")
    assert labels.get("font-size") == "10.0"  # footnotesize of a 12 pt base (§16.12)
    assert len(labels) == 1000


# ------------------------------------------------------------------ formats
def test_png_and_pdf(gfiles, tmp_path):
    pytest.importorskip("cairosvg")
    args = ["--type", "part_posn", gfiles["A"], "--subset", "0", "0.3", "0", "0.3"]
    result = invoke(*args, "--format", "png", "-o", tmp_path / "a")
    assert result.exit_code == 0, result.output
    assert (tmp_path / "a_part_posn.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    result = invoke(*args, "--format", "pdf", "-o", tmp_path / "a")
    assert (tmp_path / "a_part_posn.pdf").read_bytes()[:5] == b"%PDF-"


def test_missing_cairosvg_is_a_clear_error(gfiles, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "cairosvg", None)  # import fails
    result = invoke("--type", "part_posn", gfiles["A"], "--format", "png", "-o", tmp_path / "a")
    assert result.exit_code == 2
    assert "needs cairosvg" in result.output and "oval[plot]" in result.output


# ------------------------------------------------------------------ plugins
THIRD_PARTY = '''\
"""A third-party plot type: particles shaded by their number of contacts."""

import numpy as np

from oval_core.plotting.framework import PlotType

OVAL_PLUGIN = "plot.coordination"


class Coordination(PlotType):
    name = "coordination"
    ktype = 42
    title = "Contacts per particle"
    n_gfiles = 1
    options = frozenset({"ilabel"})

    def draw(self, ctx):
        state = ctx.ref
        counts = np.bincount(np.concatenate([state.contacts.i, state.contacts.j]),
                             minlength=state.n).astype(float)
        fills, vmax = ctx.colour_fills(counts - counts.mean())
        group = ctx.canvas.layer("particles")
        ctx.canvas.particles(group, state, np.arange(state.n), fill=fills, values=counts)
        ctx.canvas.colour_scale(vmax, "contacts - mean")


plugin = Coordination()
'''


def test_third_party_plot_type(gfiles, tmp_path, monkeypatch):
    folder = tmp_path / "plugins"
    folder.mkdir()
    (folder / "coordination.py").write_text(THIRD_PARTY)
    monkeypatch.setenv("OVAL_PLUGINS_PATH", str(folder))
    for key in ("coordination", "42"):
        result = invoke("--type", key, gfiles["A"], "-o", tmp_path / key)
        assert result.exit_code == 0, result.output
        root = ET.parse(tmp_path / f"{key}_coordination.svg").getroot()
        layer = next(g for g in root.iter(f"{SVG}g") if g.get("id") == "layer-particles")
        assert len(layer) == 1000
    result = invoke("--type", "coordination", gfiles["A"], "--idef", "1")
    assert result.exit_code == 2 and "does not take --idef" in result.output


def test_only_the_selected_type_is_imported(gfiles, tmp_path):
    code = (
        "import sys\n"
        "from oval_core.plotting.framework import build_options, make_plot\n"
        f"make_plot('cell_def', [{str(gfiles['A'])!r}, {str(gfiles['B'])!r}], build_options(),"
        f" prefix={str(tmp_path / 'x')!r})\n"
        "print(sorted(m for m in sys.modules if m.startswith('oval_plugins.plot_types.')))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "['oval_plugins.plot_types.cell_def']"
    # and the command line imports no plotting machinery to start
    code = "import sys, oval_core.cli; print([m for m in ('svgwrite', 'h5py') if m in sys.modules])"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "svgwrite" not in out.stdout


# ------------------------------------------------------------------ in a browser
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.mark.skipif(CHROMIUM is None, reason="headless Chromium is not installed")
def test_every_type_renders_in_chromium(gfiles, tmp_path):
    """One plot of each type, shown by headless Chromium side by side in one page: each
    appears at its declared size (the cell outline where the SVG puts it) with ink in
    its plot box."""
    Image = pytest.importorskip("PIL.Image", reason="Pillow reads the screenshot")

    px = 96.0 / 72.0  # CSS pixels per pt
    slots, x, y, row_h, page_w = [], 0.0, 0.0, 0.0, 0.0
    for k, name in enumerate(BUILTIN_TYPES.values()):
        out = make_plot(name, files(name, gfiles), build_options(istran=2),
                        prefix=str(tmp_path / "c"))  # fmt: skip
        root = ET.parse(out).getroot()
        w, h = (float(root.get(key)[:-2]) * px for key in ("width", "height"))
        outline = next(e for e in root.iter(f"{SVG}polygon") if e.get("id") == "cell-outline")
        corners = np.array([tuple(map(float, p.split(","))) for p in
                            outline.get("points").split()]) * px  # fmt: skip
        if k and k % 6 == 0:
            x, y, row_h = 0.0, y + row_h + 10, 0.0
        slots.append((name, out, x, y, w, h, corners))
        x += w + 10
        row_h = max(row_h, h)
        page_w = max(page_w, x)
    page_h = y + row_h
    html = tmp_path / "all.html"
    html.write_text("<html><body style='margin:0;background:white'>" + "".join(
        f"<img src='{out.name}' style='position:absolute;left:{x}px;top:{y}px'>"
        for _, out, x, y, *_ in slots) + "</body></html>")  # fmt: skip
    shot = tmp_path / "all.png"
    subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                    f"--window-size={int(page_w) + 1},{int(page_h) + 1}",
                    f"--screenshot={shot}", html.as_uri()],
                   capture_output=True, timeout=120, check=True)  # fmt: skip
    image = np.asarray(Image.open(shot).convert("L"), dtype=float)
    assert image.shape == (int(page_h) + 1, int(page_w) + 1)
    for name, _, x, y, w, h, corners in slots:
        lo, hi = corners.min(axis=0), corners.max(axis=0)
        box = image[
            int(y + lo[1]) + 2 : int(y + hi[1]) - 2, int(x + lo[0]) + 2 : int(x + hi[0]) - 2
        ]
        ink = float(np.mean(box < 200))
        assert 0.02 < ink < 0.98, (name, ink)
        # the black cell outline sits where the SVG draws it (its declared size)
        for col in (lo[0], hi[0]):
            strip = image[
                int(y + lo[1]) + 5 : int(y + hi[1]) - 5, int(x + col) - 1 : int(x + col) + 2
            ]
            assert np.mean(strip.min(axis=1) < 128) > 0.95, name
        # nothing is drawn outside the slot's declared size
        right = image[int(y) : int(y + h) - 1, int(x + w) + 2 : int(x + w) + 8]
        assert right.size == 0 or right.min() > 250, name
