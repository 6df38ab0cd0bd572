#!/usr/bin/env python3
"""What a user waits for before the first step: ``oval run`` of a tiny scene,
cold (empty kernel cache: everything compiles) and warm (second run: numba's
on-disk cache). Prints wall times of the whole command.

    python benchmarks/startup.py
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def main() -> int:
    sys.path.insert(0, str(REPO / "tests"))
    from conftest import disks

    from oval_core.formats.dfile import write_dfile
    from oval_core.formats.runfile import read_runfile, write_runfile

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        pos = [[a + 0.5, b + 0.5] for a in range(4) for b in range(4)]
        write_dfile(tmp / "Dtiny", disks([0.5] * 16, [[x * 0.995, y * 0.995] for x, y in pos],
                                         [[4 * 0.995, 0], [0, 4 * 0.995]]))  # fmt: skip
        params, segments = read_runfile(REPO / "samples" / "runfiles" / "LoadComp")
        segments[0].finalv = 4.0
        segments[1].finalv = 4.0
        write_runfile(tmp / "Tiny", params, segments)
        # an empty numba cache too, so "cold" compiles every kernel like a fresh install
        env = dict(os.environ, OVAL_CACHE_DIR=str(tmp / "cache"), NUMBA_CACHE_DIR=str(tmp / "nb"))
        times = {}
        for label in ("cold", "warm", "warm2"):
            started = time.perf_counter()
            subprocess.run([sys.executable, "-m", "oval_core.cli", "run", "Tiny", "Dtiny",
                            "--out", "out"], cwd=tmp, env=env, check=True,
                           capture_output=True)  # fmt: skip
            times[label] = time.perf_counter() - started
        started = time.perf_counter()
        subprocess.run([sys.executable, "-c", "import oval_core.run"], env=env, check=True)
        times["import_only"] = time.perf_counter() - started
    print(json.dumps({k: round(v, 3) for k, v in times.items()}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
