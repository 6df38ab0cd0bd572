#!/usr/bin/env python3
"""Throughput of this working tree against another git revision, in one invocation.

A change to the kernel must not slow the periodic scenes; on a shared
machine whose speed drifts by ±25 % within minutes, only a comparison
measured side by side means anything. This script checks the revision out
into a temporary worktree, then alternates the two trees round by round on
the same work, each in a fresh process with its own kernel cache, and
prints the median particle-steps per second of each and their ratio.

Two kinds of work:

* ``--bench FILE`` — ``oval bench``'s throughput work (linear contacts with
  friction, compression in x2, algori = 1, no output) on a D-file;
* ``--run RUNFILE STARTFILE`` — a whole ``oval run`` (outputs included), the
  run summary's particle-steps per second.

    python benchmarks/compare_revisions.py HEAD~3 --bench Dcircls_4008_2 \\
        --bench Dsphere_1800 --run samples/runfiles/LoadComp Dcircls_1002_2 --rounds 5

A bare D-file name is looked up in ``shared/reference/startfiles/``. Not a
test: it prints one JSON line per work item.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

from peer_lammps import resolve_dfile  # noqa: E402

# run in the measured tree's own interpreter state; prints particle-steps/s
BENCH = """
import json, sys, time
from oval_core.run import Run
try:
    from oval_core.apps.bench import benchmark_scene
except ImportError:
    from oval_core.bench import benchmark_scene
path, steps = sys.argv[1], int(sys.argv[2])
Run(benchmark_scene(path, 2), out_dir=sys.argv[3]).run()  # compile or load the kernel
run = Run(benchmark_scene(path, steps), out_dir=sys.argv[3])
started, cpu = time.perf_counter(), time.process_time()
run.run()
wall, cpu = time.perf_counter() - started, time.process_time() - cpu
work = run.n * run.step_count  # algori = 1: a step per cycle
print(json.dumps({"rate": work / wall, "cpu_rate": work / cpu}))
"""

RUN = """
import json, sys
from oval_core.cli import main
sys.argv = ["oval", "run", sys.argv[1], sys.argv[2], "--out", sys.argv[3]]
try:
    main(standalone_mode=False)
except SystemExit:
    pass
"""


def measure(tree: Path, cache: Path, work: tuple, out: Path, cpu: bool) -> float:
    """Particle-steps per second of one piece of work in one tree (per second
    of the process's CPU time with ``cpu``, for --bench work)."""
    env = dict(os.environ, PYTHONPATH=str(tree), OVAL_CACHE_DIR=str(cache), NUMBA_NUM_THREADS="1")
    if work[0] == "bench":
        code, args = BENCH, [work[1], str(work[2])]
    else:
        code, args = RUN, [work[1], work[2]]
    result = subprocess.run(
        [sys.executable, "-c", code, *args, str(out)],
        env=env, cwd=str(out), capture_output=True, text=True, check=False,
    )  # fmt: skip
    if work[0] == "bench":
        for line in result.stdout.splitlines():
            if line.startswith("{"):
                return float(json.loads(line)["cpu_rate" if cpu else "rate"])
    else:
        # the run-end block of the screen writer: "Particle-steps per second = 1.2345E+07"
        for line in result.stdout.splitlines():
            if line.startswith("Particle-steps per second"):
                return float(line.split("=")[-1])
    raise RuntimeError(
        f"measurement failed in {tree}:\n{result.stdout[-2000:]}{result.stderr[-2000:]}"
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("revision", help="the git revision to compare against (e.g. main, HEAD~1)")
    parser.add_argument("--bench", action="append", default=[], metavar="DFILE")
    parser.add_argument("--run", action="append", nargs=2, default=[], metavar=("RUNFILE", "START"))
    parser.add_argument("--steps", type=int, default=5000, help="steps of each --bench work")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument(
        "--cpu",
        action="store_true",
        help="rate per second of CPU time (steadier on a busy machine)",
    )
    args = parser.parse_args(argv)
    work = [("bench", str(resolve_dfile(name)), args.steps) for name in args.bench]
    work += [("run", str(Path(r).resolve()), str(resolve_dfile(s))) for r, s in args.run]
    if not work:
        parser.error("name some work: --bench DFILE and/or --run RUNFILE STARTFILE")
    with tempfile.TemporaryDirectory(prefix="oval-compare-") as tmp:
        base = Path(tmp) / "baseline"
        added = subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(base),
                                args.revision], capture_output=True, text=True)  # fmt: skip
        if added.returncode != 0:
            parser.exit(2, f"compare_revisions: cannot check out '{args.revision}': "
                           f"{added.stderr.strip()}\n")  # fmt: skip
        try:
            trees = {"baseline": base, "this": ROOT}
            for item in work:
                rates = {"baseline": [], "this": []}
                for label, tree in trees.items():  # a first round compiles the kernels
                    out = Path(tmp) / f"out-{label}"
                    out.mkdir(exist_ok=True)
                    measure(tree, Path(tmp) / f"cache-{label}", item, out, args.cpu)
                for _ in range(args.rounds):
                    for label, tree in trees.items():
                        out = Path(tmp) / f"out-{label}"
                        out.mkdir(exist_ok=True)
                        cache = Path(tmp) / f"cache-{label}"
                        rates[label].append(measure(tree, cache, item, out, args.cpu))
                medians = {k: statistics.median(v) for k, v in rates.items()}
                print(json.dumps({
                    "work": item[0], "file": Path(item[-2] if item[0] == "run" else item[1]).name,
                    "start": Path(item[2]).name if item[0] == "run" else None,
                    "baseline": args.revision, "baseline_rate": medians["baseline"],
                    "this_rate": medians["this"],
                    "ratio_this_over_baseline": medians["this"] / medians["baseline"],
                    "rounds": rates,
                }), flush=True)  # fmt: skip
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(base)],
                           check=False, capture_output=True)  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
