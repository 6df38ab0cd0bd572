"""``ixact`` (change log §22.8, "exactly integrating the kinetics of ovoid
particles"). No RunFile line holds it (§8 lists none), so a scene gives it as
``[plugin_params."shape.ovoid"] ixact``. oval has only the exact integrator
(``rotate_ovoid``): ixact = 1 is honoured as it is, ixact = 0 is read,
warned of the way oval warns of every field it reads but does not act on, and
changes nothing; any other value is refused naming the field; a sphere scene
that gives it is told the ovoid plugin is not selected."""

import numpy as np
import pytest

from oval_core.api import Assembly, InputError, RunParameters, Scene, Segment
from oval_core.formats.dfile import write_dfile
from oval_core.formats.toml_scene import read_scene_toml
from oval_core.run import Run

NOT_ACTED_ON = "which oval reads but does not act on; it is ignored"


def two_ovoids() -> Assembly:
    return Assembly(kshape=5, dim=3, xcell=np.eye(3) * 4.0,
                    shape_params=np.array([[0.5, 1.6], [0.5, 0.65]]),
                    positions=np.array([[1.0, 2.0, 2.0], [2.05, 2.2, 2.1]]),
                    orientations=np.array([[60.0, 20.0], [120.0, -70.0]]), beta=45.0,
                    source="<test>")  # fmt: skip


def scene(plugin_params, shape="ovoid", assembly=None) -> Scene:
    params = RunParameters(algori=1, kn=1.0, kratio=1.0, frict=0.5, sep=0.4,
                           pcrit=(0.0, 0.0, 0.0), rho=1.0, dt=0.0, iupdtm=200)  # fmt: skip
    return Scene(name="ixact", params=params, segments=[Segment(igoal=70, finalv=50.0, ipts=5)],
                 assembly=assembly or two_ovoids(), plugin_params=plugin_params,
                 plugins={"shape": shape, "contact": "linear", "boundary": "periodic",
                          "control": "servo", "writers": []})  # fmt: skip


def ran(plugin_params):
    run = Run(scene(plugin_params))
    run.vel[0] = [1e-3, 0.0, 0.0]
    run.omega[0] = [0.0, 1e-3, 2e-3]
    run.run()
    return run


def test_every_value_runs_the_one_exact_integrator():
    exact, zero, absent = ran({"shape.ovoid": {"ixact": 1}}), ran({"shape.ovoid": {"ixact": 0}}), ran({})
    assert exact.shape.rotation == "oval_plugins.shape_ovoid.rotation:rotate_ovoid"
    for other in (zero, absent):
        for name in ("pos", "vel", "orient", "omega"):
            assert np.array_equal(getattr(exact, name), getattr(other, name))
    assert not [w for w in exact.warnings + absent.warnings if "ixact" in w]
    said = [w for w in zero.warnings if "ixact" in w]
    assert len(said) == 1 and NOT_ACTED_ON in said[0] and "exactly" in said[0]
    # the start summary the screen prints holds it
    assert said[0] in zero.summary_start["warnings"]


@pytest.mark.parametrize("value", [2, -1, 0.5, True])
def test_other_values_are_refused_naming_the_field(value):
    with pytest.raises(InputError, match="0 or 1") as caught:
        Run(scene({"shape.ovoid": {"ixact": value}}))
    assert 'plugin_params."shape.ovoid".ixact' in str(caught.value)


def test_a_sphere_scene_is_told_it_does_not_select_the_ovoids():
    spheres = Assembly(kshape=4, dim=3, xcell=np.eye(3) * 100.0,
                       shape_params=np.array([[0.5], [0.6]]),
                       positions=np.array([[10.0, 50.0, 50.0], [30.0, 50.0, 50.0]]),
                       orientations=np.zeros((2, 0)), source="<test>")  # fmt: skip
    run = Run(scene({"shape.ovoid": {"ixact": 1}}, shape="sphere", assembly=spheres))
    assert any('"shape.ovoid" is ignored: this run does not select' in w for w in run.warnings)


def test_a_toml_scene_gives_it(tmp_path):
    write_dfile(tmp_path / "Dtwo", two_ovoids())
    (tmp_path / "two.toml").write_text(
        'startfile = "Dtwo"\n[plugins]\nshape = "ovoid"\n'
        "[[segment]]\nigoal = 70\nfinalv = 5.0\n"
        '[plugin_params."shape.ovoid"]\nixact = 0\n', encoding="utf-8")  # fmt: skip
    loaded = read_scene_toml(tmp_path / "two.toml")
    assert loaded.plugin_params == {"shape.ovoid": {"ixact": 0}}
