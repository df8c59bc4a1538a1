"""The slice model (docs/grip-model.md): oriented rings, merged edges, normals, corners, features.

A slice is one or more polygons (islands) with holes, in plane coordinates. Rings are
oriented material-on-the-left (outer counter-clockwise, holes clockwise), so every edge's
inward normal is its direction turned left. Contact features are the edges and the reflex
vertices; corners are the convex vertices turning at least ``corner_angle_deg``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.polygon import orient

from planner.errors import InvalidGeometryError
from planner.geometry import FloatArray, angle_of, wrap_pi

__all__ = [
    "Ring",
    "SliceModel",
    "build_slice_model",
    "as_polygons",
    "CORNER_SLACK_RAD",
    "REL_TOL",
    "MAX_COORDINATE",
]

# a turn this close below ``corner_angle_deg`` still makes a corner. A 45-degree chamfer
# computes as 44.99999999999999 degrees as often as 45.00000000000001, and an export in
# single precision (STL, most meshes) turns it by 44.999995 degrees on a part 1.4 across, or
# by about 0.01 degrees less for a 0.5 mm chamfer a metre from the part's origin: 0.05
# degrees absorbs that. Erring this way only adds stay-out, never lets a contact on a corner.
CORNER_SLACK_RAD = math.radians(0.05)
# Length slack for "touching", relative to the slice's bounding-box diagonal; points of a
# ring closer than it are one vertex
REL_TOL = 1e-9
# The largest coordinate magnitude planned. At 1e150 the centroid's third-order moments
# overflow to inf and the com came out NaN; 1e100 plans without a floating-point warning,
# and no part in any unit comes near it.
MAX_COORDINATE = 1e100
# turns this close to +-pi (spikes, slits) take their sign from the edges' cross product
_SPIKE_RAD = math.pi - 1e-6

IntArray = np.ndarray


@dataclass(frozen=True, slots=True)
class Ring:
    """One closed ring, material on the left. ``points`` is ``(k, 2)``, no closing point."""

    ring_id: int
    polygon_id: int
    kind: str  # "outer" or "hole"
    points: FloatArray


@dataclass(frozen=True, slots=True)
class SliceModel:
    """The planner's view of a slice. All arrays are indexed by edge, vertex or feature.

    Edges and vertices are numbered over all rings together; vertex ``i`` is the start of
    edge ``i`` and the end of edge ``prev_edge[i]``.

    Attributes
    ----------
    rings : the oriented, merged rings.
    edge_start, edge_end : ``(E, 2)`` edge endpoints.
    edge_normal : ``(E, 2)`` inward unit normals.
    edge_ring : ``(E,)`` ring of each edge; ``edge_index`` its index within the ring.
    prev_edge : ``(E,)`` the edge ending at vertex i (= at the start of edge i).
    turn_rad : ``(E,)`` signed turn at vertex i (> 0 convex, < 0 reflex).
    wedge_start_rad, wedge_width_rad : ``(E,)`` the material wedge at vertex i: directions
        counter-clockwise from ``wedge_start`` over ``wedge_width`` point into the material.
    corners : ``(C, 2)`` corner points (convex vertices turning >= corner angle).
    feat_* : the contact features (edges first, then reflex vertices): ``feat_start``,
        ``feat_end`` ``(F, 2)`` (equal for a vertex), ``feat_normal_rad`` (bisector for a
        vertex), ``feat_half_fan_rad`` (0 for an edge, half the normals' angle for a
        vertex), ``feat_edge`` (edge index, or -1), ``feat_vertex`` (vertex index, or -1),
        ``feat_ids`` (``"r{ring}e{k}"`` / ``"r{ring}v{k}"``).
    com : ``(2,)`` the projected center of mass.
    area : material area.
    diag : bounding-box diagonal (tolerances scale with it).
    polygons : the oriented shapely polygons.
    """

    rings: tuple[Ring, ...]
    edge_start: FloatArray
    edge_end: FloatArray
    edge_normal: FloatArray
    edge_ring: IntArray
    edge_index: IntArray
    prev_edge: IntArray
    turn_rad: FloatArray
    wedge_start_rad: FloatArray
    wedge_width_rad: FloatArray
    corners: FloatArray
    feat_start: FloatArray
    feat_end: FloatArray
    feat_normal_rad: FloatArray
    feat_half_fan_rad: FloatArray
    feat_edge: IntArray
    feat_vertex: IntArray
    feat_ids: tuple[str, ...]
    com: FloatArray
    area: float
    diag: float
    polygons: tuple[Polygon, ...]

    @property
    def n_features(self) -> int:
        return len(self.feat_ids)

    @property
    def com_in_material(self) -> bool:
        pt = shapely.Point(float(self.com[0]), float(self.com[1]))
        return any(poly.covers(pt) for poly in self.polygons)


def as_polygons(slice_: Polygon | MultiPolygon | Iterable[Polygon]) -> list[Polygon]:
    """Normalize a Polygon, MultiPolygon or iterable of Polygons into a list of Polygons."""
    if isinstance(slice_, Polygon):
        return [slice_]
    if isinstance(slice_, MultiPolygon):
        return list(slice_.geoms)
    if isinstance(slice_, str | bytes) or not isinstance(slice_, Iterable):
        raise InvalidGeometryError(f"expected shapely polygons, got {type(slice_).__name__}")
    polys = list(slice_)
    for p in polys:
        if not isinstance(p, Polygon):
            raise InvalidGeometryError(f"expected shapely polygons, got {type(p).__name__}")
    return polys


def _check_polygons(polys: list[Polygon]) -> None:
    if not polys:
        raise InvalidGeometryError("the slice is empty")
    for i, poly in enumerate(polys):
        where = f"polygon {i}"
        if poly.is_empty:
            raise InvalidGeometryError("empty polygon", where)
        rings = [poly.exterior, *poly.interiors]
        for k, ring in enumerate(rings):
            coords = np.asarray(ring.coords, dtype=np.float64)
            rwhere = f"{where}, ring {k}"
            if not np.all(np.isfinite(coords)):
                raise InvalidGeometryError("NaN or infinite coordinates", rwhere)
            if np.abs(coords).max() > MAX_COORDINATE:
                raise InvalidGeometryError(
                    f"coordinates beyond ±{MAX_COORDINATE:g} (areas and moments would "
                    "overflow)",
                    rwhere,
                )
            distinct = np.unique(coords, axis=0)
            if len(distinct) < 3:
                raise InvalidGeometryError(
                    f"a ring needs at least 3 distinct vertices, got {len(distinct)}", rwhere
                )
        if not poly.is_valid:
            # a collinear ring is invalid too; say "zero area" for it, not a crossing
            if shapely.make_valid(poly).area <= 0.0:
                raise InvalidGeometryError("zero-area polygon", where)
            reason = shapely.is_valid_reason(poly)
            raise InvalidGeometryError(f"invalid polygon: {reason}", where)
        if poly.area <= 0.0:
            raise InvalidGeometryError("zero-area polygon", where)
    if len(polys) > 1:
        union_area = shapely.union_all(polys).area
        if not math.isclose(union_area, sum(p.area for p in polys), rel_tol=1e-9):
            raise InvalidGeometryError("islands overlap each other")


def _merge_close(pts: FloatArray, merge_len: float) -> FloatArray:
    """Drop every point within ``merge_len`` of the last one kept (and the ring's last
    points within it of its first): a cluster of points closer than the touching slack,
    float noise of a boolean operation or an export, is one vertex."""
    step = np.hypot(*np.diff(pts, axis=0, append=pts[:1]).T)
    if not (step <= merge_len).any():
        return pts
    kept = [pts[0]]
    for x in pts[1:]:
        if math.hypot(x[0] - kept[-1][0], x[1] - kept[-1][1]) > merge_len:
            kept.append(x)
    while len(kept) > 1 and math.hypot(*(kept[-1] - kept[0])) <= merge_len:
        kept.pop()
    return np.array(kept)


def _merge_ring(points: FloatArray, collinear_tol: float, merge_len: float) -> FloatArray:
    """Drop repeated points, points closer than ``merge_len``, vertices where the
    boundary turns less than the tolerance, and the tips of spikes and slits whose sides
    meet at less than it or that are nowhere wider than ``merge_len``."""
    pts = points
    keep = np.ones(len(pts), dtype=bool)
    keep[1:] = np.any(np.abs(np.diff(pts, axis=0)) > 0, axis=1)
    pts = pts[keep]
    if len(pts) > 1 and np.all(pts[0] == pts[-1]):
        pts = pts[:-1]
    pts = _merge_close(pts, merge_len)
    changed = True
    while changed and len(pts) > 3:
        d_in = pts - np.roll(pts, 1, axis=0)
        d_out = np.roll(pts, -1, axis=0) - pts
        turn = np.abs(wrap_pi(angle_of(d_out) - angle_of(d_in)))
        # a spike (or slit) no wider than the touching slack all along, its shorter side
        # times the sine of its angle, or whose sides meet at less than the tolerance:
        # no jaw holds it or enters it, so its tip goes
        cross = np.abs(d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0])
        longer = np.maximum(np.hypot(*d_in.T), np.hypot(*d_out.T))
        hair = (turn > 0.5 * math.pi) & (cross <= merge_len * longer)
        flat = (turn < collinear_tol) | (turn > math.pi - collinear_tol) | hair
        changed = bool(flat.any())
        if changed:
            # drop one of every two adjacent flat vertices per pass: both stay well defined
            drop = flat & ~np.roll(flat, 1)
            if not drop.any():
                drop = flat
            pts = pts[~drop]
    return pts


def build_slice_model(
    slice_: Polygon | MultiPolygon | Iterable[Polygon],
    /,
    *,
    com: tuple[float, float] | FloatArray | None,
    corner_angle_rad: float,
    collinear_tol: float,
) -> SliceModel:
    """Build the slice model from shapely polygons.

    Parameters
    ----------
    slice_ : Polygon, MultiPolygon or iterable of Polygons (islands), plane coordinates.
    com : the projected center of mass ``(x, y)``; None uses the area centroid.
    corner_angle_rad : convex vertices turning at least this much are corners.
    collinear_tol : adjacent edges turning less than this are merged.

    Raises
    ------
    InvalidGeometryError
        for an empty, self-intersecting, zero-area or non-finite slice, coordinates beyond
        ``MAX_COORDINATE``, a ring with fewer than 3 vertices, overlapping islands, or a
        non-finite com.
    """
    polys = as_polygons(slice_)
    _check_polygons(polys)
    oriented = tuple(orient(p, sign=1.0) for p in polys)
    if com is None:
        merged = shapely.union_all(oriented)
        c = merged.centroid
        com_arr = np.array([c.x, c.y], dtype=np.float64)
    else:
        com_arr = np.asarray(com, dtype=np.float64).reshape(-1)
        if com_arr.shape != (2,) or not np.all(np.isfinite(com_arr)):
            raise InvalidGeometryError(f"com must be two finite numbers, got {com!r}")

    x0, y0, x1, y1 = shapely.total_bounds(oriented)
    merge_len = REL_TOL * math.hypot(x1 - x0, y1 - y0)
    rings: list[Ring] = []
    for pid, poly in enumerate(oriented):
        for k, ring in enumerate([poly.exterior, *poly.interiors]):
            pts = np.asarray(ring.coords, dtype=np.float64)
            merged_pts = _merge_ring(pts, collinear_tol, merge_len)
            if len(merged_pts) < 3:
                raise InvalidGeometryError(
                    "a ring collapses to fewer than 3 vertices", f"polygon {pid}, ring {k}"
                )
            rings.append(Ring(len(rings), pid, "outer" if k == 0 else "hole", merged_pts))
    return _assemble(tuple(rings), oriented, com_arr, corner_angle_rad)


def _turns(direction: FloatArray, prev_edge: IntArray, dir_rad: FloatArray) -> FloatArray:
    """Signed turn at each vertex, from its incoming to its outgoing edge (> 0: left).

    The difference of the edges' angles decides the sign except at a spike, where the
    boundary turns back by nearly pi: there the wrap rounds pi - 4e-16 (a needle of
    material, convex) up to pi and on to -pi (a slit, reflex). Those turns take their
    sign from the cross product of the edges themselves, which rounding does not flip.
    """
    turn = wrap_pi(dir_rad - dir_rad[prev_edge])
    spike = np.flatnonzero(np.abs(turn) > _SPIKE_RAD)
    if len(spike):
        d_in, d_out = direction[prev_edge[spike]], direction[spike]
        cross = d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0]
        dot = d_in[:, 0] * d_out[:, 0] + d_in[:, 1] * d_out[:, 1]
        turn[spike] = np.arctan2(cross, dot)
    return turn


def _assemble(
    rings: tuple[Ring, ...],
    polygons: tuple[Polygon, ...],
    com: FloatArray,
    corner_angle_rad: float,
) -> SliceModel:
    starts, ends, ring_of, index_in_ring, prev = [], [], [], [], []
    offset = 0
    for ring in rings:
        k = len(ring.points)
        starts.append(ring.points)
        ends.append(np.roll(ring.points, -1, axis=0))
        ring_of.append(np.full(k, ring.ring_id))
        index_in_ring.append(np.arange(k))
        prev.append(offset + (np.arange(k) - 1) % k)
        offset += k
    edge_start = np.concatenate(starts)
    edge_end = np.concatenate(ends)
    edge_ring = np.concatenate(ring_of)
    edge_index = np.concatenate(index_in_ring)
    prev_edge = np.concatenate(prev)

    direction = edge_end - edge_start
    length = np.hypot(direction[:, 0], direction[:, 1])
    tangent = direction / length[:, None]
    edge_normal = np.stack([-tangent[:, 1], tangent[:, 0]], axis=1)
    dir_rad = angle_of(tangent)
    turn = _turns(direction, prev_edge, dir_rad)
    wedge_start = dir_rad
    wedge_width = math.pi - turn

    convex = turn > 0
    corner_mask = convex & (turn >= corner_angle_rad - CORNER_SLACK_RAD)
    corners = edge_start[corner_mask]

    normal_rad = angle_of(edge_normal)
    reflex = np.flatnonzero(turn < 0)
    # a reflex vertex's normals rotate clockwise from the incoming to the outgoing edge;
    # the bisector is halfway, the fan half-width half the turn
    vertex_normal = wrap_pi(normal_rad[prev_edge[reflex]] + turn[reflex] / 2.0)
    n_e = len(edge_start)
    ids = [f"r{edge_ring[i]}e{edge_index[i]}" for i in range(n_e)]
    ids += [f"r{edge_ring[i]}v{edge_index[i]}" for i in reflex]
    xs = edge_start[:, 0]
    ys = edge_start[:, 1]
    diag = float(math.hypot(xs.max() - xs.min(), ys.max() - ys.min()))
    return SliceModel(
        rings=rings,
        edge_start=edge_start,
        edge_end=edge_end,
        edge_normal=edge_normal,
        edge_ring=edge_ring,
        edge_index=edge_index,
        prev_edge=prev_edge,
        turn_rad=turn,
        wedge_start_rad=wedge_start,
        wedge_width_rad=wedge_width,
        corners=corners,
        feat_start=np.concatenate([edge_start, edge_start[reflex]]),
        feat_end=np.concatenate([edge_end, edge_start[reflex]]),
        feat_normal_rad=np.concatenate([normal_rad, vertex_normal]),
        feat_half_fan_rad=np.concatenate([np.zeros(n_e), -turn[reflex] / 2.0]),
        feat_edge=np.concatenate([np.arange(n_e), np.full(len(reflex), -1)]),
        feat_vertex=np.concatenate([np.full(n_e, -1), reflex]),
        feat_ids=tuple(ids),
        com=com,
        area=float(sum(p.area for p in polygons)),
        diag=diag,
        polygons=polygons,
    )
