"""``oval sweep`` on a LocalCluster of 2 workers (issue 15).

A series of three small assemblies (``oval pack``'s series, made here) and
a broken StartFile, under two friction values: the sweep completes with a
worker killed in the middle of a task, the broken file's tasks are failed
with its one-line message while the others finish, and a second run does
no work. Small enough to take well under a minute of CPU.
"""

from __future__ import annotations

import json
import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("distributed")
pytest.importorskip("xarray")
pytest.importorskip("h5netcdf")

from click.testing import CliRunner  # noqa: E402

from oval_core.api import InputError  # noqa: E402
from oval_core.apps import sweep  # noqa: E402
from oval_core.cli import main  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
LOADCOMP = REPO / "samples" / "runfiles" / "LoadComp"
FRICTIONS = (0.2, 0.5)

SPEC = """\
name = "ensemble"
runfile = "{runfile}"
startfiles = ["Dc24_*"]   # the series and the broken member
workers = 2

[set]                     # a short LoadComp: 2 time units of rest, 6000 of compression
"segment.1.finalv" = 2.0
"segment.2.finalv" = 6000.0
"segment.2.rate_22" = -1.0e-5
"segment.2.ipts" = 500

[grid]
frict = [{frictions}]
"""


@pytest.fixture(scope="module")
def series_dir(tmp_path_factory):
    """Three 24-disk members of a series, a broken copy of the first, and the sweep file."""
    from oval_core.apps.pack import series, series_paths, write_pack

    folder = tmp_path_factory.mktemp("sweep")
    members = series("circle", 24, 3, seed=5)
    for path, (assembly, _) in zip(series_paths(folder / "Dc24", 3), members, strict=True):
        write_pack(path, assembly)
    lines = (folder / "Dc24_001").read_text().splitlines()
    tokens = lines[6].split()
    lines[6] = "  ".join([tokens[0], "not-a-number", *tokens[2:]])  # a particle line spoiled
    (folder / "Dc24_broken").write_text("\n".join(lines) + "\n")
    (folder / "ensemble.toml").write_text(SPEC.format(
        runfile=LOADCOMP, frictions=", ".join(map(str, FRICTIONS))))  # fmt: skip
    return folder


@pytest.fixture(scope="module")
def client():
    from distributed import Client

    cluster = sweep.local_cluster(2, 1)  # the embedded cluster `oval sweep` starts
    with Client(cluster) as client_:
        yield client_
    cluster.close()


def _worker_setup(dask_worker):
    return sorted(dask_worker.periodic_callbacks), os.environ.get("OVAL_THREADS")


def test_embedded_workers_run_one_kernel_thread_without_the_profiler(client):
    # the statistical profiler would sample each worker's kernel thread
    # every 10 ms; the kernel runs one thread per worker
    setups = client.run(_worker_setup)
    assert len(setups) == 2
    for callbacks, threads in setups.values():
        assert "heartbeat" in callbacks  # a live worker's callbacks are listed
        assert "profile" not in callbacks and "profile-cycle" not in callbacks
        assert threads == "1"


def _kill_a_worker_mid_task(client, out: Path, deadline: float) -> tuple[int, str]:
    """SIGKILL the worker process of a task whose run has begun (its partial
    folder holds the A-file); return the pid and the task id."""
    pids = client.run(os.getpid)
    while time.monotonic() < deadline:
        for address, keys in client.processing().items():
            for key in keys:
                task_id = key[len("oval-sweep-") : -13]
                if any(any(p.glob("A*")) for p in (out / "tasks").glob(f"{task_id}.partial-*")):
                    os.kill(pids[address], signal.SIGKILL)
                    return pids[address], task_id
        time.sleep(0.02)
    pytest.fail("no task was seen running")


def _results(out: Path) -> dict:
    return {p.name: json.loads((p / "result.json").read_text())
            for p in (out / "tasks").iterdir() if p.is_dir()}  # fmt: skip


@pytest.fixture(scope="module")
def swept(series_dir, client):
    """The sweep, run once with a worker killed mid-task."""
    out = series_dir / "ensemble.sweep"
    box = {"progress": []}

    def go():
        try:
            box["ds"] = sweep.run(series_dir / "ensemble.toml", client=client,
                                  progress=lambda state: box["progress"].append(
                                      (state.done, state.running, state.failed)))  # fmt: skip
        except BaseException as exc:  # handed to the test
            box["error"] = exc

    thread = threading.Thread(target=go)
    thread.start()
    killed_pid, killed_task = _kill_a_worker_mid_task(client, out, time.monotonic() + 120)
    thread.join(300)
    assert not thread.is_alive(), "the sweep did not finish"
    if "error" in box:
        raise box["error"]
    return out, box["ds"], killed_pid, killed_task, box["progress"]


def test_sweep_completes_with_a_worker_killed(swept):
    out, ds, killed_pid, killed_task, progress = swept
    tasks = sweep.expand(out.parent / "ensemble.toml")
    assert len(tasks) == 4 * len(FRICTIONS)
    results = _results(out)
    # every task committed exactly once, nothing half-written left behind
    assert sorted(results) == sorted(t.id for t in tasks)
    assert not list((out / "tasks").glob("*.partial-*"))
    assert {r["digest"] for r in results.values()} == {t.digest for t in tasks}
    # the killed task ran again on a live worker and finished
    assert results[killed_task]["pid"] != killed_pid
    assert results[killed_task]["status"] == "ok"
    assert ds.attrs["tasks_run"] == len(tasks)
    assert list(ds["frict"].values) == list(FRICTIONS)
    assert list(ds["startfile"].values) == ["Dc24_001", "Dc24_002", "Dc24_003", "Dc24_broken"]
    # the progress it showed: tasks running on both workers, then all done, two failed
    assert max(running for _, running, _ in progress) == 2
    assert (progress[-1][0], progress[-1][2]) == (len(tasks), 2)


def test_broken_startfile_fails_alone_with_its_message(swept):
    out, ds, *_ = swept
    status = ds["status"].values
    assert (status[:3] == "ok").all()
    assert (status[3] == "failed").all()
    for message in ds["message"].values[3]:
        assert "Dc24_broken" in message and "line 7" in message
        assert "\n" not in message
    # the others' results are the runs: their curves are the B-files they wrote
    from oval_plugins.writer_bfile import read_bfile

    for task_id in ds["task"].values[:3].ravel():
        bfile = read_bfile(out / "tasks" / task_id / "BLoadComp")
        index = tuple(int(i) for i in np.argwhere(ds["task"].values == task_id)[0])
        recorded = ds["stress22"].values[index]
        recorded = recorded[np.isfinite(recorded)]
        assert len(recorded) == len(bfile["timer"]) > 10
        np.testing.assert_allclose(recorded, bfile["stress"][:, 1, 1], rtol=2e-6, atol=1e-12)
    # friction changes the response of the same assembly
    peaks = ds["peak_stress_ratio"].values[:3]
    assert np.all(np.isfinite(peaks)) and np.all(peaks[:, 1] > peaks[:, 0])


def test_rerun_does_no_work(swept, client):
    out, *_ = swept
    stamps = {p: p.stat().st_mtime_ns for p in (out / "tasks").glob("*/result.json")}
    ds = sweep.run(out.parent / "ensemble.toml", client=client)
    assert ds.attrs["tasks_run"] == 0
    assert {p: p.stat().st_mtime_ns for p in (out / "tasks").glob("*/result.json")} == stamps
    assert (ds["status"].values[:3] == "ok").all()
    # a changed input is work again: only the tasks of the changed StartFile
    tasks = sweep.expand(out.parent / "ensemble.toml")
    broken = out.parent / "Dc24_broken"
    broken.write_text((out.parent / "Dc24_001").read_text())
    changed = {t.id for t in sweep.expand(out.parent / "ensemble.toml")
               if t.digest not in {u.digest for u in tasks}}  # fmt: skip
    assert changed == {t.id for t in tasks if t.startfile == str(broken)}


def test_report_gives_the_ensemble_statistics(swept):
    out, ds, *_ = swept
    result = CliRunner().invoke(main, ["sweep", "report", str(out / "sweep.h5")])
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert "8 tasks (6 ok, 2 failed, 0 pending)" in lines[0]
    for k, frict in enumerate(FRICTIONS):
        peaks = [json.loads((out / "tasks" / t / "result.json").read_text())["summary"]
                 ["peak_stress_ratio"] for t in ds["task"].values[:3, k]]  # fmt: skip
        row = next(line for line in lines if line.split()[:1] == [str(frict)])
        assert row.split()[1] == "3/4"
        assert f"{np.mean(peaks):.4g} ± {np.std(peaks, ddof=1):.4g}" in row
    assert sum(line.startswith("failed: Dc24_broken") for line in lines) == 2
    svg = (out / "sweep.svg").read_text()
    assert svg.count("<polyline") == len(FRICTIONS)


def test_bad_override_names_file_line_and_key(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(f'runfile = "{LOADCOMP}"\nstartfiles = ["{LOADCOMP}"]\n\n[grid]\n'
                    "frict = [0.3, -1.0]\n")  # fmt: skip
    with pytest.raises(InputError) as error:
        sweep.expand(path)
    assert error.value.file == str(path) and error.value.line == 5
    assert error.value.field == "frict"
    result = CliRunner().invoke(main, ["sweep", str(path)])
    assert result.exit_code == 2
    assert f"{path}, line 5, field 'frict'" in result.output
    path.write_text(f'runfile = "{LOADCOMP}"\nstartfiles = ["{LOADCOMP}"]\n'
                    '[grid]\n"segment.7.rate_22" = [1.0]\n')  # fmt: skip
    with pytest.raises(InputError, match="segments 1 to 2") as error:
        sweep.load_spec(path)
    assert error.value.line == 4


def test_grid_and_cases_make_the_dimensions(tmp_path):
    path = tmp_path / "cases.toml"
    path.write_text(f'runfile = "{LOADCOMP}"\nstartfiles = ["{LOADCOMP}", "x"]\n'
                    "[grid]\nkn = [1.0, 2.0, 4.0]\n[[case]]\nalgori = 1\n"
                    '[[case]]\nalgori = 2\n"segment.all.ipts" = 7\n')  # fmt: skip
    spec = sweep.load_spec(path)
    assert [name for name, _ in spec.dims] == ["startfile", "kn", "case"]
    tasks = sweep.expand(spec)
    assert len(tasks) == 2 * 3 * 2 and len({t.id for t in tasks}) == 12
    last = tasks[-1]
    assert last.index == (1, 2, 1)
    from oval_core.api import read_runfile

    runfile = tmp_path / "RunFile"
    runfile.write_text(last.runfile_text)
    params, segments = read_runfile(runfile)
    assert (params.kn, params.algori) == (4.0, 2)
    assert [s.ipts for s in segments] == [7, 7]
