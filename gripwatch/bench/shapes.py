"""Deterministic test polygons for the planner benchmark (and its tests)."""

from __future__ import annotations

import math

import numpy as np
from shapely.geometry import Polygon

__all__ = ["star", "gear", "random_polygon", "circle"]


def star(n: int, *, seed: int = 0, r_out: float = 50.0, r_in: float = 20.0) -> Polygon:
    """A star-shaped polygon of ``n`` vertices at seeded random angles and radii (mm)."""
    rng = np.random.default_rng(seed)
    ang = np.sort(rng.uniform(0.0, 2.0 * math.pi, n))
    rad = rng.uniform(r_in, r_out, n)
    return Polygon(np.c_[rad * np.cos(ang), rad * np.sin(ang)])


def gear(n: int, *, r_tip: float = 50.0, r_root: float = 45.0) -> Polygon:
    """A spur-gear outline of ``n`` vertices (``n // 4`` trapezoidal teeth), mm."""
    teeth = max(n // 4, 3)
    pts = []
    for i in range(teeth):
        a = 2.0 * math.pi * i / teeth
        da = 2.0 * math.pi / teeth
        for frac, r in ((0.0, r_root), (0.25, r_tip), (0.5, r_tip), (0.75, r_root)):
            pts.append((r * math.cos(a + frac * da), r * math.sin(a + frac * da)))
    return Polygon(pts)


def random_polygon(n: int, *, seed: int = 0, size: float = 100.0) -> Polygon:
    """A simple polygon of ``n`` vertices: a seeded random walk around a jittered circle."""
    rng = np.random.default_rng(seed)
    ang = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    ang = ang + rng.uniform(-0.3, 0.3, n) * (2.0 * math.pi / n)
    rad = size / 2.0 * (0.6 + 0.4 * np.cumsum(rng.normal(0.0, 0.15, n)) % 1.0)
    return Polygon(np.c_[rad * np.cos(ang), rad * np.sin(ang)])


def circle(n: int, *, radius: float = 20.0) -> Polygon:
    """A regular ``n``-gon: a tessellated cylinder's slice."""
    a = np.arange(n) * 2.0 * math.pi / n
    return Polygon(np.c_[radius * np.cos(a), radius * np.sin(a)])
