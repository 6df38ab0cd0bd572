"""contact.bond in runs of oval: two disks pulled apart (the force–gap curve
of the law, breakage at the strength, the broken bond's energy booked as
dissipation; an unbonded pair never pulls), a packed sample stretched (a
bonded one carries tension, an unbonded one cannot), and the command line's
``--with contact.bond --param contact.bond.KEY=VALUE``, and a restart from a
C-file taken while a pair is bonded across a gap.

oval finds the plugin by its entry point once the distribution is installed;
from a plain checkout these tests point ``$OVAL_PLUGINS_PATH`` at a manifest
naming the same object instead.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

DISTRIBUTION = Path(__file__).resolve().parents[1]
if importlib.util.find_spec("oval_contact_bond") is None:
    sys.path.insert(0, str(DISTRIBUTION))

import oval_core.api as oval  # noqa: E402
from oval_core.api import Assembly, Scene, Segment  # noqa: E402

from oval_contact_bond.kernels import BONDED, H_BOND  # noqa: E402

KEY = "contact.bond"
KN = 2.0  # OVAL's kn: the spring against the overlap is kn / 2
STRENGTH = 4e-3
REACH = 1e-2


@pytest.fixture(scope="module")
def found(tmp_path_factory):
    """Make sure oval finds contact.bond: by its entry point, or by a manifest."""
    if KEY in oval.find_plugins():
        yield
        return
    folder = tmp_path_factory.mktemp("plugins.d")
    (folder / "bond.toml").write_text(f'[plugin]\nname = "{KEY}"\n'
                                      'target = "oval_contact_bond:plugin"\n')  # fmt: skip
    patch = pytest.MonkeyPatch()
    patch.setenv("OVAL_PLUGINS_PATH", str(folder))
    yield
    patch.undo()


# ------------------------------------------------------------------ two disks


def two_disks() -> Assembly:
    """Two disks of radius 0.5, touching (gap 0) along x, in a 4 × 4 periodic cell."""
    return Assembly(kshape=1, dim=2, xcell=np.diag([4.0, 4.0, 1.0]),
                    shape_params=np.full((2, 1), 0.5),
                    positions=np.array([[1.5, 2.0, 0.0], [2.5, 2.0, 0.0]]),
                    orientations=np.zeros((2, 0)))  # fmt: skip


def pull_apart(bonding: int):
    """Stretch the cell along x with the disks carried by it (krotat 3: no
    motion of their own), so the gap grows by 2e-4 × 4 per unit time; returns
    (gap, fn, ntacts, records) of every output, fn from the stress of the
    one contact: sigma11 = -fn · l / V, l the centre distance."""
    segment = Segment(icontr="000000", defrat=(2e-4, 0.0, 0.0, 0.0, 0.0, 0.0), igoal=70,
                      finalv=80.0, ipts=1, krotat=3)  # fmt: skip
    scene = Scene.new(two_disks(), [segment], name="pull", kn=KN, frict=0.5, rho=1.0, dt=0.02,
                      pcrit=(0.0, 0.0, 0.0), iupdtm=7)  # fmt: skip
    scene.use(KEY, strength=STRENGTH, reach=REACH, bonding=bonding)
    scene.plugins["writers"] = []
    records = oval.run(scene, progress=False).records
    stretch = records["F"][:, 0, 0]
    centres = 1.0 * stretch
    fn = -records["stress"][:, 0, 0] * (16.0 * stretch) / centres
    return centres - 1.0, fn, records["ntacts"], records


def test_a_bonded_pair_holds_until_its_strength_then_separates(found):
    gap, fn, ntacts, records = pull_apart(bonding=1)
    break_gap = STRENGTH / (KN / 2)
    bonded = gap <= break_gap
    assert bonded.sum() > 100 and (~bonded).sum() > 100
    # the law while bonded: fn = (kn/2) · overlap, in tension across the gap,
    # and the pair counts as a contact
    assert np.allclose(fn[bonded], -(KN / 2) * gap[bonded], rtol=1e-9, atol=1e-12)
    assert fn[bonded].min() < -0.99 * STRENGTH
    assert np.all(ntacts[bonded] == 1)
    # beyond the strength: broken, no force, no contact
    assert np.all(np.abs(fn[~bonded]) < 1e-15) and np.all(ntacts[~bonded] == 0)
    # what the bond held went into contact dissipation, not into thin air
    first = int(np.argmin(bonded))
    stored = records["pnrgy"][first - 1] * 16.0
    booked = records["viscct"][-1] * 16.0
    assert records["pnrgy"][first:].max() == 0.0
    # (at the gap of the step that broke it, a few 1e-6 past the strength's)
    assert booked == pytest.approx(0.5 * (KN / 2) * break_gap**2, rel=5e-3)
    assert booked == pytest.approx(stored, rel=5e-3)
    assert records["energy_residual"][-1] < 2e-3  # the balance closes with it


def test_an_unbonded_pair_never_pulls(found):
    gap, fn, ntacts, records = pull_apart(bonding=0)
    assert np.all(fn > -1e-15)
    assert np.all(ntacts[gap > 0.0] == 0)
    assert records["viscct"][-1] == 0.0


# ------------------------------------------------------------ a packed sample


@pytest.fixture(scope="module")
def packed(found):
    """100 circles packed as ``oval pack --shape circle -n 100 --seed 1`` does
    (a mean stress of about -2e-4, 196 contacts)."""
    return oval.pack("circle", 100, seed=1)


def stretched(packed, bonding: int) -> dict:
    """The records of a uniaxial extension along x (rate 1e-5, to 4e-3 of
    strain, the width held), after a short rest."""
    segments = [Segment(igoal=70, finalv=10.0, ipts=5),
                Segment(icontr="000000", defrat=(1e-5, 0.0, 0.0, 0.0, 0.0, 0.0), igoal=70,
                        finalv=400.0, ipts=20)]  # fmt: skip
    scene = Scene.new(packed, segments, name="stretch", kn=1.0, kratio=1.0, frict=0.5,
                      pcrit=(0.05, 0.05, 0.0))  # fmt: skip
    scene.use(KEY, strength=5e-4, bonding=bonding)
    scene.plugins["writers"] = []
    return oval.run(scene, progress=False).records


def test_a_bonded_sample_carries_tension_that_an_unbonded_one_cannot(packed):
    unbonded = stretched(packed, 0)
    pressure = -float(np.trace(unbonded["stress"][0][:2, :2])) / 2.0
    assert pressure > 1e-4
    at_touch = stretched(packed, 1)
    at_start = stretched(packed, 2)
    # without bonds the extension unloads the sample to no stress, never tension
    assert unbonded["stress"][:, 0, 0].max() < 1e-3 * pressure
    assert unbonded["ntacts"][-1] < 0.1 * unbonded["ntacts"][0]
    for records in (at_touch, at_start):
        sigma11 = records["stress"][:, 0, 0]
        assert sigma11[0] < -0.9 * pressure  # it starts compressed, as packed
        assert sigma11.max() > pressure  # and is pulled into tension beyond it
        assert records["ntacts"][-1] > 0.5 * records["ntacts"][0]  # many bonds still hold
        assert records["viscct"][-1] > 0.0  # the broken bonds' energy, booked
    assert unbonded["viscct"][-1] == 0.0


# -------------------------------------------------------------- command line


def test_the_command_line_selects_it_and_refuses_a_misspelt_parameter(packed, tmp_path):
    start = tmp_path / "D100"
    oval.write_dfile(start, packed.assembly)
    runfile = tmp_path / "Stretch"
    params = oval.RunParameters(kn=1.0, kratio=1.0, frict=0.5, pcrit=(0.05, 0.05, 0.0))
    oval.write_runfile(runfile, params, [Segment(igoal=70, finalv=10.0, ipts=5),
                                         Segment(icontr="000000", defrat=(1e-5, 0, 0, 0, 0, 0),
                                                 igoal=70, finalv=100.0, ipts=50)])  # fmt: skip
    command = [sys.executable, "-m", "oval_core.cli", "run", str(runfile), str(start),
               "--with", KEY, "--out", str(tmp_path / "out")]  # fmt: skip
    # the command imports the package (and, from a plain checkout, finds it as
    # this process does: by its manifest, or the metadata beside the package)
    path = os.pathsep.join([str(DISTRIBUTION), os.environ.get("PYTHONPATH", "")])
    env = {**os.environ, "PYTHONPATH": path}
    done = subprocess.run([*command, "--param", f"{KEY}.strength=5e-4"], capture_output=True,
                          text=True, env=env)  # fmt: skip
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert (tmp_path / "out" / "BStretch").exists()
    typo = subprocess.run([*command, "--overwrite", "--param", f"{KEY}.strenght=5e-4"],
                          capture_output=True, text=True, env=env)  # fmt: skip
    assert typo.returncode == 2
    assert "did you mean strength?" in typo.stderr and len(typo.stderr.strip().splitlines()) == 1
    bad = subprocess.run([*command, "--overwrite", "--param", f"{KEY}.bonding=5"],
                         capture_output=True, text=True, env=env)  # fmt: skip
    assert bad.returncode == 2 and "bonding" in bad.stderr


# ------------------------------------------------------------ restart files


class Recorder:
    """Every output record's time, contact count and the pair's gap."""

    def __init__(self) -> None:
        self.records = []

    @oval.hookimpl
    def oval_output(self, run, record):
        gap = float(np.linalg.norm(run.pos[1] - run.pos[0])) - 1.0
        self.records.append({"timer": float(record["timer"]), "ntacts": int(record["ntacts"]),
                             "gap": gap})  # fmt: skip


def run_recording(scene, out):
    run = oval.Run(scene, out_dir=out)
    recorder = Recorder()
    run.registry.manager.register(recorder, name="test.recorder")
    run.run()
    return run, recorder.records


def test_a_c_file_carries_the_bond_across_the_gap_and_the_restart_continues_to_the_bit(
    found, tmp_path
):
    """Stopped while the pair is bonded across a gap (not touching, gap 1e-3,
    the strength is reached at 4e-3), the C-file keeps the bond: the restart
    from it pulls, breaks the bond at the same gap and ends in the very state
    of the run that never stopped."""
    segments = [Segment(icontr="000000", defrat=(2e-4, 0.0, 0.0, 0.0, 0.0, 0.0), igoal=70,
                        finalv=5.0, ipts=1, krotat=3, restart_file=True),
                Segment(icontr="000000", defrat=(2e-4, 0.0, 0.0, 0.0, 0.0, 0.0), igoal=70,
                        finalv=40.0, ipts=1, krotat=3)]  # fmt: skip
    scene = Scene.new(two_disks(), segments, name="Pull", kn=KN, frict=0.5, rho=1.0, dt=0.02,
                      pcrit=(0.0, 0.0, 0.0), iupdtm=7)  # fmt: skip
    scene.use(KEY, strength=STRENGTH, reach=REACH, bonding=1)
    scene.plugins["writers"] = []
    whole, whole_records = run_recording(scene, tmp_path / "whole")
    dumped = tmp_path / "whole" / "C001-Pull"
    assert dumped.is_file()

    # the second segment alone, from the C-file (OVAL's istart = 3)
    oval.write_runfile(tmp_path / "Rest", scene.params, scene.path[1:])
    params, rest_segments = oval.read_runfile(tmp_path / "Rest")
    params.istart = 3
    oval.write_runfile(tmp_path / "Rest", params, rest_segments)
    again = oval.scene_from_legacy(tmp_path / "Rest", dumped)
    again.plugins.update(contact="bond", writers=[])
    again.plugin_params[KEY] = dict(scene.plugin_params[KEY])
    rest, rest_records = run_recording(again, tmp_path / "rest")
    # at the restart the pair is apart yet bonded: one contact, in tension
    assert rest_records[0]["ntacts"] == 1 and rest_records[0]["gap"] > 9e-4
    for name in ("pos", "F", "stress", "hist", "cflag", "acc"):
        assert np.array_equal(getattr(whole, name), getattr(rest, name)), name
    assert whole_records[-1]["ntacts"] == rest_records[-1]["ntacts"] == 0  # broken in both

    def broke(records):
        return next(r["timer"] for r in records if r["ntacts"] == 0)

    assert broke(whole_records) == broke(rest_records) > 5.0


# ------------------------------------------------------------------ G-files


class Snapshots:
    """The state at the start of every segment, as a G-file records it."""

    def __init__(self) -> None:
        self.taken = []

    @oval.hookimpl
    def oval_segment_start(self, run, segment, index):
        if segment.iplot:
            self.taken.append(oval.snapshot(run))


def test_g_files_keep_the_bonds_and_their_tension_and_plot(packed, tmp_path):
    """A sample stretched with bonds: the G-file at the start of each plotted
    segment reads back to the state the run had there (contacts, forces and
    the model's history, the bond column included), the stretched one with
    bonded pairs in tension and some of them apart, and plots."""
    segments = [Segment(igoal=70, finalv=10.0, ipts=5, iplot=1),
                Segment(icontr="000000", defrat=(1e-5, 0.0, 0.0, 0.0, 0.0, 0.0), igoal=70,
                        finalv=300.0, ipts=50),
                Segment(igoal=70, finalv=5.0, ipts=5, iplot=1)]  # fmt: skip
    scene = Scene.new(packed, segments, name="stretchg", kn=1.0, kratio=1.0, frict=0.5,
                      pcrit=(0.05, 0.05, 0.0))  # fmt: skip
    scene.use(KEY, strength=5e-4, bonding=1)
    scene.plugins["writers"] = ["bfile", "gfile"]
    run = oval.Run(scene, out_dir=tmp_path)
    seen = Snapshots()
    run.registry.manager.register(seen, name="test.snapshots")
    run.run()
    result = oval.read(tmp_path)
    assert len(result.gfiles) == len(seen.taken) == 2
    for k, taken in enumerate(seen.taken):
        back = result.snapshot(k).contacts
        for key in ("i", "j", "shift", "fn", "ft", "normal", "branch", "hist"):
            assert np.array_equal(back[key], taken["contacts"][key]), key
    stretched = result.snapshot(1).contacts
    bonded = stretched["hist"][:, H_BOND] == BONDED
    assert bonded.any() and (stretched["fn"][bonded] < 0.0).any()  # bonds in tension
    radius = packed.assembly.shape_params[:, 0]
    touch = radius[stretched["i"]] + radius[stretched["j"]]
    gap = np.linalg.norm(stretched["branch"], axis=1) - touch
    assert (gap[bonded] > 0.0).any()  # and some of them across a gap
    svg = oval.plot(result.gfiles[1], "contact_forc", out=tmp_path / "forces")
    assert Path(svg).read_text().count("<line") > 0
