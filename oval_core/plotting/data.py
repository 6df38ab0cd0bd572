"""G-file data for the plots: one state, the change between states, and the
micro-quantities of manual §20 (eqs. 15–29) computed from them.

Everything is 2D and dimensioned as in the G-file; the plot types turn the
results into the dimensionless forms of the manual. Conventions (docs/plots.md):

* ``normal`` points out of particle i (toward j); ``t = ẑ × n`` is the
  tangent 90° counter-clockwise from it.
* The **Fig. 14 sign** of a tangential force or movement is positive when
  it tends to spin both particles counter-clockwise: for a force that is
  ``−ft_j · t`` (``ft`` in a G-file is the force on j), for a movement
  ``(Δu_j − Δu_i) · t``. A normal movement is positive when the particles
  separate (it tends to reduce the normal force, §20.9).
* The stress contribution of a contact is ``C = f ⊗ l`` with ``l`` the
  branch vector (i → j's image) and ``f`` the force on i, so that
  ``Σ C / A`` is the average stress with compression negative, as the
  G-file's ``cell/stress``.
* Rates are increments between two G-files: the time cancels in every
  dimensionless rate of §20 (eqs. 15, 21, 22, 24, 26, 28, 29). Eq. (27)
  keeps the time of the interval, ``Δt`` from the files' ``timer``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from oval_core.api import InputError

GFILE_FORMAT = "oval-gfile"


# --------------------------------------------------------------------- states
@dataclass
class Contacts:
    """The contacts of one G-file, 2D (m rows).

    ``shift`` (m, 2) integer image shift k (branch = x_j − x_i + H·k);
    ``branch``, ``normal``, ``ft``, ``arm_i`` (m, 2); ``fn`` (m,) compression
    positive; ``sliding`` (m,) bool; ``dissipation`` (m,) the energy each
    contact has dissipated by sliding since it formed (None if the file has
    none).
    """

    i: np.ndarray
    j: np.ndarray
    shift: np.ndarray
    branch: np.ndarray
    normal: np.ndarray
    fn: np.ndarray
    ft: np.ndarray
    arm_i: np.ndarray
    sliding: np.ndarray
    dissipation: np.ndarray | None

    @property
    def m(self) -> int:
        return int(self.i.size)

    @property
    def tangent(self) -> np.ndarray:
        """(m, 2) ẑ × n, 90° counter-clockwise from the normal."""
        return np.column_stack([-self.normal[:, 1], self.normal[:, 0]])

    @property
    def arm_j(self) -> np.ndarray:
        """(m, 2) from the centre of j's image to the contact point."""
        return self.arm_i - self.branch

    def force_on_j(self) -> np.ndarray:
        return self.fn[:, None] * self.normal + self.ft

    def keys(self) -> list[tuple[int, int, int, int]]:
        return list(zip(self.i.tolist(), self.j.tolist(), self.shift[:, 0].tolist(),
                        self.shift[:, 1].tolist(), strict=True))  # fmt: skip


@dataclass
class Walls:
    """The rigid walls of one G-file (2D; absent from a periodic run's).

    ``names`` (w,) ``x2lo``…; ``point``, ``normal`` (w, 2) a point of each
    wall and its unit normal into the assembly; ``edge`` (w, 2) the wall's
    extent along the cell face (from ``point``); ``force`` (w, 2) the force
    each exerts on the particles. Per particle-wall contact (k rows):
    ``particle``, ``wall`` (0-based), ``arm`` (k, 2) centre to contact point,
    ``fn`` (k,) compression positive, ``ft`` (k, 2) tangential force on the
    particle.
    """

    names: list
    point: np.ndarray
    normal: np.ndarray
    edge: np.ndarray
    force: np.ndarray
    particle: np.ndarray
    wall: np.ndarray
    arm: np.ndarray
    fn: np.ndarray
    ft: np.ndarray

    @property
    def touching(self) -> np.ndarray:
        """The particles touching a wall (sorted, each once)."""
        return np.unique(self.particle)

    def tangential_force(self) -> np.ndarray:
        """(k,) the tangential force with the sign of Fig. 14 (positive: it
        spins the particle counter-clockwise), the wall taking j's place."""
        outward = -self.normal[self.wall]  # from the particle into the wall
        tangent = np.column_stack([-outward[:, 1], outward[:, 0]])
        return np.sum(self.ft * tangent, axis=1)

    def force_on_particle(self) -> np.ndarray:
        return self.fn[:, None] * self.normal[self.wall] + self.ft


def load_walls(group, H: np.ndarray) -> Walls | None:
    """The :class:`Walls` of a G-file's ``walls`` group (None without one)."""
    if group is None:
        return None
    names = [name for name in str(group.get("attrs", {}).get("names", "")).split(",") if name]
    plane = np.asarray(group["plane"], dtype=float).reshape(-1, 6)
    c = group["contacts"]
    k = int(np.size(c["particle"]))
    # a wall of direction d spans the cell's other edge
    edge = np.array([H[:, 1 - (int(name[1]) - 1)] for name in names]).reshape(-1, 2)
    return Walls(
        names=names,
        point=plane[:, :2].copy(),
        normal=plane[:, 3:5].copy(),
        edge=edge,
        force=np.asarray(group["force"], dtype=float).reshape(-1, 3)[:, :2].copy(),
        particle=np.asarray(c["particle"], dtype=np.int64).reshape(k),
        wall=np.asarray(c["wall"], dtype=np.int64).reshape(k),
        arm=np.asarray(c["arm"], dtype=float).reshape(k, -1)[:, :2].copy(),
        fn=np.asarray(c["fn"], dtype=float).reshape(k),
        ft=np.asarray(c["ft"], dtype=float).reshape(k, -1)[:, :2].copy(),
    )


@dataclass
class State:
    """One G-file, reduced to what the plots use (2D)."""

    path: Path
    attrs: dict
    pos: np.ndarray  # (n, 2) centres, unwrapped
    theta: np.ndarray  # (n,) orientation / accumulated rotation, radians
    radius: np.ndarray  # (n,) mean radius
    bound_radius: np.ndarray  # (n,)
    half_width: np.ndarray  # (n,) oval half-width, ellipse major radius, circle radius
    ratio: np.ndarray  # (n,) height / width
    shape: str
    beta: float  # oval splice angle, degrees
    H: np.ndarray  # (2, 2) current cell, columns are the cell vectors
    F: np.ndarray  # (2, 2)
    stress: np.ndarray  # (2, 2) compression negative
    d50: float
    timer: float
    contacts: Contacts
    graph: object  # oval_core.analysis.Graph
    raw: dict = field(repr=False, default_factory=dict)
    walls: Walls | None = None  # rigid walls (boundary.rigid_flat), None when periodic
    #: (n,) bool, the boundary particles (external-particle platens); None without
    boundary: np.ndarray | None = None
    #: the directions (0 x1, 1 x2) boundary particles close: no periodic images there
    closed: tuple = ()
    #: (m, 2, 2) a tight-fitting membrane's segments: start and branch vector
    #: (the G-file's boundary/membrane_start, membrane_branch); None without
    membrane: np.ndarray | None = None

    @property
    def n(self) -> int:
        return int(self.pos.shape[0])

    @property
    def name(self) -> str:
        return self.path.name

    @property
    def mean_stress(self) -> float:
        """p = −(σ11 + σ22)/2, positive in compression (2D)."""
        return -0.5 * float(np.trace(self.stress))

    @property
    def area(self) -> float:
        return abs(float(np.linalg.det(self.H)))

    @property
    def in_graph(self) -> np.ndarray:
        """(n,) bool: the particle is a vertex of the particle graph (§20.2)."""
        return np.asarray(self.graph.hv) >= 0

    def strain(self, istran: int) -> float:
        """The reported strain component (F − I) of istran 1 (11), 2 (22), 3 (12)."""
        a, b = {1: (0, 0), 2: (1, 1), 3: (0, 1)}[istran]
        return float(self.F[a, b] - (1.0 if a == b else 0.0))

    def stress_component(self, istran: int) -> float:
        a, b = {1: (0, 0), 2: (1, 1), 3: (0, 1)}[istran]
        return float(self.stress[a, b])


def load_state(path: str | Path) -> State:
    """Read a G-file (HDF5, written by ``writer.gfile``) into a :class:`State`."""
    import h5py

    from oval_core.api import Graph, read_snapshot

    path = Path(path)
    try:
        with h5py.File(path, "r") as handle:
            data = read_snapshot(handle)
    except FileNotFoundError:
        raise InputError("G-file not found", file=str(path)) from None
    except OSError as exc:
        raise InputError(f"not a readable G-file (HDF5): {exc}", file=str(path)) from None
    attrs = data.get("attrs", {})
    if attrs.get("file") != GFILE_FORMAT:
        raise InputError(f"not an oval G-file (its attribute 'file' is not {GFILE_FORMAT!r})",
                         file=str(path))  # fmt: skip
    if int(attrs.get("dim", 0)) != 2:
        raise InputError("OVALPLOT's plots are 2D; this G-file is of a 3D assembly (§3.2)",
                         file=str(path))  # fmt: skip
    p, c, cell = data["particles"], data["contacts"], data["cell"]
    n = int(attrs["n"])
    fb = p.get("fb_columns")
    if fb is None:
        fb = np.column_stack([p["radius"], np.ones(n)])
    hist = c.get("hist")
    dissipation = None
    for name in ("cdiss", "cslide"):  # a core that keeps its own array
        if name in c:
            dissipation = np.asarray(c[name], dtype=float)
    if dissipation is None and hist is not None and np.ndim(hist) == 2 and hist.shape[1] > 0:
        dissipation = np.asarray(hist[:, -1], dtype=float)  # the core's last history column
    m = int(np.size(c["i"]))

    def vec(name):
        return np.asarray(c[name], dtype=float).reshape(m, -1)[:, :2]

    contacts = Contacts(
        i=np.asarray(c["i"], dtype=np.int64).reshape(m),
        j=np.asarray(c["j"], dtype=np.int64).reshape(m),
        shift=np.asarray(c["shift"], dtype=np.int64).reshape(m, -1)[:, :2],
        branch=vec("branch"),
        normal=vec("normal"),
        fn=np.asarray(c["fn"], dtype=float).reshape(m),
        ft=vec("ft"),
        arm_i=vec("arm_i"),
        sliding=np.asarray(c["sliding"], dtype=bool).reshape(m),
        dissipation=dissipation,
    )
    graph = Graph.from_arrays(data["graph"]) if "graph" in data else None
    if graph is None:
        raise InputError("the G-file has no particle graph", file=str(path))
    H = np.asarray(cell["H"], dtype=float)[:2, :2].copy()
    return State(
        path=path,
        attrs=attrs,
        pos=np.asarray(p["pos"], dtype=float)[:, :2].copy(),
        theta=np.asarray(p["orient"], dtype=float)[:, 0].copy(),
        radius=np.asarray(p["radius"], dtype=float),
        bound_radius=np.asarray(p["bound_radius"], dtype=float),
        half_width=np.asarray(fb, dtype=float)[:, 0],
        ratio=np.asarray(fb, dtype=float)[:, 1],
        shape=str(attrs.get("shape", "circle")),
        beta=float(attrs.get("beta", 0.0) or 0.0),
        H=H,
        F=np.asarray(cell["F"], dtype=float)[:2, :2].copy(),
        stress=np.asarray(cell["stress"], dtype=float)[:2, :2].copy(),
        d50=float(attrs["d50"]),
        timer=float(attrs.get("timer", 0.0)),
        contacts=contacts,
        graph=graph,
        raw=data,
        walls=load_walls(data.get("walls"), H),
        boundary=np.asarray(data["boundary"]["particle"], dtype=bool) if "boundary" in data
        else None,
        closed=tuple(int(d) for d in np.flatnonzero(np.asarray(data["boundary"]["periodic"])[:2]
                                                    == 0)) if "boundary" in data else (),
        membrane=_membrane(data.get("boundary")),
    )  # fmt: skip


def _membrane(group) -> np.ndarray | None:
    """(m, 2, 2) the membrane segments of a G-file's ``boundary`` group, None without."""
    if group is None or "membrane_start" not in group:
        return None
    start = np.asarray(group["membrane_start"], dtype=float).reshape(-1, 3)[:, :2]
    branch = np.asarray(group["membrane_branch"], dtype=float).reshape(-1, 3)[:, :2]
    return np.stack([start, branch], axis=1)


def check_same_assembly(states: list[State]) -> None:
    """The G-files of one plot must come from one assembly, in time order."""
    first = states[0]
    for later in states[1:]:
        if later.n != first.n:
            raise InputError(
                f"has {later.n} particles, {first.name} has {first.n}: the G-files "
                "of one plot must come from one run",
                file=str(later.path),
            )
    for a, b in zip(states, states[1:], strict=False):
        if b.timer < a.timer:
            raise InputError(f"is earlier (timer {b.timer:g}) than {a.name} (timer {a.timer:g}); "
                             "give the G-files in time order", file=str(b.path))  # fmt: skip


# --------------------------------------------------------------------- tensors
def norm(tensor: np.ndarray) -> float:
    """|P| = sqrt(P_ij P_ij), eq. (25)."""
    return float(np.sqrt(np.sum(np.asarray(tensor) ** 2)))


def sym(tensor: np.ndarray) -> np.ndarray:
    return 0.5 * (tensor + tensor.T)


def spin(tensor: np.ndarray) -> float:
    """The rotation rate of a 2D velocity gradient, (L21 − L12)/2, counter-clockwise positive."""
    return 0.5 * float(tensor[1, 0] - tensor[0, 1])


def rot_cw(vectors: np.ndarray) -> np.ndarray:
    """Vectors turned 90° clockwise, (a2, −a1): ``rot_cw(x_b − x_a)`` is the outward
    normal times the length of a counter-clockwise polygon side a → b."""
    vectors = np.asarray(vectors, dtype=float)
    return np.stack([vectors[..., 1], -vectors[..., 0]], axis=-1)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


# --------------------------------------------------------------------- motion
@dataclass
class Motion:
    """A movement of the assembly from the reference state (the first G-file).

    ``du`` (n, 2) particle displacements, ``dtheta`` (n,) rotations,
    ``dH`` (2, 2) the change of the cell matrix, ``Lbar`` = dH·H⁻¹ the
    mean-field velocity gradient (times the interval), ``Dnorm`` |D̄| of the
    *total* movement A → B (the divisor of every rate, eqs. 21–29), ``dt``
    the time of the interval. Linear in the increments, so elastic,
    inelastic and relative parts are Motions too.
    """

    ref: State
    du: np.ndarray
    dtheta: np.ndarray
    dH: np.ndarray
    Dnorm: float
    dt: float
    label: str = ""

    @property
    def Lbar(self) -> np.ndarray:
        return self.dH @ np.linalg.inv(self.ref.H)

    def relative(self) -> Motion:
        """The movement relative to the mean field (idef = 1, §21.2): ``du − L̄·x``,
        ``dθ − w̄`` (w̄ the spin of L̄), and no cell change."""
        L = self.Lbar
        return Motion(self.ref, self.du - self.ref.pos @ L.T, self.dtheta - spin(L),
                      np.zeros((2, 2)), self.Dnorm, self.dt, self.label)  # fmt: skip

    def __sub__(self, other: Motion) -> Motion:
        return Motion(self.ref, self.du - other.du, self.dtheta - other.dtheta,
                      self.dH - other.dH, self.Dnorm, self.dt, self.label)  # fmt: skip

    # ---- at contacts (rows of ``contacts``, a Contacts of the reference state)
    def branch_change(self, contacts: Contacts) -> np.ndarray:
        """(m, 2) Δl = Δx_j − Δx_i + ΔH·k: the relative translation across each
        contact, the periodic image included."""
        return self.du[contacts.j] - self.du[contacts.i] + contacts.shift @ self.dH.T

    def contact_sliding(self, contacts: Contacts) -> np.ndarray:
        """(m, 2) relative displacement of the two material points at the contact
        (j's minus i's), rotations included: what the contact's spring and
        slider see (Kuhn & Bagi's contact deformation)."""
        dl = self.branch_change(contacts)
        zi = self.dtheta[contacts.i][:, None] * np.column_stack(
            [-contacts.arm_i[:, 1], contacts.arm_i[:, 0]])  # fmt: skip
        arm_j = contacts.arm_j
        zj = self.dtheta[contacts.j][:, None] * np.column_stack([-arm_j[:, 1], arm_j[:, 0]])
        return dl + zj - zi

    def contact_rolling(self, contacts: Contacts) -> np.ndarray:
        """(m, 2) the rolling displacement (tangential): the mean movement of the contact
        point across the two surfaces, relative to the rotation of the branch vector
        (Kuhn & Bagi 2004). Zero for a pair turning as one rigid body."""
        dl = self.branch_change(contacts)
        l2 = np.sum(contacts.branch**2, axis=1)
        dalpha = cross(contacts.branch, dl) / np.where(l2 > 0, l2, 1.0)
        t = contacts.tangent
        arm_i, arm_j = contacts.arm_i, contacts.arm_j

        def perp(a):
            return np.column_stack([-a[:, 1], a[:, 0]])

        roll = -0.5 * ((self.dtheta[contacts.i] - dalpha)[:, None] * perp(arm_i)
                       + (self.dtheta[contacts.j] - dalpha)[:, None] * perp(arm_j))  # fmt: skip
        return np.sum(roll * t, axis=1)[:, None] * t


def total_motion(a: State, b: State) -> Motion:
    """The movement A → B between two G-files (eqs. 15–16, 21)."""
    dH = b.H - a.H
    L = dH @ np.linalg.inv(a.H)
    Dnorm = norm(sym(L))
    if not Dnorm > 0.0:
        raise InputError(f"the cell did not deform between {a.name} and {b.name} (|D̄| = 0): "
                         "rate plots divide by |D̄| (eq. 21); choose G-files of a deforming "
                         "segment", file=str(b.path))  # fmt: skip
    return Motion(a, b.pos - a.pos, wrap_angle(b.theta - a.theta), dH, Dnorm,
                  b.timer - a.timer, "total")  # fmt: skip


def wrap_angle(angle: np.ndarray) -> np.ndarray:
    """Rotations between two G-files into (−π, π]: orientations of ovals and
    ellipses may be stored modulo a half or whole turn."""
    return np.angle(np.exp(1j * np.asarray(angle, dtype=float)))


def elastic_ratio(a: State, b: State, c: State, istran: int) -> float:
    """Eq. (17): the proportion of elastic deformation (σ^B − σ^A)/(σ^B − σ^C),
    on the stress component istran names."""
    sa, sb, sc = (s.stress_component(istran) for s in (a, b, c))
    if sb == sc:
        raise InputError(f"the stress component of istran={istran} did not change between "
                         f"{b.name} and {c.name}, so eq. (17) is undefined; unload between "
                         "the second and the third G-file (Fig. 12)", file=str(c.path))  # fmt: skip
    return (sb - sa) / (sb - sc)


def elastic_split(a: State, b: State, c: State, istran: int, ielast: int) -> Motion:
    """The elastic (ielast 1), inelastic (2) or total (3) movement of A → B (§17, §21.6).

    The unloading B → C recovers the elastic movement of a stress change
    σ^B − σ^C; scaled by eq. (17) to the stress change of A → B, the
    elastic part is ``−r·(x_C − x_B)``, the inelastic part the rest.
    """
    total = total_motion(a, b)
    if ielast == 3:
        return total
    r = elastic_ratio(a, b, c, istran)
    # the recovered movement, measured in A's frame (positions unwrapped throughout)
    unload = Motion(a, c.pos - b.pos, wrap_angle(c.theta - b.theta), c.H - b.H, total.Dnorm,
                    total.dt)  # fmt: skip
    elastic = Motion(a, -r * unload.du, -r * unload.dtheta, -r * unload.dH, total.Dnorm,
                     total.dt, "elastic")  # fmt: skip
    if ielast == 1:
        return elastic
    inelastic = total - elastic
    inelastic.label = "inelastic"
    return inelastic


# --------------------------------------------------------------------- matching
def match_contacts(a: Contacts, b: Contacts) -> tuple[np.ndarray, np.ndarray]:
    """For each row of ``a`` its row in ``b`` (−1 if gone) and for each row of ``b``
    its row in ``a`` (−1 if new); contacts are matched by (i, j, image shift)."""
    index_b = {key: row for row, key in enumerate(b.keys())}
    a_to_b = np.array([index_b.get(key, -1) for key in a.keys()], dtype=np.int64)
    b_to_a = np.full(b.m, -1, dtype=np.int64)
    found = a_to_b >= 0
    b_to_a[a_to_b[found]] = np.flatnonzero(found)
    return a_to_b, b_to_a


# --------------------------------------------------------------------- void cells
@dataclass
class Cells:
    """The void cells of a state's particle graph, as unwrapped polygons.

    ``walks[f]`` the half-edges of face f (counter-clockwise), ``corners[f]``
    (k, 2) its corners, ``area`` (F,), ``centroid`` (F, 2) unwrapped in the
    frame of the face's first corner, whose particle is ``first[f]``.
    """

    state: State
    walks: list
    corners: list
    area: np.ndarray
    centroid: np.ndarray
    first: np.ndarray

    @property
    def count(self) -> int:
        return len(self.walks)


def void_cells(state: State) -> Cells:
    g = state.graph
    walks, corners = [], []
    # with rigid walls, only the cells away from them: a wall edge has no
    # contact row, so no relative movement in the G-file (docs/micro.md)
    faces = [(f, np.asarray(walk, dtype=np.int64)) for f, walk in enumerate(g.faces())]
    faces = [(f, h) for f, h in faces if np.all(h // 2 < np.asarray(g.rows).size)]
    first = np.zeros(len(faces), dtype=np.int64)
    area = np.zeros(len(faces))
    centroid = np.zeros((len(faces), 2))
    for f, (face, h) in enumerate(faces):
        origin = int(g.origin(h[:1])[0])
        poly = g.face_polygon(face, start=state.pos[origin])
        walks.append(h)
        corners.append(poly)
        first[f] = origin
        nxt = np.roll(poly, -1, axis=0)
        c = cross(poly, nxt)
        a = 0.5 * c.sum()
        area[f] = a
        if a != 0:
            centroid[f] = ((poly + nxt) * c[:, None]).sum(axis=0) / (6.0 * a)
        else:
            centroid[f] = poly.mean(axis=0)
    return Cells(state, walks, corners, area, centroid, first)


def half_edge_rows(state: State, walk: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Contact rows of the half-edges of a walk, and +1/−1 for v1→v2 / v2→v1."""
    g = state.graph
    rows = np.asarray(g.rows)[walk // 2]
    sign = np.where(walk % 2 == 0, 1.0, -1.0)
    return rows, sign


def cell_gradients(cells: Cells, edge_change: np.ndarray) -> np.ndarray:
    """(F, 2, 2) average velocity gradient of each void cell (Bagi 1996; Kuhn 1999).

    ``edge_change`` (m, 2) is the relative movement across each contact row
    (j's side minus i's). By Green's theorem, L̄ = (1/A) ∮ u ⊗ n ds; written
    with the movements across the sides of the polygon this is
    L̄ = −(1/A) Σ_e Δu_e ⊗ R(m_e − c), R the 90° clockwise turn, m_e the
    side's midpoint and c the centroid: the same for the whole movement, and
    the form that splits into the effects of normal and tangential movements
    at the contacts (inorm, §21.3).
    """
    out = np.zeros((cells.count, 2, 2))
    for f in range(cells.count):
        rows, sign = half_edge_rows(cells.state, cells.walks[f])
        poly = cells.corners[f]
        mid = 0.5 * (poly + np.roll(poly, -1, axis=0))
        du = sign[:, None] * edge_change[rows]
        out[f] = -np.einsum("ea,eb->ab", du, rot_cw(mid - cells.centroid[f])) / cells.area[f]
    return out


def cell_gradients_vertex(cells: Cells, motion: Motion) -> np.ndarray:
    """(F, 2, 2) the same gradients from the corner displacements (the Green's-theorem
    form of DESIGN.md: L̄ = (1/A) Σ_sides ū ⊗ n ℓ); corner displacements are
    carried along the walk with the image shifts of the contacts."""
    change = motion.branch_change(cells.state.contacts)
    out = np.zeros((cells.count, 2, 2))
    for f in range(cells.count):
        rows, sign = half_edge_rows(cells.state, cells.walks[f])
        du = sign[:, None] * change[rows]
        corner_u = motion.du[cells.first[f]] + np.vstack([np.zeros((1, 2)),
                                                          np.cumsum(du[:-1], axis=0)])  # fmt: skip
        poly = cells.corners[f]
        side = np.roll(poly, -1, axis=0) - poly
        mean_u = 0.5 * (corner_u + np.roll(corner_u, -1, axis=0))
        out[f] = np.einsum("ea,eb->ab", mean_u, rot_cw(side)) / cells.area[f]
    return out


def split_normal_tangential(vectors: np.ndarray, normal: np.ndarray, inorm: int) -> np.ndarray:
    """The total (inorm 0), normal (1) or tangential (2) part of (m, 2) vectors."""
    if inorm == 0:
        return vectors
    along = np.sum(vectors * normal, axis=1)[:, None] * normal
    return along if inorm == 1 else vectors - along


# --------------------------------------------------------------------- filters
MOVEMENT_FILTERS = {
    1: "the mean-field (global) deformation",
    2: "rotation [0 -1; 1 0]",
    3: "dilation [1 0; 0 1]",
    4: "right slip deformation",
    5: "left slip deformation",
    6: "shear [0 1; 1 0]",
    7: "your filter",
    8: "simple shear [0 1; 0 0]",
    9: "simple shear [0 0; 1 0]",
}
STRESS_FILTERS = {
    1: "the average stress",
    2: "un-symmetric stress [0 1; -1 0]",
    3: "mean stress [1 0; 0 1]",
    4: "right slip shearing",
    5: "left slip shearing",
    6: "pure shear stress [0 1; 1 0]",
    7: "your filter",
}


def slip_tensor(beta_degrees: float, right: bool) -> np.ndarray:
    """The slip modes of Fig. 15, each a unit simple shear along a band.

    Left slip: counter-clockwise (sinistral) shear along the band at angle β
    from the x1 axis, ``−s ⊗ m`` with s = (cos β, sin β), m = (−sin β, cos β).
    Right slip: clockwise (dextral) shear along the mirror band at 180° − β,
    ``s' ⊗ m'`` with s' = (−cos β, sin β), m' = (−sin β, −cos β). Under
    vertical compression (x2 shortening) both conjugate modes shorten x2 for
    0 < β < 90° (docs/plots.md).
    """
    b = np.radians(beta_degrees)
    if right:
        s = np.array([-np.cos(b), np.sin(b)])
        m = np.array([-np.sin(b), -np.cos(b)])
        return np.outer(s, m)  # spin −1/2: clockwise
    s = np.array([np.cos(b), np.sin(b)])
    m = np.array([-np.sin(b), np.cos(b)])
    return -np.outer(s, m)  # spin +1/2: counter-clockwise


def filter_tensor(ifiltr: int, reference: np.ndarray, beta: float | None = None,
                  phi: tuple | None = None) -> np.ndarray:  # fmt: skip
    """Φ of §21.4 (both lists share the numbering 2–7; ``reference`` is Φ for 1:
    the mean-field L̄, or the average stress or stress rate)."""
    fixed = {
        2: [[0.0, -1.0], [1.0, 0.0]],
        3: [[1.0, 0.0], [0.0, 1.0]],
        6: [[0.0, 1.0], [1.0, 0.0]],
        8: [[0.0, 1.0], [0.0, 0.0]],
        9: [[0.0, 0.0], [1.0, 0.0]],
    }
    if ifiltr == 1:
        return np.asarray(reference, dtype=float)
    if ifiltr in fixed:
        return np.array(fixed[ifiltr])
    if ifiltr in (4, 5):
        return slip_tensor(float(beta), right=ifiltr == 4)
    if ifiltr == 7:
        p11, p12, p21, p22 = phi
        return np.array([[p11, p12], [p21, p22]], dtype=float)
    raise ValueError(f"unknown filter {ifiltr}")


def stress_filter_tensor(ifiltr: int, reference: np.ndarray, beta=None, phi=None) -> np.ndarray:
    """The stress list of §21.4: 2 is the un-symmetric [0 1; −1 0]."""
    if ifiltr == 2:
        return np.array([[0.0, 1.0], [-1.0, 0.0]])
    return filter_tensor(ifiltr, reference, beta, phi)


def contract(tensors: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """A : Φ for (k, 2, 2) tensors."""
    return np.einsum("kab,ab->k", tensors, phi)


def alignment(tensors: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """A : Φ / (|A| |Φ|) (§21.5), 0 where |A| = 0."""
    size = np.sqrt(np.einsum("kab,kab->k", tensors, tensors)) * norm(phi)
    return np.where(size > 0, contract(tensors, phi) / np.where(size > 0, size, 1.0), 0.0)


# --------------------------------------------------------------------- forces
def fig14_tangential(contacts: Contacts, vectors: np.ndarray) -> np.ndarray:
    """Fig. 14 sign of the tangential part of (m, 2) movements (j relative to i)."""
    return np.sum(vectors * contacts.tangent, axis=1)


def tangential_force(contacts: Contacts) -> np.ndarray:
    """(m,) the tangential force with the sign of Fig. 14 (positive spins both
    particles counter-clockwise): −ft_j · t."""
    return -np.sum(contacts.ft * contacts.tangent, axis=1)


def contact_stress_tensors(contacts: Contacts, inorm: int = 0,
                           force: np.ndarray | None = None) -> np.ndarray:  # fmt: skip
    """(m, 2, 2) f ⊗ l of each contact (f the force on i; Σ / A = σ̄), with the
    total, normal or tangential part of the force (inorm)."""
    f_j = contacts.force_on_j() if force is None else force
    f_j = split_normal_tangential(f_j, contacts.normal, inorm)
    return np.einsum("ka,kb->kab", -f_j, contacts.branch)


# --------------------------------------------------------------------- changes at contacts
@dataclass
class ForceChange:
    """The contacts of A and B together (A's rows, then the contacts new in B).

    ``pos`` (k, 2) the centre of i (A's position, B's for a new contact),
    ``branch``, ``normal`` (k, 2) of the state the row comes from,
    ``df`` (k, 2) the change of the force on j (−f_A for a contact that
    opened, f_B for one that formed), ``in_a``, ``in_b`` (k,) bool,
    ``row_a``, ``row_b`` (k,) rows in each file (−1 where absent).
    """

    pos: np.ndarray
    branch: np.ndarray
    normal: np.ndarray
    df: np.ndarray
    in_a: np.ndarray
    in_b: np.ndarray
    row_a: np.ndarray
    row_b: np.ndarray

    @property
    def tangent(self) -> np.ndarray:
        return np.column_stack([-self.normal[:, 1], self.normal[:, 0]])

    @property
    def count(self) -> int:
        return int(self.pos.shape[0])


def force_changes(a: State, b: State) -> ForceChange:
    ca, cb = a.contacts, b.contacts
    a_to_b, b_to_a = match_contacts(ca, cb)
    new = np.flatnonzero(b_to_a < 0)
    fa, fb = ca.force_on_j(), cb.force_on_j()
    df_a = np.where((a_to_b >= 0)[:, None], fb[np.maximum(a_to_b, 0)], 0.0) - fa
    return ForceChange(
        pos=np.vstack([a.pos[ca.i], b.pos[cb.i[new]]]),
        branch=np.vstack([ca.branch, cb.branch[new]]),
        normal=np.vstack([ca.normal, cb.normal[new]]),
        df=np.vstack([df_a, fb[new]]),
        in_a=np.concatenate([np.ones(ca.m, bool), np.zeros(new.size, bool)]),
        in_b=np.concatenate([a_to_b >= 0, np.ones(new.size, bool)]),
        row_a=np.concatenate([np.arange(ca.m), np.full(new.size, -1)]),
        row_b=np.concatenate([a_to_b, new]),
    )


def affine_force_change(a: State, change: ForceChange, Lbar: np.ndarray) -> np.ndarray:
    """(k, 2) the change of each force that the mean-field movement L̄·l alone would
    make with linear contact springs (manual §8.1.14–15: OVAL's kn multiplies the
    indentation, half the overlap): −kn/2 (δ·n) n − kratio·kn/2 δ_t, δ = L̄·l;
    zero for contacts that opened or formed. Only for the linear model."""
    if str(a.attrs.get("contact", "linear")) != "linear":
        raise InputError(f"idef = 1 for force rates subtracts the mean-field force change, "
                         f"which needs linear contact springs; this run used the "
                         f"'{a.attrs.get('contact')}' model", file=str(a.path))  # fmt: skip
    kn = 0.5 * float(a.attrs.get("kn", 1.0))
    kt = kn * float(a.attrs.get("kratio", 1.0))
    delta = change.branch @ Lbar.T
    along = np.sum(delta * change.normal, axis=1)[:, None]
    out = -kn * along * change.normal - kt * (delta - along * change.normal)
    both = change.in_a & change.in_b
    return np.where(both[:, None], out, 0.0)


@dataclass
class SlidingChange:
    """Contacts of B that slid between A and B (§20.13–14).

    ``rows`` (k,) rows of B; ``dissipated`` (k,) the energy each lost to
    sliding in the interval; ``slip`` (k,) the slip ΔW/|f_t| with the sign
    of Fig. 14 (the friction force points the way the contact slips).
    """

    rows: np.ndarray
    dissipated: np.ndarray
    slip: np.ndarray


def sliding_changes(a: State, b: State) -> SlidingChange:
    ca, cb = a.contacts, b.contacts
    if cb.dissipation is None:
        raise InputError("the G-file holds no per-contact sliding dissipation (contacts/hist's "
                         "last column); sliding plots need G-files of oval >= 0.1",
                         file=str(b.path))  # fmt: skip
    _, b_to_a = match_contacts(ca, cb)
    before = np.where(b_to_a >= 0, ca.dissipation[np.maximum(b_to_a, 0)], 0.0)
    after = cb.dissipation
    # a contact that opened and closed again in between restarted its count
    gained = np.where(after >= before, after - before, after)
    scale = float(np.max(gained)) if gained.size else 0.0
    slid = gained > max(1e-12 * scale, 1e-300)
    rows = np.flatnonzero(slid)
    ft_b = np.linalg.norm(cb.ft[rows], axis=1)
    ft_a = np.where(b_to_a[rows] >= 0, np.linalg.norm(ca.ft[np.maximum(b_to_a[rows], 0)], axis=1),
                    ft_b)  # fmt: skip
    mean_ft = 0.5 * (ft_a + ft_b)
    magnitude = np.where(mean_ft > 0, gained[rows] / np.where(mean_ft > 0, mean_ft, 1.0), 0.0)
    sign = np.where(tangential_force(cb)[rows] >= 0, 1.0, -1.0)
    return SlidingChange(rows=rows, dissipated=gained[rows], slip=sign * magnitude)
