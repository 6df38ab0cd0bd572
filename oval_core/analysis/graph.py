"""The 2D particle graph of the load-bearing framework on the periodic cell.

The cell is a torus: vertices are particle centres, edges are contacts
(branch vectors), faces are void cells (manual §20.2, Fig. 13), with the
doubly-connected edge list (DCEL) of §10.6.3. Particle and face indices
are 0-based here; the F-files print them 1-based. Angles around a vertex
are ``atan2`` of the branch directions (counter-clockwise positive, x1 to
the right and x2 up). See docs/micro.md for the user's account.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from oval_core.analysis.contacts import contact_table

#: ``Graph.excluded`` codes: why a particle is not a vertex of the particle graph.
IN_GRAPH = 0
ISLAND = 1  # not connected to the framework at all (no contacts, or a separate cluster)
PENDANT = 2  # hangs on by a chain of single contacts (degree 1, removed repeatedly)
PENINSULA = 3  # a cluster attached to the framework through one particle only
EXCLUDED_NAMES = {IN_GRAPH: "in graph", ISLAND: "island", PENDANT: "pendant",
                  PENINSULA: "peninsula"}  # fmt: skip


def _rank2(vectors: np.ndarray) -> int:
    """Rank (0, 1 or 2) of a set of integer 2-vectors, exactly."""
    vectors = np.asarray(vectors, dtype=np.int64).reshape(-1, 2)
    nonzero = vectors[np.any(vectors != 0, axis=1)]
    if nonzero.size == 0:
        return 0
    a = nonzero[0]
    cross = a[0] * nonzero[:, 1] - a[1] * nonzero[:, 0]
    return 2 if np.any(cross != 0) else 1


def _adjacency(n: int, i: np.ndarray, j: np.ndarray, edges: np.ndarray):
    """Per vertex, the list of (edge, other end, +1 if the vertex is the edge's i else −1)."""
    adjacency: list[list[tuple[int, int, int]]] = [[] for _ in range(n)]
    for e in edges.tolist():
        a, b = int(i[e]), int(j[e])
        adjacency[a].append((e, b, 1))
        adjacency[b].append((e, a, -1))
    return adjacency


def _components(n, i, j, shift, edges):
    """Connected components over ``edges``; per component the rank of its cycle lattice.

    The rank is that of the image shifts of the graph's cycles: 2 when the
    component wraps around the torus in two independent directions (only
    then can its faces be disks), 1 for a chain or band that wraps one way,
    0 for a cluster that does not wrap.
    """
    adjacency = _adjacency(n, i, j, edges)
    component = np.full(n, -1, dtype=np.int64)
    offset = np.zeros((n, 2), dtype=np.int64)
    ranks = []
    for root in range(n):
        if component[root] >= 0 or not adjacency[root]:
            continue
        c = len(ranks)
        component[root] = c
        stack = [root]
        cycles = []
        while stack:
            v = stack.pop()
            for e, w, sign in adjacency[v]:
                step = sign * shift[e, :2]
                if component[w] < 0:
                    component[w] = c
                    offset[w] = offset[v] + step
                    stack.append(w)
                else:
                    cycles.append(offset[v] + step - offset[w])
        ranks.append(_rank2(np.array(cycles)) if cycles else 0)
    return component, ranks


def _blocks(n, i, j, shift, edges):
    """Blocks (biconnected components) of the multigraph on ``edges``.

    An iterative Tarjan depth-first search keyed on edge ids, so two edges
    between the same particles (two images) form a block of their own. Returns
    a list of edge-id arrays and, per block, the cycle shifts of its non-tree
    edges (the fundamental cycles of a DFS tree lie within one block).
    """
    adjacency = _adjacency(n, i, j, edges)
    disc = np.full(n, -1, dtype=np.int64)
    low = np.zeros(n, dtype=np.int64)
    offset = np.zeros((n, 2), dtype=np.int64)
    cycle = {}
    blocks = []
    clock = 0
    for root in range(n):
        if disc[root] >= 0 or not adjacency[root]:
            continue
        disc[root] = low[root] = clock
        clock += 1
        edge_stack: list[int] = []
        stack = [[root, -1, 0]]
        while stack:
            frame = stack[-1]
            v, parent_edge, k = frame
            if k < len(adjacency[v]):
                frame[2] += 1
                e, w, sign = adjacency[v][k]
                if e == parent_edge:
                    continue
                if disc[w] < 0:
                    disc[w] = low[w] = clock
                    clock += 1
                    offset[w] = offset[v] + sign * shift[e, :2]
                    edge_stack.append(e)
                    stack.append([w, e, 0])
                elif disc[w] < disc[v]:  # a back edge to an ancestor
                    low[v] = min(low[v], disc[w])
                    cycle[e] = offset[v] + sign * shift[e, :2] - offset[w]
                    edge_stack.append(e)
                # disc[w] > disc[v]: w's subtree already pushed this edge
                continue
            stack.pop()
            if not stack:
                continue
            u = stack[-1][0]
            low[u] = min(low[u], low[v])
            if low[v] >= disc[u]:  # u separates v's subtree: pop one block
                block = []
                while True:
                    e = edge_stack.pop()
                    block.append(e)
                    if e == parent_edge:
                        break
                blocks.append(np.array(block, dtype=np.int64))
    shifts = [np.array([cycle[e] for e in b if e in cycle], dtype=np.int64).reshape(-1, 2)
              for b in blocks]  # fmt: skip
    return blocks, shifts


def _framework(n, i, j, shift):
    """Which contacts and particles form the load-bearing framework (docs/micro.md).

    Returns (edge mask over the contacts, ``excluded`` code per particle).
    """
    m = i.size
    excluded = np.full(n, ISLAND, dtype=np.int8)
    alive = np.zeros(m, dtype=bool)
    if m == 0:
        return alive, excluded
    # 1. islands: every connected component but the one that wraps the torus
    #    both ways (at most one can: two such would have to cross)
    component, ranks = _components(n, i, j, shift, np.arange(m))
    main = [c for c, r in enumerate(ranks) if r == 2]
    if not main:
        return alive, excluded
    in_main = component == main[0]
    alive = in_main[i].copy()
    excluded[in_main] = IN_GRAPH
    # 2. pendants: particles with fewer than two contacts, repeatedly
    while True:
        degree = np.bincount(i[alive], minlength=n) + np.bincount(j[alive], minlength=n)
        leaves = (excluded == IN_GRAPH) & (degree < 2)
        if not leaves.any():
            break
        excluded[leaves] = PENDANT
        alive &= ~(leaves[i] | leaves[j])
    # 3. peninsulas: blocks hanging on the rest by one particle, as long as the
    #    rest still wraps both ways
    blocks, shifts = _blocks(n, i, j, shift, np.flatnonzero(alive))
    ranks = [_rank2(s) for s in shifts]
    members = [np.unique(np.concatenate([i[b], j[b]])) for b in blocks]
    count = np.zeros(n, dtype=np.int64)  # remaining blocks holding each particle
    for vertices in members:
        count[vertices] += 1
    remaining = set(range(len(blocks)))

    def is_leaf(b):
        return np.count_nonzero(count[members[b]] >= 2) <= 1

    def remove(b):
        remaining.discard(b)
        alive[blocks[b]] = False
        count[members[b]] -= 1
        gone = members[b][count[members[b]] == 0]
        excluded[gone] = PENINSULA

    while len(remaining) > 1:
        # contractible leaf blocks never carry the framework around the torus
        flat = [b for b in sorted(remaining) if ranks[b] == 0 and is_leaf(b)]
        if flat:
            remove(flat[0])
            continue
        # a wrapping leaf block goes only if the others still wrap both ways
        candidates = sorted((b for b in remaining if is_leaf(b)), key=lambda b: (blocks[b].size, b))
        for b in candidates:
            rest = [shifts[c] for c in remaining if c != b]
            if _rank2(np.concatenate(rest)) == 2:
                remove(b)
                break
        else:
            break
    return alive, excluded


def _walled_framework(n, i, j, wall_particle, wall_node, corners, anchored=None, shift=None):
    """The framework of a run with rigid walls (docs/micro.md), as :func:`_framework`.

    The walls are nodes ``n..n+w-1`` of the pruning graph, joined to each
    other by ``corners`` (pairs of wall nodes, the box's corners when every
    face is walled); ``wall_particle``, ``wall_node`` give the particle–wall
    contacts. The framework is the connected piece that holds every wall;
    pendants (particles with fewer than two contacts, walls counted) and
    peninsulas (blocks that hang on by one particle and touch no wall) go,
    repeatedly. With ``anchored`` (n,) bool, the platens' particles (and
    ``shift`` the contacts' image shifts): the framework is the cluster that
    holds most of them and wraps the cell, and a peninsula is a block that
    holds none of them and does not wrap. Returns
    (mask over the contacts, mask over the wall contacts, ``excluded`` per
    particle).
    """
    m, c = i.size, wall_particle.size
    corners = np.asarray(corners, dtype=np.int64).reshape(-1, 2)
    a = np.concatenate([i, wall_particle, corners[:, 0]])
    b = np.concatenate([j, wall_node, corners[:, 1]])
    nodes = max(n, int(max(wall_node.max(initial=-1), corners.max(initial=-1))) + 1)
    image = np.zeros((a.size, 2), dtype=np.int64)
    if shift is not None:
        image[:m] = np.asarray(shift, dtype=np.int64)[:, :2]
    shift = image
    excluded = np.full(n, ISLAND, dtype=np.int8)
    none = (np.zeros(m, dtype=bool), np.zeros(c, dtype=bool), excluded)
    anchor = np.arange(nodes) >= n
    if anchored is not None:
        anchor[:n] = anchored
    component, ranks = _components(nodes, a, b, shift, np.arange(a.size))
    walls = component[anchor & ((np.arange(nodes) >= n) | (component >= 0))]
    if anchored is not None and walls.size:  # platens: the cluster holding most of them
        walls = np.array([np.bincount(walls).argmax()])
        if ranks[walls[0]] == 0:
            return none
    if walls.size == 0 or np.any(walls < 0) or np.any(walls != walls[0]):  # not joined
        return none
    in_main = component == walls[0]
    alive = in_main[a].copy()
    excluded[in_main[:n]] = IN_GRAPH
    particle = np.arange(nodes) < n
    while True:
        while True:  # pendants
            degree = np.bincount(a[alive], minlength=nodes) + np.bincount(b[alive], minlength=nodes)
            leaves = particle & (degree < 2)
            leaves[:n] &= excluded == IN_GRAPH
            if not leaves.any():
                break
            excluded[leaves[:n]] = PENDANT
            alive &= ~(leaves[a] | leaves[b])
        # peninsulas: leaf blocks without a wall, all at once, then again
        blocks, cycles = _blocks(nodes, a, b, shift, np.flatnonzero(alive))
        members = [np.unique(np.concatenate([a[k], b[k]])) for k in blocks]
        count = np.zeros(nodes, dtype=np.int64)
        for vertices in members:
            count[vertices] += 1
        flat = [
            k
            for k, vertices in enumerate(members)
            if not np.any(anchor[vertices])
            and np.count_nonzero(count[vertices] >= 2) <= 1
            and _rank2(cycles[k]) == 0
        ]
        if not flat or len(blocks) <= 1:
            break
        for k in flat:
            alive[blocks[k]] = False
            count[members[k]] -= 1
            excluded[members[k][count[members[k]] == 0]] = PENINSULA
    degree = np.bincount(a[alive], minlength=nodes) + np.bincount(b[alive], minlength=nodes)
    if np.any(degree[n:] == 0):  # a wall lost all its contacts
        return none
    return alive[:m], alive[m : m + c], excluded


def _wall_geometry(n, points, wall, planes, names, cell, alive):
    """Vertices and edges of the walls: one vertex at each kept wall contact's
    point, the box's corners when every face is walled, and along each wall an
    edge between consecutive vertices (the last to the first across the
    periodic boundary where the wall wraps).

    Returns (vertex points (W, 2), contact edges' wall vertex (c_alive,),
    segment ends (s, 2) and branch vectors (s, 2)); vertices are numbered
    from ``n``.
    """
    kept = np.flatnonzero(alive)
    vertex = points[kept, :2].copy()
    axis = np.array([int(name[1]) - 1 for name in names])
    normal = planes[:, 3:5]
    origin = planes[:, :2]
    boxed = len(set(axis.tolist())) == 2
    corner_of = {}
    if boxed:  # a corner where each wall of one axis meets each of the other
        extra = []
        for p in np.flatnonzero(axis == 0).tolist():
            for q in np.flatnonzero(axis == 1).tolist():
                matrix = np.array([normal[p], normal[q]])
                rhs = np.array([normal[p] @ origin[p], normal[q] @ origin[q]])
                corner_of[(p, q)] = corner_of[(q, p)] = vertex.shape[0] + len(extra)
                extra.append(np.linalg.solve(matrix, rhs))
        vertex = np.vstack([vertex, np.array(extra)])
    ends, branch = [], []
    for k in range(len(names)):
        along = np.array([-normal[k, 1], normal[k, 0]])
        mine = np.flatnonzero(wall[kept] == k).tolist()
        if boxed:
            mine += [v for (p, q), v in corner_of.items() if p == k]
        s = (vertex[mine] - origin[k]) @ along
        order = [mine[t] for t in np.argsort(s, kind="stable")]
        for u, w in zip(order[:-1], order[1:], strict=True):
            ends.append((u, w))
            branch.append(vertex[w] - vertex[u])
        if not boxed and order:  # the wall wraps: close it across the boundary
            period = np.asarray(cell, dtype=np.float64)[:2, 1 - axis[k]]
            period = period if period @ along > 0 else -period
            ends.append((order[-1], order[0]))
            branch.append(vertex[order[0]] + period - vertex[order[-1]])
    ends = np.array(ends, dtype=np.int64).reshape(-1, 2) + n
    return vertex, n + np.arange(kept.size), ends, np.array(branch).reshape(-1, 2)


@dataclass
class Graph:
    """The 2D particle graph on the torus with its DCEL (manual §10.6.3, §20.2).

    Edges are numbered 0..E−1 in the order of the contact table rows they
    come from (``rows``). Per edge: ``v1``, ``v2`` the particles (``v1`` is
    the table's ``i``); ``branch`` from v1 to v2; ``f1`` the face on the left
    of v1→v2, ``f2`` the face on its right; ``p1`` the next edge clockwise
    around v1, ``p2`` the next edge clockwise around v2. ``hv`` (n,) one edge
    of each particle (the lowest-numbered), −1 when the particle is not a
    vertex; ``hf`` (F,) one edge of each face; ``excluded`` (n,) why a
    particle is not a vertex (:data:`EXCLUDED_NAMES`). Faces are numbered by
    sweeping the vertices in particle order, each clockwise from its ``hv``
    (the numbering of the manual's Table 4).

    With rigid walls (docs/micro.md) the graph also has wall vertices,
    numbered ``n..n+W−1`` (``wall_points`` (W, 2) where they are: the wall
    contacts' points, then the box's corners), and after the ``rows.size``
    contact edges come the wall edges: ``wall_rows`` gives each its row in
    the walls' contact table (the Fw-file's line, 0-based), particle →
    wall vertex, or −1 for an edge along a wall between consecutive wall
    vertices. ``wall_particle``, ``wall_index`` (c,) are that table's
    particle and wall of every wall contact (kept or not). The faces beyond
    the walls are no faces: their half-edges have face −1.

    Half-edges: ``2e`` runs v1→v2 and has face ``f1`` on its left; ``2e+1``
    runs v2→v1 with ``f2`` on its left. A face is walked counter-clockwise:
    the half-edge after h is the one clockwise after h's twin around h's head.
    """

    n: int
    n_rows: int
    rows: np.ndarray
    v1: np.ndarray
    v2: np.ndarray
    branch: np.ndarray
    f1: np.ndarray
    f2: np.ndarray
    p1: np.ndarray
    p2: np.ndarray
    hv: np.ndarray
    hf: np.ndarray
    excluded: np.ndarray
    cell: np.ndarray | None = None
    solid_area: np.ndarray | None = None
    wall_rows: np.ndarray | None = None
    wall_points: np.ndarray | None = None
    wall_particle: np.ndarray | None = None
    wall_index: np.ndarray | None = None
    _cw: np.ndarray | None = field(default=None, repr=False)
    _next: np.ndarray | None = field(default=None, repr=False)
    _face: np.ndarray | None = field(default=None, repr=False)
    _walk: tuple | None = field(default=None, repr=False)

    # ---- sizes
    @property
    def n_vertices(self) -> int:
        return int(np.count_nonzero(self.hv >= 0))

    @property
    def n_wall_vertices(self) -> int:
        return 0 if self.wall_points is None else int(len(self.wall_points))

    @property
    def n_edges(self) -> int:
        return int(self.v1.size)

    @property
    def n_wall_rows(self) -> int:
        """Wall contacts (the Fw-file's lines), kept in the graph or not."""
        return 0 if self.wall_particle is None else int(self.wall_particle.size)

    @property
    def n_faces(self) -> int:
        return int(self.hf.size)

    def euler_characteristic(self) -> int:
        """V − E + F, wall vertices counted; 0 for a graph that divides the
        torus (or, walled two ways, the strip between the walls) into disks,
        1 for a box walled on every face."""
        return self.n_vertices + self.n_wall_vertices - self.n_edges + self.n_faces

    def vertices(self) -> np.ndarray:
        """The particles that are vertices, ascending."""
        return np.flatnonzero(self.hv >= 0)

    def degree(self) -> np.ndarray:
        """(n,) number of graph edges at each particle (wall edges included)."""
        count = np.bincount(self.v1, minlength=self.n) + np.bincount(self.v2, minlength=self.n)
        return count[: self.n]

    # ---- half-edges
    def origin(self, h) -> np.ndarray:
        h = np.asarray(h)
        return np.where(h % 2 == 0, self.v1[h // 2], self.v2[h // 2])

    def vector(self, h) -> np.ndarray:
        """Branch vector of half-edge h, from its origin to its head."""
        h = np.asarray(h)
        sign = np.where(h % 2 == 0, 1.0, -1.0)
        return sign[..., None] * self.branch[h // 2]

    def out_half_edge(self, e: int, v: int) -> int:
        """The half-edge of edge e that leaves particle v."""
        return 2 * int(e) if int(self.v1[e]) == int(v) else 2 * int(e) + 1

    @property
    def cw(self) -> np.ndarray:
        """(2E,) the half-edge next clockwise around the origin of each half-edge."""
        if self._cw is None:
            cw = np.empty(2 * self.n_edges, dtype=np.int64)
            for e in range(self.n_edges):
                cw[2 * e] = self.out_half_edge(self.p1[e], self.v1[e])
                cw[2 * e + 1] = self.out_half_edge(self.p2[e], self.v2[e])
            self._cw = cw
        return self._cw

    def next_half_edge(self) -> np.ndarray:
        """(2E,) the half-edge after each one in the walk of the face on its left."""
        if self._next is None:
            self._next = self.cw[np.arange(2 * self.n_edges) ^ 1]
        return self._next

    def face_of(self) -> np.ndarray:
        """(2E,) the face on the left of each half-edge."""
        if self._face is None:
            face = np.empty(2 * self.n_edges, dtype=np.int64)
            face[0::2] = self.f1
            face[1::2] = self.f2
            self._face = face
        return self._face

    def around(self, v: int) -> list[int]:
        """Edges at particle v in clockwise order, starting with ``hv[v]``."""
        if self.hv[v] < 0:
            return []
        start = self.out_half_edge(self.hv[v], v)
        order, h = [], start
        while True:
            order.append(h // 2)
            h = int(self.cw[h])
            if h == start:
                return order

    def _walks(self) -> tuple[np.ndarray, np.ndarray]:
        """All face walks concatenated, and where each face's walk starts ((F+1,))."""
        if self._walk is None:
            face, nxt = self.face_of(), self.next_half_edge()
            walk = np.empty(2 * self.n_edges, dtype=np.int64)
            starts = np.zeros(self.n_faces + 1, dtype=np.int64)
            k = 0
            for f, e in enumerate(self.hf.tolist()):
                start = 2 * e if face[2 * e] == f else 2 * e + 1
                h = start
                while True:
                    walk[k] = h
                    k += 1
                    h = int(nxt[h])
                    if h == start or k == walk.size:
                        break
                starts[f + 1] = k
            self._walk = (walk[:k], starts)
        return self._walk

    def face_walk(self, f: int) -> list[int]:
        """Half-edges around face f, counter-clockwise, starting on edge ``hf[f]``."""
        walk, starts = self._walks()
        return walk[starts[f] : starts[f + 1]].tolist()

    def faces(self) -> list[list[int]]:
        """The half-edge walk of every face (see :meth:`face_walk`)."""
        walk, starts = self._walks()
        return [walk[starts[f] : starts[f + 1]].tolist() for f in range(self.n_faces)]

    def face_vertices(self, f: int) -> np.ndarray:
        """Particles at the corners of face f, in walk order (a particle may recur)."""
        return self.origin(np.array(self.face_walk(f), dtype=np.int64))

    def face_polygon(self, f: int, start: np.ndarray | None = None) -> np.ndarray:
        """(m, 2) corners of face f as one unwrapped polygon, counter-clockwise.

        The first corner is ``start`` (default: the origin), the others follow
        along the branch vectors, so the polygon is whole even where it
        crosses the periodic boundary.
        """
        steps = self.vector(np.array(self.face_walk(f), dtype=np.int64))[:, :2]
        corners = np.vstack([np.zeros((1, 2)), np.cumsum(steps[:-1], axis=0)])
        if start is not None:
            corners = corners + np.asarray(start, dtype=float)[:2]
        return corners

    def face_areas(self) -> np.ndarray:
        """(F,) signed areas of the void cells (positive: counter-clockwise)."""
        walk, starts = self._walks()
        if self.n_faces == 0:
            return np.zeros(0)
        steps = self.vector(walk)[:, :2]
        # corners relative to each face's first corner: a cumulative sum per face
        total = np.cumsum(steps, axis=0)
        before = np.vstack([np.zeros((1, 2)), total])[starts[:-1]]
        counts = np.diff(starts)
        corner = total - steps - np.repeat(before, counts, axis=0)
        cross = corner[:, 0] * steps[:, 1] - corner[:, 1] * steps[:, 0]
        return 0.5 * np.add.reduceat(cross, starts[:-1])

    def effective_void_ratio(self) -> float:
        """Void ratio of the framework: (Σ A_f − A_s) / A_s.

        Σ A_f is the total area of the void cells (which tile the cell, so it
        is the cell's area when the graph is valid) and A_s the solid area of
        the particles that are vertices only: islands, pendants and
        peninsulas count as void. NaN without solid areas or vertices.
        """
        if self.solid_area is None or self.n_vertices == 0:
            return float("nan")
        solid = float(np.sum(np.asarray(self.solid_area)[self.hv >= 0]))
        return (float(np.sum(self.face_areas())) - solid) / solid

    # ---- file forms
    def file_rows(self) -> np.ndarray:
        """(E,) each edge's Fc row, 0-based: the contact-table rows, then (with
        walls) ``n_rows`` + the wall contact's row; −1 for an edge along a wall."""
        if self.wall_rows is None or self.wall_rows.size == 0:
            return self.rows
        wall = np.where(self.wall_rows >= 0, self.n_rows + self.wall_rows, -1)
        return np.concatenate([self.rows, wall]).astype(np.int64)

    def dcel(self, table_i: np.ndarray, table_j: np.ndarray) -> np.ndarray:
        """(n_rows + n_wall_rows, 6) V1 V2 F1 F2 P1 P2 per Fc row, 1-based as in an Fc-file.

        P1/P2 are row numbers; F1, F2, P1, P2 are 0 for a contact that is not
        an edge of the graph (islands, pendants, peninsulas). With walls, a
        row per wall contact follows the contacts: V1 the particle, V2 = −k
        for the k-th wall (1-based, Fw's order of walls), F2 0 for the face
        beyond the wall, P2 0 (the edges along a wall have no rows).
        """
        out = np.zeros((self.n_rows + self.n_wall_rows, 6), dtype=np.int64)
        out[: self.n_rows, 0] = np.asarray(table_i) + 1
        out[: self.n_rows, 1] = np.asarray(table_j) + 1
        if self.n_wall_rows:
            out[self.n_rows :, 0] = self.wall_particle + 1
            out[self.n_rows :, 1] = -(self.wall_index + 1)
        rows = self.file_rows()
        edge = np.flatnonzero(rows >= 0)
        # a face −1 (beyond a wall) and a row −1 (an edge along a wall) print as 0
        out[rows[edge], 2] = self.f1[edge] + 1
        out[rows[edge], 3] = self.f2[edge] + 1
        out[rows[edge], 4] = np.where(rows[self.p1[edge]] >= 0, rows[self.p1[edge]] + 1, 0)
        out[rows[edge], 5] = np.where(rows[self.p2[edge]] >= 0, rows[self.p2[edge]] + 1, 0)
        return out

    def hv_rows(self) -> np.ndarray:
        """(n,) the Fb-file's ``hv``: 1-based Fc row, 0 for a particle not in the graph."""
        if self.n_edges == 0:  # no framework (a loose gas, walls not yet joined)
            return np.zeros(self.hv.shape, dtype=np.int64)
        return np.where(self.hv >= 0, self.file_rows()[np.maximum(self.hv, 0)] + 1, 0)

    def hf_rows(self) -> np.ndarray:
        """(F,) the Fd-file's pointers: 1-based Fc row of one edge of each face."""
        return self.file_rows()[self.hf] + 1

    def to_arrays(self) -> dict:
        names = ("rows", "v1", "v2", "branch", "f1", "f2", "p1", "p2", "hv", "hf", "excluded")
        arrays = {name: getattr(self, name) for name in names}
        arrays["n"] = self.n
        arrays["n_rows"] = self.n_rows
        if self.cell is not None:
            arrays["cell"] = self.cell
        if self.solid_area is not None:
            arrays["solid_area"] = self.solid_area
        for name in _WALL_ARRAYS:  # walled runs only: a periodic run's group is OVAL's
            if getattr(self, name) is not None and self.n_wall_rows:
                arrays[name] = getattr(self, name)
        return arrays

    @classmethod
    def from_arrays(cls, arrays: dict) -> Graph:
        """The inverse of :meth:`to_arrays` (e.g. from a G-file's ``graph`` group)."""
        names = ("rows", "v1", "v2", "branch", "f1", "f2", "p1", "p2", "hv", "hf", "excluded")
        kwargs = {name: np.asarray(arrays[name]) for name in names}
        return cls(
            n=int(arrays["n"]),
            n_rows=int(arrays["n_rows"]),
            cell=arrays.get("cell"),
            solid_area=arrays.get("solid_area"),
            **{name: np.asarray(arrays[name]) for name in _WALL_ARRAYS if name in arrays},
            **kwargs,
        )


_WALL_ARRAYS = ("wall_rows", "wall_points", "wall_particle", "wall_index")


def _empty_graph(n, n_rows, excluded, cell, solid_area) -> Graph:
    none = np.zeros(0, dtype=np.int64)
    return Graph(n=n, n_rows=n_rows, rows=none, v1=none, v2=none, branch=np.zeros((0, 3)),
                 f1=none, f2=none, p1=none, p2=none, hv=np.full(n, -1, dtype=np.int64),
                 hf=none, excluded=excluded, cell=cell, solid_area=solid_area)  # fmt: skip


def particle_graph(
    source,
    n: int | None = None,
    *,
    cell: np.ndarray | None = None,
    solid_area: np.ndarray | None = None,
    walls: dict | None = None,
    platens: np.ndarray | None = None,
) -> Graph:
    """The 2D particle graph of the load-bearing framework, with its DCEL.

    ``source`` is a 2D :class:`~oval_core.run.Run` (then ``n``, ``cell`` and
    ``solid_area`` come from it) or a :func:`contact_table` of one, with
    ``n`` given. Any 2D shape: the contacts give the edges, the branch
    directions their order around each particle.

    Excluded (docs/micro.md): *islands* — every connected cluster but the one
    that wraps the torus in two independent directions (particles without
    contacts included); *pendants* — particles left with fewer than two
    contacts, removed repeatedly; *peninsulas* — blocks (biconnected pieces)
    attached to the rest through a single particle, removed repeatedly while
    the rest still wraps both ways. What remains divides the torus into
    disks, the void cells, so V − E + F = 0. With no wrapping cluster the
    graph is empty.

    With rigid walls (``walls``: the boundary's ``wall_snapshot``, taken
    from the run when it has walls) the walls close the cell instead: each
    wall contact is an edge to a wall vertex at the contact point, and the
    wall vertices along a wall are joined (across the periodic boundary
    where the wall wraps; at the box's corners where every face is walled).
    The framework is the piece joined to every wall (pendants and
    peninsulas that touch no wall left out); the faces are the void cells
    between the walls, and the faces beyond them are dropped: V − E + F = 0
    between two walls, 1 in a box.

    With external-particle platens (``platens``: (n,) bool, the boundary
    particles, taken from the run's boundary) the platens bound one
    direction: the framework is the piece that holds every platen particle
    with contacts (pendants and peninsulas that touch no platen left out),
    the platen particles are ordinary vertices, and the face beyond the
    outermost platen rows (on the torus an annulus: its two walks go around
    the cell) is dropped: V − E + F = 0.
    """
    if hasattr(source, "cflag"):
        run = source
        if run.dim != 2:
            raise ValueError("the particle graph is defined for 2D assemblies only")
        table = contact_table(run)
        n = run.n
        cell = run.cell_matrix() if cell is None else cell
        solid_area = run.shape_data.volume if solid_area is None else solid_area
        present = getattr(run, "walls", None)
        if (walls is None and present is not None and present.plane.shape[0]
                and hasattr(run.boundary, "wall_snapshot")):  # fmt: skip
            walls = run.boundary.wall_snapshot(run)
        marked = getattr(run.boundary, "boundary_particles", None)
        if platens is None and walls is None and marked is not None:
            platens = np.asarray(marked(run), dtype=bool)
    else:
        table = source
        if n is None:
            raise ValueError("particle_graph(table) needs n, the number of particles")
    i = np.asarray(table["i"], dtype=np.int64)
    j = np.asarray(table["j"], dtype=np.int64)
    shift = np.asarray(table["shift"], dtype=np.int64)
    branch_all = np.asarray(table["branch"], dtype=np.float64)
    n_rows = int(i.size)
    # a shape with several contact points per pair lists the pair once per
    # point: the graph has one edge per pair (its first row)
    pair_rows = _first_row_of_each_pair(i, j, shift)
    if pair_rows is not None:
        i, j, shift = i[pair_rows], j[pair_rows], shift[pair_rows]
        branch_all = branch_all[pair_rows]
    wall_arrays = {}
    if walls is not None and np.asarray(walls["plane"]).shape[0]:
        v1, v2, branch, rows, excluded, wall_arrays = _walled_edges(
            n, i, j, branch_all, walls, cell, _pos_of(source, table)
        )
        if v1.size == 0:
            graph = _empty_graph(n, n_rows, excluded, cell, solid_area)
            graph.wall_particle, graph.wall_index = (wall_arrays["wall_particle"],
                                                     wall_arrays["wall_index"])  # fmt: skip
            return graph
    elif platens is not None and np.any(platens):
        none = np.zeros(0, dtype=np.int64)
        alive, _, excluded = _walled_framework(n, i, j, none, none, [], platens, shift)
        rows = np.flatnonzero(alive)
        if rows.size == 0:
            return _empty_graph(n, n_rows, excluded, cell, solid_area)
        v1, v2, branch = i[rows], j[rows], branch_all[rows]
    else:
        alive, excluded = _framework(n, i, j, shift)
        rows = np.flatnonzero(alive)
        if rows.size == 0:
            return _empty_graph(n, n_rows, excluded, cell, solid_area)
        v1, v2, branch = i[rows], j[rows], branch_all[rows]
    E = v1.size
    vertices = n + (len(wall_arrays["wall_points"]) if wall_arrays else 0)

    # rotation system: the out-going half-edges of each vertex by angle
    origin = np.empty(2 * E, dtype=np.int64)
    origin[0::2], origin[1::2] = v1, v2
    angle = np.empty(2 * E)
    angle[0::2] = np.arctan2(branch[:, 1], branch[:, 0])
    angle[1::2] = np.arctan2(-branch[:, 1], -branch[:, 0])
    order = np.lexsort((angle, origin))  # by vertex, then counter-clockwise
    first = np.searchsorted(origin[order], origin[order], side="left")
    last = np.searchsorted(origin[order], origin[order], side="right") - 1
    position = np.arange(2 * E)
    previous = np.where(position == first, last, position - 1)  # next smaller angle, wrapping
    cw = np.empty(2 * E, dtype=np.int64)
    cw[order] = order[previous]
    p1, p2 = cw[0::2] // 2, cw[1::2] // 2

    hv = np.full(vertices, -1, dtype=np.int64)
    for e in range(E - 1, -1, -1):
        hv[v1[e]] = e
        hv[v2[e]] = e
    hv = hv[:n]

    # faces: sweep the vertices in order, each clockwise from hv; every new
    # sector starts a face, which is walked whole (manual Table 4's numbering)
    nxt = cw[np.arange(2 * E) ^ 1]
    face = np.full(2 * E, -1, dtype=np.int64)
    heads = []
    for v in np.flatnonzero(hv >= 0).tolist():
        start = 2 * hv[v] if v1[hv[v]] == v else 2 * hv[v] + 1
        h = start
        while True:
            # the sector clockwise after h is the face on the left of h's twin
            g = h ^ 1
            if face[g] < 0:
                f = len(heads)
                # the face's edge at a particle (g may come from a wall vertex)
                heads.append(g // 2 if v1[g // 2] < n and v2[g // 2] < n else nxt[g] // 2)
                k = g
                while face[k] < 0:
                    face[k] = f
                    k = nxt[k]
            h = cw[h]
            if h == start:
                break
    if platens is not None and not wall_arrays and np.any(platens):
        face, heads = _drop_winding_faces(face, heads, branch)
    if pair_rows is not None:
        rows = pair_rows[rows]
    return Graph(n=n, n_rows=n_rows, rows=rows, v1=v1, v2=v2, branch=branch,
                 f1=face[0::2].copy(), f2=face[1::2].copy(), p1=p1, p2=p2, hv=hv,
                 hf=np.array(heads, dtype=np.int64), excluded=excluded, cell=cell,
                 solid_area=solid_area, _cw=cw, **wall_arrays)  # fmt: skip


def _first_row_of_each_pair(i, j, shift):
    """The first row of each pair (i, j, image shift), in table order, when
    some pair has several rows (several contact points); None when none has."""
    if i.size < 2:
        return None
    keys = np.column_stack([i, j, shift.reshape(i.size, -1)])
    _, first = np.unique(keys, axis=0, return_index=True)
    if first.size == i.size:
        return None
    return np.sort(first)


def _drop_winding_faces(face, heads, branch):
    """Drop the faces whose walk goes around the cell (net step not 0): with
    platens, the annulus beyond the outermost rows; renumber the others in order."""
    step = np.empty((face.size, 2))
    step[0::2], step[1::2] = branch[:, :2], -branch[:, :2]
    total = np.zeros((len(heads), 2))
    np.add.at(total, face, step)
    scale = np.abs(branch[:, :2]).sum(axis=0).max()
    winding = np.linalg.norm(total, axis=1) > 1e-9 * scale
    number = np.cumsum(~winding) - 1
    number[winding] = -1
    kept = [h for h, w in zip(heads, winding.tolist(), strict=True) if not w]
    return number[face], kept


def _pos_of(source, table) -> np.ndarray:
    """Particle centres: the run's, or from a table's contact points and arms."""
    if hasattr(source, "pos"):
        return np.asarray(source.pos, dtype=np.float64)
    raise ValueError("a walled particle graph needs the run (the wall contacts' points)")


def _walled_edges(n, i, j, branch_all, walls, cell, pos):
    """Edges of the walled graph: the framework's contacts, then each kept wall
    contact (particle → its wall vertex), then the edges along the walls."""
    table = walls["contacts"]
    names = walls["attrs"]["names"].split(",")
    planes = np.asarray(walls["plane"], dtype=np.float64)
    wall_particle = np.asarray(table["particle"], dtype=np.int64)
    wall_index = np.asarray(table["wall"], dtype=np.int64)
    axis = [int(name[1]) - 1 for name in names]
    corners = [(n + p, n + q) for p in range(len(names)) for q in range(len(names))
               if axis[p] == 0 and axis[q] == 1]  # fmt: skip
    alive, wall_alive, excluded = _walled_framework(n, i, j, wall_particle, n + wall_index,
                                                    corners)  # fmt: skip
    rows = np.flatnonzero(alive)
    arrays = {"wall_particle": wall_particle, "wall_index": wall_index}
    if not wall_alive.any():
        none = np.zeros(0, dtype=np.int64)
        return none, none, np.zeros((0, 3)), none, excluded, arrays
    points = pos[wall_particle, :2] + np.asarray(table["arm"], dtype=np.float64)[:, :2]
    vertex, contact_vertex, ends, along = _wall_geometry(n, points, wall_index, planes, names,
                                                         cell, wall_alive)  # fmt: skip
    kept = np.flatnonzero(wall_alive)
    v1 = np.concatenate([i[rows], wall_particle[kept], ends[:, 0]])
    v2 = np.concatenate([j[rows], contact_vertex, ends[:, 1]])
    branch = np.zeros((v1.size, 3))
    branch[: rows.size] = branch_all[rows]
    branch[rows.size : rows.size + kept.size, :2] = points[kept] - pos[wall_particle[kept], :2]
    branch[rows.size + kept.size :, :2] = along
    arrays["wall_rows"] = np.concatenate([kept, np.full(len(ends), -1)]).astype(np.int64)
    arrays["wall_points"] = vertex
    return v1, v2, branch, rows, excluded, arrays
