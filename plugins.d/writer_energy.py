"""writer.energy: the energy balance of a run as CSV, ``<name>.energy.csv``.

A drop-in plugin: oval finds this file by the literal ``OVAL_PLUGIN`` below
(read without importing the module) and imports it only when a scene selects
the writer, e.g. ``oval run RunFile StartFile --with writer.energy`` or TOML
``writers = ["afile", "bfile", "energy"]``.

One row per output record (every ``ipts`` steps and once at the start), with
the energy terms of the record (manual §10.3–10.4), per unit of the initial
volume and cumulative from the start of the run:

``timer``  time; ``work1t`` boundary work; ``pnrgy`` elastic energy in the
contacts; ``knrgy`` kinetic energy; ``slidet`` lost by contact sliding;
``viscbt`` lost by body damping; ``viscct`` lost by contact damping;
``energy_residual`` the relative residual of
work1t = Δpnrgy + knrgy + slidet + viscbt + viscct.

(The name is not ``E<name>``: the manual's E-files are binary StartFiles.)
Values are written with ``repr`` precision, so they read back exactly.
"""

from __future__ import annotations

import csv
from pathlib import Path

from oval_core.api import WriterPlugin, hookimpl

OVAL_PLUGIN = "writer.energy"
OVAL_PLUGIN_OBJECT = "plugin"
__version__ = "0.1.0"

COLUMNS = (
    "timer",
    "work1t",
    "pnrgy",
    "knrgy",
    "slidet",
    "viscbt",
    "viscct",
    "energy_residual",
)


class EnergyWriter(WriterPlugin):
    """Writes ``<name>.energy.csv`` in ``run.out_dir``, one row per output record."""

    name = "energy"

    def __init__(self) -> None:
        # one open file per run object: one process may hold several runs
        self._files: dict[int, tuple] = {}

    @staticmethod
    def path_for(run) -> Path:
        return Path(run.out_dir) / f"{run.scene.name}.energy.csv"

    @hookimpl
    def oval_run_start(self, run) -> None:
        path = self.path_for(run)
        path.parent.mkdir(parents=True, exist_ok=True)
        handle = open(path, "w", encoding="utf-8", newline="")
        writer = csv.writer(handle)
        writer.writerow(COLUMNS)
        handle.flush()
        self._files[id(run)] = (handle, writer)

    @hookimpl
    def oval_output(self, run, record: dict) -> None:
        entry = self._files.get(id(run))
        if entry is None:
            raise RuntimeError("writer.energy: oval_output called before oval_run_start")
        handle, writer = entry
        writer.writerow([repr(float(record[column])) for column in COLUMNS])
        handle.flush()  # a run stopped later keeps every row written so far

    @hookimpl
    def oval_run_end(self, run, summary: dict) -> None:
        entry = self._files.pop(id(run), None)
        if entry is not None:
            entry[0].close()


plugin = EnergyWriter()
