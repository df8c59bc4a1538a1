"""More random slices for the property tests: general polygons, tessellated round parts
and machined plates (hypothesis strategies).

- ``general``: unions of two or three triangles on a half-unit grid, some with a third
  triangle cut out: no symmetry to lean on, reflex corners at any angle, slivers, tiny
  holes and holes touching their outer ring;
- ``tessellated``: rings, stadiums, rounded rectangles and D-shafts as a mesh export
  tessellates them, with chamfers at exactly 45 degrees;
- ``plates``: a plate with a step or notch and one to three holes and slots, for expand
  mode above all;
- ``nested_cases``: an island inside a hole, sometimes another beside the part, scaled
  from 1e-3 to 1e3 and drawn up to 5e4 of its size away from the origin, as a CAD frame
  may place a part.

Slices whose rings of one polygon come within 1e-7 of the diagonal of each other without
touching, or touch along more than isolated points, are left out: walls of next to no
width are where the oracle's slacks and the planner's differ, not the grip model. Rings
touching at isolated points (pinches, docs/grip-model.md) stay in.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st
from oracle_shapes import Case, star
from shapely import affinity
from shapely.geometry import LinearRing, LineString, MultiPolygon, Point, Polygon, box
from shapely.geometry.base import BaseGeometry
from shapely.ops import unary_union

__all__ = ["more_cases", "nested_cases"]


def _polygons(geom: BaseGeometry) -> list[Polygon]:
    return list(geom.geoms) if isinstance(geom, MultiPolygon) else [geom]


def _vertex_count(geom: BaseGeometry) -> int:
    return sum(len(p.exterior.coords) - 1 + sum(len(r.coords) - 1 for r in p.interiors)
               for p in _polygons(geom))


def _usable(geom: BaseGeometry, max_vertices: int) -> bool:
    """Valid polygons, within the oracle's budget, whose rings of one polygon touch at
    isolated points if at all."""
    if not geom.is_valid or geom.is_empty or _vertex_count(geom) > max_vertices:
        return False
    if not all(p.geom_type == "Polygon" and p.area > 0.2 for p in _polygons(geom)):
        return False
    x0, y0, x1, y1 = geom.bounds
    diag = math.hypot(x1 - x0, y1 - y0)
    for poly in _polygons(geom):
        rings = [np.asarray(poly.exterior.coords)[:-1]]
        rings += [np.asarray(r.coords)[:-1] for r in poly.interiors]
        for i in range(len(rings)):
            for j in range(i + 1, len(rings)):
                a, b = LinearRing(rings[i]), LinearRing(rings[j])
                if a.distance(b) > 1e-7 * diag:
                    continue
                meet = a.intersection(b)
                points = list(getattr(meet, "geoms", [meet]))
                if meet.is_empty or any(q.geom_type != "Point" for q in points):
                    return False
    return True


@st.composite
def _general(draw: st.DrawFn) -> BaseGeometry:
    def coordinate() -> float:
        return draw(st.integers(0, 8)) + draw(st.sampled_from([0.0, 0.5, draw(st.floats(0, 1))]))

    pieces = []
    for _ in range(draw(st.integers(2, 3))):
        triangle = Polygon([(coordinate(), coordinate()) for _ in range(3)])
        assume(triangle.is_valid and triangle.area > 1.0)
        pieces.append(triangle)
    geom = unary_union(pieces)
    if draw(st.booleans()):
        cut = Polygon([(draw(st.floats(0, 8)), draw(st.floats(0, 8))) for _ in range(3)])
        assume(cut.is_valid and cut.area > 0.3)
        geom = geom.difference(cut)
    geom = geom.buffer(0)
    assume(_usable(geom, 14))
    return geom


@st.composite
def _tessellated(draw: st.DrawFn) -> BaseGeometry:
    kind = draw(st.sampled_from(["ring", "stadium", "rounded", "dshaft", "disk"]))
    segments = draw(st.sampled_from([1, 2, 3]))
    if kind == "disk":
        geom = Point(0, 0).buffer(10.0, quad_segs=segments + 1)
    elif kind == "ring":
        hole = Point(draw(st.floats(-2, 2)), draw(st.floats(-2, 2))).buffer(
            draw(st.floats(3, 6)), quad_segs=draw(st.sampled_from([1, 2])))
        geom = Point(0, 0).buffer(10.0, quad_segs=segments + 1).difference(hole)
    elif kind == "stadium":
        geom = box(-10, -1, 10, 1).buffer(draw(st.floats(2, 6)), quad_segs=segments)
    elif kind == "rounded":
        geom = box(-10, -5, 10, 5).buffer(-draw(st.floats(1, 4)), quad_segs=2).buffer(
            draw(st.floats(1, 3)), quad_segs=segments)
    else:
        geom = Point(0, 0).buffer(10.0, quad_segs=segments + 1).intersection(
            box(-10, -10, 10, 10 * draw(st.floats(0.3, 0.9))))
    assume(_usable(geom, 22))
    return affinity.rotate(geom, draw(st.floats(0, 180)), origin=(0, 0))


@st.composite
def _plate(draw: st.DrawFn) -> BaseGeometry:
    w = draw(st.sampled_from([10.0, 20.0, 30.0]))
    h = draw(st.sampled_from([6.0, 10.0, 20.0]))
    geom = box(0, 0, w, h)
    if draw(st.booleans()):  # a notch or step in the outline
        x = draw(st.floats(0.2, 0.8)) * w
        geom = geom.difference(box(x, h - draw(st.floats(1.0, 0.6 * h)),
                                   x + draw(st.floats(1.0, 4.0)), h + 1))
    for _ in range(draw(st.integers(1, 3))):
        cx, cy = draw(st.floats(0.15, 0.85)) * w, draw(st.floats(0.2, 0.8)) * h
        r = draw(st.floats(0.5, 0.3 * min(w, h)))
        if draw(st.sampled_from(["hole", "hole", "slot"])) == "hole":
            k, turn = draw(st.integers(3, 8)), draw(st.floats(0, 2 * math.pi))
            cut = Polygon([(cx + r * math.cos(turn + 2 * math.pi * i / k),
                            cy + r * math.sin(turn + 2 * math.pi * i / k)) for i in range(k)])
        else:
            half = draw(st.floats(0.5, 3.0))
            cut = affinity.rotate(
                LineString([(cx - half, cy), (cx + half, cy)]).buffer(0.5 * r, quad_segs=1),
                draw(st.floats(0, 180)), origin=(cx, cy))
        geom = geom.difference(cut)
    geom = geom.buffer(0)
    assume(_usable(geom, 28))
    return affinity.rotate(geom, draw(st.sampled_from([0.0, 0.0, draw(st.floats(0, 90))])),
                           origin=(0, 0))


def _com_and_diag(draw: st.DrawFn,
                  geom: BaseGeometry) -> tuple[tuple[float, float] | None, float]:
    """A com (None: the area centroid; else anywhere in the slice's box grown by a tenth)
    and the box's diagonal."""
    minx, miny, maxx, maxy = geom.bounds
    diag = math.hypot(maxx - minx, maxy - miny)
    com = None if draw(st.booleans()) else (minx + draw(st.floats(-0.1, 1.1)) * (maxx - minx),
                                            miny + draw(st.floats(-0.1, 1.1)) * (maxy - miny))
    return com, diag


@st.composite
def more_cases(draw: st.DrawFn) -> Case:
    """A general, tessellated or plate slice with parameters, expand mode weighted up."""
    geom = draw(st.one_of(_general(), _tessellated(), _plate()))
    com, diag = _com_and_diag(draw, geom)
    params = {"mu": draw(st.one_of(st.sampled_from([0.0, 0.25, 0.6, 1.0]), st.floats(0.05, 1.6))),
              "epsilon": draw(st.sampled_from([0.0, 0.005, 0.02, 0.05])) * diag,
              "max_opening": draw(st.sampled_from([10.0, 10.0, 0.8, 0.5, 0.2])) * diag,
              "min_opening": draw(st.sampled_from([0.0, 0.0, 0.05])) * diag,
              "corner_angle_deg": draw(st.sampled_from([0.0, 20.0, 45.0, 61.0])),
              "mode": draw(st.sampled_from(["squeeze", "expand", "expand", "both"])),
              "rank_by": draw(st.sampled_from(["friction", "torque"]))}
    return Case(geom, com, params)


def _star_ring(draw: st.DrawFn, n_max: int, scale: float, centre: tuple[float, float],
               r_min: float = 0.5) -> np.ndarray:
    n = draw(st.integers(3, n_max))
    gaps = draw(st.lists(st.floats(0.4, 1.0), min_size=n, max_size=n))
    radii = draw(st.lists(st.floats(r_min, 1.0), min_size=n, max_size=n))
    return star(gaps, radii, draw(st.floats(0.0, 2 * math.pi)), scale, centre)


def _shrunk_into(ring: np.ndarray, room: BaseGeometry, centre: tuple[float, float]) -> Polygon:
    """``ring`` shrunk about ``centre`` until it fits in ``room`` (or nothing: rejected)."""
    c = np.asarray(centre)
    for _ in range(12):
        if room.contains(Polygon(ring)):
            return Polygon(ring)
        ring = (ring - c) * 0.7 + c
    assume(False)
    raise AssertionError  # not reached: assume(False) ends the example


@st.composite
def _nested(draw: st.DrawFn) -> BaseGeometry:
    outer = _star_ring(draw, 7, 10.0, (0.0, 0.0), r_min=0.6)
    hole_centre = (draw(st.floats(-1, 1)), draw(st.floats(-1, 1)))
    hole = _shrunk_into(_star_ring(draw, 5, 5.0, hole_centre, r_min=0.6),
                        Polygon(outer).buffer(-0.2), hole_centre)
    inside = hole.representative_point()
    island = _shrunk_into(_star_ring(draw, 5, draw(st.floats(0.3, 3.0)), (inside.x, inside.y)),
                          hole.buffer(-0.05), (inside.x, inside.y))
    parts = [Polygon(outer, [np.asarray(hole.exterior.coords)[:-1]]), island]
    if draw(st.booleans()):
        beside = (float(outer[:, 0].max()) + draw(st.floats(4.5, 9.0)), draw(st.floats(-5, 5)))
        parts.append(Polygon(_star_ring(draw, 4, draw(st.floats(1.0, 4.0)), beside)))
    geom = MultiPolygon(parts)
    assume(geom.is_valid)
    k = draw(st.sampled_from([1e-3, 1.0, 1.0, 37.0, 1e3]))
    away = draw(st.sampled_from([0.0, 0.0, 1e3, 1e5])) * 10.0 * k
    return affinity.translate(affinity.scale(geom, k, k, origin=(0, 0)), away, -0.5 * away)


@st.composite
def nested_cases(draw: st.DrawFn) -> Case:
    """A nested slice (``_nested``) with parameters, expand mode weighted up."""
    geom = draw(_nested())
    com, diag = _com_and_diag(draw, geom)
    params = {"mu": draw(st.one_of(st.sampled_from([0.0, 0.25, 0.6, 1.0]), st.floats(0.05, 1.6))),
              "epsilon": draw(st.sampled_from([0.0, 0.005, 0.02, 0.05])) * diag,
              "max_opening": draw(st.sampled_from([10.0, 10.0, 0.8, 0.3])) * diag,
              "min_opening": draw(st.sampled_from([0.0, 0.0, 0.15])) * diag,
              "corner_angle_deg": draw(st.sampled_from([0.0, 10.0, 20.0, 45.0])),
              "mode": draw(st.sampled_from(["squeeze", "expand", "both", "expand"])),
              "rank_by": draw(st.sampled_from(["friction", "torque"]))}
    return Case(geom, com, params)
