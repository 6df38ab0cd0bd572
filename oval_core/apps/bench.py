"""Measurements behind ``oval bench``: throughput in particle-steps per second.

The work is the peer benchmark's (benchmarks/README.md): a dense periodic
assembly, linear contacts with tangential history and Coulomb friction
(μ = 0.5), strain-controlled compression in x2 (F22 rate −5e-7 per unit
time, other components fixed), conventional algorithm (algori = 1), neighbour
lists rebuilt as needed. No output is written during the measured steps.
"""

from __future__ import annotations

import statistics
import time

from oval_core.api import RunParameters, Scene, Segment, read_dfile


def benchmark_scene(startfile: str, steps: int, lateral: str = "fixed") -> Scene:
    """The throughput scene on a D-file; ``lateral`` 'fixed' or 'servo' (σ11 held)."""
    assembly = read_dfile(startfile)
    params = RunParameters(
        title="throughput benchmark",
        algori=1,
        iupdtm=200,
        kn=1.0,
        kratio=1.0,
        frict=0.5,
        sep=0.4,
        pcrit=(0.05, 0.05, 0.0),
    )
    icontr = "100000" if lateral == "servo" else "000000"
    segment = Segment(icontr=icontr, defrat=(0.0, -5e-7, 0.0, 0.0, 0.0, 0.0), igoal=70,
                      finalv=float(steps), ipts=max(1, steps), line=None)  # fmt: skip
    return Scene(
        name="bench",
        params=params,
        segments=[segment],
        assembly=assembly,
        plugins={
            "shape": assembly.shape,
            "contact": "linear",
            "boundary": "periodic",
            "control": "servo",
            "writers": [],
        },  # fmt: skip
        startfile=str(startfile),
    )


def throughput(startfile: str, steps: int = 2000, repeat: int = 3, lateral: str = "fixed",
               out_dir: str = ".", threads: int | None = None) -> dict:  # fmt: skip
    """Median particle-steps/s of ``repeat`` runs of ``steps`` steps (after one
    short warm-up run that compiles or loads the kernels) on ``threads``
    threads (None: as ``oval run`` chooses)."""
    from oval_core.api import Run

    scene = benchmark_scene(startfile, 2, lateral)
    Run(scene, out_dir=out_dir, threads=threads).run()  # compile / load cache
    rates = []
    last = None
    for _ in range(repeat):
        run = Run(benchmark_scene(startfile, steps, lateral), out_dir=out_dir, threads=threads)
        started = time.perf_counter()
        run.run()
        wall = time.perf_counter() - started
        cycles = int(run.cycles)
        rates.append(run.n * cycles / wall)
        last = run
    return {
        "file": str(startfile),
        "n": last.n,
        "steps": steps,
        "particle_steps_per_s": statistics.median(rates),
        "all": rates,
        "contacts": int(last.n_contacts),
        "rebuilds": last.nupd,
        "lateral": lateral,
        "threads": last.threads,
    }


PEERS = ("lammps",)


def side_by_side(startfile: str, peer: str = "lammps", steps: int = 2000, repeat: int = 3,
                 ranks: int | None = None, threads: int | None = None) -> dict:  # fmt: skip
    """oval's throughput and the peer's on one D-file, measured one after the
    other in this call, and their ratio (oval / peer).

    The peer runs the same work (benchmarks/README.md: Hooke normal and
    tangential springs with history, Coulomb μ = 0.5, periodic, x2 compressed
    at a fixed rate with the lateral sides fixed) for the same number of
    steps; its figure is n·steps over LAMMPS's own loop time. Where the peer
    cannot run (not installed, a shape it does not model) the row says why in
    ``peer_skipped`` or ``peer_error`` and has no ratio. ``ranks``: the
    peer's MPI ranks; None gives it as many as oval's run had threads, so
    each row compares the two codes on the same cores.
    """
    from oval_core.apps import peer_lammps

    if peer not in PEERS:
        raise ValueError(f"unknown peer {peer!r}: oval compares with {', '.join(PEERS)}")
    ours = throughput(startfile, steps=steps, repeat=repeat, threads=threads)
    ranks = int(ours["threads"]) if ranks is None else ranks
    theirs = peer_lammps.run_peer(startfile, steps=steps, mode="oedo", repeat=repeat,
                                  ranks=ranks)  # fmt: skip
    row = dict(ours, peer=peer, peer_ranks=ranks)
    if "particle_steps_per_s" in theirs:
        row["peer_particle_steps_per_s"] = theirs["particle_steps_per_s"]
        row["ratio"] = ours["particle_steps_per_s"] / theirs["particle_steps_per_s"]
        row["peer_version"] = theirs.get("lammps_version", "")
    elif "skipped" in theirs:
        row["peer_skipped"] = theirs["skipped"]
    else:
        row["peer_error"] = theirs.get("error", "the peer gave no figure")
    return row
