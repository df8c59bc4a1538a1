"""Thin walls for the property tests (a hypothesis strategy): sheet-metal sections (L, U,
Z, V and hat channels, mitred or bevelled at their bends) and thin tubes, with the wall
from 1e-4 to 1e-1 of the part's size and openings and stay-outs near the wall.

A bent sheet is the common robot-picked part whose slice is all long edges a wall apart:
a stay-out disk of the wall's size on an edge 1e4 times longer found a planner fault.
"""

from __future__ import annotations

import math

from hypothesis import assume
from hypothesis import strategies as st
from oracle_more_shapes import _usable
from oracle_shapes import Case
from shapely import affinity
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry

__all__ = ["thin_cases"]

# centre lines of the channel sections, in a unit box
_PATHS = {
    "L": [(0.0, 1.0), (0.0, 0.0), (1.0, 0.0)],
    "U": [(0.0, 1.0), (0.0, 0.0), (1.0, 0.0), (1.0, 1.0)],
    "Z": [(0.0, 1.0), (0.5, 1.0), (0.5, 0.0), (1.0, 0.0)],
    "hat": [(0.0, 0.0), (0.25, 0.0), (0.25, 1.0), (0.75, 1.0), (0.75, 0.0), (1.0, 0.0)],
    "V": [(0.0, 1.0), (0.5, 0.0), (1.0, 1.0)],
}


def _tube(size: float, wall: float, sides: int) -> Polygon:
    r = 0.5 * size
    outer = [(r * math.cos(2 * math.pi * i / sides), r * math.sin(2 * math.pi * i / sides))
             for i in range(sides)]
    k = (r - wall) / r
    return Polygon(outer, [[(k * x, k * y) for x, y in outer]])


@st.composite
def _thin(draw: st.DrawFn) -> tuple[BaseGeometry, float, float]:
    size = draw(st.sampled_from([10.0, 100.0, 1000.0]))
    wall = draw(st.sampled_from([1e-4, 1e-3, 1e-2, 3e-2, 0.1])) * size
    kind = draw(st.sampled_from([*_PATHS, "tube"]))
    if kind == "tube":
        geom: BaseGeometry = _tube(size, wall, draw(st.sampled_from([8, 12, 16])))
    else:
        stretch = draw(st.sampled_from([1.0, 0.5, 2.0]))
        path = [(x * size, y * size * stretch) for x, y in _PATHS[kind]]
        join = draw(st.sampled_from(["mitre", "mitre", "bevel"]))
        geom = LineString(path).buffer(wall / 2, cap_style="flat", join_style=join)
    assume(geom.geom_type == "Polygon" and geom.is_valid)
    angle = draw(st.sampled_from([0.0, 90.0, draw(st.floats(0, 180))]))
    geom = affinity.rotate(geom, angle, origin=(0, 0))
    geom = affinity.translate(geom, draw(st.sampled_from([0.0, 37.5, -1e4])), 0.0)
    assume(_usable(geom, 40))
    return geom, size, wall


@st.composite
def thin_cases(draw: st.DrawFn) -> Case:
    """A thin-walled section with openings and stay-outs of the wall's size."""
    geom, size, wall = draw(_thin())
    minx, miny, maxx, maxy = geom.bounds
    com = None if draw(st.booleans()) else (minx + draw(st.floats(0, 1)) * (maxx - minx),
                                            miny + draw(st.floats(0, 1)) * (maxy - miny))
    params = {"mu": draw(st.sampled_from([0.0, 0.1, 0.3, 0.6, 1.0])),
              "epsilon": draw(st.sampled_from([0.0, 0.25, 0.5, 1.0, 3.0])) * wall,
              "max_opening": draw(st.sampled_from([10.0 * size, wall, 2.0 * wall, 0.5 * size])),
              "min_opening": draw(st.sampled_from([0.0, 0.0, 0.5 * wall])),
              "corner_angle_deg": draw(st.sampled_from([0.0, 20.0, 45.0])),
              "mode": draw(st.sampled_from(["squeeze", "expand", "both"])),
              "rank_by": draw(st.sampled_from(["friction", "torque"]))}
    return Case(geom, com, params)
