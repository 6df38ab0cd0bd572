"""The contacts now touching, one row each (manual §10.6.3, §10.7.3).

Conventions: particle indices are 0-based here (the F-files print them
1-based); ``normal`` points outward from particle ``i`` (toward ``j``);
``fn`` is positive in compression; ``ft`` is the tangential force **on j**,
so the force on j is ``fn·normal + ft`` and the force on i its negative
(the contact kernel's convention, :mod:`oval_core.api`).
"""

from __future__ import annotations

import numpy as np


def contact_table(run) -> dict[str, np.ndarray]:
    """The contacts now touching, one row per contact (two images of a pair are two rows).

    Keys (m = number of contacts):

    ``entry`` (m,) index into the run's candidate list (``run.hist[entry]``);
    ``i``, ``j`` (m,) the two particles, 0-based (i < j);
    ``shift`` (m, 3) int image shift k; ``branch`` (m, 3) = x_j − x_i + H·k,
    from the centre of i to the centre of j's image; ``normal`` (m, 3) unit
    normal outward from i; ``fn`` (m,) normal force, compression positive;
    ``ft`` (m, 3) tangential force on j; ``arm_i`` (m, 3) from the centre of
    i to the contact point; ``point`` (m, 3) the contact point (unwrapped, in
    i's frame); ``sliding`` (m,) bool, the slider is active.
    In 2D the third components are 0.
    """
    entry = run.contacts()
    i_all, j_all = run.contact_pairs()
    i = np.asarray(i_all[entry], dtype=np.int64)
    j = np.asarray(j_all[entry], dtype=np.int64)
    shift = np.asarray(run.nb_k[entry], dtype=np.int64)
    H = run.cell_matrix()
    branch = run.pos[j] - run.pos[i] + shift @ H.T
    arm_i = np.array(run.carm[entry], dtype=np.float64)
    if run.dim == 2:
        branch[:, 2] = 0.0
    return {
        "entry": np.asarray(entry, dtype=np.int64),
        "i": i,
        "j": j,
        "shift": shift,
        "branch": branch,
        "normal": np.array(run.cnorm[entry], dtype=np.float64),
        "fn": np.array(run.cfn[entry], dtype=np.float64),
        "ft": np.array(run.cft[entry], dtype=np.float64),
        "arm_i": arm_i,
        "point": run.pos[i] + arm_i,
        "sliding": np.asarray(run.cflag[entry] == 2),
    }
