"""The platen-confined 3D sample (samples/runfiles/PlatenTriaxial on
samples/startfiles/Dspheres_1800 between samples/platens/Pspheres_1800_bottom
and _top): its files read, each platen sphere was fitted to touch the
assembly without overlap, a short stretch of its path runs with the
platens on F, the Fb-file marking them and the energy residual at the
periodic run's level, and its end D-file, which holds the platens, is
refused with the platen files."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from oval_core.formats.legacy import scene_from_legacy
from oval_plugins.boundary_external_particles.platens import read_platen_file

KEY = "boundary.external_particles"
REPO = Path(__file__).resolve().parents[3]
RUNFILE = REPO / "samples" / "runfiles" / "PlatenTriaxial"
START = REPO / "samples" / "startfiles" / "Dspheres_1800"
PLATENS = [REPO / "samples" / "platens" / f"Pspheres_1800_{side}" for side in ("bottom", "top")]


def test_the_sample_s_platen_files_read_as_two_fitted_grids_of_spheres():
    from oval_core.formats.dfile import read_dfile

    assembly = read_dfile(START)
    width = np.diag(assembly.xcell)
    r = assembly.shape_params[:, 0]
    for path in PLATENS:
        platen = read_platen_file(path, 3)
        assert platen.idirec == 1 and platen.radius.size == 100
        assert platen.ixfix.tolist() == [1, 1, 1] and platen.ithfix.tolist() == [1, 1, 1]
        # each platen sphere touches a sphere of the assembly (or its periodic
        # image in x1 and x3) and overlaps none
        d = platen.positions[:, None, :] - assembly.positions[None, :, :]
        for axis in (0, 2):
            d[..., axis] -= width[axis] * np.round(d[..., axis] / width[axis])
        gap = np.linalg.norm(d, axis=2) - platen.radius[:, None] - r[None, :]
        assert np.all(np.abs(gap.min(axis=1)) < 1e-9)


def short_path(nplatn: int, steps: int = 150, imicro: int = 0):
    """The sample's path cut short: its first segment and ``steps`` time
    units of the compression (F-files at its start with ``imicro``), with
    ``nplatn`` platen files."""
    sc = scene_from_legacy(RUNFILE, START)
    first, _, loading = sc.segments
    sc.segments = [dataclasses.replace(first, finalv=100.0, ipts=100),
                   dataclasses.replace(loading, finalv=float(steps), ipts=steps,
                                       imicro=imicro)]  # fmt: skip
    sc.params = dataclasses.replace(sc.params, nplatn=nplatn)
    sc.plugins["writers"] = ["ffiles"] if imicro else []
    if nplatn:
        sc.plugin_params[KEY] = {"files": [str(p) for p in PLATENS]}
    return sc


def test_the_3d_platen_sample_starts_with_its_platens_on_f(tmp_path):
    from oval_core.run import Run
    from oval_plugins.writer_ffiles import read_fb

    run = Run(short_path(2, imicro=1), out_dir=tmp_path)
    assert run.boundary.name == "external_particles"
    assert run.n == 2000 and run.periodic.tolist() == [1, 0, 1]
    start = run.pos[1800:].copy()
    assert start[:100, 1].mean() == pytest.approx(0.0, abs=1e-12)
    run.run()
    assert run.F[1, 1] < 1.0 - 5e-4
    # every translation constrained: the platen spheres are at F·x0
    assert np.allclose(run.pos[1800:], start @ run.F.T, rtol=0, atol=1e-12)
    assert np.all(run.omega[1800:] == 0.0)  # no spin without shear
    columns = run.boundary.output_columns(run)
    assert columns["platen1_stress"] < 0.0 and columns["platen2_stress"] < 0.0
    # the Fb-file marks each platen sphere with its file
    fb = read_fb(tmp_path / "Fb002PlatenTriaxial")
    assert np.bincount(fb["bset"]).tolist() == [1800, 100, 100]
    assert fb["bset"][1800:1900].tolist() == [1] * 100
    residual = run.last_record["energy_residual"]
    periodic = Run(short_path(0))
    periodic.run()
    # 2.5e-3 against the periodic run's 3.2e-3 (the energies are small yet)
    assert residual < 1.5 * periodic.last_record["energy_residual"]


def test_an_end_d_file_of_a_platen_run_is_refused_with_the_same_platen_files(tmp_path):
    """An end D-file (iend = 1) holds the platen particles as ordinary ones:
    starting a run from it with the same platen files would give each platen
    twice, and is refused in one line saying so and what to do."""
    from oval_core.api import InputError
    from oval_core.formats.dfile import read_dfile
    from oval_core.run import Run

    run = Run(short_path(2, steps=20), out_dir=tmp_path)
    run.run()
    end = run.write_end_file(1)
    again = short_path(2, steps=20)
    again.assembly = read_dfile(end)
    with pytest.raises(InputError, match="last 200 particles are the platen particles") as error:
        Run(again)
    assert error.value.field == "nplatn" and "C-file" in str(error.value)
    assert "\n" not in str(error.value)
    # the D-file the platen run started from is taken as before
    assert Run(short_path(2, steps=20)).n == 2000


@pytest.mark.slow
def test_the_sample_triaxial_compression_between_platens(tmp_path):
    """samples/runfiles/PlatenTriaxial as docs/boundaries.md reports it."""
    from oval_core.api import hookimpl
    from oval_core.run import Run

    sc = scene_from_legacy(RUNFILE, START)
    sc.plugin_params[KEY] = {"files": [str(p) for p in PLATENS]}
    sc.plugins["writers"] = []
    records = []

    class Recorder:
        @hookimpl
        def oval_output(self, run, record):
            records.append((record["timer"], np.diag(record["stress"]).copy(),
                            record["energy_residual"]))  # fmt: skip

    run = Run(sc, out_dir=tmp_path)
    run.registry.manager.register(Recorder())
    run.run()
    loading = [r for r in records if r[0] >= 400.0]
    p0 = -loading[0][1].mean()
    q = [((s[0] + s[2]) / 2 - s[1]) / p0 for _, s, _ in loading]
    assert max(q) == pytest.approx(2.247, abs=0.02)
    assert q[-1] == pytest.approx(2.11, abs=0.02)
    assert records[-1][2] < 1e-3
