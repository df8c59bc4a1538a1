"""CAD outlines for the property tests (a hypothesis strategy): plates, L and T brackets
and hex bars whose corners are chamfered or filleted by 1e-4 to 5e-2 of the part's size,
some with round holes, and parameters that meet those features exactly.

Machined parts are cut this way. A chamfer turns by 45 deg at a 90 deg corner, so a corner
angle of 45 deg sits exactly on its vertices; a stay-out of the chamfer's size reaches
across it; a max opening of the bar's thickness, less the chamfers, meets them end to end.
"""

from __future__ import annotations

import math

from hypothesis import assume
from hypothesis import strategies as st
from oracle_more_shapes import _usable
from oracle_shapes import Case
from shapely import affinity
from shapely.geometry import Point, Polygon
from shapely.geometry.base import BaseGeometry

__all__ = ["cad_cases"]


def chamfered(ring: list[tuple[float, float]], leg: float) -> list[tuple[float, float]]:
    """``ring`` with every corner cut by a chamfer of leg ``leg`` along both edges."""
    out = []
    for i, corner in enumerate(ring):
        for other in (ring[i - 1], ring[(i + 1) % len(ring)]):
            dx, dy = other[0] - corner[0], other[1] - corner[1]
            length = math.hypot(dx, dy)
            out.append((corner[0] + leg * dx / length, corner[1] + leg * dy / length))
    return out


def _outline(kind: str, width: float, height: float, bar: float) -> list[tuple[float, float]]:
    if kind == "plate":
        return [(0, 0), (width, 0), (width, height), (0, height)]
    if kind == "L":
        return [(0, 0), (width, 0), (width, bar), (bar, bar), (bar, height), (0, height)]
    if kind == "T":
        mid = width / 2
        return [(0, height - bar), (0, height), (width, height), (width, height - bar),
                (mid + bar / 2, height - bar), (mid + bar / 2, 0), (mid - bar / 2, 0),
                (mid - bar / 2, height - bar)]
    r = width / 2
    return [(r * math.cos(k * math.pi / 3), r * math.sin(k * math.pi / 3)) for k in range(6)]


@st.composite
def _part(draw: st.DrawFn) -> tuple[BaseGeometry, float, float, float, float, float]:
    size = draw(st.sampled_from([10.0, 100.0]))
    kind = draw(st.sampled_from(["plate", "L", "T", "hex"]))
    width, height = size, size * draw(st.sampled_from([0.3, 0.5, 1.0]))
    bar = size * draw(st.sampled_from([0.1, 0.2]))
    leg = size * draw(st.sampled_from([1e-4, 1e-3, 1e-2, 5e-2]))
    ring = _outline(kind, width, height, bar)
    finish = draw(st.sampled_from(["chamfer", "chamfer", "fillet", "sharp"]))
    if finish == "chamfer":
        geom: BaseGeometry = Polygon(chamfered(ring, leg))
    elif finish == "fillet":
        geom = Polygon(ring).buffer(-leg, join_style="mitre").buffer(
            leg, quad_segs=draw(st.sampled_from([1, 2])))
    else:
        geom = Polygon(ring)
    assume(geom.is_valid and geom.geom_type == "Polygon")
    for _ in range(draw(st.integers(0, 2))):
        x0, y0, x1, y1 = geom.bounds
        centre = (x0 + draw(st.floats(0.1, 0.9)) * (x1 - x0),
                  y0 + draw(st.floats(0.1, 0.9)) * (y1 - y0))
        hole = Point(centre).buffer(draw(st.sampled_from([0.02, 0.05, 0.1])) * size,
                                    quad_segs=draw(st.sampled_from([1, 2])))
        if geom.buffer(-2 * leg - 1e-3 * size).contains(hole):
            geom = geom.difference(hole)
    assume(geom.is_valid and geom.geom_type == "Polygon")
    angle = draw(st.sampled_from([0.0, 90.0, draw(st.floats(0, 180))]))
    geom = affinity.rotate(geom, angle, origin=(0, 0))
    geom = affinity.translate(geom, draw(st.sampled_from([0.0, 12.25, -1e3])), 0.0)
    assume(_usable(geom, 44))
    return geom, size, leg, bar, width, height


@st.composite
def cad_cases(draw: st.DrawFn) -> Case:
    """A chamfered or filleted outline with parameters at its features' own sizes."""
    geom, size, leg, bar, width, height = draw(_part())
    minx, miny, maxx, maxy = geom.bounds
    com = None if draw(st.booleans()) else (minx + draw(st.floats(0, 1)) * (maxx - minx),
                                            miny + draw(st.floats(0, 1)) * (maxy - miny))
    params = {"mu": draw(st.sampled_from([0.0, 0.1, 0.3, 0.6, 1.0,
                                          math.tan(math.radians(22.5))])),
              "epsilon": draw(st.sampled_from([0.0, 0.5, 1.0, math.sqrt(0.5), 2.0, 10.0])) * leg,
              "max_opening": draw(st.sampled_from([10.0 * size, bar, width, height,
                                                   bar - 2 * leg, 0.5 * size])),
              "min_opening": draw(st.sampled_from([0.0, 0.0, bar, 0.5 * bar])),
              "corner_angle_deg": draw(st.sampled_from([0.0, 20.0, 45.0, 44.999, 45.001, 61.0])),
              "mode": draw(st.sampled_from(["squeeze", "expand", "both"])),
              "rank_by": draw(st.sampled_from(["friction", "torque"]))}
    assume(params["max_opening"] > 0 and params["min_opening"] <= params["max_opening"])
    return Case(geom, com, params)
