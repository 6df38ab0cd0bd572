#!/usr/bin/env python3
"""Make the plot gallery (docs/gallery.md, docs/img/gallery/): one SVG of each plot
type from a biaxial compression of the shipped 1000-circle sample.

The run (about 20 s) leaves G-files at 0.2 % vertical strain (A), 0.02 % later
(B) and after a small unloading (C), as in oval_plugins.plot_types.sample.

    python docs/make_gallery.py [--out docs/img/gallery] [--work /tmp/oval-gallery]

Set SOURCE_DATE_EPOCH for a fixed date in the footers.
"""

from __future__ import annotations

import argparse
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
OVALS = REPO.parent / "shared" / "reference" / "startfiles" / "Dovals_1002_1d"

#: (type, extra options, G-files) for each picture; "AB" a rate, "ABC" the elastic split
GALLERY = [
    ("part_posn", {}, "A"),
    ("graph", {"subset": (0.0, 0.5, 0.0, 0.5), "ilabel": True}, "A"),
    ("contact_forc", {"inorm": "tangential"}, "A"),
    ("contact_stress", {}, "A"),
    ("part_move", {"idef": "relative", "ncopy": (2, 1)}, "AB"),
    ("part_rotat", {}, "AB"),
    ("move_rotat", {"idef": "relative", "subset": (0.3, 0.6, 0.3, 0.6)}, "AB"),
    ("cell_def", {"ifiltr": "right-slip", "beta": 60.0, "inorm": "tangential",
                  "idef": "relative"}, "AB"),
    ("contact_move", {"inorm": "tangential"}, "AB"),
    ("contact_def", {"ifiltr": "right-slip", "beta": 60.0, "idef": "relative"}, "AB"),
    ("contact_dforc", {"inorm": "normal"}, "AB"),
    ("contact_dstres", {}, "AB"),
    ("cell_rotat", {}, "AB"),
    ("cell_rotgrad", {}, "AB"),
    ("contact_disloc", {}, "AB"),
    ("contact_slip", {}, "AB"),
    ("contact_dis", {}, "AB"),
]  # fmt: skip
EXTRAS = [
    ("part_move", {"ielast": "inelastic", "idef": "relative"}, "ABC", "part_move_inelastic"),
    ("contact_move", {"motion": "rolling", "inorm": "tangential"}, "AB", "contact_move_rolling"),
]


def main() -> None:
    from oval_core.plotting.framework import build_options, make_plot
    from oval_plugins.plot_types.sample import sample_gfiles

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(REPO / "docs" / "img" / "gallery"))
    parser.add_argument("--work", default="/tmp/oval-gallery")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    files = sample_gfiles(Path(args.work) / "circles", load=4000.0, step=400.0, unload=15.0)
    for name, flags, roles, *stem in GALLERY + EXTRAS:
        opts = build_options(istran=2, **flags)
        path = make_plot(name, [str(files[r]) for r in roles], opts, prefix=str(out / "g"))
        if stem:
            path = path.rename(out / f"{stem[0]}.svg")
        else:
            path = path.rename(out / f"{name}.svg")
        print(f"{path}  {path.stat().st_size // 1024} kB")
    if OVALS.exists():  # OVAL's own oval sample, where ../shared is at hand
        ovals = sample_gfiles(Path(args.work) / "ovals", load=200.0, step=50.0, startfile=OVALS)
        for name, flags, roles in (("part_posn", {"subset": (0.0, 0.4, 0.0, 0.4)}, "A"),
                                   ("contact_forc", {"inorm": "tangential"}, "A")):  # fmt: skip
            opts = build_options(istran=2, **flags)
            path = make_plot(name, [str(ovals[r]) for r in roles], opts, prefix=str(out / "g"))
            path = path.rename(out / f"ovals_{name}.svg")
            print(f"{path}  {path.stat().st_size // 1024} kB")


if __name__ == "__main__":
    main()
