#!/usr/bin/env python3
"""Throughput of oval against the peer LAMMPS, side by side, on one core.

For each D-file: oval's particle-steps per second on the benchmark work
(``oval_core.apps.bench``: dense periodic packing, linear contacts with
tangential history and friction μ = 0.5, compression in x2, algori = 1,
neighbour lists rebuilt as needed), then LAMMPS on the same file (if
installed, see peer_lammps.py), and their ratio. Not a test: it prints.

    python benchmarks/throughput.py                      # OVAL's samples + shipped ones
    python benchmarks/throughput.py Dcircls_4008_2 --steps 20000 --repeat 3
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
os.environ.setdefault("NUMBA_NUM_THREADS", "1")

from peer_lammps import resolve_dfile, run_peer  # noqa: E402

from oval_core.apps.bench import throughput  # noqa: E402

DEFAULT = ["Dcircls_4008_2", "Dsphere_1800", "Dcircls_1002_2",
           str(HERE.parent / "samples" / "startfiles" / "Dcircles_4000"),
           str(HERE.parent / "samples" / "startfiles" / "Dspheres_1800")]  # fmt: skip


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("files", nargs="*", default=DEFAULT)
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--no-peer", action="store_true", help="skip LAMMPS")
    args = parser.parse_args(argv)
    for name in args.files:
        path = resolve_dfile(name)
        if not path.exists():
            print(json.dumps({"file": str(name), "skipped": "file not found"}))
            continue
        ours = throughput(str(path), steps=args.steps, repeat=args.repeat, out_dir="/tmp")
        row = {"file": path.name, "n": ours["n"], "steps": args.steps,
               "oval_particle_steps_per_s": ours["particle_steps_per_s"],
               "oval_runs": ours["all"], "rebuilds": ours["rebuilds"]}  # fmt: skip
        if not args.no_peer:
            peer = run_peer(path, steps=args.steps, mode="oedo", repeat=args.repeat)
            if "particle_steps_per_s" in peer:
                row["lammps_particle_steps_per_s"] = peer["particle_steps_per_s"]
                row["ratio_oval_over_lammps"] = (
                    ours["particle_steps_per_s"] / peer["particle_steps_per_s"]
                )
            else:
                row["lammps"] = peer.get("skipped") or peer.get("error")
        print(json.dumps(row), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
