#!/usr/bin/env python3
"""``oval sweep`` on 2 workers against the same runs one after another (issue 15).

An ensemble of 1000-disk assemblies (``oval pack --series``, made once in
the work folder) under LoadComp (``samples/runfiles/LoadComp``) at four
friction values: 4 members × 4 frictions = 16 runs. In one invocation:

1. serial: the 16 tasks one after another in this process, with the very
   function a worker calls (:func:`oval_core.apps.sweep.run_task`), kernel
   loaded once — the best a user gets without a cluster;
2. parallel: ``oval sweep SWEEP.toml --workers 2`` as a user types it, in a
   fresh output folder, everything counted: the LocalCluster's start, each
   worker's kernel load, the dataset.

It prints one JSON line: both wall times, their ratio (the issue asks
≤ 0.55), the load average before and after each part (the machine may be
shared: a ratio measured under load says little), and whether the ensemble
statistics of the sweep's dataset equal those of the serial runs bit for bit
(every record quantity of every task, and the mean and standard deviation
of the report's quantities except the wall time). Exit status 1 when they
do not.

    python benchmarks/sweep_bench.py                 # 16 runs, as the issue asks
    python benchmarks/sweep_bench.py --quick         # 8 runs of a quarter of the path
    python benchmarks/sweep_bench.py --work DIR      # keep (and reuse) the series in DIR
    python benchmarks/sweep_bench.py --repeat 3      # serial, sweep, serial, sweep, …

With ``--repeat N`` the serial runs and the sweep alternate N times (this
VM's speed drifts from minute to minute: a ratio from one pair of
measurements can be off by 10 % either way); the line then has every
pair's ratio and their median (``ratio``).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
LOADCOMP = REPO / "samples" / "runfiles" / "LoadComp"


def make_series(folder: Path, members: int, n: int, seed: int) -> Path:
    """The members ``Dc<n>_001`` … of a series in ``folder`` (made when missing)."""
    from oval_core.apps.pack import series, series_paths, write_pack

    stem = folder / f"Dc{n}"
    paths = series_paths(stem, members)
    if not all(p.is_file() for p in paths):
        print(f"packing a series of {members} × {n} disks in {folder} …", file=sys.stderr)
        for path, (assembly, _) in zip(paths, series("circle", n, members, seed=seed),
                                       strict=True):  # fmt: skip
            write_pack(path, assembly)
    return stem


def write_spec(folder: Path, stem: Path, members: int, frictions, quick: bool) -> Path:
    lines = [
        'name = "bench"',
        f'runfile = "{LOADCOMP}"',
        f'series = "{stem}"',
        f"count = {members}",
    ]
    if quick:
        lines += ["", "[set]", '"segment.2.finalv" = 2500.0']
    lines += ["", "[grid]", f"frict = [{', '.join(map(str, frictions))}]"]
    path = folder / "bench.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def serial(spec_path: Path, out: Path) -> tuple[float, dict]:
    """The tasks one after another in this process; (wall seconds, results)."""
    from oval_core.apps import sweep

    tasks = sweep.expand(spec_path)
    started = time.perf_counter()
    results = {task.id: sweep.run_task(task, str(out)) for task in tasks}
    return time.perf_counter() - started, results


def parallel(spec_path: Path, out: Path, workers: int) -> float:
    started = time.perf_counter()
    subprocess.run([sys.executable, "-m", "oval_core.cli", "sweep", str(spec_path), "--out",
                    str(out), "--workers", str(workers), "--quiet"], check=True)  # fmt: skip
    return time.perf_counter() - started


def same_statistics(ds_a, ds_b) -> tuple[bool, list[str]]:
    """Whether two sweep datasets hold the same bits: every record quantity,
    and the ensemble mean and std of the report's quantities but wall time."""
    from oval_core.apps import sweep

    differ = []
    for name in ds_a.data_vars:
        if "record" in ds_a[name].dims and not np.array_equal(
            ds_a[name].values, ds_b[name].values, equal_nan=True
        ):
            differ.append(name)
    quantities = [q for q in sweep.REPORT_QUANTITIES if q != "wall_time"]
    for row_a, row_b in zip(sweep.ensemble_stats(ds_a, quantities),
                            sweep.ensemble_stats(ds_b, quantities), strict=True):  # fmt: skip
        for q in quantities:
            if not np.array_equal(np.array(row_a[q]), np.array(row_b[q]), equal_nan=True):
                differ.append(f"{q} at {row_a['labels']}")
    return not differ, differ


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true",
                        help="8 runs (4 members × 2 frictions), a quarter of the path")  # fmt: skip
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--work", type=Path, default=None,
                        help="folder of the series and outputs (default: temporary)")  # fmt: skip
    parser.add_argument("--seed", type=int, default=11)
    parser.add_argument("--repeat", type=int, default=1,
                        help="alternate the serial runs and the sweep this many times")  # fmt: skip
    args = parser.parse_args()
    from oval_core.apps import sweep

    members = 4
    frictions = (0.3, 0.5) if args.quick else (0.3, 0.4, 0.5, 0.6)
    work = args.work or Path(tempfile.mkdtemp(prefix="oval-sweep-bench-"))
    work.mkdir(parents=True, exist_ok=True)
    stem = make_series(work, members, 1000, args.seed)
    spec_path = write_spec(work, stem, members, frictions, args.quick)
    outs = {label: work / f"{label}.out" for label in ("serial", "parallel")}
    load = {"before": os.getloadavg()[0]}
    pairs = []
    for _ in range(max(1, args.repeat)):
        for out in outs.values():
            shutil.rmtree(out, ignore_errors=True)
        serial_s, results = serial(spec_path, outs["serial"])
        load["after_serial"] = os.getloadavg()[0]
        parallel_s = parallel(spec_path, outs["parallel"], args.workers)
        load["after_parallel"] = os.getloadavg()[0]
        pairs.append((serial_s, parallel_s))
    ratios = [p / s for s, p in pairs]
    spec = sweep.load_spec(spec_path, out=outs["serial"])
    serial_ds = sweep.write_outputs(spec, sweep.expand(spec), results)
    parallel_ds = sweep.open_dataset(outs["parallel"] / sweep.DATASET_FILE)
    equal, differ = same_statistics(serial_ds, parallel_ds)
    ok = int((np.asarray(parallel_ds["status"].values, dtype=str) == "ok").sum())
    print(json.dumps({
        "runs": len(results), "ok": ok, "workers": args.workers, "quick": args.quick,
        "serial_s": [round(s, 2) for s, _ in pairs] if len(pairs) > 1 else round(serial_s, 2),
        "parallel_s": [round(p, 2) for _, p in pairs] if len(pairs) > 1 else round(parallel_s, 2),
        "ratio": round(float(np.median(ratios)), 3), "target_ratio": 0.55,
        **({"ratios": [round(r, 3) for r in ratios]} if len(pairs) > 1 else {}),
        "statistics_bit_equal": equal, "differ": differ[:5],
        "loadavg_1min": {k: round(v, 2) for k, v in load.items()}, "cores": os.cpu_count(),
    }))  # fmt: skip
    if args.work is None:
        shutil.rmtree(work, ignore_errors=True)
    return 0 if equal and ok == len(results) else 1


if __name__ == "__main__":
    sys.exit(main())
