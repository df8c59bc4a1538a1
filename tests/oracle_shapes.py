"""Random valid slices and parameters for the property tests (hypothesis strategies).

Slices are star-shaped polygons around the origin (valid by construction), some with a
star-shaped hole around the origin shrunk until it fits, some with a second island to the
right; at most about a dozen vertices in all, so the oracle stays fast.
``rectilinear_cases`` adds unions of a few grid rectangles, rotated: parallel edges,
equal normals, touching islands and exact ties, as machined parts have them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from hypothesis import strategies as st
from shapely import affinity
from shapely.geometry import MultiPolygon, Polygon, box
from shapely.geometry.base import BaseGeometry
from shapely.ops import unary_union

__all__ = ["Case", "cases", "rectilinear_cases", "star"]


def star(angles_01: list[float], radii: list[float], turn: float, scale: float,
         centre: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    """(n, 2) vertices of a star-shaped ring: gaps ``angles_01`` (relative), radii."""
    gaps = np.asarray(angles_01, float)
    ang = turn + 2 * math.pi * np.cumsum(gaps) / gaps.sum()
    r = np.asarray(radii, float) * scale
    return np.c_[centre[0] + r * np.cos(ang), centre[1] + r * np.sin(ang)]


@dataclass(frozen=True)
class Case:
    """One random planning problem."""

    geometry: BaseGeometry
    com: tuple[float, float] | None
    params: dict[str, Any]

    def describe(self) -> str:
        # WKT for reading; the hex WKB holds the coordinates exactly (GEOS prints WKT with
        # at most 16 or 17 digits, which loses the last bit of some coordinates)
        return (f"geometry={self.geometry.wkt} com={self.com} params={self.params} "
                f"wkb={shapely.to_wkb(self.geometry, hex=True)}")


@st.composite
def _geometry(draw: st.DrawFn) -> BaseGeometry:
    n = draw(st.integers(3, 8))
    gaps = draw(st.lists(st.floats(0.25, 1.0), min_size=n, max_size=n))
    radii = draw(st.lists(st.floats(0.3, 1.0), min_size=n, max_size=n))
    turn = draw(st.floats(0.0, 2 * math.pi))
    scale = draw(st.sampled_from([1.0, 13.0, 250.0]))
    outer = star(gaps, radii, turn, scale)
    kind = draw(st.sampled_from(["plain", "plain", "hole", "island"]))
    body = Polygon(outer)
    if kind == "hole":
        m = draw(st.integers(3, 5))
        hgaps = draw(st.lists(st.floats(0.4, 1.0), min_size=m, max_size=m))
        hr = draw(st.lists(st.floats(0.5, 1.0), min_size=m, max_size=m))
        hole = star(hgaps, hr, draw(st.floats(0.0, 2 * math.pi)), 0.6 * scale)
        inner = body.buffer(-0.02 * scale)
        for _ in range(12):
            if inner.contains(Polygon(hole)):
                return Polygon(outer, [hole])
            hole = hole * 0.6
        return body
    if kind == "island":
        m = draw(st.integers(3, 5))
        igaps = draw(st.lists(st.floats(0.4, 1.0), min_size=m, max_size=m))
        ir = draw(st.lists(st.floats(0.5, 1.0), min_size=m, max_size=m))
        size = draw(st.floats(0.2, 0.6))
        dx = float(outer[:, 0].max()) + (size + draw(st.floats(0.05, 0.5))) * scale
        dy = draw(st.floats(-0.5, 0.5)) * scale
        island = star(igaps, ir, draw(st.floats(0.0, 2 * math.pi)), size * scale, (dx, dy))
        return MultiPolygon([body, Polygon(island)])
    return body


@st.composite
def cases(draw: st.DrawFn, *, modes: tuple[str, ...] = ("squeeze", "squeeze", "expand",
                                                        "both")) -> Case:
    """A random slice with random mu, epsilon, openings, corner angle, com and mode."""
    geom = draw(_geometry())
    minx, miny, maxx, maxy = geom.bounds
    diag = math.hypot(maxx - minx, maxy - miny)
    # now and then a cone near a half-plane: up to mu = 100, where cones are capped
    mu = draw(st.one_of(st.sampled_from([0.0, 0.25, 0.6, 1.0]), st.floats(0.05, 1.6),
                        st.sampled_from([5.0, 100.0, 1e6])))
    eps = draw(st.sampled_from([0.0, 0.005, 0.02, 0.05])) * diag
    max_open = draw(st.sampled_from([10.0, 10.0, 0.8, 0.5])) * diag
    min_open = draw(st.sampled_from([0.0, 0.0, 0.0, 0.15])) * diag
    corner = draw(st.sampled_from([0.0, 20.0, 45.0]))
    if draw(st.booleans()):
        com = None
    else:
        com = (minx + draw(st.floats(-0.1, 1.1)) * (maxx - minx),
               miny + draw(st.floats(-0.1, 1.1)) * (maxy - miny))
    params = {"mu": mu, "epsilon": eps, "max_opening": max_open, "min_opening": min_open,
              "corner_angle_deg": corner, "mode": draw(st.sampled_from(modes)),
              "rank_by": draw(st.sampled_from(["friction", "torque"]))}
    return Case(geom, com, params)


@st.composite
def _rectilinear(draw: st.DrawFn) -> BaseGeometry:
    rects = []
    for _ in range(draw(st.integers(2, 4))):
        x0, y0 = draw(st.integers(0, 6)), draw(st.integers(0, 6))
        rects.append(box(x0, y0, x0 + draw(st.integers(1, 5)), y0 + draw(st.integers(1, 5))))
    geom = unary_union(rects)
    if draw(st.booleans()):
        hx, hy = draw(st.integers(0, 8)), draw(st.integers(0, 8))
        geom = geom.difference(box(hx + 0.25, hy + 0.25, hx + 0.75 + draw(st.integers(0, 2)),
                                   hy + 0.75))
    polys = list(getattr(geom, "geoms", [geom]))
    usable = geom.is_valid and not geom.is_empty and all(p.geom_type == "Polygon" for p in polys)
    n_vertices = sum(len(p.exterior.coords) - 1 + sum(len(r.coords) - 1 for r in p.interiors)
                     for p in polys)
    if not usable or n_vertices > 16:  # rare: a plain bar keeps the example cheap
        return box(0, 0, 3, 1)
    geom = MultiPolygon(polys) if len(polys) > 1 else polys[0]
    angle = draw(st.sampled_from([0.0, 0.0, 30.0, draw(st.floats(0.0, 90.0))]))
    scale = draw(st.sampled_from([1.0, 10.0, 37.5]))
    return affinity.scale(affinity.rotate(geom, angle, origin=(0, 0)), scale, scale,
                          origin=(0, 0))


@st.composite
def rectilinear_cases(draw: st.DrawFn) -> Case:
    """A rectilinear slice with parameters on round values, where ties are exact."""
    geom = draw(_rectilinear())
    minx, miny, maxx, maxy = geom.bounds
    diag = math.hypot(maxx - minx, maxy - miny)
    at = st.sampled_from([0.0, 0.25, 0.5, 1.0])
    com = None if draw(st.booleans()) else (minx + draw(at) * (maxx - minx),
                                            miny + draw(at) * (maxy - miny))
    params = {"mu": draw(st.sampled_from([0.0, 0.25, 0.6, 1.0, 1.5])),
              "epsilon": draw(st.sampled_from([0.0, 0.0, 0.02, 0.05])) * diag,
              "max_opening": draw(st.sampled_from([10.0, 10.0, 0.5, 0.3])) * diag,
              "min_opening": draw(st.sampled_from([0.0, 0.0, 0.1])) * diag,
              "corner_angle_deg": draw(st.sampled_from([0.0, 20.0, 45.0, 100.0])),
              "mode": draw(st.sampled_from(["squeeze", "expand", "both"])),
              "rank_by": draw(st.sampled_from(["friction", "torque"]))}
    return Case(geom, com, params)
