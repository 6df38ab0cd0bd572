"""G-files (manual §8.2.13, §17) as HDF5: written at segments with iplot = 1, read back."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest

from oval_core.api import (
    Graph,
    Run,
    RunParameters,
    Scene,
    Segment,
    contact_table,
    hookimpl,
    particle_graph,
    read_dfile,
)
from oval_core.testing import WriterSpec, parametrize_with_checks
from oval_plugins.writer_gfile import GFILE_FORMAT, gfile_name, read_gfile, write_gfile
from oval_plugins.writer_gfile import plugin as gfile_plugin

STARTFILES = Path(__file__).resolve().parents[3].parent / "shared" / "reference" / "startfiles"


def startfile(name: str) -> Path:
    path = STARTFILES / name
    if not path.exists():
        pytest.skip(f"{path} is not available (../shared absent)")
    return path


def make_scene(assembly, segments) -> Scene:
    params = RunParameters(algori=1, kn=1.0, kratio=1.0, frict=0.5, sep=0.4, rho=0.0, dt=0.0)
    shape = {1: "circle", 4: "sphere"}[assembly.kshape]
    return Scene(name="test", params=params, segments=list(segments), assembly=assembly,
                 plugins={"shape": shape, "contact": "linear", "boundary": "periodic",
                          "control": "servo", "writers": ["gfile"]})  # fmt: skip


class Capture:
    def __init__(self) -> None:
        self.states = {}

    @hookimpl
    def oval_segment_start(self, run, segment, index):
        self.states[index] = {
            "table": contact_table(run),
            "pos": run.pos.copy(),
            "orient": run.orient.copy(),
            "vel": run.vel.copy(),
            "F": run.F.copy(),
            "stress": run.macro()["stress"],
            "acc": run.acc.copy(),
            "hist": run.hist.copy(),
            "d50": run.d50(),
            "graph": particle_graph(run) if run.dim == 2 else None,
        }


@pytest.fixture(scope="module")
def circles(tmp_path_factory):
    out = tmp_path_factory.mktemp("g")
    segments = [
        Segment(igoal=70, finalv=5.0, ipts=5, imicro=1, iplot=1),
        Segment(icontr="000000", defrat=(0.0, -1e-4, 0.0, 0.0, 0.0, 0.0), igoal=70,
                finalv=20.0, ipts=10, imicro=1),
        Segment(igoal=70, finalv=2.0, ipts=2, iplot=1),
    ]  # fmt: skip
    run = Run(make_scene(read_dfile(startfile("Dcircls_1002_2")), segments), out_dir=out)
    capture = Capture()
    run.registry.manager.register(capture, name="test.capture")
    run.run()
    return out, capture.states, run


def test_gfiles_only_at_segments_with_iplot(circles):
    out, _, _ = circles
    gfiles = sorted(p.name for p in out.iterdir() if p.name.startswith("G"))
    assert gfiles == ["G001test.h5", "G003test.h5"]
    assert gfile_name(12, "Load") == "G012Load.h5"


def test_gfile_round_trip(circles):
    out, states, run = circles
    for index in (1, 3):
        data = read_gfile(out / gfile_name(index, "test"))
        state = states[index]
        attrs = data["attrs"]
        assert attrs["file"] == GFILE_FORMAT
        assert (attrs["dim"], attrs["n"], attrs["shape"], attrs["kshape"]) == (2, 1002, "circle", 1)
        assert attrs["segment"] == index
        assert attrs["d50"] == state["d50"]
        particles = data["particles"]
        np.testing.assert_array_equal(particles["pos"], state["pos"])
        np.testing.assert_array_equal(particles["orient"], state["orient"])
        np.testing.assert_array_equal(particles["vel"], state["vel"])
        np.testing.assert_array_equal(particles["shape_params"], run.params_block)
        np.testing.assert_array_equal(particles["fb_columns"][:, 0], run.radius)
        contacts, table = data["contacts"], state["table"]
        for key in ("i", "j", "shift", "branch", "normal", "fn", "ft", "arm_i", "sliding"):
            np.testing.assert_array_equal(contacts[key], table[key], err_msg=key)
        assert contacts["sliding"].dtype == bool
        np.testing.assert_array_equal(contacts["hist"], state["hist"][table["entry"]])
        np.testing.assert_array_equal(data["cell"]["F"], state["F"])
        np.testing.assert_array_equal(data["cell"]["stress"], state["stress"])
        np.testing.assert_array_equal(data["cell"]["H"], state["F"] @ run.H0)
        np.testing.assert_array_equal(data["energy"]["acc"], state["acc"])
        assert data["energy"]["slidet"] == pytest.approx(state["acc"][2] / run.V0)
        graph = Graph.from_arrays(data["graph"])
        assert graph.euler_characteristic() == 0
        np.testing.assert_array_equal(graph.f1, state["graph"].f1)
        np.testing.assert_array_equal(graph.p2, state["graph"].p2)
        np.testing.assert_array_equal(graph.hv, state["graph"].hv)
        assert data["graph"]["attrs"]["n_faces"] == state["graph"].n_faces
        fabric = data["fabric"]
        assert np.trace(fabric["A"]) == pytest.approx(1.0)


def test_two_gfiles_give_rates(circles):
    """What a rate plot does (manual eq. 15–16): difference two G-files."""
    out, _, _ = circles
    first = read_gfile(out / "G001test.h5")
    second = read_gfile(out / "G003test.h5")
    F1, F2 = first["cell"]["F"], second["cell"]["F"]
    L = (F2 - F1) @ np.linalg.inv(F1)
    assert np.linalg.norm(L) == pytest.approx(20 * 1e-4, rel=1e-9)
    move = second["particles"]["pos"] - first["particles"]["pos"]
    assert np.all(np.isfinite(move)) and np.abs(move).max() > 0


def test_3d_gfile(tmp_path):
    segments = [Segment(igoal=70, finalv=2.0, ipts=2)]
    run = Run(make_scene(read_dfile(startfile("Dsphere_1800")), segments), out_dir=tmp_path)
    path = write_gfile(run, 4)
    assert path.name == "G004test.h5"
    data = read_gfile(path)
    assert "graph" not in data
    assert data["attrs"]["dim"] == 3
    np.testing.assert_array_equal(data["particles"]["pos"], run.pos)
    np.testing.assert_allclose(data["particles"]["rotation_vector"], 0.0)
    assert data["contacts"]["i"].size == run.contacts().size


def test_read_gfile_rejects_other_files(tmp_path):
    path = tmp_path / "x.h5"
    with h5py.File(path, "w") as handle:
        handle.attrs["file"] = "something"
    with pytest.raises(ValueError, match="not an oval G-file"):
        read_gfile(path)


def test_plugin_object_is_what_the_registry_loads_and_its_hooks_match_the_specs():
    """The registry's ``writer.gfile`` is this object, and pluggy accepts its
    hook implementations against oval_core/hookspecs.py (a misspelt hook or
    argument name is refused)."""
    import pluggy

    from oval_core import hookspecs
    from oval_core.registry import Registry
    from oval_plugins.writer_gfile import plugin

    assert Registry().load("writer", "gfile") is plugin
    manager = pluggy.PluginManager("oval")
    manager.add_hookspecs(hookspecs)
    manager.register(plugin, name="writer.gfile")
    manager.check_pending()
    assert manager.get_hookcallers(plugin)


# ------------------------------------------------------------ conformance
@parametrize_with_checks(
    [WriterSpec(gfile_plugin, files=("G*.h5",), read=read_gfile, segment={"iplot": 1})]
)
def test_conformance(spec, check):
    """The kit's writer checks: a G-file per iplot segment, each read back,
    none left half-written by a run stopped by an error."""
    check(spec)
