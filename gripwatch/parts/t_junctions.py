"""Splitting edges at the vertices that lie on them (T-junctions).

An exporter that tessellates neighbouring faces apart can end one face's edge at a
vertex in the middle of its neighbour's edge. The surface is closed, but not edge to
edge: the long edge and the two short ones each have one face, so the mesh counts as
open and its volume integrals cannot be trusted. Splitting the long edge at the vertex
(and its face into two) joins them. The split changes the surface by at most the
tolerance a vertex may lie off the edge, so it never changes the part.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from gripwatch.parts.topology import open_half_edges

__all__ = ["split_t_junctions"]

# rim half-edges x rim vertices compared at once; beyond it a mesh is too open to be
# closed by splitting edges, and the step is skipped
MAX_PAIRS = 20_000_000
_CHUNK_PAIRS = 1_000_000
_PASSES = 3  # a face is split along one of its edges per pass


def _hits(
    vertices: NDArray[np.float64], ends: NDArray[np.int64], rim: NDArray[np.int64], tol: float
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]]:
    """(edge, vertex, t) for every rim vertex within ``tol`` of an open edge's inside,
    at parameter t along it, farther than ``tol`` from both ends."""
    a = vertices[ends[:, 0]]
    d = vertices[ends[:, 1]] - a
    length2 = np.einsum("ij,ij->i", d, d)
    p = vertices[rim]
    out_e, out_v, out_t = [], [], []
    step = max(1, _CHUNK_PAIRS // max(1, len(rim)))
    for s in range(0, len(ends), step):
        rel = p[None, :, :] - a[s : s + step, None, :]
        along = np.einsum("evk,ek->ev", rel, d[s : s + step])
        t = along / length2[s : s + step, None]
        off = rel - t[:, :, None] * d[s : s + step, None, :]
        length = np.sqrt(length2[s : s + step, None])
        inside = (t * length > tol) & ((1.0 - t) * length > tol)
        near = np.einsum("evk,evk->ev", off, off) <= tol * tol
        e, v = np.nonzero(inside & near)
        out_e.append(e + s)
        out_v.append(rim[v])
        out_t.append(t[e, v])
    return np.concatenate(out_e), np.concatenate(out_v), np.concatenate(out_t)


def _split_once(
    vertices: NDArray[np.float64], faces: NDArray[np.int64], tol: float
) -> tuple[NDArray[np.int64], int]:
    open_he, ends = open_half_edges(faces)
    if len(open_he) == 0:
        return faces, 0
    rim = np.unique(ends[open_he])
    if len(open_he) * len(rim) > MAX_PAIRS:
        return faces, 0
    edge, vertex, t = _hits(vertices, ends[open_he], rim, tol)
    if len(edge) == 0:
        return faces, 0
    half_edge = open_he[edge]
    face = half_edge // 3
    # a sliver's own third corner may lie on its edge: that is no junction
    other = ~(faces[face] == vertex[:, None]).any(axis=1)
    half_edge, face, vertex, t = half_edge[other], face[other], vertex[other], t[other]
    if len(half_edge) == 0:
        return faces, 0
    # one edge per face per pass: the face's first half-edge with a vertex on it
    first_of_face = np.full(len(faces), np.iinfo(np.int64).max)
    np.minimum.at(first_of_face, face, half_edge)
    mine = half_edge == first_of_face[face]
    half_edge, vertex, t = half_edge[mine], vertex[mine], t[mine]
    new: list[list[int]] = []
    split = np.unique(half_edge)
    for he in split.tolist():
        f, k = divmod(he, 3)
        corner = faces[f]
        a, b, c = int(corner[k]), int(corner[(k + 1) % 3]), int(corner[(k + 2) % 3])
        on = half_edge == he
        chain = [a, *vertex[on][np.argsort(t[on])].tolist(), b]
        # a fan from the opposite corner keeps the face's winding
        new.extend([u, w, c] for u, w in zip(chain[:-1], chain[1:], strict=True))
    keep = np.ones(len(faces), dtype=bool)
    keep[split // 3] = False
    return np.concatenate([faces[keep], np.asarray(new, np.int64)]), len(split)


def split_t_junctions(
    vertices: NDArray[np.float64], faces: NDArray[np.int64], tol: float
) -> tuple[NDArray[np.int64], int]:
    """Split every open edge at the open-rim vertices within ``tol`` of it.

    Parameters
    ----------
    vertices : (n, 3) float64, merged
    faces : (m, 3) int64, no degenerate faces
    tol : how far a vertex may lie off an edge, in the units of ``vertices``

    Returns
    -------
    faces : the faces with split faces replaced by their pieces (same vertices)
    edges : how many edges were split
    """
    total = 0
    if len(faces) == 0:
        return faces, 0
    for _ in range(_PASSES):
        faces, split = _split_once(vertices, faces, tol)
        total += split
        if not split:
            break
    return faces, total
