"""A short biaxial run that leaves G-files for the plots (tests, gallery, trying things out).

The 1000-circle sample (samples/startfiles/Dcircles_1000) is relaxed, then
compressed vertically at the rate of samples/runfiles/LoadComp, with
``iplot = 1`` on the segments that follow (§8.2.13, §17, Fig. 12):

* ``G002…`` at the start of loading, ``G003…`` after ``load`` time units,
* ``G004…`` after ``step`` more (a rate interval: G003 → G004),
* ``G005…`` after unloading for ``unload`` time units (the third state C
  of the elastic/inelastic separation: A = G003, B = G004, C = G005).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
STARTFILE = REPO / "samples" / "startfiles" / "Dcircles_1000"
RUNFILE = REPO / "samples" / "runfiles" / "LoadComp"


def sample_gfiles(folder: str | Path, *, load: float = 600.0, step: float = 100.0,
                  unload: float = 60.0, rate: float = 5.0e-7,
                  startfile: str | Path = STARTFILE) -> dict[str, Path]:  # fmt: skip
    """Run the sample (unless its G-files are already in ``folder``); return the
    G-files by role: ``start``, ``A``, ``B``, ``C``."""
    from oval_core.api import Run, read_runfile, scene_from_legacy, write_runfile

    folder = Path(folder)
    name = "PlotSample"
    files = {role: folder / f"G{k:03d}{name}.h5" for role, k in
             (("start", 2), ("A", 3), ("B", 4), ("C", 5))}  # fmt: skip
    if all(path.exists() for path in files.values()):
        return files
    folder.mkdir(parents=True, exist_ok=True)
    params, segments = read_runfile(RUNFILE)
    relax, compress = segments[0], segments[1]

    def segment(duration, iplot, sign=-1.0, icontr="100000"):
        rates = list(compress.defrat)
        rates[1] = sign * rate
        return dataclasses.replace(compress, finalv=duration, iplot=iplot, ipts=50,
                                   defrat=tuple(rates), icontr=icontr)  # fmt: skip

    path = [dataclasses.replace(relax, ipts=50), segment(load, 1), segment(step, 1),
            segment(unload, 1, sign=1.0, icontr="101000"), segment(5.0, 1)]  # fmt: skip
    runfile = folder / name
    write_runfile(runfile, params, path)
    scene = scene_from_legacy(str(runfile), str(startfile))
    scene.plugins["writers"] = ["gfile"]
    Run(scene, out_dir=folder).run()
    return files
