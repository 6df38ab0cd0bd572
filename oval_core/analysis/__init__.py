"""Analysis of a state: what writers and plots read, never what the time step runs.

* :mod:`.contacts` — :func:`contact_table`, the contacts now touching.
* :mod:`.fabric` — :func:`fabric` (manual §10.1) and the A-file columns
  (:func:`fabric_labels`, :func:`afile_extra`).
* :mod:`.graph` — :func:`particle_graph` and :class:`Graph`, the 2D
  particle graph with its DCEL (§20.2, §10.6.3).
* :mod:`.snapshot` — :func:`snapshot`, :func:`write_snapshot`,
  :func:`read_snapshot` (G-files, the run archive).

Everything here reads a :class:`~oval_core.run.Run` (or arrays taken from
one) and never changes it. It imports numpy (h5py lazily) and its own
modules only: never ``oval_core.apps``, ``oval_core.cli``, the plotting or
any plugin. Plugins reach these names through :mod:`oval_core.api`.
"""

from oval_core.analysis.contacts import contact_table
from oval_core.analysis.fabric import MIN_CONTACTS, afile_extra, fabric, fabric_labels
from oval_core.analysis.graph import (
    EXCLUDED_NAMES,
    IN_GRAPH,
    ISLAND,
    PENDANT,
    PENINSULA,
    Graph,
    particle_graph,
)
from oval_core.analysis.snapshot import (
    SNAPSHOT_FORMAT,
    SNAPSHOT_VERSION,
    quaternion_rotation_vector,
    read_snapshot,
    snapshot,
    write_snapshot,
)

__all__ = ["contact_table", "MIN_CONTACTS", "afile_extra", "fabric", "fabric_labels",
           "EXCLUDED_NAMES", "IN_GRAPH", "ISLAND", "PENDANT", "PENINSULA", "Graph",
           "particle_graph", "SNAPSHOT_FORMAT", "SNAPSHOT_VERSION", "quaternion_rotation_vector",
           "read_snapshot", "snapshot", "write_snapshot"]  # fmt: skip
