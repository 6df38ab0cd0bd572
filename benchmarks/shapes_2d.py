#!/usr/bin/env python3
"""Cost of oval particles against circles: particle-steps per second of the
dense oval sample and the circle sample of the same size, and their ratio.

The manual (§13, Table 6) reports ovals at about twice the cost of circles
in OVAL. The work is ``oval_core.apps.bench``'s (dense periodic packing, linear
contacts with friction, compression in x2, algori = 1). Runs alternate
between the two files so that a machine shared with other work slows both
alike; each figure is the median of ``--repeat`` runs. Not a test: it prints
one JSON line.

    python benchmarks/shapes_2d.py                     # Dovals_1002_2d vs Dcircls_1002_2
    python benchmarks/shapes_2d.py --steps 4000 --repeat 7
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
os.environ.setdefault("NUMBA_NUM_THREADS", "1")
STARTFILES = HERE.parent.parent / "shared" / "reference" / "startfiles"

from oval_core.apps.bench import throughput  # noqa: E402


def resolve(name: str) -> Path:
    path = Path(name)
    return path if path.exists() else STARTFILES / name


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ovals", default="Dovals_1002_2d")
    parser.add_argument("--circles", default="Dcircls_1002_2")
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args(argv)
    files = {"ovals": resolve(args.ovals), "circles": resolve(args.circles)}
    for path in files.values():
        if not path.exists():
            print(json.dumps({"file": str(path), "skipped": "file not found"}))
            return 1
    rates = {key: [] for key in files}
    contacts = {}
    for _ in range(args.repeat):
        for key, path in files.items():
            result = throughput(str(path), steps=args.steps, repeat=1, out_dir="/tmp")
            rates[key].append(result["particle_steps_per_s"])
            contacts[key] = result["contacts"]
    ovals = statistics.median(rates["ovals"])
    circles = statistics.median(rates["circles"])
    print(json.dumps({
        "ovals": files["ovals"].name, "circles": files["circles"].name, "steps": args.steps,
        "repeat": args.repeat,
        "oval_particle_steps_per_s": ovals, "circle_particle_steps_per_s": circles,
        "cost_ratio_oval_over_circle": circles / ovals,
        "contacts": contacts, "oval_runs": rates["ovals"], "circle_runs": rates["circles"],
    }), flush=True)  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
