"""Write the platen files (manual §7.4) of samples/runfiles/PlatenBiaxial and
samples/runfiles/PlatenTriaxial: a row of equal circles just below and one
just above the 1000 disks of samples/startfiles/Dcircles_1000, spanning the
periodic width in x1 (Pcircles_1000_bottom, _top), and a square grid of equal
spheres just below and one just above the 1800 spheres of
samples/startfiles/Dspheres_1800, spanning the periodic x1 × x3 cross-section
(Pspheres_1800_bottom, _top).

    python samples/platens/make_platens.py

Each row has ``count`` circles of radius ``radius`` spaced evenly across the
cell in x1 (the small gaps keep the platen particles from touching each
other); each circle is put as close to the assembly as it goes without
overlapping a disk (or a disk's periodic image in x1), so the rows fit the
rough surfaces the periodic cell leaves when it is cut at x2 = 0: every
platen particle touches a disk and the assembly has no gap to fall into.
Both rows: translation constrained in x1 and x2 (they follow F), rotation
constrained (they turn with the cell), idirec = 2. The sphere grids likewise
(``count`` × ``count`` spheres, each the nearest it goes to a sphere or a
sphere's periodic image in x1 and x3), every translation and rotation
constrained, idirec = 2.
"""

from pathlib import Path

import numpy as np

from oval_core.formats.dfile import read_dfile
from oval_plugins.boundary_external_particles.platens import PlatenSet, write_platen_file

HERE = Path(__file__).resolve().parent
START = HERE.parent / "startfiles" / "Dcircles_1000"
START_3D = HERE.parent / "startfiles" / "Dspheres_1800"


def circles(radius: float = 0.5, count: int = 25) -> None:
    """The two rows of circles for Dcircles_1000."""
    assembly = read_dfile(START)
    r = assembly.shape_params[:, 0]
    y = assembly.positions[:, 1]
    width = float(assembly.xcell[0, 0])
    x = (np.arange(count) + 0.5) * width / count
    # the x1 distance of each platen particle to each disk's nearest x1 image
    dx = x[:, None] - assembly.positions[None, :, 0]
    dx -= width * np.round(dx / width)
    reach = r[None, :] + radius
    near = np.abs(dx) < reach
    lift = np.sqrt(np.where(near, reach**2 - dx**2, 0.0))
    below = np.where(near, y[None, :] - lift, np.inf).min(axis=1)
    above = np.where(near, y[None, :] + lift, -np.inf).max(axis=1)
    for name, level in (("Pcircles_1000_bottom", below), ("Pcircles_1000_top", above)):
        positions = np.column_stack([x, level, np.zeros(count)])
        platen = PlatenSet(
            ixfix=np.array([1, 1, 0]),
            ithfix=np.array([0, 0, 1]),
            idirec=1,
            radius=np.full(count, radius),
            positions=positions,
            source=name,
            lines=np.zeros(count, dtype=np.int64),
        )
        write_platen_file(HERE / name, platen, dim=2)
        print(f"{name}: {count} circles of radius {radius}, mean x2 = {level.mean():.6g}")


def spheres(radius: float = 0.5, count: int = 10) -> None:
    """The two grids of spheres for Dspheres_1800 (the cell is orthogonal)."""
    assembly = read_dfile(START_3D)
    r = assembly.shape_params[:, 0]
    y = assembly.positions[:, 1]
    width1 = float(assembly.xcell[0, 0])
    width3 = float(assembly.xcell[2, 2])
    g1, g3 = np.meshgrid((np.arange(count) + 0.5) * width1 / count,
                         (np.arange(count) + 0.5) * width3 / count, indexing="ij")  # fmt: skip
    x, z = g1.ravel(), g3.ravel()
    # the x1 and x3 distances of each platen sphere to each sphere's nearest image
    dx = x[:, None] - assembly.positions[None, :, 0]
    dx -= width1 * np.round(dx / width1)
    dz = z[:, None] - assembly.positions[None, :, 2]
    dz -= width3 * np.round(dz / width3)
    reach = r[None, :] + radius
    across = dx**2 + dz**2
    near = across < reach**2
    lift = np.sqrt(np.where(near, reach**2 - across, 0.0))
    below = np.where(near, y[None, :] - lift, np.inf).min(axis=1)
    above = np.where(near, y[None, :] + lift, -np.inf).max(axis=1)
    size = x.size
    for name, level in (("Pspheres_1800_bottom", below), ("Pspheres_1800_top", above)):
        positions = np.column_stack([x, level, z])
        platen = PlatenSet(
            ixfix=np.array([1, 1, 1]),
            ithfix=np.array([1, 1, 1]),
            idirec=1,
            radius=np.full(size, radius),
            positions=positions,
            source=name,
            lines=np.zeros(size, dtype=np.int64),
        )
        write_platen_file(HERE / name, platen, dim=3)
        print(f"{name}: {size} spheres of radius {radius}, mean x2 = {level.mean():.6g}")


def main() -> None:
    circles()
    spheres()


if __name__ == "__main__":
    main()
