"""The section of a triangle mesh by a plane, as oriented segments with exact topology.

Every vertex is classed as above the plane (signed height ``>= 0``) or below it
(``< 0``). A face is cut when its vertices are in both classes; it is then cut along
exactly two of its edges, and the cut point of an edge is computed once, from the edge's
vertices in a fixed order, so the two faces sharing an edge produce bitwise-equal
endpoints. Counting a vertex that lies exactly on the plane as above is a symbolic
perturbation: the section is the limit of sections an infinitesimal distance below the
plane. Faces lying in the plane are never cut, and a closed mesh always gives closed
loops, with no tolerance involved.

Each segment is oriented with the material on its left when the plane is seen from the
side its normal points to (outer loops counter-clockwise), which follows from the face's
winding: the segment runs from the cut point of the edge that goes from above to below
to the cut point of the edge that goes from below to above.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["Section", "section_segments"]


@dataclass(frozen=True, slots=True)
class Section:
    """Oriented segments of a plane section.

    Attributes
    ----------
    points : (p, 3) float64, cut points in part coordinates
    segments : (s, 2) int64, start and end index into ``points``, material on the left
    face_index : (s,) int64, the mesh face each segment comes from
    open_ends : points used by an odd number of segments: the ends of chains that do not
        close (0 for a closed mesh)
    unbalanced_points : points where segments start and end unequally often; 0 when the
        loops are consistently oriented, which the winding rule needs
    """

    points: NDArray[np.float64]
    segments: NDArray[np.int64]
    face_index: NDArray[np.int64]
    open_ends: int
    unbalanced_points: int


def section_segments(
    vertices: NDArray[np.float64],
    faces: NDArray[np.int64],
    *,
    plane_origin: NDArray[np.float64],
    plane_normal: NDArray[np.float64],
) -> Section:
    """Cut a mesh with the plane through ``plane_origin`` normal to ``plane_normal``.

    Parameters
    ----------
    vertices : (n, 3) float64, part coordinates
    faces : (m, 3) int64, no degenerate faces
    plane_origin : (3,) float64, a point of the plane, part coordinates
    plane_normal : (3,) float64, unit normal; "above" is the side it points to

    Returns
    -------
    Section (empty arrays when the plane misses the mesh)
    """
    n = len(vertices)
    height = (vertices - plane_origin) @ plane_normal
    above = height >= 0.0
    face_above = above[faces]
    count = face_above.sum(axis=1)
    cut = np.flatnonzero((count == 1) | (count == 2))
    if len(cut) == 0:
        empty = np.zeros((0, 2), np.int64)
        return Section(np.zeros((0, 3)), empty, np.zeros(0, np.int64), 0, 0)
    tri = faces[cut]
    tri_above = face_above[cut]
    nxt = tri_above[:, [1, 2, 0]]
    rows = np.arange(len(cut))
    # edge j runs from corner j to corner j+1; exactly one edge goes down, one goes up
    down = np.argmax(tri_above & ~nxt, axis=1)
    up = np.argmax(~tri_above & nxt, axis=1)
    start_a, start_b = tri[rows, down], tri[rows, (down + 1) % 3]
    end_a, end_b = tri[rows, up], tri[rows, (up + 1) % 3]
    lo = np.minimum(np.r_[start_a, end_a], np.r_[start_b, end_b])
    hi = np.maximum(np.r_[start_a, end_a], np.r_[start_b, end_b])
    # a cut edge ending on the plane is cut at that (above) vertex: name the point by the
    # vertex so that every edge through it gives the same point
    on_plane_vertex = np.where(height[lo] == 0.0, lo, np.where(height[hi] == 0.0, hi, -1))
    key = np.where(on_plane_vertex >= 0, on_plane_vertex, n + lo * np.int64(n) + hi)
    unique_key, point_of = np.unique(key, return_inverse=True)
    first = np.zeros(len(unique_key), np.int64)
    first[point_of[::-1]] = np.arange(len(key))[::-1]
    p_lo, p_hi, p_vertex = lo[first], hi[first], on_plane_vertex[first]
    h_lo, h_hi = height[p_lo], height[p_hi]
    with np.errstate(invalid="ignore", divide="ignore"):
        t = h_lo / (h_lo - h_hi)
    points = vertices[p_lo] + (vertices[p_hi] - vertices[p_lo]) * t[:, None]
    exact = p_vertex >= 0
    points[exact] = vertices[p_vertex[exact]]
    segments = np.column_stack([point_of[: len(cut)], point_of[len(cut) :]])
    keep = segments[:, 0] != segments[:, 1]
    segments, face_index = segments[keep], cut[keep]
    starts = np.bincount(segments[:, 0], minlength=len(points))
    ends = np.bincount(segments[:, 1], minlength=len(points))
    return Section(
        points=points,
        segments=segments,
        face_index=face_index,
        open_ends=int(np.count_nonzero((starts + ends) % 2)),
        unbalanced_points=int(np.count_nonzero(starts != ends)),
    )
