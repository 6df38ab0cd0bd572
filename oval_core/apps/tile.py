"""``oval tile``: a bigger dense assembly from periodic images of a small one.

A periodic D-file describes an infinite assembly; any block of K1 × K2 (× K3)
of its cells is again a valid periodic assembly with the same void ratio,
coordination number and overlaps, only with K1·K2·K3 times the particles.
That is how the scaling benchmarks reach 10⁶ particles without an hour of
packing (issue "Speed": flat cost from 10³ to 10⁶ particles).

The new cell's edge vectors are the old ones times the counts (the columns
of ``xcell``; a sheared cell stays sheared, upper triangular); image
(i, j, k) of particle p sits at ``x_p + i c1 + j c2 + k c3``, in image-major
order so that particles near in the file stay near in memory.
"""

from __future__ import annotations

import click
import numpy as np

from oval_core.api import Assembly, InputError, read_dfile, user_errors, write_dfile


def parse_counts(text: str, dim: int) -> tuple[int, int, int]:
    """``"10x10"`` (2D) or ``"4x4x4"`` (3D) → three counts (K3 = 1 in 2D)."""
    parts = text.lower().replace("×", "x").split("x")
    if len(parts) != dim:
        raise InputError(
            f"--times {text!r}: a {dim}D assembly needs {dim} counts, e.g. "
            + ("'10x10'" if dim == 2 else "'4x4x4'")
        )
    try:
        counts = [int(part) for part in parts]
    except ValueError:
        raise InputError(f"--times {text!r}: expected whole numbers such as '10x10'") from None
    if any(count < 1 for count in counts):
        raise InputError(f"--times {text!r}: every count must be at least 1")
    while len(counts) < 3:
        counts.append(1)
    return counts[0], counts[1], counts[2]


def tile_assembly(assembly: Assembly, counts: tuple[int, int, int]) -> Assembly:
    """The assembly repeated ``counts`` times along the cell's edge vectors."""
    k1, k2, k3 = counts
    if assembly.dim == 2 and k3 != 1:
        raise InputError("a 2D assembly tiles in two directions only")
    cell = np.asarray(assembly.xcell, dtype=float)
    shifts = np.array(
        [i * cell[:, 0] + j * cell[:, 1] + k * cell[:, 2]
         for k in range(k3) for j in range(k2) for i in range(k1)]
    )  # fmt: skip
    if assembly.dim == 2:
        shifts[:, 2] = 0.0
    images = shifts.shape[0]
    positions = (assembly.positions[None, :, :] + shifts[:, None, :]).reshape(-1, 3)
    new_cell = cell.copy()
    for axis, count in enumerate(counts):
        new_cell[:, axis] *= count
    if assembly.dim == 2:
        new_cell[2, 2] = cell[2, 2]
    return Assembly(
        kshape=assembly.kshape,
        dim=assembly.dim,
        xcell=new_cell,
        shape_params=np.tile(assembly.shape_params, (images, 1)),
        positions=positions,
        orientations=np.tile(assembly.orientations, (images, 1)),
        beta=assembly.beta,
        source=f"{assembly.source} tiled {k1}x{k2}" + (f"x{k3}" if assembly.dim == 3 else ""),
    )


@click.command("tile")
@click.argument("dfile")
@click.option("--times", "times", required=True, metavar="K1xK2[xK3]",
              help="How many cells along each edge, e.g. 10x10 (2D) or 4x4x4 (3D).")
@click.option("-o", "--output", required=True, help="The D-file to write.")
@user_errors
def tile_command(dfile: str, times: str, output: str) -> None:
    """Write a D-file of K1 × K2 (× K3) periodic images of DFILE."""
    assembly = read_dfile(dfile)
    tiled = tile_assembly(assembly, parse_counts(times, assembly.dim))
    write_dfile(output, tiled)
    click.echo(f"{output}: {tiled.n} particles ({assembly.n} × {tiled.n // assembly.n}), "
               f"cell {' × '.join(f'{tiled.xcell[a, a]:.6g}' for a in range(assembly.dim))}")
