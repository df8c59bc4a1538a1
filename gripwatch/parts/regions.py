"""From the oriented segments of a section to shapely polygons with holes and islands.

The segments are noded and polygonized into the faces of their arrangement; each face
is material when the winding number of the segments around an interior point of it is
non-zero (``rule="nonzero"``, for consistently wound meshes: overlapping bodies unite),
or odd (``rule="evenodd"``, for meshes whose winding cannot be trusted). The material
faces are then united. This is independent of how trimesh stitches loops, so a
non-manifold section such as two squares touching at a corner comes out as the two
squares, not as overlapping loops.

Segments that close no loop (the section of a mesh with a hole in it) bound no face and
are dropped; their total length is reported so the caller can warn.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import shapely
from numpy.typing import NDArray

__all__ = ["Regions", "FillRule", "regions_from_segments", "winding_numbers"]

FillRule = Literal["nonzero", "evenodd"]


@dataclass(frozen=True, slots=True)
class Regions:
    """The material of a section.

    Attributes
    ----------
    polygons : valid shapely Polygons, plane coordinates, disjoint interiors
    open_length : total length of segments that bound no face (dropped), plane units
    slivers : number of material polygons dropped for an area below the floor
    overlap : some material lies inside two loops of the same orientation (winding
        number 2 or more): bodies overlap there (non-zero rule only)
    """

    polygons: tuple[shapely.Polygon, ...]
    open_length: float
    slivers: int
    overlap: bool = False


def winding_numbers(
    segments_xy: NDArray[np.float64], points_xy: NDArray[np.float64]
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Winding number and crossing count of oriented segments around query points.

    A ray from each point towards +x is tested against every segment whose bounding box
    it meets (an STR-tree query); a segment counts when it crosses the ray's line in the
    half-open sense ``min(y) <= y_point < max(y)`` to the right of the point.

    Parameters
    ----------
    segments_xy : (s, 2, 2) float64, start and end of each oriented segment
    points_xy : (f, 2) float64, query points, none of them on a segment

    Returns
    -------
    winding : (f,) int64, counter-clockwise loops count +1
    crossings : (f,) int64, number of segments the ray crosses (parity = even-odd rule)
    """
    f = len(points_xy)
    if f == 0 or len(segments_xy) == 0:
        return np.zeros(f, np.int64), np.zeros(f, np.int64)
    tree = shapely.STRtree(shapely.linestrings(segments_xy))
    x_far = float(segments_xy[:, :, 0].max()) + 1.0
    rays = shapely.linestrings(
        np.stack([points_xy, np.column_stack([np.full(f, x_far), points_xy[:, 1]])], axis=1)
    )
    ray, seg = tree.query(rays)
    px, py = points_xy[ray, 0], points_xy[ray, 1]
    x0, y0 = segments_xy[seg, 0, 0], segments_xy[seg, 0, 1]
    x1, y1 = segments_xy[seg, 1, 0], segments_xy[seg, 1, 1]
    side = (x1 - x0) * (py - y0) - (px - x0) * (y1 - y0)  # > 0: point left of segment
    upward = (y0 <= py) & (y1 > py) & (side > 0)
    downward = (y1 <= py) & (y0 > py) & (side < 0)
    winding = np.bincount(ray, weights=upward.astype(np.float64) - downward, minlength=f)
    crossings = np.bincount(ray, weights=(upward | downward).astype(np.float64), minlength=f)
    return np.rint(winding).astype(np.int64), np.rint(crossings).astype(np.int64)


def regions_from_segments(
    points_xy: NDArray[np.float64],
    segments: NDArray[np.int64],
    *,
    rule: FillRule,
    area_floor: float,
) -> Regions:
    """Polygons of the material bounded by oriented segments.

    Parameters
    ----------
    points_xy : (p, 2) float64, plane coordinates of the section's points
    segments : (s, 2) int64, oriented segments (material on the left) as point indices
    rule : "nonzero" or "evenodd", see the module docstring
    area_floor : material faces smaller than this (plane units^2) are rounding slivers

    Returns
    -------
    Regions (no polygons when nothing is enclosed)

    Examples
    --------
    >>> sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    >>> regions_from_segments(sq, np.array([[0, 1], [1, 2], [2, 3], [3, 0]]),
    ...                       rule="nonzero", area_floor=0.0).polygons[0].area
    1.0
    >>> regions_from_segments(sq, np.array([[0, 1], [1, 2]]), rule="nonzero",
    ...                       area_floor=0.0).polygons
    ()
    """
    if len(segments) == 0:
        return Regions((), 0.0, 0)
    segments_xy = points_xy[segments]
    lines = shapely.linestrings(segments_xy)
    noded = shapely.get_parts(shapely.node(shapely.multilinestrings(lines)))
    faces_gc, cuts, dangles, invalid = shapely.polygonize_full(noded)
    open_length = float(shapely.length(cuts) + shapely.length(dangles) + shapely.length(invalid))
    faces = shapely.get_parts(faces_gc)
    if len(faces) == 0:
        return Regions((), open_length, 0)
    inside = shapely.get_coordinates(shapely.point_on_surface(faces))
    winding, crossings = winding_numbers(segments_xy, inside)
    material = winding != 0 if rule == "nonzero" else crossings % 2 == 1
    overlap = rule == "nonzero" and bool(np.any(np.abs(winding) >= 2))
    chosen = faces[material]
    if len(chosen) == 0:
        return Regions((), open_length, 0)
    merged = shapely.union_all(chosen)
    parts = [p for p in shapely.get_parts(merged) if isinstance(p, shapely.Polygon)]
    kept = tuple(p for p in parts if p.area > area_floor)
    return Regions(kept, open_length, len(parts) - len(kept), overlap)
