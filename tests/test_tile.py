"""``oval tile``: periodic images of a dense assembly are a dense assembly with
the same void ratio, coordination number and overlaps (issue "Speed", item 3)."""

from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import disks, scene

from oval_core.apps.tile import parse_counts, tile_assembly
from oval_core.cli import main
from oval_core.errors import InputError
from oval_core.formats.dfile import read_dfile
from oval_core.run import Run

SAMPLES = Path(__file__).resolve().parent.parent / "samples" / "startfiles"


def _start_figures(assembly):
    summary = Run(scene(assembly)).summary_start
    return summary["void_ratio"], summary["coordination"], summary["overlap_ratio"]


@pytest.mark.parametrize(("name", "times"), [("Dcircles_1000", "2x3"), ("Dspheres_1800", "2x1x2")])
def test_tiled_sample_keeps_its_table5_figures(tmp_path, name, times):
    small = read_dfile(f"{SAMPLES}/{name}")
    out = tmp_path / "tiled"
    args = ["tile", f"{SAMPLES}/{name}", "--times", times, "-o", str(out)]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 0, result.output
    big = read_dfile(out)
    images = int(np.prod([int(t) for t in times.split("x")]))
    assert big.n == images * small.n
    before, after = _start_figures(small), _start_figures(big)
    assert after == pytest.approx(before, rel=1e-9)


def test_a_sheared_cell_tiles_along_its_edge_vectors():
    """Two disks touching across the sheared boundary of a 1 × 1 cell with
    offset 0.3: each image of the pair must still touch, so the 3 × 2 tiling
    has exactly six times the contacts of the one cell."""
    cell = np.array([[1.0, 0.3, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    # particle 1 touches the image of particle 0 shifted by the second edge (0.3, 1)
    one = disks([0.26, 0.26], [[0.2, 0.1, 0.0], [0.5, 0.6, 0.0]], cell)
    tiled = tile_assembly(one, (3, 2, 1))
    np.testing.assert_allclose(tiled.xcell[:2, :2], [[3.0, 0.6], [0.0, 2.0]])
    contacts_one = Run(scene(one)).n_contacts
    contacts_tiled = Run(scene(tiled)).n_contacts
    assert contacts_one > 0
    assert contacts_tiled == 6 * contacts_one


@pytest.mark.parametrize(("text", "dim"), [("2x2", 3), ("2x0", 2), ("axb", 2), ("2x2x2", 2)])
def test_bad_counts_are_refused_with_what_was_expected(text, dim):
    with pytest.raises(InputError, match="--times"):
        parse_counts(text, dim)
