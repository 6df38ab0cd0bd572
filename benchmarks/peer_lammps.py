#!/usr/bin/env python3
"""Run the peer code LAMMPS on OVAL D-files and print one JSON line each.

The runner is ``oval_core.apps.peer_lammps`` (``oval bench throughput --peer
lammps`` uses it too); this script is its command line, and the other
benchmark scripts import ``run_peer`` and ``resolve_dfile`` from here.
"""
from __future__ import annotations

import sys

from oval_core.apps.peer_lammps import main, resolve_dfile, run_peer  # noqa: F401

if __name__ == "__main__":
    sys.exit(main())
