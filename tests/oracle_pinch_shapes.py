"""Holes touching their outer ring at a point (pinches) for the property tests (a hypothesis
strategy): a hole's corner on the middle of an outer edge, at a quarter, half or three
quarters of it; sometimes a second hole's corner at the same point (three rings there),
or a second hole whose corner touches the middle of the first hole's edge.

Coordinates are dyadic (outer vertices on a half-unit grid, hole vertices on a
sixteenth), so a point at a quarter of an edge lies on it exactly and shapely's exact
predicates see the rings touch, not cross or miss by a rounding error.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st
from oracle_shapes import Case, star
from shapely.geometry import LinearRing, Point, Polygon

__all__ = ["pinch_cases"]

Xy = tuple[float, float]


def _grid(x: float, step: float) -> float:
    return round(x / step) * step


def _cone_ring(apex: Xy, a1: float, a2: float, lengths: list[float]) -> list[Xy]:
    """A ring with a corner at ``apex`` spanning the directions ``a1 .. a2`` (radians,
    ``a1 < a2``): the apex, then points at ``lengths`` along directions spread evenly
    from ``a1`` to ``a2``, on a sixteenth grid."""
    angles = np.linspace(a1, a2, len(lengths))
    far = [(_grid(apex[0] + r * math.cos(a), 1 / 16), _grid(apex[1] + r * math.sin(a), 1 / 16))
           for a, r in zip(angles, lengths, strict=True)]
    return [apex, *far]


def _fitted(draw: st.DrawFn, outer: Polygon, holes: list[list[Xy]], apex: Xy, a1: float,
            a2: float) -> list[Xy]:
    """A hole with its corner at ``apex`` that fits: inside the outer ring and away from
    the other holes but for points of touching, shrunk until it does (or rejected)."""
    k = draw(st.integers(2, 4))
    lengths = [draw(st.floats(0.8, 3.0)) for _ in range(k)]
    for _ in range(10):
        ring = _cone_ring(apex, a1, a2, lengths)
        hole = Polygon(ring)
        if hole.is_valid and hole.area > 0.05 and outer.covers(hole) and all(
                not Polygon(h).intersection(hole).area > 0 for h in holes):
            return ring
        lengths = [0.7 * r for r in lengths]
    assume(False)
    raise AssertionError  # not reached: assume(False) ends the example


def _inward(ring: list[Xy], k: int) -> tuple[float, float]:
    """Edge k's length and the angle of its inward normal (towards the material)."""
    (x0, y0), (x1, y1) = ring[k], ring[(k + 1) % len(ring)]
    turn = math.pi / 2 if LinearRing(ring).is_ccw else -math.pi / 2
    return math.hypot(x1 - x0, y1 - y0), math.atan2(y1 - y0, x1 - x0) + turn


@st.composite
def _pinched(draw: st.DrawFn) -> Polygon:
    n = draw(st.integers(3, 7))
    gaps = draw(st.lists(st.floats(0.4, 1.0), min_size=n, max_size=n))
    radii = draw(st.lists(st.floats(0.5, 1.0), min_size=n, max_size=n))
    ring = [(_grid(x, 0.5), _grid(y, 0.5))
            for x, y in star(gaps, radii, draw(st.floats(0, 2 * math.pi)), 8.0)]
    outer = Polygon(ring)
    assume(outer.is_valid and outer.area > 8.0 and len(set(ring)) == n)
    k = draw(st.integers(0, n - 1))
    length, normal = _inward(ring, k)
    assume(length >= 2.0)
    t = draw(st.sampled_from([0.25, 0.5, 0.75]))
    (x0, y0), (x1, y1) = ring[k], ring[(k + 1) % n]
    at = (x0 + t * (x1 - x0), y0 + t * (y1 - y0))
    kind = draw(st.sampled_from(["one", "one", "two at the point", "hole on hole"]))
    half = math.pi / 2 - 0.15
    if kind == "two at the point":
        cut = draw(st.floats(-0.5, 0.5))
        holes = [_fitted(draw, outer, [], at, normal - half, normal + cut - 0.1)]
        holes.append(_fitted(draw, outer, holes, at, normal + cut + 0.1, normal + half))
    else:
        lo = draw(st.floats(-half, half - 0.4))
        hi = draw(st.floats(lo + 0.3, half))
        holes = [_fitted(draw, outer, [], at, normal + lo, normal + hi)]
    if kind == "hole on hole":
        # a corner of a second hole on the middle of the first hole's far edge
        first = holes[0]
        (u0, v0), (u1, v1) = first[1], first[2]
        mid = ((u0 + u1) / 2, (v0 + v1) / 2)
        away = math.atan2(v1 - v0, u1 - u0) + math.pi / 2
        centre = Polygon(first).centroid
        if (mid[0] - centre.x) * math.cos(away) + (mid[1] - centre.y) * math.sin(away) < 0:
            away += math.pi
        spread = draw(st.floats(0.2, half))
        holes.append(_fitted(draw, outer, holes, mid, away - spread, away + spread))
    # the pinch anywhere in its ring's list of vertices, not only first
    holes = [h[j:] + h[:j] for h in holes for j in [draw(st.integers(0, len(h) - 1))]]
    geom = Polygon(ring, holes)
    assume(geom.is_valid)
    # the rings touch where they were built to, and nowhere else
    assume(geom.exterior.intersection(LinearRing(holes[0])).equals(Point(at)))
    return geom


@st.composite
def pinch_cases(draw: st.DrawFn, *, modes: tuple[str, ...] = ("squeeze",)) -> Case:
    """A slice with a pinch (``_pinched``) and random parameters."""
    geom = draw(_pinched())
    minx, miny, maxx, maxy = geom.bounds
    diag = math.hypot(maxx - minx, maxy - miny)
    com = None if draw(st.booleans()) else (minx + draw(st.floats(-0.1, 1.1)) * (maxx - minx),
                                            miny + draw(st.floats(-0.1, 1.1)) * (maxy - miny))
    params = {"mu": draw(st.one_of(st.sampled_from([0.0, 0.25, 0.6, 1.0]), st.floats(0.05, 1.6))),
              "epsilon": draw(st.sampled_from([0.0, 0.005, 0.02, 0.05])) * diag,
              "max_opening": draw(st.sampled_from([10.0, 10.0, 0.8, 0.5])) * diag,
              "min_opening": draw(st.sampled_from([0.0, 0.0, 0.05])) * diag,
              "corner_angle_deg": draw(st.sampled_from([0.0, 20.0, 45.0])),
              "mode": draw(st.sampled_from(modes)),
              "rank_by": draw(st.sampled_from(["friction", "torque"]))}
    return Case(geom, com, params)
