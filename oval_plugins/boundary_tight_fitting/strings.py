"""The boundary strings of a tight-fitting boundary (manual §7.2), found
from the particle graph.

A periodic 2D cell is a torus. Breaking it in direction ``axis`` (0: the
x1 faces, left and right; 1: the x2 faces, bottom and top) cuts the torus
along a seam, a line of constant fractional coordinate s_axis = c, into a
cylinder that is periodic only in the other direction. What this module
picks, precisely:

1. The edges are the contacts of the load-bearing framework (the graph
   module's :func:`~oval_core.analysis.graph.particle_graph`: no rattlers,
   pendants or peninsulas). Every particle is moved by whole cell edges
   into the strip c ≤ s_axis < c + 1 (a periodic image, so nothing
   changes physically); the contacts whose branch then still needs an
   image shift in ``axis`` cross the seam and are cut.
2. Particles left with fewer than two contacts are pruned, repeatedly:
   they hang outside the strings and would make a string fold back on
   itself.
3. On the cylinder the graph's faces are the void cells (disks) and two
   regions beyond the outermost particles, one on each side; only these
   two have boundary walks that go once around the cell (their net image
   shift along the periodic direction is ±1). Each walk is reduced to a
   simple closed path by cutting out the loops where it comes back to a
   particle (the same image) it has visited: what remains is the closed
   string of contacting particles that surrounds the assembly on that
   side, the outermost one. The string with the smaller mean s_axis is
   the *low* string (left or bottom), the other the *high* one.
4. The seam offset c is tried at ``SEAM_OFFSETS`` and the one that leaves
   the fewest particles outside the strings (pruned, or cut out of a walk)
   wins, the first on a tie: the cleanest pair of strings.

A string is returned as its particles in order along the periodic
direction (increasing, from its lowest-numbered particle) and, per
particle, the image shift (along the periodic direction, an integer) of
the next particle of the string, the last one's next being the first:
consecutive particles are in contact.

Four sides (both directions broken, :func:`cut_ring`): the cell is cut
along both seams into a disk, and the string is the outer face's walk of
the planar graph, its largest simple cycle: one ring around the assembly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: the seam offsets tried (fractions of the cell in the broken direction)
SEAM_OFFSETS = tuple(k / 8 for k in range(8))
#: the seam offsets tried for a ring (both directions broken)
RING_OFFSETS = tuple((a / 4, b / 4) for a in range(4) for b in range(4))


@dataclass
class Strings:
    """A cut: ``low``/``high`` (m,) the particles of each string in order,
    ``low_shift``/``high_shift`` (m,) the image shift along the periodic
    direction from each to the next; ``wrap`` (n,) the whole cell edges each
    particle is moved by in ``axis`` (its position becomes x − wrap·H[:, axis]);
    ``offset`` the seam offset c; ``outside`` how many particles of the
    framework the cut left outside the strings; ``cut`` how many contacts
    crossed the seam."""

    axis: int
    low: np.ndarray
    low_shift: np.ndarray
    high: np.ndarray
    high_shift: np.ndarray
    wrap: np.ndarray
    offset: float
    outside: int
    cut: int



def _face_successors(origin: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """The rotation system of a graph's half-edges (2k and 2k + 1 the two
    halves of edge k, leaving vertex ``origin`` at ``angle``): for each
    half-edge, the next one around the face on its left — the half-edge
    clockwise from its twin around the twin's origin."""
    count = origin.size
    order = np.lexsort((angle, origin))
    first = np.searchsorted(origin[order], origin[order], side="left")
    last = np.searchsorted(origin[order], origin[order], side="right") - 1
    position = np.arange(count)
    previous = np.where(position == first, last, position - 1)
    cw = np.empty(count, dtype=np.int64)
    cw[order] = order[previous]
    return cw[np.arange(count) ^ 1]

def _prune(n, a, b, keep):
    """Drop, repeatedly, the edges at particles with fewer than two; returns
    the kept edge mask and how many particles were pruned."""
    keep = keep.copy()
    pruned = np.zeros(n, dtype=bool)
    while True:
        degree = np.bincount(a[keep], minlength=n) + np.bincount(b[keep], minlength=n)
        leaves = (degree == 1) & ~pruned
        if not leaves.any():
            return keep, int(np.count_nonzero(pruned))
        pruned |= leaves
        keep &= ~(leaves[a] | leaves[b])


def _winding_walks(a, b, branch, shift_p, edges):
    """The boundary walks of the cylinder graph on ``edges`` whose net image
    shift along the periodic direction is not 0: per walk the list of
    (particle, image offset) visited and the net shift."""
    E = edges.size
    if E == 0:
        return []
    v1, v2, br, sp = a[edges], b[edges], branch[edges], shift_p[edges]
    origin = np.empty(2 * E, dtype=np.int64)
    origin[0::2], origin[1::2] = v1, v2
    angle = np.empty(2 * E)
    angle[0::2] = np.arctan2(br[:, 1], br[:, 0])
    angle[1::2] = np.arctan2(-br[:, 1], -br[:, 0])
    step = np.empty(2 * E, dtype=np.int64)  # image shift along the half-edge
    step[0::2], step[1::2] = sp, -sp
    nxt = _face_successors(origin, angle)  # the face on the left, walked counter-clockwise
    seen = np.zeros(2 * E, dtype=bool)
    walks = []
    for start in range(2 * E):
        if seen[start]:
            continue
        h, total, visited = start, 0, []
        while not seen[h]:
            seen[h] = True
            visited.append((int(origin[h]), total))
            total += int(step[h])
            h = int(nxt[h])
        if total != 0:
            walks.append((visited, total))
    return walks


def _simple_cycle(visited, total):
    """The walk with its loops cut out: (particles, shift to the next) of a
    simple closed path running in the increasing periodic direction, and how
    many visits were cut; None when it does not go once around."""
    if abs(total) != 1:
        return None
    path: list[tuple[int, int]] = []
    where: dict[tuple[int, int], int] = {}
    for vertex, offset in visited:
        key = (vertex, offset)
        if key in where:  # back at a particle: drop the loop since then
            for dropped in path[where[key] + 1 :]:
                del where[dropped]
            del path[where[key] + 1 :]
            continue
        where[key] = len(path)
        path.append(key)
    vertices = np.array([v for v, _ in path], dtype=np.int64)
    offsets = np.array([o for _, o in path] + [total], dtype=np.int64)
    shifts = np.diff(offsets)
    if total < 0:  # run it the other way: increasing along the periodic direction
        vertices = np.concatenate([vertices[:1], vertices[:0:-1]])
        shifts = -shifts[::-1]
    first = int(np.argmin(vertices))  # a cycle: start at its lowest-numbered particle
    vertices, shifts = np.roll(vertices, -first), np.roll(shifts, -first)
    cut = len(visited) - len(path)
    return vertices, shifts, cut


def cut_strings(s, a, b, shift, branch, axis, offset, cut=True):
    """The strings of one seam offset (see the module), or None when the
    graph does not give two of them. ``s`` (n, 2) fractional coordinates,
    ``a``, ``b`` (m,) the contacts' particles, ``shift`` (m, 2) their image
    shifts, ``branch`` (m, 2). With ``cut`` False the cell is already broken
    (no particle is moved and no contact crosses a seam): the strings of the
    present topology, for ``ncownt``."""
    n = s.shape[0]
    periodic = 1 - axis
    if cut:
        wrap = np.floor(s[:, axis] - offset).astype(np.int64)
    else:
        wrap = np.zeros(n, dtype=np.int64)
    across = shift[:, axis] + wrap[b] - wrap[a]
    keep, pruned = _prune(n, a, b, across == 0)
    walks = _winding_walks(a, b, branch, shift[:, periodic], np.flatnonzero(keep))
    placed = s[:, axis] - wrap
    found = []
    for visited, total in walks:
        simple = _simple_cycle(visited, total)
        if simple is not None:
            vertices, shifts, dropped = simple
            found.append((float(np.mean(placed[vertices])), vertices, shifts, dropped))
    if len(found) < 2:
        return None
    found.sort(key=lambda item: item[0])
    low, high = found[0], found[-1]
    if np.intersect1d(low[1], high[1]).size:
        return None  # one string on both sides: the assembly is too thin to cut
    outside = pruned + low[3] + high[3]
    return Strings(axis=axis, low=low[1], low_shift=low[2], high=high[1], high_shift=high[2],
                   wrap=wrap, offset=float(offset), outside=int(outside),
                   cut=int(np.count_nonzero(across != 0)))  # fmt: skip


def find_strings(s, a, b, shift, branch, axis, offsets=SEAM_OFFSETS):
    """The cleanest cut of the periodic cell in ``axis`` over the seam
    ``offsets`` (see the module); None when none gives two strings."""
    best = None
    for offset in offsets:
        strings = cut_strings(s, a, b, shift, branch, axis, offset)
        if strings is not None and (best is None or strings.outside < best.outside):
            best = strings
    return best


def membrane_area(pos, low, low_shift, high, high_shift, period):
    """Area enclosed by the two strings' branch vectors over one period: the
    membrane's area (the shoelace sum of the closed polygon up the high
    string, across, down the low string). ``period`` (2,) the cell edge of
    the periodic direction."""

    def polyline(vertices, shifts):
        offsets = np.concatenate([[0], np.cumsum(shifts)[:-1]])
        return pos[vertices, :2] + offsets[:, None] * period[None, :]

    up = polyline(high, high_shift)
    down = polyline(low, low_shift)
    ring = np.vstack([up, up[:1] + period, down[:1] + period, down[::-1]])
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * abs(float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)))


def _faces(a, b, branch, edges):
    """Every face walk of the planar graph on ``edges``: per walk the
    particles visited, their corners (from the branch vectors, (m, 2)) and
    its signed area."""
    E = edges.size
    v1, v2, br = a[edges], b[edges], branch[edges]
    origin = np.empty(2 * E, dtype=np.int64)
    origin[0::2], origin[1::2] = v1, v2
    vector = np.empty((2 * E, 2))
    vector[0::2], vector[1::2] = br, -br
    nxt = _face_successors(origin, np.arctan2(vector[:, 1], vector[:, 0]))
    seen = np.zeros(2 * E, dtype=bool)
    walks = []
    for start in range(2 * E):
        if seen[start]:
            continue
        h, walk = start, []
        while not seen[h]:
            seen[h] = True
            walk.append(h)
            h = int(nxt[h])
        steps = vector[walk]
        corners = np.vstack([np.zeros((1, 2)), np.cumsum(steps[:-1], axis=0)])
        area = 0.5 * float(np.sum(corners[:, 0] * steps[:, 1] - corners[:, 1] * steps[:, 0]))
        walks.append((origin[walk], corners, area))
    return walks


def _largest_cycle(vertices, corners):
    """A closed walk split at the particles it passes more than once into
    simple cycles; the one enclosing the largest area (the main ring; the
    others are lobes hanging on one particle) and how many visits it drops."""
    stack: list[tuple[int, int]] = []
    where: dict[int, int] = {}
    cycles = []
    for k, v in enumerate(vertices.tolist()):
        if v in where:
            q = where[v]
            cycles.append(stack[q:])
            for u, _ in stack[q + 1 :]:
                del where[u]
            del stack[q + 1 :]
            continue
        where[v] = len(stack)
        stack.append((v, k))
    cycles.append(stack)

    def area(cycle):
        xy = corners[[k for _, k in cycle]]
        x, y = xy[:, 0], xy[:, 1]
        return 0.5 * abs(float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)))

    best = max(cycles, key=area)
    return np.array([v for v, _ in best], dtype=np.int64), len(vertices) - len(best)


def cut_ring(s, a, b, shift, branch, offset=(0.0, 0.0), cut=True):
    """The ring of a cell broken in both directions: the cell is cut along
    the seams s1 = c1 and s2 = c2 (every particle moved by whole cell edges
    into the cell between them, every contact that still needs an image
    shift cut), particles with one contact pruned, and the outer face of
    the planar graph — the walk with the largest area going clockwise — cut
    of its loops: the closed string of contacting particles around the
    assembly, returned counter-clockwise as ``low`` (``high`` empty,
    ``axis`` 2). None when the graph gives none. With ``cut`` False the
    cell is already broken (for ``ncownt``)."""
    n = s.shape[0]
    if cut:
        wrap = np.floor(s - np.asarray(offset)[None, :]).astype(np.int64)
    else:
        wrap = np.zeros((n, 2), dtype=np.int64)
    across = shift[:, :2] + wrap[b] - wrap[a]
    keep, pruned = _prune(n, a, b, np.all(across == 0, axis=1))
    edges = np.flatnonzero(keep)
    if edges.size == 0:
        return None
    walks = _faces(a, b, branch, edges)
    vertices, corners, area = min(walks, key=lambda walk: walk[2])
    if not area < 0.0:
        return None
    # the outer walk goes clockwise: its main cycle, run the other way
    vertices, dropped = _largest_cycle(vertices, corners)
    if vertices.size < 3:
        return None
    vertices = vertices[::-1]
    first = int(np.argmin(vertices))
    vertices = np.roll(vertices, -first)
    zero = np.zeros(vertices.size, dtype=np.int64)
    return Strings(axis=2, low=vertices, low_shift=zero, high=np.zeros(0, dtype=np.int64),
                   high_shift=np.zeros(0, dtype=np.int64), wrap=wrap,
                   offset=tuple(float(c) for c in offset), outside=int(pruned + dropped),
                   cut=int(np.count_nonzero(np.any(across != 0, axis=1))))  # fmt: skip


def find_ring(s, a, b, shift, branch, offsets=RING_OFFSETS):
    """The cleanest ring over the seam ``offsets`` (see :func:`cut_ring`)."""
    best = None
    for offset in offsets:
        ring = cut_ring(s, a, b, shift, branch, offset)
        if ring is not None and (best is None or ring.outside < best.outside):
            best = ring
    return best


def ring_area(pos, ring):
    """The area the ring's branch vectors enclose (its centres' polygon)."""
    x, y = pos[ring, 0], pos[ring, 1]
    return 0.5 * abs(float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)))


def ring_normals(pos, ring):
    """(m, 2) each ring particle's outward direction: the sum of its two
    branches' outward normals times length (the ring counter-clockwise)."""
    xy = pos[ring, :2]
    ahead = np.roll(xy, -1, axis=0) - xy  # to the next particle
    normals = np.column_stack([ahead[:, 1], -ahead[:, 0]])  # turned by −90°: outward
    return normals + np.roll(normals, 1, axis=0)
