"""Conformance checks of writer plugins: a tiny scene run with the writer
alone, its files found and read back, and a run that stops on an error.

The writer object is registered into the run itself (the core's own writers
the scene would add are taken out), so a writer under test needs no entry
point.
"""

from __future__ import annotations

import contextlib
import io
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from oval_core.api import (
    Assembly,
    Run,
    RunParameters,
    Scene,
    Segment,
    SimulationError,
    hookimpl,
)
from oval_core.testing.base import Spec, check, check_plugin

__all__ = ["WriterSpec", "tiny_scene", "run_with_writer", "check_writer_plugin"]


@dataclass
class WriterSpec(Spec):
    """A writer plugin and what to expect of it.

    ``files``: glob patterns (in the run's folder) of the files it leaves, at
    least one of each (none given: at least one file of any name);
    ``stdout``: it writes to standard output instead; ``read(path)``: its
    reader, which must read every file back; ``records``: whether what the
    reader gives holds the run's output records (matched by name: timer,
    stress, ntacts …, to the precision of the format); ``segment``: fields
    set on every segment of the tiny scene (``imicro = 1`` for F-files,
    ``iplot = 1`` for G-files).
    """

    files: tuple[str, ...] = ()
    stdout: bool = False
    read: Callable | None = None
    records: bool = False
    segment: dict = field(default_factory=dict)
    #: the record fields to compare (None: every one the reader gives by name)
    fields: tuple[str, ...] | None = None
    rtol: float = 1e-2


def tiny_assembly(side: int = 4, seed: int = 0) -> Assembly:
    """``side``² circles of radius about 0.52 on a unit lattice in a periodic
    cell: each touches its neighbours, so the scene has contacts at once."""
    rng = np.random.default_rng(seed)
    n = side * side
    grid = np.stack(np.meshgrid(np.arange(side), np.arange(side)), axis=-1).reshape(n, 2)
    pos = np.zeros((n, 3))
    pos[:, :2] = grid + 0.5 + rng.uniform(-0.01, 0.01, (n, 2))
    radii = rng.uniform(0.51, 0.53, (n, 1))
    return Assembly(
        kshape=1,
        dim=2,
        xcell=np.diag([side, side, 1.0]).astype(float),
        shape_params=radii,
        positions=pos,
        orientations=np.zeros((n, 0)),
        source="<oval_core.testing>",
    )


def tiny_scene(
    name: str = "Kit",
    segments: int = 3,
    steps: int = 20,
    side: int = 4,
    writers=(),
    **segment_fields,
) -> Scene:
    """A tiny 2D scene: ``segments`` segments of ``steps`` steps of vertical
    compression (a rate of 1e-4 per time unit, dt = 1), output every 5 steps."""
    fields = dict(igoal=70, finalv=float(steps), ipts=5, defrat=(0.0, -1e-4, 0.0, 0.0, 0.0, 0.0))
    fields.update(segment_fields)
    params = RunParameters(
        algori=1,
        kn=1.0,
        kratio=1.0,
        frict=0.5,
        sep=0.4,
        rho=0.0,
        dt=1.0,
        pcrit=(0.0, 0.0, 0.0),
        iupdtm=200,
    )
    return Scene(
        name=name,
        params=params,
        segments=[Segment(**fields) for _ in range(segments)],
        assembly=tiny_assembly(side),
        plugins={
            "shape": "circle",
            "contact": "linear",
            "boundary": "periodic",
            "control": "servo",
            "writers": list(writers),
        },
    )


class _Recorder:
    """Keeps the records the run hands its writers, and whether it ended."""

    def __init__(self, stop_at: int | None = None) -> None:
        self.records: list[dict] = []
        self.ended = False
        self.stop_at = stop_at

    @hookimpl
    def oval_output(self, run, record):
        self.records.append(
            {
                k: np.array(v, copy=True) if isinstance(v, np.ndarray) else v
                for k, v in record.items()
            }
        )

    @hookimpl
    def oval_segment_start(self, run, segment, index):
        if self.stop_at is not None and index == self.stop_at:
            raise SimulationError("stopped by oval_core.testing (a run that fails on purpose)")

    @hookimpl
    def oval_run_end(self, run, summary):
        self.ended = True


def run_with_writer(
    plugin, folder, scene: Scene | None = None, stop_at: int | None = None, **segment_fields
):
    """Run ``scene`` (default :func:`tiny_scene`) in ``folder`` with ``plugin`` as
    its only writer; return (run, recorder, stdout text, error or None)."""
    scene = scene if scene is not None else tiny_scene(**segment_fields)
    scene.plugins["writers"] = []
    run = Run(scene, out_dir=folder)
    manager = run.registry.manager
    for key in [k for k in run.registry.loaded if k.startswith("writer.")]:
        manager.unregister(run.registry.loaded.pop(key))
    manager.register(plugin, name=f"{getattr(plugin, 'kind', 'writer')}.{plugin.name}")
    recorder = _Recorder(stop_at)
    manager.register(recorder, name="oval_core.testing.recorder")
    out = io.StringIO()
    error = None
    with contextlib.redirect_stdout(out):
        try:
            run.run()
        except Exception as exc:  # noqa: BLE001  (judged by the check)
            error = exc
    return run, recorder, out.getvalue(), error


def _written(spec: WriterSpec, folder: Path) -> list[Path]:
    if spec.files:
        return sorted({p for pattern in spec.files for p in folder.glob(pattern)})
    # the core's own lock file is no writer's output
    return sorted(p for p in folder.rglob("*") if p.is_file() and p.name != ".oval-lock")


def _leaves(data, prefix=""):
    """(name, value) of every leaf of nested dicts/tuples/lists of arrays."""
    if isinstance(data, dict):
        for key, value in data.items():
            yield from _leaves(value, str(key))
    elif isinstance(data, tuple | list) and not (data and np.isscalar(data[0])):
        for value in data:
            yield from _leaves(value, prefix)
    else:
        yield prefix, data


def _compare_records(spec: WriterSpec, path: Path, data, records: list[dict]) -> int:
    """Compare the reader's arrays named like record fields, one entry per
    record, with the records; return how many fields matched."""
    matched = 0
    for name, value in _leaves(data):
        if not records or name not in records[0] or name in ("extra",):
            continue
        if spec.fields is not None and name not in spec.fields:
            continue
        try:
            got = np.asarray(value, dtype=np.float64)
            want = np.asarray([r[name] for r in records], dtype=np.float64)
        except (TypeError, ValueError):
            continue
        if got.shape != want.shape:
            continue  # another quantity of that name (a snapshot's), or another layout
        scale = float(np.nanmax(np.abs(want))) if want.size else 0.0
        close = np.isclose(got, want, rtol=spec.rtol, atol=1e-6 * scale + 1e-300)
        if not np.all(close):
            k = tuple(int(i) for i in np.argwhere(~close)[0])
            raise spec.fail(
                "round trip",
                f"{path.name}: {name}{list(k)} reads back as "
                f"{got[k]:.9g}, the record had {want[k]:.9g}",
            )
        matched += 1
    return matched


@check("writer")
def check_writes_files(spec: WriterSpec) -> None:
    """A tiny run with the writer alone leaves its files (non-empty), or its
    text on standard output."""
    prop = "writes its files"
    with tempfile.TemporaryDirectory() as folder:
        run, recorder, out, error = run_with_writer(spec.plugin, folder, **spec.segment)
        if error is not None:
            raise spec.fail(prop, f"the tiny run failed: {type(error).__name__}: {error}")
        if spec.stdout:
            if not out.strip():
                raise spec.fail(prop, "nothing was written to standard output")
            return
        written = _written(spec, Path(folder))
        if not written:
            matching = f" matching {', '.join(spec.files)}" if spec.files else ""
            raise spec.fail(prop, f"the tiny run left no file{matching}")
        for pattern in spec.files:
            if not list(Path(folder).glob(pattern)):
                raise spec.fail(prop, f"no file matching {pattern}")
        empty = [p.name for p in written if p.stat().st_size == 0]
        if empty:
            raise spec.fail(prop, f"empty file(s): {', '.join(empty)}")


@check("writer")
def check_round_trip(spec: WriterSpec) -> None:
    """Every file the writer leaves reads back with its reader; where the reader
    gives record fields, they are the records the run made."""
    prop = "round trip"
    if spec.read is None:
        return
    with tempfile.TemporaryDirectory() as folder:
        run, recorder, out, error = run_with_writer(spec.plugin, folder, **spec.segment)
        if error is not None:
            raise spec.fail(prop, f"the tiny run failed: {type(error).__name__}: {error}")
        matched = 0
        for path in _written(spec, Path(folder)):
            try:
                data = spec.read(path)
            except Exception as exc:  # noqa: BLE001
                raise spec.fail(
                    prop, f"{path.name} does not read back: {type(exc).__name__}: {exc}"
                ) from exc
            if spec.records:
                matched += _compare_records(spec, path, data, recorder.records)
        if spec.records and not matched:
            raise spec.fail(prop, "the reader gives none of the record fields back")


@check("writer")
def check_survives_error_stop(spec: WriterSpec) -> None:
    """A run that stops on an error (a SimulationError at segment 2) still ends
    with oval_run_end, the writer raises nothing of its own, and what it wrote
    before the stop is complete and reads back."""
    prop = "survives a run stopped by an error"
    with tempfile.TemporaryDirectory() as folder:
        run, recorder, out, error = run_with_writer(spec.plugin, folder, stop_at=2, **spec.segment)
        if not isinstance(error, SimulationError):
            what = "no error" if error is None else f"{type(error).__name__}: {error}"
            raise spec.fail(
                prop, f"the stopped run ended with {what}, not the SimulationError that stopped it"
            )
        if not recorder.ended:
            raise spec.fail(prop, "oval_run_end was not called")
        if spec.stdout:
            return
        written = _written(spec, Path(folder))
        if not written:
            raise spec.fail(prop, "a run stopped in segment 2 left no file")
        if spec.read is not None:
            for path in written:
                try:
                    spec.read(path)
                except Exception as exc:  # noqa: BLE001
                    raise spec.fail(
                        prop,
                        f"{path.name} does not read back after the stop: "
                        f"{type(exc).__name__}: {exc}",
                    ) from exc


def check_writer_plugin(plugin, **spec) -> None:
    """Run every writer check on ``plugin`` (keywords: those of :class:`WriterSpec`).
    Raises AssertionError naming the plugin and each property it lacks."""
    check_plugin(plugin, WriterSpec, spec)
