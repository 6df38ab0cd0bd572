"""contact.linear_viscoelastic in a run's G-files: a packed sample sheared
with the model writes G-files that read back to the run's state (contacts,
forces, the model's tangential history) and plot.

oval finds the plugin by its entry point once the distribution is installed;
from a plain checkout this test points ``$OVAL_PLUGINS_PATH`` at a manifest
naming the same object instead.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

if importlib.util.find_spec("oval_contact_viscoelastic") is None:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import oval_core.api as oval  # noqa: E402
from oval_core.api import Scene, Segment  # noqa: E402

KEY = "contact.linear_viscoelastic"


@pytest.fixture(scope="module")
def found(tmp_path_factory):
    """Make sure oval finds the model: by its entry point, or by a manifest."""
    if KEY in oval.find_plugins():
        yield
        return
    folder = tmp_path_factory.mktemp("plugins.d")
    (folder / "viscoelastic.toml").write_text(
        f'[plugin]\nname = "{KEY}"\ntarget = "oval_contact_viscoelastic:plugin"\n'
    )
    patch = pytest.MonkeyPatch()
    patch.setenv("OVAL_PLUGINS_PATH", str(folder))
    yield
    patch.undo()


class Snapshots:
    """The state at the start of every plotted segment, as its G-file records it."""

    def __init__(self) -> None:
        self.taken = []

    @oval.hookimpl
    def oval_segment_start(self, run, segment, index):
        if segment.iplot:
            self.taken.append(oval.snapshot(run))


def test_g_files_read_back_to_the_run_and_plot(found, tmp_path):
    packed = oval.pack("circle", 60, seed=2)
    shear = (0.0, 0.0, 0.0, 2e-5, 0.0, 0.0)
    segments = [Segment(igoal=70, finalv=10.0, ipts=5, iplot=1),
                Segment(icontr="000000", defrat=shear, igoal=70, finalv=100.0, ipts=20),
                Segment(igoal=70, finalv=5.0, ipts=5, iplot=1)]  # fmt: skip
    scene = Scene.new(packed, segments, name="shearg", kn=1.0, kratio=1.0, frict=0.5,
                      pcrit=(0.05, 0.05, 0.0))  # fmt: skip
    scene.use(KEY, zeta=0.2)
    scene.plugins["writers"] = ["bfile", "gfile"]
    run = oval.Run(scene, out_dir=tmp_path)
    seen = Snapshots()
    run.registry.manager.register(seen, name="test.snapshots")
    run.run()
    result = oval.read(tmp_path)
    assert len(result.gfiles) == len(seen.taken) == 2
    for k, taken in enumerate(seen.taken):
        snap = result.snapshot(k)
        assert snap.attrs["segment"] == taken["attrs"]["segment"]
        for key in ("i", "j", "shift", "fn", "ft", "normal", "branch", "hist"):
            assert np.array_equal(snap.contacts[key], taken["contacts"][key]), key
        assert np.array_equal(snap.particles["pos"], taken["particles"]["pos"])
    sheared = result.snapshot(1).contacts
    assert sheared["fn"].size > 60 and np.all(sheared["fn"] >= 0.0)  # no tension
    # the model's tangential springs carry the shear
    assert np.abs(sheared["hist"][:, :3]).max() > 0.0
    svg = oval.plot(result.gfiles[1], "contact_forc", out=tmp_path / "forces")
    assert Path(svg).read_text().count("<line") > 0
