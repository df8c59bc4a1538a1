"""Random valid slices and parameters for the property tests (hypothesis strategies).

Slices are star-shaped polygons around the origin (valid by construction), some with a
star-shaped hole around the origin shrunk until it fits, some with a second island to the
right; at most about a dozen vertices in all, so the oracle stays fast.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from hypothesis import strategies as st
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry

__all__ = ["Case", "cases", "star"]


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
        return f"geometry={self.geometry.wkt} com={self.com} params={self.params}"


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
    mu = draw(st.one_of(st.sampled_from([0.0, 0.25, 0.6, 1.0]), st.floats(0.05, 1.6)))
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
