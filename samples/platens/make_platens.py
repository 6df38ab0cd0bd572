"""Write the two platen files (manual §7.4) of samples/runfiles/PlatenBiaxial:
a row of equal circles just below and one just above the 1000 disks of
samples/startfiles/Dcircles_1000, spanning the periodic width in x1.

    python samples/platens/make_platens.py

Each row has ``count`` circles of radius ``radius`` spaced evenly across the
cell in x1 (the small gaps keep the platen particles from touching each
other); each circle is put as close to the assembly as it goes without
overlapping a disk (or a disk's periodic image in x1), so the rows fit the
rough surfaces the periodic cell leaves when it is cut at x2 = 0: every
platen particle touches a disk and the assembly has no gap to fall into.
Both rows: translation constrained in x1 and x2 (they follow F), rotation
constrained (they turn with the cell), idirec = 2.
"""

from pathlib import Path

import numpy as np

from oval_core.formats.dfile import read_dfile
from oval_plugins.boundary_external_particles.platens import PlatenSet, write_platen_file

HERE = Path(__file__).resolve().parent
START = HERE.parent / "startfiles" / "Dcircles_1000"


def main(radius: float = 0.5, count: int = 25) -> None:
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


if __name__ == "__main__":
    main()
