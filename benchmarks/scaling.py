#!/usr/bin/env python3
"""Cost per particle-step from 10³ to 10⁶ particles, and memory per particle.

Large assemblies are periodic tilings of OVAL's dense samples (``oval tile``:
the same void ratio, coordination and overlaps, K² or K³ times the
particles), so nothing is packed. Each size runs in a subprocess of its own
on the throughput benchmark's work (``oval_core.apps.bench``: linear contacts
with history and friction, x2 compressed, lateral sides fixed, no output),
which prints its particle-steps per second and its peak resident memory.
Bytes per particle are the marginal ones: the growth of the peak memory
from the smallest size, over the growth of the particle count (the
interpreter, numba and the compiled kernels are not per particle; below
~10⁵ particles the compiler's own peak hides the particles' memory).

    python benchmarks/scaling.py                      # disks and spheres, 10^3..10^6
    python benchmarks/scaling.py --max-n 200000 --svg docs/img/scaling.svg

Not a test: it prints one JSON line per size and a table, and draws the
log-log plot (particle-steps per second against particles) as SVG.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

#: (base D-file, tiling factors): disks 1002·K², spheres 1800·K³
SERIES = {
    "disks": ("Dcircls_1002_2", [1, 3, 10, 32]),
    "spheres": ("Dsphere_1800", [1, 2, 4, 8]),
}
WORK = 2.0e7  # particle-steps per measured run (the step count follows from n, 200 at least)


def measure_one(dfile: str, steps: int, repeat: int) -> dict:
    """In this process: the throughput of one D-file and the peak memory."""
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    from oval_core.apps.bench import throughput

    with tempfile.TemporaryDirectory() as out:
        row = throughput(dfile, steps=steps, repeat=repeat, out_dir=out)
    row["max_rss_bytes"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    return row


def measure(dfile: Path, repeat: int) -> dict:
    from oval_core.formats.dfile import read_dfile

    n = read_dfile(dfile).n
    steps = max(200, int(WORK / n))
    done = subprocess.run([sys.executable, __file__, "--one", str(dfile), "--steps", str(steps),
                           "--repeat", str(repeat)],
                          capture_output=True, text=True, check=True)  # fmt: skip
    return json.loads(done.stdout.strip().splitlines()[-1])


def tiled(base: Path, k: int, dim: int, folder: Path) -> Path:
    if k == 1:
        return base
    from oval_core.apps.tile import tile_assembly
    from oval_core.formats.dfile import read_dfile, write_dfile

    path = folder / f"{base.name}_x{k}"
    if not path.exists():
        write_dfile(path, tile_assembly(read_dfile(base), (k, k, k if dim == 3 else 1)))
    return path


def loglog_svg(path: Path, series: dict) -> None:
    """Particle-steps per second against particles, both axes logarithmic."""
    import math

    import svgwrite

    width, height, margin = 640, 420, 70
    points = [p for rows in series.values() for p in rows]
    xs = [math.log10(p[0]) for p in points]
    ys = [math.log10(p[1]) for p in points]
    x0, x1 = math.floor(min(xs)), math.ceil(max(xs))
    y0, y1 = math.floor(min(ys)), math.ceil(max(ys))

    def at(n, rate):
        u = (math.log10(n) - x0) / (x1 - x0)
        v = (math.log10(rate) - y0) / (y1 - y0)
        return margin + u * (width - 2 * margin), height - margin - v * (height - 2 * margin)

    dwg = svgwrite.Drawing(str(path), size=(width, height))
    dwg.add(dwg.rect((0, 0), (width, height), fill="white"))
    for e in range(x0, x1 + 1):
        x, _ = at(10**e, 10**y0)
        dwg.add(dwg.line((x, margin), (x, height - margin), stroke="#ddd"))
        dwg.add(dwg.text(f"10^{e}", insert=(x - 12, height - margin + 18), font_size=12))
    for e in range(y0, y1 + 1):
        _, y = at(10**x0, 10**e)
        dwg.add(dwg.line((margin, y), (width - margin, y), stroke="#ddd"))
        dwg.add(dwg.text(f"10^{e}", insert=(margin - 45, y + 4), font_size=12))
    dwg.add(dwg.text("particles", insert=(width / 2 - 30, height - 20), font_size=14))
    dwg.add(dwg.text("particle-steps per second (one core)", insert=(margin, margin - 20),
                     font_size=14))  # fmt: skip
    for (label, rows), colour in zip(series.items(), ("#1f77b4", "#d62728")):
        line = [at(n, rate) for n, rate in rows]
        dwg.add(dwg.polyline(line, stroke=colour, fill="none", stroke_width=2))
        for x, y in line:
            dwg.add(dwg.circle((x, y), 3, fill=colour))
        dwg.add(dwg.text(label, insert=(line[-1][0] + 6, line[-1][1]), fill=colour, font_size=13))
    dwg.save()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--one", help=argparse.SUPPRESS)
    parser.add_argument("--steps", type=int, default=200, help=argparse.SUPPRESS)
    parser.add_argument("--repeat", type=int, default=3, help="runs per size (median)")
    parser.add_argument("--max-n", type=float, default=1.1e6, help="largest assembly")
    parser.add_argument("--series", nargs="*", default=list(SERIES), choices=list(SERIES))
    parser.add_argument("--work", default=None, help="folder for the tiled D-files")
    parser.add_argument("--svg", default=None, help="draw the log-log plot here")
    args = parser.parse_args(argv)
    if args.one:
        print(json.dumps(measure_one(args.one, args.steps, args.repeat)))
        return 0
    from peer_lammps import resolve_dfile

    work = Path(args.work or tempfile.mkdtemp(prefix="oval_scaling_"))
    work.mkdir(parents=True, exist_ok=True)
    plotted = {}
    for label in args.series:
        name, factors = SERIES[label]
        base = resolve_dfile(name)
        dim = 3 if label == "spheres" else 2
        rows = []
        from oval_core.formats.dfile import read_dfile

        n_base = read_dfile(base).n
        for k in factors:
            if n_base * k**dim > args.max_n:
                break
            row = measure(tiled(base, k, dim, work), args.repeat)
            rows.append(row)
            smallest = rows[0]
            grown = row["n"] - smallest["n"]
            row["bytes_per_particle"] = (
                (row["max_rss_bytes"] - smallest["max_rss_bytes"]) / grown if grown else None
            )
            row["cost_vs_smallest"] = smallest["particle_steps_per_s"] / row["particle_steps_per_s"]
            print(json.dumps(dict(row, series=label, tiles=k)), flush=True)
        plotted[label] = [(r["n"], r["particle_steps_per_s"]) for r in rows]
        print(f"\n{label}: n, particle-steps/s, cost per particle-step vs the smallest, "
              f"peak memory (MB), bytes per particle beyond the smallest run's")  # fmt: skip
        for r in rows:
            bpp = f"{r['bytes_per_particle']:.0f}" if r["bytes_per_particle"] is not None else "-"
            print(f"  {r['n']:>8}  {r['particle_steps_per_s']:.3e}  "
                  f"{r['cost_vs_smallest']:.2f}  {r['max_rss_bytes'] / 1e6:8.0f}  {bpp}")  # fmt: skip
    if args.svg:
        loglog_svg(Path(args.svg), plotted)
        print(f"wrote {args.svg}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
