"""OVAL's own sample assemblies (manual Table 5, §11) read unchanged and give
the void ratios, coordination numbers and overlaps the manual lists."""

import pytest
from conftest import reference_startfile, scene

from oval_core.formats.dfile import read_dfile
from oval_core.run import Run

# file: (void ratio, coordination number) as Table 5 prints them
TABLE5 = {
    "Dcircls_1002_2": (0.18042, 3.820),
    "Dcircls_4008_2": (0.17911, 3.813),
    "Dsphere_1800": (0.53583, 5.700),
}


@pytest.mark.parametrize("name", sorted(TABLE5))
def test_void_ratio_and_coordination_to_table5_digits(name):
    run = Run(scene(read_dfile(reference_startfile(name))))
    void_ratio, coordination = TABLE5[name]
    assert round(run.summary_start["void_ratio"], 5) == void_ratio
    assert round(run.summary_start["coordination"], 3) == coordination


def test_sphere_sample_reports_oval_screen_figures():
    """§11's screen output for Dsphere_1800, line for line: with dt = rho = 0
    the time step 1, advised maximum 1.25, mass 9.76563, and the assembly's
    figures."""
    from oval_plugins.writer_screen.screen import start_lines

    run = Run(scene(read_dfile(reference_startfile("Dsphere_1800")), dt=0.0, rho=0.0))
    lines = start_lines(run)
    for expected in [
        "Your time step is: 1.00000E+00",
        "The maximum advised time step is: 1.25000E+00",
        "The assigned particle mass is: 9.76563E+00",
        "Spherical, 3D particles",
        "Number of particles = 1800",
        "Initial void ratio = 0.535828",
        "Initial solids fraction = 0.651115",
        "Initial porosity = 0.348885",
        "Volume of the cell = 2.248245E+03",
        "Initial number of contacts = 5130",
        "Average ratio of overlap/diameter = 3.186E-04",
    ]:
        assert expected in lines


@pytest.mark.parametrize(("name", "overlap"), [("Dcircls_1002_2", 3.10e-4),
                                               ("Dcircls_4008_2", 3.19e-4)])  # fmt: skip
def test_dimensionless_overlap_of_the_disk_samples(name, overlap):
    run = Run(scene(read_dfile(reference_startfile(name))))
    assert run.summary_start["overlap_ratio"] == pytest.approx(overlap, abs=0.005e-4)
