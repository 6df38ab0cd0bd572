"""The fabric tensor A of eq. (4), the strong-contact fabric A^s of
eqs. (5)–(7), the proportion of strong contacts (manual §10.1) and the
fabric and graph columns of the A-file."""

from __future__ import annotations

import numpy as np

from oval_core.analysis.contacts import contact_table
from oval_core.analysis.graph import particle_graph

#: Eq. (4) counts contacts between particles with at least this many contacts.
MIN_CONTACTS = {2: 2, 3: 3}


def fabric(table: dict, n: int, dim: int) -> dict:
    """Fabric of the contact table (manual §10.1, eqs. 4–7).

    A = (1/N) Σ n ⊗ n over the N *counted* contacts: those between two
    particles that each have at least 2 (2D) or 3 (3D) contacts (a single
    pass over the contact counts; two images of a pair are two contacts).
    ``n`` is the unit direction of the branch vector.

    A^s = (1/N) Σ_{k∈S} n ⊗ n over the strong contacts S = {k : |f^k| > f̄},
    f̄ = sqrt(Σ|f^k|²/N) (eq. 7 is a root mean square). As the manual writes
    eq. (5) it divides by N, the number of all counted contacts, not by |S|:
    so trace(A^s) equals the proportion of strong contacts.

    Returns ``A``, ``A_s`` ((3, 3); the 2D tensors sit in the upper-left
    2×2), ``strong_proportion`` (|S|/N), ``n_counted`` (N), ``n_strong``,
    ``n_contacts`` (all rows), ``n_sliding`` (all rows whose slider is
    active), ``f_bar`` and ``counted`` (bool mask over the rows).
    """
    i = np.asarray(table["i"], dtype=np.int64)
    j = np.asarray(table["j"], dtype=np.int64)
    degree = np.bincount(i, minlength=n) + np.bincount(j, minlength=n)
    counted = (degree[i] >= MIN_CONTACTS[dim]) & (degree[j] >= MIN_CONTACTS[dim])
    branch = np.asarray(table["branch"], dtype=np.float64)[counted]
    N = int(counted.sum())
    A = np.zeros((3, 3))
    A_s = np.zeros((3, 3))
    n_strong = 0
    f_bar = 0.0
    if N:
        direction = branch / np.linalg.norm(branch, axis=1)[:, None]
        A = direction.T @ direction / N  # eq. (4)
        force = (np.asarray(table["fn"])[counted, None] * np.asarray(table["normal"])[counted]
                 + np.asarray(table["ft"])[counted])  # fmt: skip
        magnitude = np.linalg.norm(force, axis=1)
        f_bar = float(np.sqrt(np.sum(magnitude**2) / N))  # eq. (7)
        strong = magnitude > f_bar  # eq. (6)
        n_strong = int(strong.sum())
        A_s = direction[strong].T @ direction[strong] / N  # eq. (5), over N
    return {
        "A": A,
        "A_s": A_s,
        "strong_proportion": n_strong / N if N else 0.0,
        "n_counted": N,
        "n_strong": n_strong,
        "n_contacts": int(i.size),
        "n_sliding": int(np.count_nonzero(table["sliding"])),
        "f_bar": f_bar,
        "counted": counted,
    }


def fabric_labels(dim: int, graph: bool = True) -> list[str]:
    """The A-file labels :func:`afile_extra` fills, in order."""
    comps = ("1,1", "2,2", "1,2") if dim == 2 else ("1,1", "2,2", "3,3", "1,2", "1,3", "2,3")
    labels = [f"F({c})" for c in comps] + [f"Fs({c})" for c in comps] + ["v_strong", "sliding"]
    if dim == 2 and graph:
        labels += ["vertices", "edges", "faces", "e_eff"]
    return labels


def afile_extra(run, graph: bool = True) -> dict[str, float]:
    """The fabric and particle-graph columns of the A-file (manual §10.1).

    ``F(i,j)`` the fabric tensor A (eq. 4; the manual's own label), ``Fs(i,j)``
    the strong-contact fabric A^s (eqs. 5–7), ``v_strong`` the proportion of
    strong contacts and, in 2D, the numbers of ``vertices``, ``edges`` and
    ``faces`` of the particle graph and its effective void ratio ``e_eff``
    (when ``graph``), and the number of ``sliding`` contacts. Meant for
    ``record["extra"]`` in :meth:`oval_core.run.Run.macro`.
    """
    table = contact_table(run)
    fab = fabric(table, run.n, run.dim)
    comps = ((0, 0), (1, 1), (0, 1)) if run.dim == 2 else (
        (0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))  # fmt: skip
    values = [float(fab["A"][a, b]) for a, b in comps]
    values += [float(fab["A_s"][a, b]) for a, b in comps]
    values.append(float(fab["strong_proportion"]))
    values.append(float(fab["n_sliding"]))
    if run.dim == 2 and graph:
        g = particle_graph(run)
        values += [g.n_vertices, g.n_edges, g.n_faces, g.effective_void_ratio()]
    return dict(zip(fabric_labels(run.dim, graph), values, strict=True))
