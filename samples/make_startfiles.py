#!/usr/bin/env python
"""Make oval's own dense periodic sample assemblies (D-file StartFiles).

A thin wrapper around :func:`oval_core.apps.pack.pack` (``oval pack``), which
holds the recipe (manual §12: a sparse gas compressed isotropically with
friction turned off, D50 = 1.00) and documents its stages; see
docs/pack.md. This script knows the shipped files -- their names, seeds and
targets -- writes them into samples/startfiles/ and prints their Table 5
attributes as a user's first run sees them (LoadComp's parameters: friction
0.5, tangential forces zero; chi1 at the start and after LoadComp's first
segment, 10 time units at rest).

The same seed gives the same file, byte for byte, with the same oval core.

Usage::

    python samples/make_startfiles.py --all              # every shipped file
    python samples/make_startfiles.py --file Dovals_4000 # one of them
    python samples/make_startfiles.py --shape circle -n 200 -o /tmp/Dtest
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from oval_core.apps.pack import measure, pack, write_pack
from oval_core.formats.dfile import read_dfile

HERE = Path(__file__).resolve().parent

#: (file name, shape, N, seed, options of oval_core.apps.pack.pack)
SHIPPED = (
    ("Dcircles_1000", "circle", 1000, 1, dict(target_overlap=3.0e-4)),
    ("Dcircles_4000", "circle", 4000, 2, dict(target_overlap=3.0e-4)),
    ("Dspheres_1800", "sphere", 1800, 3, dict(target_overlap=3.2e-4)),
    # Table 5's ovals as OVAL's own: aspect ratio (long/short) uniform in
    # 1.05-1.40, beta 30°; dense: frictionless (Dovals_1002_2d); loose: the
    # rotations prevented while compacting (krotat = 1), which gives what
    # OVAL's Dovals_1002_1d is: loose, and a force equilibrium without
    # tangential forces; overlaps as Table 5's in the mean-volume-diameter sense
    ("Dovals_1000_dense", "oval", 1000, 4, dict(target_overlap=1.3e-4, beta=30.0)),
    (
        "Dovals_1000_loose",
        "oval",
        1000,
        5,
        dict(target_overlap=1.9e-4, beta=30.0, fix_rotation=True),
    ),
    ("Dovals_4000", "oval", 4000, 6, dict(target_overlap=1.45e-4, beta=30.0)),
)


def attributes(path: str | Path) -> dict:
    """Table 5's attributes of a D-file as a fresh run sees it (friction 0.5,
    tangential forces zero), and chi1 after 10 time units at rest."""
    out = measure(read_dfile(path), friction=0.5, settle=10.0)
    out["file"] = str(path)
    out["chi1_after_10"] = out["chi1_after"]
    return out


def print_attributes(a: dict) -> None:
    print(
        f"{a['file']}: {a['n']} {a['shape']} particles, "
        f"mean radii {a['radius_min']:.4f}..{a['radius_max']:.4f}, D50 {a['d50']:.4f}"
    )
    print(f"  void ratio            {a['void_ratio']:.5f}")
    print(f"  solids fraction       {a['solids_fraction']:.5f}")
    print(f"  contacts              {a['contacts']}")
    print(f"  coordination 2C/N     {a['coordination']:.3f}")
    print(f"  mean overlap / D50    {a['overlap_d50']:.3e}   (max {a['max_overlap_d50']:.3e})")
    print(
        f"  mean overlap / Dmv    {a['overlap_ratio']:.3e}   "
        f"(Dmv = {a['mean_volume_diameter']:.4f}, diameter of the mean-volume particle)"
    )
    print(f"  stress (diagonal)     {' '.join(f'{x:.4e}' for x in a['stress'])}")
    print(f"  mean stress           {a['mean_stress']:.4e}")
    print(
        f"  chi1 fresh start      {a['chi1_start']:.2e}   (after 10 time units at rest: "
        f"{a['chi1_after_10']:.2e})",
        flush=True,
    )


def make_one(shape: str, n: int, seed: int, out: Path, verbose: bool = True, **options) -> dict:
    """Pack, write ``out`` and return its attributes (:func:`attributes`)."""
    progress = (lambda line: print(line, flush=True)) if verbose else None
    assembly, report = pack(shape, n, seed=seed, progress=progress, **options)
    write_pack(out, assembly)
    attrs = attributes(out)
    attrs.update(
        wall=report["wall_time"],
        sim_time=report["sim_time"],
        cycles=report["time_steps"],
        chi1_end=report["chi1_compaction"],
        seed=seed,
    )
    print(
        f"wrote {out}  ({report['wall_time']:.1f} s wall, {report['stages']} stages, "
        f"{report['time_steps']} time steps, final chi1 of the compaction "
        f"{report['chi1_compaction']:.2e})"
    )
    for warning in report["warnings"]:
        print(f"  warning: {warning}")
    print_attributes(attrs)
    return attrs


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--shape", default="circle", help="a shape plugin (circle, oval, ...)")
    parser.add_argument("-n", type=int, default=1000, help="number of particles")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("-o", "--out", help="the D-file to write")
    parser.add_argument(
        "--target-overlap",
        type=float,
        default=None,
        help="mean overlap / D50 to aim at (default 3e-4; with --all/--file each "
        "shipped file's own)",
    )
    parser.add_argument("--friction", type=float, default=None, help="friction while compacting")
    parser.add_argument(
        "--all", action="store_true", help="make every shipped file in samples/startfiles/"
    )
    parser.add_argument(
        "--file",
        action="append",
        choices=[s[0] for s in SHIPPED],
        help="make this shipped file (repeatable)",
    )
    parser.add_argument("--quiet", action="store_true", help="no per-stage progress")
    args = parser.parse_args(argv)
    started = time.perf_counter()
    extra = {}
    if args.target_overlap is not None:
        extra["target_overlap"] = args.target_overlap
    if args.friction is not None:
        extra["friction"] = args.friction
    if args.all or args.file:
        chosen = [s for s in SHIPPED if args.all or s[0] in args.file]
        results = []
        for name, shape, n, seed, options in chosen:
            results.append(
                make_one(
                    shape,
                    n,
                    seed,
                    HERE / "startfiles" / name,
                    not args.quiet,
                    **{**options, **extra},
                )
            )
        print()
        print(
            "| file | N | void ratio | solids fraction | contacts | coordination 2C/N | "
            "ovl/D50 | ovl/Dmv | mean stress | chi1 at start | chi1 after 10 | wall |"
        )
        print("|---|---|---|---|---|---|---|---|---|---|---|---|")
        for (name, *_), a in zip(chosen, results, strict=True):
            print(
                f"| {name} | {a['n']} | {a['void_ratio']:.5f} | {a['solids_fraction']:.5f} | "
                f"{a['contacts']} | {a['coordination']:.3f} | {a['overlap_d50']:.3e} | "
                f"{a['overlap_ratio']:.3e} | {a['mean_stress']:.4e} | {a['chi1_start']:.1e} | "
                f"{a['chi1_after_10']:.1e} | {a['wall']:.0f} s |"
            )
    else:
        if not args.out:
            parser.error("-o OUT is needed (or --all, or --file NAME)")
        make_one(
            args.shape,
            args.n,
            args.seed,
            Path(args.out),
            not args.quiet,
            **{"target_overlap": 3e-4, **extra},
        )
    print(f"total {time.perf_counter() - started:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
