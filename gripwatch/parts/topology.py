"""Vertex identity and edge topology of a triangle mesh, as pure array functions.

A mesh here is ``vertices`` (n, 3) float64 and ``faces`` (m, 3) int64. The functions are
vectorized so that a million-face part is checked in well under a second; trimesh's
equivalents (``merge_vertices``, ``is_watertight``, ``is_winding_consistent``) give the
same answers on merged meshes and are used by the tests as the reference.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

__all__ = [
    "bounds",
    "body_bounds",
    "diagonal",
    "Topology",
    "merge_vertices",
    "drop_degenerate_faces",
    "drop_duplicate_faces",
    "drop_unreferenced_vertices",
    "open_half_edges",
    "edge_topology",
]

GRID_BITS = 21  # per axis: three axes pack into one int64 key


def bounds(vertices: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Lowest and highest coordinate per axis, (3,) each (column by column: 3x faster)."""
    columns = [np.ascontiguousarray(vertices[:, k]) for k in range(3)]
    return np.array([c.min() for c in columns]), np.array([c.max() for c in columns])


def body_bounds(
    tri: NDArray[np.float64], body: NDArray[np.int64], bodies: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Per body, the low and high corners of the bounding box of its triangles ``tri``
    (m, 3, 3), each (bodies, 3)."""
    low = np.full((bodies, 3), np.inf)
    high = np.full((bodies, 3), -np.inf)
    np.minimum.at(low, body, tri.min(axis=1))
    np.maximum.at(high, body, tri.max(axis=1))
    return low, high


def diagonal(vertices: NDArray[np.float64]) -> float:
    """Length of the bounding box's diagonal."""
    low, high = bounds(vertices)
    return float(np.linalg.norm(high - low))


def merge_vertices(
    vertices: NDArray[np.float64], faces: NDArray[np.int64], *, cell: float | None = None
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Merge vertices that round to the same point of a grid over the bounding box.

    Exporters write one vertex per face corner (STL) or split vertices by normal and
    texture coordinate (glTF, STEP via cascadio); the copies of one corner are equal, or
    differ by rounding noise such as ``-8.5e-18`` against ``0.0``. Rounding to a grid
    recovers the shared corners; with three axes of :data:`GRID_BITS` bits the grid
    point is one exact int64 key, so the merge is a single sort, with no hashing.

    Parameters
    ----------
    vertices : (n, 3) float64, finite
    faces : (m, 3) int64 indices into ``vertices``
    cell : grid spacing in the units of ``vertices``; None for the finest grid, 2**21
        points along each axis of the bounding box (about 5e-7 of its extent, a
        twentieth of a micrometre on a 100 mm part)

    Returns
    -------
    unique : (k, 3) float64, one representative position per merged vertex
    faces : (m, 3) int64 indices into ``unique``

    Raises
    ------
    ValueError
        When ``cell`` is finer than the grid an int64 key can hold.
    """
    if len(vertices) == 0:
        return vertices.reshape(0, 3), faces.reshape(0, 3)
    v = np.asarray(vertices, dtype=np.float64)
    low, high = bounds(v)
    extent = high - low
    # An even number of steps: with an odd one the middle of the bounding box fell on a
    # cell boundary, where rounding ties, so a part centred on its origin had 0.0 and a
    # noisy -8.5e-18 in different cells. Boundaries now lie at odd multiples of
    # 1/(2 * steps) of the extent, fractions no designed dimension hits.
    steps = float(2**GRID_BITS - 2)
    finest = extent / steps
    if cell is None:
        spacing = np.where(finest > 0, finest, 1.0)
    else:
        if not np.all(cell >= finest):
            raise ValueError(f"merge cell {cell} is finer than 1/{steps:.0f} of the part")
        spacing = np.full(3, float(cell))
    grid = np.rint((v - low) / spacing).astype(np.int64)
    key = (grid[:, 0] << (2 * GRID_BITS)) | (grid[:, 1] << GRID_BITS) | grid[:, 2]
    order = np.argsort(key)
    sorted_key = key[order]
    first = np.empty(len(key), dtype=bool)
    first[0] = True
    np.not_equal(sorted_key[1:], sorted_key[:-1], out=first[1:])
    new_index = np.empty(len(key), dtype=np.int64)
    new_index[order] = np.cumsum(first) - 1
    return v[order[first]], new_index[faces]


def drop_degenerate_faces(faces: NDArray[np.int64]) -> NDArray[np.int64]:
    """Faces whose three vertex indices are distinct (a repeated index has no area).

    Parameters
    ----------
    faces : (m, 3) int64

    Returns
    -------
    (k, 3) int64, k <= m, in the original order
    """
    ok = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 2] != faces[:, 0])
    return faces if ok.all() else faces[ok]


def drop_duplicate_faces(faces: NDArray[np.int64]) -> NDArray[np.int64]:
    """Faces on the same three vertices, reduced to what their windings add up to.

    A face written twice with one winding (an exporter's slip) counts its area twice in
    every volume integral: one copy is kept. A face written once each way (the wall
    between two bodies exported as one shell) cancels itself: both go, leaving the
    union. Faces without a twin are kept as they are.

    Parameters
    ----------
    faces : (m, 3) int64, no degenerate faces

    Returns
    -------
    (k, 3) int64, k <= m, in the original order
    """
    if len(faces) < 2:
        return faces
    ordered = np.sort(faces, axis=1)
    # +1 for an even permutation of the sorted corners (a rotation of them), -1 for odd
    rotations = (
        (faces[:, 0] < faces[:, 1]).astype(np.int64)
        + (faces[:, 1] < faces[:, 2])
        + (faces[:, 2] < faces[:, 0])
    )
    sign = np.where(rotations == 2, 1, -1)
    n = int(faces.max()) + 1
    if n < 2**21:  # one exact int64 key per face: a sort, far faster than rows
        key = (ordered[:, 0] * n + ordered[:, 1]) * n + ordered[:, 2]
        _, group, count = np.unique(key, return_inverse=True, return_counts=True)
    else:
        _, group, count = np.unique(ordered, axis=0, return_inverse=True, return_counts=True)
    group = group.reshape(-1)
    if count.max() == 1:
        return faces
    net = np.zeros(len(count), np.int64)
    np.add.at(net, group, sign)
    # per group, the first face wound as the group's net winding (none when it is 0)
    candidate = np.flatnonzero(sign == np.sign(net[group]))
    _, first = np.unique(group[candidate], return_index=True)
    keep = np.zeros(len(faces), dtype=bool)
    keep[candidate[first]] = True
    return faces[keep]


def drop_unreferenced_vertices(
    vertices: NDArray[np.float64], faces: NDArray[np.int64]
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Keep only the vertices some face uses, in their original order.

    Parameters
    ----------
    vertices : (n, 3) float64
    faces : (m, 3) int64

    Returns
    -------
    vertices : (k, 3) float64, k <= n
    faces : (m, 3) int64 re-indexed
    """
    used = np.zeros(len(vertices), dtype=bool)
    used[faces.reshape(-1)] = True
    if used.all():
        return vertices, faces
    new_index = np.cumsum(used) - 1
    return vertices[used], new_index[faces]


def open_half_edges(faces: NDArray[np.int64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """The half-edges whose edge has one face (the rims of holes), and every half-edge's
    ends.

    Returns
    -------
    open : (k,) int64, half-edge indices ``face * 3 + corner``, from corner to the next
    ends : (3m, 2) int64, (tail, head) of every half-edge
    """
    tail = faces.reshape(-1)
    head = faces[:, [1, 2, 0]].reshape(-1)
    n = np.int64(faces.max()) + 1
    undirected = np.minimum(tail, head) * n + np.maximum(tail, head)
    _, inverse, count = np.unique(undirected, return_inverse=True, return_counts=True)
    return np.flatnonzero(count[inverse.reshape(-1)] == 1), np.stack([tail, head], axis=1)


@dataclass(frozen=True, slots=True)
class Topology:
    """How the faces of a merged mesh fit together.

    Attributes
    ----------
    closed : every edge is traversed as often in one direction as in the other. The
        surface is then a closed, consistently wound 2-cycle, which is exactly what the
        divergence theorem needs for a volume and a center of mass that do not depend on
        the origin. Non-manifold edges are allowed (two cubes sharing an edge are closed);
        trimesh's ``is_watertight and is_winding_consistent`` is the manifold special case.
    manifold : every edge is shared by exactly two faces
    boundary_edges : edges used by one face only (the rims of holes)
    nonmanifold_edges : edges used by more than two faces
    unbalanced_edges : edges with more half-edges one way than the other (holes, or
        neighbouring faces wound against each other)
    body : (m,) int64, connected component of each face (faces sharing an edge)
    bodies : number of connected components
    """

    closed: bool
    manifold: bool
    boundary_edges: int
    nonmanifold_edges: int
    unbalanced_edges: int
    body: NDArray[np.int64]
    bodies: int


def edge_topology(faces: NDArray[np.int64], n_vertices: int) -> Topology:
    """Edge use counts, winding balance and connected bodies, from one sort of half-edges.

    Parameters
    ----------
    faces : (m, 3) int64, no degenerate faces (see :func:`drop_degenerate_faces`)
    n_vertices : number of vertices the faces index

    Returns
    -------
    Topology
    """
    m = len(faces)
    if m == 0:
        return Topology(False, False, 0, 0, 0, np.zeros(0, np.int64), 0)
    a = faces.reshape(-1)
    b = faces[:, [1, 2, 0]].reshape(-1)
    lo = np.minimum(a, b)
    hi = np.maximum(a, b)
    # one int64 per half-edge: the undirected edge, then its direction in the lowest bit
    code = (lo * np.int64(n_vertices) + hi) * 2 + (a > b)
    order = np.argsort(code)
    sorted_code = code[order]
    edge = sorted_code >> 1
    starts = np.flatnonzero(np.r_[True, edge[1:] != edge[:-1]])
    counts = np.diff(np.r_[starts, len(edge)])
    backward = np.add.reduceat(sorted_code & 1, starts)
    unbalanced = int(np.count_nonzero(2 * backward != counts))
    boundary = int(np.count_nonzero(counts == 1))
    nonmanifold = int(np.count_nonzero(counts > 2))
    # faces sharing an edge are in one body; pair each half-edge with the next in its group
    linked = np.flatnonzero(edge[1:] == edge[:-1])
    fa = order[linked] // 3
    fb = order[linked + 1] // 3
    graph = coo_matrix((np.ones(len(fa), np.int8), (fa, fb)), shape=(m, m))
    bodies, body = connected_components(graph, directed=False)
    return Topology(
        closed=unbalanced == 0,
        manifold=boundary == 0 and nonmanifold == 0,
        boundary_edges=boundary,
        nonmanifold_edges=nonmanifold,
        unbalanced_edges=unbalanced,
        body=body.astype(np.int64),
        bodies=int(bodies),
    )
