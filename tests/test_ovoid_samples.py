"""OVAL's three ovoid samples (Table 5) read unchanged and give the void
ratios and coordination numbers the manual lists, from the contacts oval
finds at t = 0; a sphere scene imports nothing of the ovoid plugin."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import reference_startfile

from oval_core.formats.dfile import read_dfile
from oval_core.run import Run
from oval_core.scene import RunParameters, Scene, Segment

# file: (void ratio, coordination number) as Table 5 prints them
TABLE5 = {
    "DOblate_1800": (0.41520, 8.214),
    "DProlate_1800": (0.41223, 8.438),
    "DObProlate_1800": (0.41367, 8.351),
}


def ovoid_scene(assembly, **params):
    defaults = dict(algori=1, kn=1.0, kratio=1.0, frict=0.5, sep=0.4, pcrit=(0.0, 0.0, 0.0),
                    rho=1.0, dt=0.0, iupdtm=200)  # fmt: skip
    defaults.update(params)
    return Scene(name="test", params=RunParameters(**defaults),
                 segments=[Segment(igoal=70, finalv=10.0, ipts=5)], assembly=assembly,
                 plugins={"shape": "ovoid", "contact": "linear", "boundary": "periodic",
                          "control": "servo", "writers": []})  # fmt: skip


@pytest.mark.parametrize("name", sorted(TABLE5))
def test_void_ratio_and_coordination_to_table5_digits(name):
    run = Run(ovoid_scene(read_dfile(reference_startfile(name))))
    void_ratio, coordination = TABLE5[name]
    assert round(run.summary_start["void_ratio"], 5) == void_ratio
    assert round(run.summary_start["coordination"], 3) == coordination
    assert run.summary_start["overlap_ratio"] == pytest.approx(1.8e-4, rel=0.15)


def test_gamma_read_as_radians_is_not_a_packing():
    """§9.2.5 says γ1, γ2 are radians; read so, the oblate sample's axes are
    others and its particles overlap by more than half a radius: the
    degree reading is OVAL's."""
    from oval_core.errors import InputError

    assembly = read_dfile(reference_startfile("DOblate_1800"))
    assembly.orientations = np.degrees(assembly.orientations)  # build takes degrees
    with pytest.raises(InputError, match="not a valid packing"):
        Run(ovoid_scene(assembly))


def test_a_sphere_scene_imports_nothing_of_the_ovoid_plugin():
    code = (
        "import sys\n"
        "sys.path.insert(0, 'tests')\n"
        "from conftest import reference_startfile, scene\n"
        "from oval_core.formats.dfile import read_dfile\n"
        "from oval_core.run import Run\n"
        "run = Run(scene(read_dfile(reference_startfile('Dsphere_1800'))))\n"
        "run.kernel.evaluate\n"
        "print(sorted(m for m in sys.modules if 'ovoid' in m))\n"
    )
    reference_startfile("Dsphere_1800")
    root = str(Path(__file__).resolve().parents[1])
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=root)  # fmt: skip
    assert out.stdout.strip().splitlines()[-1] == "[]"
