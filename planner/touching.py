"""Where rings touch, and the material wedge each ring has there.

Rings of a valid slice may touch at isolated points: two islands at a corner, a hole at the
outer ring. A contact at such a point belongs to one ring, but the jaw path leaving it can
enter another island's material at once, crossing no edge and passing no vertex on its
way, so the contact piece carries that island's wedge there (``planner.contact_rows``).
Where rings of one polygon meet (a hole at its outer ring: a pinch), the material is the
intersection of their wedges, in pieces (``planner.pinch_blockers``), and a contact there,
or another island's contact touching that point, carries those pieces
(``touches_at_pinches``; the contacts' own corners in ``planner.plan_context``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import shapely

from planner.contact_rows import Wedge
from planner.geometry import FloatArray, segment_distance
from planner.pinch_blockers import Pinch
from planner.slice_model import SliceModel

__all__ = ["Touch", "touches_at_pinches", "touches_of", "wedges_touching"]

# (ring, wedge) of one ring at one touching point
Touch = tuple[int, Wedge]


def touches_of(model: SliceModel, tol: float) -> list[Touch]:
    """Every ring's wedge at every point where it touches another ring (within ``tol``):
    a vertex's own wedge, or the half-plane behind an edge a vertex of the other ring
    lies on."""
    if len(model.rings) < 2:
        return []
    rings = [shapely.LinearRing(r.points) for r in model.rings]
    tree = shapely.STRtree(rings)
    points = shapely.points(model.edge_start)
    vert, ring = tree.query(points, predicate="dwithin", distance=tol)
    # only rings of other polygons: a hole touching its own outer ring (or another hole
    # of it) leaves the material there the outer ring's wedge minus the hole's, which
    # each vertex's own wedge already bounds; adding the outer ring's whole wedge would
    # block the paths into the hole
    polygon = np.array([r.polygon_id for r in model.rings])
    foreign = polygon[ring] != polygon[model.edge_ring[vert]]
    out: list[Touch] = []
    for v, r in zip(vert[foreign].tolist(), ring[foreign].tolist(), strict=True):
        x = model.edge_start[v]
        out.append((int(model.edge_ring[v]), _vertex_wedge(model, v)))
        # the other ring there: its own vertex, or an edge the vertex lies on
        edges = np.flatnonzero(model.edge_ring == r)
        gap = np.hypot(*(model.edge_start[edges] - x).T)
        if gap.min() <= tol:
            out.append((r, _vertex_wedge(model, int(edges[np.argmin(gap)]))))
            continue
        d = np.asarray(segment_distance(model.edge_start[edges], model.edge_end[edges], x, x))
        e = int(edges[np.argmin(d)])
        along = model.edge_end[e] - model.edge_start[e]
        # the material lies left of an edge: the half-plane from its direction, ccw
        start = math.atan2(along[1], along[0])
        out.append((r, (float(x[0]), float(x[1]), start, math.pi)))
    return _distinct(out)


def _vertex_wedge(model: SliceModel, v: int) -> Wedge:
    x = model.edge_start[v]
    return (
        float(x[0]),
        float(x[1]),
        float(model.wedge_start_rad[v]),
        float(model.wedge_width_rad[v]),
    )


def _distinct(touches: list[Touch]) -> list[Touch]:
    seen: set[tuple[int, float, float]] = set()
    out: list[Touch] = []
    for r, w in touches:
        key = (r, round(w[0], 9), round(w[1], 9))
        if key not in seen:
            seen.add(key)
            out.append((r, w))
    return out


def touches_at_pinches(
    touches: list[Touch], pinches: Sequence[Pinch], polygon_of: Sequence[int], tol: float
) -> list[Touch]:
    """``touches`` with each ring's wedge at a pinch of its own polygon replaced by the
    material there (``Pinch.wedges``): every ring's own wedge there holds directions of
    the other rings' sides, which are no material at all."""
    out: list[Touch] = []
    seen: set[tuple[int, tuple[float, ...]]] = set()
    for r, w in touches:
        pinch = next(
            (
                p
                for p in pinches
                if p.polygon == polygon_of[r]
                and min(math.hypot(x - w[0], y - w[1]) for x, y, _, _ in p.wedges) <= tol
            ),
            None,
        )
        for piece in (w,) if pinch is None else pinch.wedges:
            key = (polygon_of[r], tuple(round(x, 9) for x in piece))
            if key not in seen:
                seen.add(key)
                out.append((r, piece))
    return out


def wedges_touching(
    touches: list[Touch],
    ring: int,
    start: FloatArray,
    end: FloatArray,
    tol: float,
    polygon_of: Sequence[int],
) -> tuple[Wedge, ...]:
    """The wedges of other polygons' rings at the touching points on the piece
    ``start..end`` of ``ring`` (``polygon_of``: each ring's polygon). Where an island
    touches a point at which rings of the piece's own polygon meet, those rings' wedges
    are left out too: the piece's own corner bounds its polygon's material there."""
    out: list[Wedge] = []
    for r, w in touches:
        if polygon_of[r] == polygon_of[ring]:
            continue
        x = np.array(w[:2])
        if float(np.asarray(segment_distance(start, end, x, x))) <= tol:
            out.append(w)
    return tuple(out)
