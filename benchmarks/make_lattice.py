#!/usr/bin/env python3
"""Write a small periodic lattice D-file, for measuring the fixed cost of a
time step (where the per-particle work is small).

    python benchmarks/make_lattice.py /tmp/Dtiny64 --side 8            # 64 disks
    python benchmarks/make_lattice.py /tmp/Dtiny64s --side 4 --dim 3   # 64 spheres
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from oval_core.api import Assembly, write_dfile


def lattice(side: int, dim: int, spacing: float = 0.99) -> Assembly:
    """``side``^dim particles of radius 0.5 on a square (cubic) lattice,
    touching with an overlap of 1 − spacing."""
    axes = [(np.arange(side) + 0.5) * spacing] * dim
    points = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, dim)
    n = points.shape[0]
    positions = np.zeros((n, 3))
    positions[:, :dim] = points
    cell = np.eye(3)
    cell[:dim, :dim] *= side * spacing
    return Assembly(kshape=1 if dim == 2 else 4, dim=dim, xcell=cell,
                    shape_params=np.full((n, 1), 0.5), positions=positions,
                    orientations=np.zeros((n, 0)), source="<lattice>")  # fmt: skip


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dfile")
    parser.add_argument("--side", type=int, default=8)
    parser.add_argument("--dim", type=int, choices=(2, 3), default=2)
    args = parser.parse_args(argv)
    write_dfile(args.dfile, lattice(args.side, args.dim))
    return 0


if __name__ == "__main__":
    sys.exit(main())
