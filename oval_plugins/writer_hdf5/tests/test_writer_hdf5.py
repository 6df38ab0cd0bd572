"""The HDF5 run archive: macro time series, micro snapshots, flushing, and
reading it with h5py (and xarray, where installed) without oval."""

from __future__ import annotations

import shutil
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
    afile_extra,
    contact_table,
    fabric_labels,
    hookimpl,
    read_dfile,
)
from oval_core.testing import WriterSpec, parametrize_with_checks
from oval_plugins.writer_hdf5 import ARCHIVE_FORMAT, HDF5Writer, archive_path, read_archive
from oval_plugins.writer_hdf5 import plugin as hdf5_plugin

STARTFILES = Path(__file__).resolve().parents[3].parent / "shared" / "reference" / "startfiles"


def startfile(name: str) -> Path:
    path = STARTFILES / name
    if not path.exists():
        pytest.skip(f"{path} is not available (../shared absent)")
    return path


def make_scene(assembly, segments, plugin_params=None) -> Scene:
    params = RunParameters(algori=1, kn=1.0, kratio=1.0, frict=0.5, sep=0.4, rho=0.0, dt=0.0)
    shape = {1: "circle", 4: "sphere"}[assembly.kshape]
    return Scene(name="test", params=params, segments=list(segments), assembly=assembly,
                 plugins={"shape": shape, "contact": "linear", "boundary": "periodic",
                          "control": "servo", "writers": ["hdf5"]},
                 plugin_params=plugin_params or {})  # fmt: skip


class Capture:
    """Adds the fabric columns to each record (as the core's macro() will) and keeps
    copies of the records and of the state at each segment start."""

    def __init__(self) -> None:
        self.records = []
        self.starts = {}

    @hookimpl(tryfirst=True)
    def oval_output(self, run, record):
        record["extra"] = afile_extra(run)
        self.records.append({k: (np.copy(v) if isinstance(v, np.ndarray) else v)
                             for k, v in record.items()})  # fmt: skip

    @hookimpl
    def oval_segment_start(self, run, segment, index):
        self.starts[index] = {"pos": run.pos.copy(), "fn": contact_table(run)["fn"]}


SEGMENTS = [
    Segment(igoal=70, finalv=5.0, ipts=5, imicro=1, iplot=1),
    Segment(icontr="000000", defrat=(0.0, -1e-4, 0.0, 0.0, 0.0, 0.0), igoal=70, finalv=20.0,
            ipts=10, imicro=1),
    Segment(igoal=70, finalv=4.0, ipts=2),
]  # fmt: skip


@pytest.fixture(scope="module")
def archive(tmp_path_factory):
    out = tmp_path_factory.mktemp("h5")
    scene = make_scene(read_dfile(startfile("Dcircls_1002_2")), SEGMENTS,
                       {"writer.hdf5": {"snapshot_every": 3}})  # fmt: skip
    run = Run(scene, out_dir=out)
    capture = Capture()
    run.registry.manager.register(capture, name="test.capture")
    run.run()
    return archive_path(run), capture, run


def test_macro_time_series_round_trip(archive):
    path, capture, _ = archive
    assert path.name == "test.h5"
    data = read_archive(path)
    records = capture.records
    assert len(records) == 1 + 1 + 2 + 2  # start, segment 1, segment 2, segment 3
    macro = data["macro"]
    np.testing.assert_array_equal(macro["record"], np.arange(len(records)))
    for key in ("timer", "knrgy", "pnrgy", "chi1", "psi", "slidet", "work1t", "energy_residual"):
        np.testing.assert_array_equal(macro[key], [r[key] for r in records], err_msg=key)
    for key in ("iout", "istep", "ntacts", "nslide", "step_count"):
        assert macro[key].dtype == np.int64
        np.testing.assert_array_equal(macro[key], [r[key] for r in records], err_msg=key)
    for key in ("stress", "defout", "F"):
        assert macro[key].shape == (len(records), 3, 3)
        np.testing.assert_array_equal(macro[key], np.array([r[key] for r in records]))
    extra = macro["extra"]
    assert set(extra) == set(fabric_labels(2))
    np.testing.assert_array_equal(extra["F(1,1)"], [r["extra"]["F(1,1)"] for r in records])
    np.testing.assert_array_equal(extra["faces"], [r["extra"]["faces"] for r in records])


def test_attributes(archive):
    path, _, run = archive
    with h5py.File(path, "r") as handle:
        attrs = handle.attrs
        assert attrs["format"] == ARCHIVE_FORMAT
        assert attrs["status"] == "finished"
        assert (attrs["dim"], attrs["n"], attrs["shape"]) == (2, 1002, "circle")
        assert attrs["stress_sign"] == "compression negative"
        assert attrs["summary_steps"] == 5 + 20 + 4
        stress = handle["macro/stress"]
        assert stress.attrs["units"] == "stress"
        assert "compression negative" in stress.attrs["description"]
        assert stress.maxshape == (None, 3, 3)


def test_snapshots(archive):
    path, capture, _ = archive
    data = read_archive(path)
    snaps = data["snapshots"]
    triggers = [(s["attrs"]["trigger"], s["attrs"]["segment_index"]) for s in snaps.values()]
    # every 3rd record (iout 0 and 3), and the starts of segments 1 and 2
    assert sorted(triggers) == sorted([("every", 0), ("segment_start", 1), ("every", 2),
                                       ("segment_start", 2)])  # fmt: skip
    assert sorted(snaps) == [f"{k:06d}" for k in range(4)]
    for snap in snaps.values():
        if snap["attrs"]["trigger"] == "segment_start":
            start = capture.starts[snap["attrs"]["segment_index"]]
            np.testing.assert_array_equal(snap["particles"]["pos"], start["pos"])
            np.testing.assert_array_equal(snap["contacts"]["fn"], start["fn"])
        record = snap["attrs"]["record"]
        assert snap["attrs"]["timer"] == data["macro"]["timer"][record]
        assert Graph.from_arrays(snap["graph"]).euler_characteristic() == 0


def test_each_record_is_on_disk_before_the_run_ends(tmp_path):
    """A copy taken mid-run (as after a crash) holds every record written so far."""
    segments = [Segment(igoal=70, finalv=2.0, ipts=1, imicro=1)]
    run = Run(make_scene(read_dfile(startfile("Dcircls_1002_2")), segments, {}),
              out_dir=tmp_path)  # fmt: skip
    writer = HDF5Writer()
    writer.oval_run_start(run=run)
    for k in range(3):
        record = run.macro()
        record["iout"] = k
        writer.oval_output(run=run, record=record)
    writer.oval_segment_start(run=run, segment=segments[0], index=1)
    copy = tmp_path / "copy.h5"
    shutil.copy(archive_path(run), copy)
    with h5py.File(copy, "r") as handle:
        assert handle.attrs["status"] == "running"
        np.testing.assert_array_equal(handle["macro/iout"][()], [0, 1, 2])
        assert "000000" in handle["snapshots"]
        np.testing.assert_array_equal(handle["snapshots/000000/particles/pos"][()], run.pos)
    writer.oval_run_end(run=run, summary={"stopped": "boom"})
    with h5py.File(archive_path(run), "r") as handle:
        assert handle.attrs["status"] == "stopped: boom"


def test_plain_h5py_reading_as_in_the_docs(archive):
    path, capture, _ = archive
    # the snippet of docs/hdf5-schema.md
    with h5py.File(path, "r") as f:
        timer = f["macro/timer"][:]
        s22 = f["macro/stress"][:, 1, 1]
        first = sorted(f["snapshots"])[0]
        pos = f[f"snapshots/{first}/particles/pos"][:]
        fn = f[f"snapshots/{first}/contacts/fn"][:]
    assert timer.size == s22.size == len(capture.records)
    assert pos.shape == (1002, 3) and fn.size > 1000


def test_xarray_reads_the_macro_group(archive):
    xr = pytest.importorskip("xarray")
    pytest.importorskip("h5netcdf")
    path, capture, _ = archive
    ds = xr.open_dataset(path, group="macro", engine="h5netcdf")
    try:
        assert ds["stress"].dims == ("record", "row", "col")
        np.testing.assert_array_equal(ds["stress"].sel(row=2, col=2).values,
                                      [r["stress"][1, 1] for r in capture.records])  # fmt: skip
        assert ds["timer"].dims == ("record",)
    finally:
        ds.close()


def test_plugin_object_is_what_the_registry_loads_and_its_hooks_match_the_specs():
    """The registry's ``writer.hdf5`` is this object, and pluggy accepts its
    hook implementations against oval_core/hookspecs.py (a misspelt hook or
    argument name is refused)."""
    import pluggy

    from oval_core import hookspecs
    from oval_core.registry import Registry
    from oval_plugins.writer_hdf5 import plugin

    assert Registry().load("writer", "hdf5") is plugin
    manager = pluggy.PluginManager("oval")
    manager.add_hookspecs(hookspecs)
    manager.register(plugin, name="writer.hdf5")
    manager.check_pending()
    assert manager.get_hookcallers(plugin)


# ------------------------------------------------------------ conformance
@parametrize_with_checks(
    [
        WriterSpec(
            hdf5_plugin, files=("*.h5",), read=read_archive, records=True, segment={"imicro": 1}
        )
    ]  # fmt: skip
)
def test_conformance(spec, check):
    """The kit's writer checks: the archive appears, its macro table reads back
    as the run's records, and it is closed and readable after a run stopped
    by an error."""
    check(spec)
