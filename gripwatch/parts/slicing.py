"""The slice of a part: the section through the com normal to ``up_axis``, as polygons.

* Plane and frame: :mod:`gripwatch.parts.frames`.
* Section: :mod:`gripwatch.parts.section` (vertices on the plane count as above it, so
  faces lying in the plane are never cut and a closed mesh always gives closed loops).
* Open segments: where the plane cuts a hole of an open mesh (one the repair could not
  fill), a loop breaks into a chain with free ends. Short gaps are bridged by straight
  segments (:mod:`gripwatch.parts.gaps`); chains that still close no loop bound no
  material and are dropped. Both are reported in a warning. Nudging the plane would not
  close them: the hole is in the mesh, not in the plane's position.
* Material: faces of the segments' arrangement with a non-zero winding number when the
  mesh is a closed volume (consistent winding; touching or overlapping bodies unite),
  with an odd crossing count otherwise (see :mod:`gripwatch.parts.regions`). A
  non-manifold section (two cubes sharing an edge) gives the correct union.
* An empty slice, or one whose pieces are all below 1e-10 of the squared bounding-box
  diagonal, is an error.
* ``simplify_tolerance > 0``: Douglas-Peucker simplification that preserves topology,
  applied to the whole slice at once so rings never cross each other; then holes and
  islands thinner than the tolerance (mean width ``2 * area / perimeter``) are removed,
  as they are not features at that scale (typically slivers between bodies that touch).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely
from numpy.typing import NDArray

from gripwatch.errors import PartError
from gripwatch.parts.frames import part_from_plane
from gripwatch.parts.gaps import close_gaps
from gripwatch.parts.regions import regions_from_segments
from gripwatch.parts.section import Section, section_segments
from gripwatch.parts.topology import diagonal

__all__ = ["Slice", "slice_mesh", "closed_segments", "SLIVER_AREA"]

SLIVER_AREA = 1e-10  # fraction of the squared bounding-box diagonal
# of the part's size or its distance from the origin, whichever is more: rounding (a seam
# point this near its neighbours' line is on it; slice segments this short in all are noise)
SEAM_NOISE = 1e-6


@dataclass(frozen=True, slots=True)
class Slice:
    """The slice in plane coordinates.

    Attributes
    ----------
    polygons : valid shapely Polygons with holes, disjoint interiors, plane coordinates
    com2 : the com in plane coordinates
    part_from_plane : (4, 4) float64, plane (x, y, 0, 1) -> part coordinates
    simplify_tolerance : tolerance applied (0 = none)
    warnings : user-visible notes
    """

    polygons: tuple[shapely.Polygon, ...]
    com2: tuple[float, float]
    part_from_plane: NDArray[np.float64]
    simplify_tolerance: float
    warnings: tuple[str, ...]


def closed_segments(segments: NDArray[np.int64], n_points: int) -> NDArray[np.bool_]:
    """Which segments lie on closed chains: repeatedly remove segments with a free end.

    Parameters
    ----------
    segments : (s, 2) int64 point indices
    n_points : number of points

    Returns
    -------
    (s,) bool, True for the segments that remain (every remaining point has degree >= 2)

    Examples
    --------
    >>> closed_segments(np.array([[0, 1], [1, 2], [2, 0], [2, 3]]), 4).tolist()
    [True, True, True, False]
    """
    alive = np.ones(len(segments), dtype=bool)
    degree = np.bincount(segments.reshape(-1), minlength=n_points)
    while True:
        leaf = degree == 1
        dying = alive & (leaf[segments[:, 0]] | leaf[segments[:, 1]])
        if not dying.any():
            return alive
        alive &= ~dying
        degree -= np.bincount(segments[dying].reshape(-1), minlength=n_points)


def _vertex_count(polygons: Sequence[shapely.Polygon]) -> int:
    return sum(
        len(p.exterior.coords) - 1 + sum(len(r.coords) - 1 for r in p.interiors) for p in polygons
    )


def _mean_width(ring: shapely.Polygon) -> float:
    return 2.0 * float(ring.area) / float(ring.exterior.length)


def _simplified(
    polygons: tuple[shapely.Polygon, ...], tolerance: float, area_floor: float
) -> tuple[tuple[shapely.Polygon, ...], int]:
    """Simplify, then drop holes and islands thinner than ``tolerance``; count the drops."""
    simple = shapely.simplify(
        shapely.MultiPolygon(list(polygons)), tolerance, preserve_topology=True
    )
    if not simple.is_valid:
        simple = shapely.make_valid(simple)
    kept: list[shapely.Polygon] = []
    thin = 0
    for p in shapely.get_parts(simple):
        if not isinstance(p, shapely.Polygon) or p.area <= area_floor:
            continue
        if _mean_width(shapely.Polygon(p.exterior)) < tolerance:
            thin += 1
            continue
        holes = [r for r in p.interiors if _mean_width(shapely.Polygon(r)) >= tolerance]
        thin += len(p.interiors) - len(holes)
        kept.append(shapely.Polygon(p.exterior, holes) if len(holes) < len(p.interiors) else p)
    return tuple(kept), thin


def _material(
    xy: NDArray[np.float64],
    section: Section,
    *,
    closed: bool,
    area_floor: float,
    notes: list[str],
    united: bool = False,
    noise: float = 0.0,
) -> tuple[tuple[shapely.Polygon, ...], int]:
    """Bridge gaps, drop open chains, fill by the rule; notes what was done.

    Returns the polygons and the number of material pieces dropped as slivers.
    """
    segments = section.segments
    if section.open_ends:
        gaps = close_gaps(xy, segments)
        if len(gaps.segments):
            segments = np.concatenate([segments, gaps.segments])
            n = len(gaps.segments)
            notes.append(
                f"closed {n} gap{'s' * (n != 1)} in the slice with straight segments (longest "
                f"{gaps.longest:.4g}) where the plane crosses holes in the mesh"
            )
    keep = closed_segments(segments, len(xy))
    regions = regions_from_segments(
        xy, segments[keep], rule="nonzero" if closed else "evenodd", area_floor=area_floor
    )
    dropped = int(np.count_nonzero(~keep))
    open_xy = xy[segments[~keep]]
    length = float(np.linalg.norm(open_xy[:, 1] - open_xy[:, 0], axis=1).sum())
    if length > noise:  # below it, rounding where the plane passes through vertices
        notes.append(
            f"dropped slice segments of total length {length:.4g} that close no loop "
            f"({dropped} open-ended): the mesh has holes where the plane cuts it"
        )
    if regions.open_length > noise:  # on closed chains, yet with the same side both ways
        notes.append(
            f"dropped slice segments of total length {regions.open_length:.4g} that bound no "
            "material (the same on both sides): faces folded back over each other, as a "
            "concave polygon face split into a fan gives, or a sheet of no thickness"
        )
    if regions.overlap and united:
        notes.append("bodies overlap in the slice: it shows their union, as the com does")
    elif regions.overlap:
        notes.append(
            "bodies overlap in the slice: it shows their union, but the com and the mass "
            "count the shared material once per body"
        )
    return regions.polygons, regions.slivers


def _no_area(section: Section, slivers: int) -> str:
    """Why a slice has no polygons, for its error: the slivers dropped, or the segments.

    With nothing left, every segment of the section was dropped; a segment and its
    reverse (the two sides of a sheet, as a repaired triangle soup has them) are one.
    """
    if slivers:
        pieces = f"{slivers} piece{'s' * (slivers != 1)} of area below {SLIVER_AREA:g}"
        return f"{pieces} of the squared bounding-box diagonal dropped"
    n = len(np.unique(np.sort(section.segments, axis=1), axis=0))
    return f"{n} open segment{'s' * (n != 1)} dropped"


def slice_mesh(
    path: str | Path,
    vertices: NDArray[np.float64],
    faces: NDArray[np.int64],
    *,
    com3: NDArray[np.float64],
    up_axis: str,
    closed: bool,
    simplify_tolerance: float,
    united: bool = False,
) -> Slice:
    """Slice a mesh through ``com3`` normal to ``up_axis``.

    Parameters
    ----------
    path : the part file (for messages)
    vertices : (n, 3) float64, part coordinates
    faces : (m, 3) int64, no degenerate faces
    com3 : (3,) float64, the point the plane passes through
    up_axis : "x", "y" or "z"
    closed : the mesh is a closed volume (non-zero winding rule) or not (even-odd rule)
    simplify_tolerance : Douglas-Peucker tolerance in part units, 0 for none
    united : the com is that of the bodies' union (they overlap), for the overlap note

    Returns
    -------
    Slice

    Raises
    ------
    PartError (stage "slice")
        When the slice is empty or degenerate.
    """
    transform = part_from_plane(up_axis, com3)
    axes, origin = transform[:3, :3], transform[:3, 3]
    diag = diagonal(vertices)
    scale = max(diag, float(np.abs(vertices).max()))  # what rounding is relative to
    where = f"the slice through the com normal to {up_axis}"
    section = section_segments(vertices, faces, plane_origin=com3, plane_normal=axes[:, 2])
    if len(section.segments) == 0:
        raise PartError(path, f"{where} is empty: the plane does not cut the part", stage="slice")
    notes: list[str] = []
    xy = (section.points - origin) @ axes[:, :2]
    area_floor = SLIVER_AREA * diag * diag
    polygons, slivers = _material(
        xy,
        section,
        closed=closed,
        area_floor=area_floor,
        notes=notes,
        united=united,
        noise=SEAM_NOISE * scale,
    )
    if not polygons:
        why = _no_area(section, slivers)
        raise PartError(path, f"{where} encloses no area ({why})", stage="slice")
    if simplify_tolerance > 0:
        # collinear points (tessellation seams) carry no shape: dropping them is no change.
        # Collinear within rounding (a seam's point in single precision lies some 1e-7 of
        # its coordinates off the line), so only points off it by more than that change it.
        seam = min(simplify_tolerance, SEAM_NOISE * scale)
        before = _vertex_count([p.simplify(seam, preserve_topology=True) for p in polygons])
        polygons, thin = _simplified(polygons, simplify_tolerance, area_floor)
        if not polygons:
            raise PartError(
                path,
                f"{where} vanishes when simplified with tolerance {simplify_tolerance:g}",
                stage="slice",
            )
        what = "hole or island" if thin == 1 else "holes or islands"
        removed = f", {thin} {what} thinner than that removed" if thin else ""
        if thin or _vertex_count(polygons) < before:
            notes.append(
                f"slice simplified with tolerance {simplify_tolerance:g} "
                f"({before} -> {_vertex_count(polygons)} vertices{removed}); contacts lie on "
                "the simplified outline"
            )
    com2 = (com3 - origin) @ axes[:, :2]
    return Slice(
        polygons=polygons,
        com2=(float(com2[0]), float(com2[1])),
        part_from_plane=transform,
        simplify_tolerance=float(simplify_tolerance) if simplify_tolerance > 0 else 0.0,
        warnings=tuple(notes),
    )
