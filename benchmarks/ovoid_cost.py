#!/usr/bin/env python3
"""Ovoids against spheres: cost per particle-step and a LoadComp-like run.

For OVAL's sphere sample and its three ovoid samples (Table 5, 1800
particles each), the same path: 20 steps to settle, then F22 compressed at
``--rate`` per step with σ11 and σ33 held by the servo (icontr 101000),
linear contacts (kn = 1, friction 0.5), body damping 0.05, time step and
mass assigned; ``--algori 1`` (default: one time step per deformation step,
so the cost is per particle-step) or 2 (LoadComp's: up to 101 time steps per
deformation step until chi1 < 0.01). Per sample it prints one JSON line:
particle-steps per second (the median of ``--repeat`` runs, measured
interleaved with the spheres, after a first run that compiles), the cost
per particle-step relative to the spheres, the final chi1 and energy
residual, the peak stress ratio q/p = (σ22 − (σ11 + σ33)/2)/|mean stress|
and the strain at the peak, the sweep count (mean Newton sweeps per
torus–torus contact, §11, over the outputs, the first of them from cold
starts; ``sweep_last`` the last output's, warm started as the steps are) and
the contacts where a start hit the sweep cap.
Not a test: it prints.

    python benchmarks/ovoid_cost.py                       # the four samples
    python benchmarks/ovoid_cost.py --steps 3000 --rate -1e-5 --repeat 3
    python benchmarks/ovoid_cost.py --runfile samples/runfiles/Biaxial --algori 1

With ``--runfile`` it measures strength instead of cost: the legacy RunFile
run on each file as it stands (its own plugins, time step and mass; only
``algori`` and the last segment's ``finalv`` replaced when given), printing
the peak q/p0 and friction angle of the loading segment (:func:`biaxial_peak`).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import tempfile
from pathlib import Path

import numpy as np

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

from oval_core.api import Run, RunParameters, Scene, Segment, hookimpl, read_dfile  # noqa: E402
from oval_core.scene import KSHAPE_PLUGINS  # noqa: E402

STARTFILES = Path(__file__).resolve().parents[2] / "shared" / "reference" / "startfiles"
SAMPLES = ["Dsphere_1800", "DOblate_1800", "DProlate_1800", "DObProlate_1800"]


class Recorder:
    def __init__(self):
        self.records = []

    @hookimpl
    def oval_output(self, run, record):
        self.records.append(record)


def loadcomp(name: str, steps: int, rate: float, every: int, algori: int = 1):
    """Run the path on sample ``name``; return (run, records)."""
    assembly = read_dfile(STARTFILES / name)
    params = RunParameters(algori=algori, nloop1=3, kn=1.0, kratio=1.0, frict=0.5, sep=0.4,
                           pcrit=(0.05, 0.05, 0.0), rho=0.0, dt=0.0, iupdtm=200)  # fmt: skip
    segments = [Segment(igoal=70, finalv=20.0, ipts=20),
                Segment(icontr="101000", defrat=(0.0, rate, 0.0, 0.0, 0.0, 0.0), igoal=70,
                        finalv=float(steps), ipts=every)]  # fmt: skip
    plugins = {"shape": KSHAPE_PLUGINS[assembly.kshape], "contact": "linear",
               "boundary": "periodic", "control": "servo", "writers": []}  # fmt: skip
    out = tempfile.mkdtemp(prefix="ovoid_cost_")  # restart files on a stop land there
    run = Run(Scene(name=name, params=params, segments=segments, assembly=assembly,
                    plugins=plugins), out_dir=out)  # fmt: skip
    recorder = Recorder()
    run.registry.manager.register(recorder, name="recorder")
    run.run()
    return run, recorder.records


def strength(records) -> tuple[float, float]:
    """Peak q/p and the axial strain −ε22 (%) where it is reached; q =
    (σ11 + σ33)/2 − σ22, positive as x2 is compressed (compression negative)."""
    best, at = -1.0, 0.0
    for record in records[1:]:
        s = record["stress"]
        mean = (s[0, 0] + s[1, 1] + s[2, 2]) / 3.0
        if mean == 0.0:
            continue
        q = (0.5 * (s[0, 0] + s[2, 2]) - s[1, 1]) / abs(mean)
        if q > best:
            best, at = q, -100.0 * float(record["defout"][1, 1])
    return best, at


def biaxial(runfile: Path, name: str, algori: int | None, steps: int | None):
    """Run the legacy RunFile on sample ``name`` (its own plugins, no output
    files), ``algori`` and the last segment's ``finalv`` replaced when given;
    return the run and its output records."""
    from oval_core.formats.legacy import scene_from_legacy

    scene = scene_from_legacy(runfile, STARTFILES / name)
    if algori is not None:
        scene.params.algori = algori
    if steps is not None:
        scene.segments[-1].finalv = float(steps)
    scene.plugins["writers"] = []
    run = Run(scene, out_dir=tempfile.mkdtemp(prefix="ovoid_peak_"))
    recorder = Recorder()
    run.registry.manager.register(recorder, name="recorder")
    run.run()
    return run, recorder.records


def biaxial_peak(records) -> dict:
    """The loading segment's peak of q/p0, q = (σ11 − σ22)/2 with x2 the
    loading direction and σ11 the held stress (the manual's biaxial test;
    in 3D x3 is held at its strain), p0 = −(σ11 + σ22 + σ33)/3 when it starts
(the last record before the loading segment),
    and the mobilised friction angle sin φ = (σ11 − σ22)/−(σ11 + σ22) there."""
    loading = [r for r in records if r["istep"] == records[-1]["istep"]]
    start = [r for r in records if r["istep"] < records[-1]["istep"]][-1]["stress"]
    p0 = -np.trace(start) / 3.0
    best = max(loading, key=lambda r: r["stress"][0, 0] - r["stress"][1, 1])
    s = best["stress"]
    q = 0.5 * (s[0, 0] - s[1, 1])
    phi = math.degrees(math.asin((s[0, 0] - s[1, 1]) / -(s[0, 0] + s[1, 1])))
    final = records[-1]["stress"]
    return {"p0": p0, "peak_q_over_p0": round(q / p0, 4),
            "peak_friction_angle_deg": round(phi, 2),
            "peak_at_axial_strain_percent": round(-100.0 * float(best["defout"][1, 1]), 3),
            "final_q_over_p0": round(0.5 * (final[0, 0] - final[1, 1]) / p0, 4),
            "final_axial_strain_percent": round(-100.0 * float(records[-1]["defout"][1, 1]), 3),
            "sigma11_over_p0_at_peak": round(-float(s[0, 0]) / p0, 4),
            "sigma33_over_p0_at_peak": round(-float(s[2, 2]) / p0, 4),
            "start_sigma11_22_33_over_p0": [round(-float(start[k, k]) / p0, 4) for k in range(3)],
            "q_over_p0_at_strain_percent": {f"{e:g}": round(0.5 * float(r["stress"][0, 0] - r["stress"][1, 1]) / p0, 4)
                                            for e in (0.25, 0.5, 1.0, 2.0, 3.0, 5.0)
                                            for r in [min(loading, key=lambda r: abs(-100.0 * float(r["defout"][1, 1]) - e))]
                                            if abs(-100.0 * float(r["defout"][1, 1]) - e) < 0.05},
            "chi1_end": records[-1]["chi1"],
            "energy_residual_end": records[-1]["energy_residual"]}  # fmt: skip


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("files", nargs="*", default=SAMPLES)
    parser.add_argument("--runfile", type=Path, help="instead of the cost: run this RunFile "
                        "(e.g. samples/runfiles/Biaxial) on each file and print its peak "
                        "strength (--algori, --steps replace its algori and last finalv)")
    parser.add_argument("--steps", type=int, default=None,
                        help="steps of the loading segment (default 1500)")
    parser.add_argument("--rate", type=float, default=-2e-5, help="F22 rate per step")
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--algori", type=int, default=None, choices=(1, 2),
                        help="default 1 (the RunFile's own with --runfile)")
    args = parser.parse_args(argv)
    missing = [name for name in args.files if not (STARTFILES / name).exists()]
    if missing:
        print(json.dumps({"skipped": missing, "reason": f"not in {STARTFILES}"}))
        return 1
    if args.runfile is not None:
        for name in args.files:
            run, records = biaxial(args.runfile, name, args.algori, args.steps)
            print(json.dumps({"file": name, "runfile": str(args.runfile),
                              "algori": run.params.algori, "steps": int(run.summary["steps"]),
                              "wall_s": round(run.summary["wall_time"], 1),
                              **biaxial_peak(records)}), flush=True)  # fmt: skip
        return 0
    args.steps = 1500 if args.steps is None else args.steps
    args.algori = 1 if args.algori is None else args.algori
    for name in args.files:  # compile every kernel first
        loadcomp(name, 10, args.rate, 10, args.algori)
    rates = {name: [] for name in args.files}
    results = {}
    for _ in range(args.repeat):  # interleaved: the machine is noisy
        for name in args.files:
            run, records = loadcomp(
                name, args.steps, args.rate, max(1, args.steps // 40), args.algori
            )
            rates[name].append(run.summary["particle_steps_per_s"])
            results[name] = (run, records)
            print(json.dumps({"run": name, "particle_steps_per_s": round(rates[name][-1])}),
                  file=sys.stderr, flush=True)  # fmt: skip
    sphere = statistics.median(rates[args.files[0]])
    for name in args.files:
        run, records = results[name]
        peak, at = strength(records)
        sweeps = [r["sweep"] for r in records if r["sweep"] > 0]
        capped = max(r["extra"].get("sweep_capped", 0) for r in records)
        median = statistics.median(rates[name])
        print(json.dumps({
            "file": name, "n": run.n, "steps": int(run.summary["steps"]),
            "particle_steps_per_s": round(median),
            "cost_vs_first": round(sphere / median, 3),
            "chi1": records[-1]["chi1"], "energy_residual": records[-1]["energy_residual"],
            "peak_q_over_p": round(peak, 4), "peak_at_strain_percent": round(at, 3),
            "contacts_end": records[-1]["ntacts"],
            "sweep": round(statistics.mean(sweeps), 3) if sweeps else 0.0,
            "sweep_last": round(sweeps[-1], 3) if sweeps else 0.0,
            "sweep_capped_max": capped,
        }), flush=True)  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
