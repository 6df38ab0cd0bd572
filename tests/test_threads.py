"""The threaded kernel (``--threads N``, ``OVAL_THREADS``): one thread and N
threads agree to round-off (only the order of the force sums differs), a
given N gives the same bits run after run, and a bad count is one line.

Each thread count is its own composed kernel (THREADS is a compile-time
constant), so the first run of these tests compiles a few kernels.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from oval_core.apps.bench import benchmark_scene
from oval_core.cli import main
from oval_core.errors import InputError
from oval_core.run import AUTO_THREADS_MIN_PARTICLES, Run, parse_threads, thread_count

REPO = Path(__file__).resolve().parents[1]
SAMPLES = REPO / "samples"
STEPS = 300


def final_state(startfile: str, threads: int, lateral: str = "fixed") -> dict:
    """The state after STEPS steps of the benchmark's compression on ``threads`` threads."""
    run = Run(benchmark_scene(str(SAMPLES / "startfiles" / startfile), STEPS, lateral),
              out_dir=tempfile.mkdtemp(prefix="oval-threads-"), threads=threads)  # fmt: skip
    run.run()
    assert run.threads == threads
    return {
        "pos": run.pos.copy(),
        "vel": run.vel.copy(),
        "omega": run.omega.copy(),
        "orient": run.orient.copy(),
        "force": run.force.copy(),
        "stress": run.stress.copy(),
        "F": run.F.copy(),
        "acc": run.acc.copy(),
        "contacts": int(run.n_contacts),
    }


def assert_round_off(one: dict, many: dict) -> None:
    """Agreement to what a reordering of the sums allows, each array against
    its own largest value: positions, orientations, stress, F and the energy
    sums to 1e-11; the velocities, spins and net forces to 1e-6, for they are
    the small imbalances of nearly balanced contact forces (chi1 ~ 1e-5 here),
    so 1e-6 of them is ~1e-11 of the contact forces. Measured after 300 steps:
    1e-13 and 1e-8 at most."""
    assert one["contacts"] == many["contacts"]
    tolerances = {"pos": 1e-11, "orient": 1e-11, "stress": 1e-11, "F": 1e-11, "acc": 1e-11,
                  "vel": 1e-6, "omega": 1e-6, "force": 1e-6}  # fmt: skip
    for key, tolerance in tolerances.items():
        scale = max(float(np.abs(one[key]).max()), 1e-300)
        assert np.abs(one[key] - many[key]).max() <= tolerance * scale, key


@pytest.mark.parametrize(
    "startfile, lateral",
    [
        ("Dcircles_1000", "servo"),  # disks; the servo also sums the stiffness per thread
        # each shape is two more kernels to compile (a minute on a cold cache):
        # the shape call is the same in every thread's range, so these two run
        # with the slow studies (-m slow)
        pytest.param("Dspheres_1800", "fixed", marks=pytest.mark.slow),  # spheres
        pytest.param("Dovals_1000_dense", "fixed", marks=pytest.mark.slow),  # non-circular
    ],
)
def test_one_and_two_threads_agree_to_round_off(startfile, lateral):
    one = final_state(startfile, 1, lateral)
    two = final_state(startfile, 2, lateral)
    assert_round_off(one, two)


def test_rigid_walls_one_and_two_threads_agree(tmp_path):
    """A walled run (WallBiaxial on 1000 disks, shortened: 200 steps of
    platens coming in, 200 holding both stresses): the threads' forces are
    summed before the boundary and the wall stage, which stay serial."""
    from oval_core.formats.legacy import scene_from_legacy
    from oval_core.formats.runfile import read_runfile, write_runfile

    params, segments = read_runfile(SAMPLES / "runfiles" / "WallBiaxial")
    params.iend = 0
    first, second = segments[0], segments[1]
    first.igoal, first.finalv, first.ipts, first.idump = 70, 200.0, 50, 0
    second.finalv, second.ipts, second.idump = 200.0, 50, 0
    write_runfile(tmp_path / "Walls", params, [first, second])
    states = []
    for threads in (1, 2):
        scene = scene_from_legacy(tmp_path / "Walls", SAMPLES / "startfiles" / "Dcircles_1000")
        run = Run(scene, out_dir=tmp_path / f"t{threads}", threads=threads)
        run.run()
        states.append({"pos": run.pos.copy(), "vel": run.vel.copy(), "omega": run.omega.copy(),
                       "orient": run.orient.copy(), "force": run.force.copy(),
                       "stress": run.stress.copy(), "F": run.F.copy(), "acc": run.acc.copy(),
                       "contacts": int(run.n_contacts)})  # fmt: skip
        wall_force = run.walls.force.copy()
        if threads == 1:
            walls_one = wall_force
    assert np.abs(walls_one).max() > 0.0 and run.threads == 2
    assert_round_off(states[0], states[1])
    assert np.abs(wall_force - walls_one).max() <= 1e-9 * np.abs(walls_one).max()


def test_a_resumed_run_keeps_its_thread_count(tmp_path):
    """``oval run --resume`` of a run stopped on 2 threads continues on 2
    (a small scene would otherwise take one) and ends in the bits of the run
    never stopped."""
    from oval_core.api import hookimpl
    from oval_core.cli import load_scene, resume_scene
    from oval_core.formats.runfile import read_runfile, write_runfile

    class Stop:
        @hookimpl(trylast=True)
        def oval_output(self, run, record):
            if record["iout"] == 3:
                run._interrupted = "SIGTERM"

    params, segments = read_runfile(SAMPLES / "runfiles" / "LoadComp")
    first_segment = segments[0]
    first_segment.igoal, first_segment.finalv, first_segment.ipts = 70, 60.0, 10
    write_runfile(tmp_path / "Short", params, [first_segment])
    runfile, startfile = str(tmp_path / "Short"), str(SAMPLES / "startfiles" / "Dcircles_1000")
    whole = Run(load_scene(runfile, startfile), out_dir=tmp_path / "whole", threads=2)
    whole.run()
    stopped = Run(load_scene(runfile, startfile), out_dir=tmp_path / "stopped", threads=2)
    stopped.registry.manager.register(Stop())
    assert stopped.run()["stopped"].startswith("terminated")
    scene, folder = resume_scene(str(tmp_path / "stopped"))
    again = Run(scene, out_dir=folder)
    assert again.threads == 2
    again.run()
    for name in ("pos", "vel", "omega", "stress", "F", "acc"):
        assert np.array_equal(getattr(whole, name), getattr(again, name)), name


def test_a_thread_count_gives_the_same_bits_every_run():
    first = final_state("Dcircles_1000", 2)
    second = final_state("Dcircles_1000", 2)
    for key in ("pos", "vel", "omega", "force", "stress", "acc"):
        assert np.array_equal(first[key], second[key]), key


@pytest.mark.slow  # a third thread count is a kernel of its own to compile
def test_more_threads_than_cores_still_agree():
    # three ranges shared out over numba's threads (two on a two-core machine):
    # the bits depend on the count, not on how many threads run them
    assert_round_off(final_state("Dcircles_1000", 1), final_state("Dcircles_1000", 3))


def test_the_default_is_every_core_but_one_for_a_small_scene(monkeypatch):
    monkeypatch.delenv("OVAL_THREADS", raising=False)
    from oval_core.run import available_cores

    assert thread_count(None, AUTO_THREADS_MIN_PARTICLES - 1) == 1
    assert thread_count(None, AUTO_THREADS_MIN_PARTICLES) == available_cores()
    monkeypatch.setenv("OVAL_THREADS", "3")
    assert thread_count(None, 10) == 3
    assert thread_count(2, 10) == 2  # --threads before the environment


@pytest.mark.parametrize("value", ["0", "-1", "two", "1.5", ""])
def test_a_bad_count_is_an_input_error(value):
    with pytest.raises(InputError, match="whole number of threads"):
        parse_threads(value, "--threads")


@pytest.mark.parametrize("value", ["0", "x"])
def test_the_command_line_says_so_in_one_line(value):
    result = CliRunner().invoke(main, ["run", str(SAMPLES / "runfiles" / "LoadComp"),
                                       str(SAMPLES / "startfiles" / "Dcircles_1000"),
                                       "--threads", value, "--out", "unused"])  # fmt: skip
    assert result.exit_code == 2
    lines = result.output.strip().splitlines()
    assert lines == [f"oval: error: --threads must be a whole number of threads, 1 or more; "
                     f"got {value!r}"]  # fmt: skip


def test_a_bad_environment_value_names_it(monkeypatch):
    monkeypatch.setenv("OVAL_THREADS", "0")
    with pytest.raises(InputError, match="OVAL_THREADS must be a whole number"):
        thread_count(None, 10)


@pytest.mark.parametrize("busy, spins, policy", [(0.0, "3M", None), (1.9, None, "passive")])
def test_waiting_threads_spin_a_little_on_free_cores_and_sleep_on_busy_ones(
    monkeypatch, busy, spins, policy
):
    """On free cores the threads spin a bounded while between the parallel loops
    (OMP_WAIT_POLICY=active spun on after the run, taking a core from whatever the
    process did next); on busy ones they sleep at once."""
    from oval_core import run as run_module

    for name in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT"):
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setattr(run_module, "busy_cores", lambda: busy)
    monkeypatch.setattr(run_module, "available_cores", lambda: 2)
    run_module.use_threads(2)
    assert os.environ.get("GOMP_SPINCOUNT") == spins
    assert os.environ.get("OMP_WAIT_POLICY") == policy
