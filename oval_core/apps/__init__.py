"""Applications built on the core, as a third party would build them.

* :mod:`.pack` — ``oval pack``: dense periodic assemblies (D-files).
* :mod:`.studies` — ``oval bench accuracy`` / ``stability``: work-precision
  and stability studies.
* :mod:`.bench` — ``oval bench throughput``: particle-steps per second.

An application imports from the core only :mod:`oval_core.api` (and its own
sub-package); nothing in the core imports an application except the CLI,
which adds their commands.
"""
