#!/usr/bin/env python3
"""Run the peer code LAMMPS on an OVAL D-file, side by side with oval's benchmark.

The peer's files live outside the project, in ``shared/peers/lammps``
(README.md, in.biax2d, in.biax3d, packing.py); they are used from there,
never copied. For each D-file this script

1. converts it to a LAMMPS data file (atom_style sphere) with the peer's
   ``packing.py d2data`` (run as a subprocess from its own folder),
2. runs ``lmp -in in.biax2d`` (kshape 1, disks) or ``lmp -in in.biax3d``
   (kshape 4, spheres) in a temporary folder with the variables the peer's
   README uses (data, mode, nsteps, csv, log),
3. parses ``Loop time of X on P procs for S steps with N atoms`` from the
   log and prints one JSON line::

     {"peer": "lammps", "file": "Dcircls_4008_2", "n": 4008, "steps": 20000,
      "loop_time_s": 1.9, "particle_steps_per_s": 4.2e7, "ranks": 1, ...}

With ``--repeat K`` the run is done K times and the median loop time is
reported (all K are in ``loop_times_s``).

When LAMMPS (``lmp``) or the peer folder is missing, or the D-file holds a
shape LAMMPS's scripts do not model (anything but kshape 1 or 4), the line
carries ``"skipped": reason`` instead and the exit code is 0, so oval's
benchmark can call this optionally. A LAMMPS run that fails gives
``"error": ...`` and exit code 1.

It lives in the package so that ``oval bench throughput --peer lammps`` can
use it; ``benchmarks/peer_lammps.py`` runs its ``main``. Other code imports it
with::

    from oval_core.apps.peer_lammps import run_peer
    row = run_peer(dfile, steps=20000, mode="oedo", repeat=1)

Install LAMMPS: ``apt-get update && apt-get install -y lammps`` (Debian 12
ships LAMMPS 29 Sep 2021, binary ``/usr/bin/lmp``, with the GRANULAR package).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]

#: lateral modes accepted by in.biax2d / in.biax3d: ``servo`` (fix
#: press/berendsen holds the lateral pressure) and ``oedo`` (lateral box
#: lengths fixed, which the peer's README table calls "fixed").
MODES = ("oedo", "servo")
MODE_ALIASES = {"fixed": "oedo", "oedometric": "oedo", "stress": "servo"}
DEFAULT_MODE = "oedo"  # the mode of the command in the peer's README
DEFAULT_STEPS = 20000

_LOOP_RE = re.compile(
    r"^Loop time of\s+([0-9.eE+-]+)\s+on\s+(\d+)\s+procs\s+for\s+(\d+)\s+steps\s+with\s+(\d+)\s+atoms",
    re.M,
)
_TIMESTEP_RE = re.compile(r"^timestep\s+([0-9.eE+-]+)\s*$", re.M)
_VERSION_RE = re.compile(r"^LAMMPS \(([^)]*)\)", re.M)
_NEIGH_RE = re.compile(r"^Neighbor list builds\s*=\s*(\d+)", re.M)


def peer_dir() -> Path | None:
    """The folder holding the peer's scripts (env OVAL_LAMMPS_PEER_DIR wins)."""
    cands = []
    env = os.environ.get("OVAL_LAMMPS_PEER_DIR")
    if env:
        cands.append(Path(env))
    for base in (Path.cwd(), REPO):
        cands += [base.parent / "shared" / "peers" / "lammps", base / "shared" / "peers" / "lammps"]
    for c in cands:
        if (c / "packing.py").is_file() and (c / "in.biax2d").is_file():
            return c
    return None


def find_lmp() -> str | None:
    """Path of the LAMMPS binary (env OVAL_LMP wins), or None."""
    env = os.environ.get("OVAL_LMP")
    if env:
        return shutil.which(env) or (env if os.access(env, os.X_OK) else None)
    return shutil.which("lmp") or shutil.which("lmp_serial") or shutil.which("lmp_mpi")


def resolve_dfile(name: str | os.PathLike) -> Path:
    """A D-file path; a bare name is also looked up in shared/reference/startfiles."""
    p = Path(name)
    if p.is_file():
        return p
    for base in (
        Path.cwd().parent / "shared" / "reference" / "startfiles",
        REPO.parent / "shared" / "reference" / "startfiles",
    ):
        if (base / p.name).is_file():
            return base / p.name
    return p


def dfile_kshape(path: Path) -> int:
    with open(path) as f:
        return int(f.readline().split()[0])


def _base(dfile, mode, steps, ranks) -> dict:
    return {
        "peer": "lammps",
        "file": Path(dfile).name,
        "mode": mode,
        "steps": steps,
        "ranks": ranks,
    }


def _convert(pdir: Path, dfile: Path, out: Path) -> None:
    """D-file -> LAMMPS data file with the peer's packing.py (needs numpy + scipy)."""
    script = str(pdir / "packing.py")
    errs = []
    pythons = [sys.executable] + [
        p for p in (shutil.which("python3"),) if p and p != sys.executable
    ]
    for py in pythons:
        r = subprocess.run(
            [py, script, "d2data", str(dfile), str(out)], cwd=pdir, capture_output=True, text=True
        )
        if r.returncode == 0 and out.is_file():
            return
        errs.append("%s: %s" % (py, (r.stderr or r.stdout).strip()[-500:]))
    raise RuntimeError("packing.py d2data failed: " + " | ".join(errs))


def _lmp_cmd(lmp: str, ranks: int) -> list[str]:
    if ranks <= 1:
        return [lmp]
    mpirun = shutil.which("mpirun") or shutil.which("mpiexec")
    if not mpirun:
        raise RuntimeError("ranks=%d needs mpirun, which is not on PATH" % ranks)
    cmd = [mpirun, "-np", str(ranks)]
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        cmd.append("--allow-run-as-root")  # Open MPI refuses root otherwise
    return cmd + [lmp]


def parse_log(text: str) -> dict:
    """Figures from a LAMMPS log: the last 'Loop time' line, timestep, version."""
    loops = _LOOP_RE.findall(text)
    if not loops:
        raise RuntimeError("no 'Loop time of ...' line in the LAMMPS log")
    t, procs, steps, atoms = loops[-1]
    out = {"loop_time_s": float(t), "procs": int(procs), "steps": int(steps), "n": int(atoms)}
    ts = _TIMESTEP_RE.findall(text)
    if ts:
        out["timestep"] = float(ts[-1])
    v = _VERSION_RE.search(text)
    if v:
        out["lammps_version"] = v.group(1)
    nb = _NEIGH_RE.findall(text)
    if nb:
        out["neighbor_list_builds"] = int(nb[-1])
    return out


def run_peer(
    dfile,
    steps: int = DEFAULT_STEPS,
    mode: str = DEFAULT_MODE,
    repeat: int = 1,
    ranks: int = 1,
    timeout: float | None = None,
    keep: str | None = None,
) -> dict:
    """Run LAMMPS on ``dfile`` ``repeat`` times; return one result dict.

    The dict has ``particle_steps_per_s`` (= n * steps / median loop time) on
    success, ``skipped`` (a reason) when LAMMPS or the peer is not available
    or the shape is unsupported, or ``error`` when a run failed. It never
    raises for those cases. ``keep`` names a folder to keep the last run's
    data file, log and csv in.
    """
    mode = MODE_ALIASES.get(mode, mode)
    dfile = resolve_dfile(dfile)
    row = _base(dfile, mode, steps, ranks)
    if mode not in MODES:
        row["error"] = "mode %r not in %s (in.biax2d/in.biax3d accept these)" % (mode, MODES)
        return row
    lmp = find_lmp()
    if lmp is None:
        row["skipped"] = "LAMMPS binary 'lmp' not found on PATH (apt-get install -y lammps)"
        return row
    pdir = peer_dir()
    if pdir is None:
        row["skipped"] = "peer folder shared/peers/lammps not found (set OVAL_LAMMPS_PEER_DIR)"
        return row
    if not dfile.is_file():
        row["error"] = "D-file not found: %s" % dfile
        return row
    try:
        kshape = dfile_kshape(dfile)
    except (OSError, ValueError, IndexError) as e:
        row["error"] = "cannot read kshape of %s: %s" % (dfile, e)
        return row
    if kshape not in (1, 4):
        row["skipped"] = "kshape %d: the LAMMPS peer models only disks (1) and spheres (4)" % kshape
        return row
    dim = 3 if kshape == 4 else 2
    infile = pdir / ("in.biax3d" if dim == 3 else "in.biax2d")
    row.update(dim=dim, input=infile.name)
    env = dict(os.environ, OMP_NUM_THREADS="1")
    times = []
    try:
        with tempfile.TemporaryDirectory(prefix="peer_lammps_") as tmp:
            tmp = Path(tmp)
            data = tmp / (dfile.name + ".data")
            _convert(pdir, dfile, data)
            base_cmd = _lmp_cmd(lmp, ranks)
            for k in range(max(1, repeat)):
                log, csv = tmp / ("run%d.log" % k), tmp / ("run%d.csv" % k)
                cmd = base_cmd + [
                    "-in",
                    str(infile),
                    "-var",
                    "data",
                    str(data),
                    "-var",
                    "mode",
                    mode,
                    "-var",
                    "nsteps",
                    str(steps),
                    "-var",
                    "csv",
                    str(csv),
                    "-log",
                    str(log),
                    "-screen",
                    "none",
                ]
                r = subprocess.run(
                    cmd, cwd=tmp, env=env, capture_output=True, text=True, timeout=timeout
                )
                text = log.read_text() if log.is_file() else ""
                if r.returncode != 0:
                    tail = (text or r.stdout + r.stderr).strip().splitlines()[-8:]
                    raise RuntimeError("lmp exited %d: %s" % (r.returncode, " / ".join(tail)))
                p = parse_log(text)
                if p["steps"] != steps:
                    raise RuntimeError("log reports %d steps, asked %d" % (p["steps"], steps))
                times.append(p["loop_time_s"])
            if keep:
                kd = Path(keep) / dfile.name
                kd.mkdir(parents=True, exist_ok=True)
                for f in tmp.iterdir():
                    shutil.copy2(f, kd / f.name)
    except (RuntimeError, OSError, subprocess.TimeoutExpired) as e:
        row["error"] = str(e)
        return row
    t = statistics.median(times)
    row.update(
        n=p["n"],
        steps=p["steps"],
        loop_time_s=t,
        particle_steps_per_s=p["n"] * p["steps"] / t,
        ranks=p["procs"],
        repeat=len(times),
        loop_times_s=times,
    )
    for key in ("timestep", "lammps_version", "neighbor_list_builds"):
        if key in p:
            row[key] = p[key]
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "dfiles",
        nargs="+",
        help="OVAL D-files (a bare name is looked up in "
        "shared/reference/startfiles), e.g. Dcircls_4008_2 Dsphere_1800",
    )
    ap.add_argument(
        "--steps", type=int, default=DEFAULT_STEPS, help="time steps (default %(default)s)"
    )
    ap.add_argument(
        "--mode",
        default=DEFAULT_MODE,
        help="lateral condition: oedo (lateral box fixed; alias 'fixed') or servo "
        "(lateral stress servo); default %(default)s as in the peer README",
    )
    ap.add_argument("--repeat", type=int, default=1, help="runs per file; the median is reported")
    ap.add_argument("--ranks", type=int, default=1, help="MPI ranks (mpirun -np) (default 1)")
    ap.add_argument("--timeout", type=float, default=None, help="seconds per LAMMPS run")
    ap.add_argument(
        "--keep",
        default=None,
        help="folder to keep the last run's data/log/csv in (one subfolder per D-file)",
    )
    a = ap.parse_args(argv)
    rc = 0
    for f in a.dfiles:
        row = run_peer(
            f,
            steps=a.steps,
            mode=a.mode,
            repeat=a.repeat,
            ranks=a.ranks,
            timeout=a.timeout,
            keep=a.keep,
        )
        print(json.dumps(row), flush=True)
        if "error" in row:
            rc = 1
    return rc


if __name__ == "__main__":
    sys.exit(main())
