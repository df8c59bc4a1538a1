"""What every pair of one plan shares: the slice, the parameters, the contact pieces, the
blockers and the slack for touching; and a pair's angles and problem from it."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import shapely

from planner.contact_rows import MAX_WEDGES, Wedge
from planner.early import PieceTable
from planner.friction import PairAngles, pair_angles
from planner.geometry import FloatArray
from planner.jaw_paths import EdgeIndex
from planner.lines import Blockers, ContactPiece
from planner.pair_solver import PairProblem
from planner.params import PlanParams
from planner.pinch_blockers import Pinch, pinch_layout
from planner.pockets import Pockets, pockets_of
from planner.slice_model import REL_TOL, SliceModel
from planner.stayout import contact_pieces
from planner.touching import touches_at_pinches, touches_of, wedges_touching

__all__ = [
    "MIN_WIDTH_REL",
    "REL_TOL",
    "PlanContext",
    "pair_angles_of",
    "pair_problem",
    "plan_context",
]

# Contacts closer than this (relative to the diagonal) are one point, not a grip: without
# it, a corner with epsilon = 0 or a hole's corner in expand mode would have "grips" of
# vanishing width whose measures only approach their best values.
MIN_WIDTH_REL = 1e-6


@dataclass(frozen=True, slots=True)
class PlanContext:
    model: SliceModel
    params: PlanParams
    alpha: float
    pieces: list[tuple[ContactPiece, ...]]
    piece_table: PieceTable
    blockers: Blockers
    edge_index: EdgeIndex
    tol: float
    min_width: float
    torque_per_delta: float | None
    # per feature: an edge on the slice's convex hull; on a ring a squeeze jaw cannot reach
    on_hull: list[bool]
    enclosed: list[bool]
    pockets: Pockets


def _next_edge(model: SliceModel) -> npt.NDArray[np.int64]:
    next_edge = np.empty_like(model.prev_edge)
    next_edge[model.prev_edge] = np.arange(len(model.prev_edge))
    return next_edge


def _contact_pieces(
    model: SliceModel,
    epsilon: float,
    next_edge: npt.NDArray[np.int64],
    tol: float,
    pinches: tuple[Pinch, ...],
) -> list[tuple[ContactPiece, ...]]:
    polygon_of = [r.polygon_id for r in model.rings]
    # each ring's own wedge where it touches another ring (blocks at least the material
    # there), and the exact material where the touching point is a pinch
    ring_touches = touches_of(model, tol)
    touches = touches_at_pinches(ring_touches, pinches, polygon_of, tol)
    reflex = _reflex_wedges(model)
    at_pinch = {v: p.wedges for p in pinches for v in p.vertices}
    out: list[tuple[ContactPiece, ...]] = []
    for f, spans in enumerate(contact_pieces(model, epsilon)):
        e = int(model.feat_edge[f])
        owned: tuple[int, ...]
        if e >= 0:
            owned = (e, int(next_edge[e]))
            line = (model.edge_start[e], model.edge_end[e])
        else:
            v = int(model.feat_vertex[f])
            owned = (v,)
            line = (model.edge_start[v], model.edge_start[v])
        ring = int(model.edge_ring[owned[0]])
        pieces = []
        for s, t in spans:
            wedges = _own_wedges(reflex, owned, s, t, at_pinch) + wedges_touching(
                touches, ring, s, t, tol, polygon_of
            )
            if len(wedges) > MAX_WEDGES:
                # more pieces of material than a contact holds: each ring's own wedge
                # holds its share of the material there, so these block more, never less
                wedges = _own_wedges(reflex, owned, s, t, {}) + wedges_touching(
                    ring_touches, ring, s, t, tol, polygon_of
                )
            pieces.append(ContactPiece(f, s, t, line[0], line[1], e, owned, wedges))
        out.append(tuple(pieces))
    return out


def _reflex_wedges(model: SliceModel) -> dict[int, Wedge]:
    """The wedge of every reflex vertex, by vertex index (plain floats: a plan asks for
    them once per contact piece)."""
    reflex = np.flatnonzero(model.wedge_width_rad > math.pi)
    rows = zip(
        model.edge_start[reflex, 0].tolist(),
        model.edge_start[reflex, 1].tolist(),
        model.wedge_start_rad[reflex].tolist(),
        model.wedge_width_rad[reflex].tolist(),
        strict=True,
    )
    return dict(zip(reflex.tolist(), rows, strict=True))


def _own_wedges(
    reflex: dict[int, Wedge],
    owned: tuple[int, ...],
    start: FloatArray,
    end: FloatArray,
    at_pinch: dict[int, tuple[Wedge, ...]],
) -> tuple[Wedge, ...]:
    """The wedges of the owned reflex vertices the piece ``start..end`` reaches (its ends
    within a rounding margin of the vertex: a piece's ends are computed along its edge).
    At a pinch (``at_pinch``, by vertex) the material there replaces the vertex's wedge:
    the intersection of the wedges of the rings meeting there, in pieces."""
    wedges = [(v, reflex[v]) for v in owned if v in reflex]
    if not wedges:
        return ()
    (sx, sy), (ex, ey) = start.tolist(), end.tolist()
    span = math.hypot(ex - sx, ey - sy)
    out: list[Wedge] = []
    for v, w in wedges:
        x, y = w[0], w[1]
        near = min(math.hypot(sx - x, sy - y), math.hypot(ex - x, ey - y))
        if near <= 1e-12 * max(span, abs(x), abs(y), 1.0):
            out.extend(at_pinch.get(v, (w,)))
    return tuple(out)


def pair_angles_of(ctx: PlanContext, fa: int, fb: int) -> PairAngles:
    m = ctx.model
    alpha_a = ctx.alpha + float(m.feat_half_fan_rad[fa])
    alpha_b = ctx.alpha + float(m.feat_half_fan_rad[fb])
    return pair_angles(
        float(m.feat_normal_rad[fa]),
        float(m.feat_normal_rad[fb]),
        alpha_a,
        alpha_b,
        float(m.feat_half_fan_rad[fa]),
        float(m.feat_half_fan_rad[fb]),
    )


def pair_problem(ctx: PlanContext, fa: int, fb: int, mode: str, angles: PairAngles) -> PairProblem:
    return PairProblem(
        pieces_a=ctx.pieces[fa],
        pieces_b=ctx.pieces[fb],
        angles=angles,
        sign=1 if mode == "squeeze" else -1,
        min_width=ctx.min_width,
        max_width=ctx.params.max_opening,
        com=ctx.model.com,
        tol=ctx.tol,
        blockers=ctx.blockers,
        pockets=ctx.pockets,
    )


def plan_context(
    model: SliceModel, params: PlanParams, torque_per_delta: float | None
) -> PlanContext:
    next_edge = _next_edge(model)
    tol = max(REL_TOL * model.diag, 1e-12)
    layout = pinch_layout(model, next_edge, tol)
    pieces = _contact_pieces(model, params.epsilon, next_edge, tol, layout.pinches)
    return PlanContext(
        model=model,
        params=params,
        alpha=params.alpha_rad,
        pieces=pieces,
        piece_table=PieceTable.of(pieces),
        blockers=layout.blockers,
        edge_index=EdgeIndex(model.edge_start, model.edge_end, model.diag),
        tol=tol,
        min_width=max(params.min_opening, MIN_WIDTH_REL * model.diag),
        torque_per_delta=torque_per_delta,
        on_hull=_features_on_hull(model, tol).tolist(),
        enclosed=_features_enclosed(model, tol).tolist(),
        pockets=pockets_of(
            model.edge_start,
            model.edge_ring,
            next_edge,
            [i for i, ring in enumerate(model.rings) if ring.kind == "outer"],
            model.diag,
            tol,
        ),
    )


def _features_on_hull(model: SliceModel, tol: float) -> npt.NDArray[np.bool_]:
    """Edge features lying on the convex hull of the whole slice (ends and middle on it)."""
    hull = shapely.MultiPoint(model.edge_start).convex_hull.boundary
    is_edge = model.feat_edge >= 0
    pts = np.concatenate(
        [model.feat_start, model.feat_end, 0.5 * (model.feat_start + model.feat_end)]
    )
    dist = shapely.distance(shapely.points(pts), hull).reshape(3, -1)
    return np.asarray(is_edge & (dist <= tol).all(axis=0))


def _features_enclosed(model: SliceModel, tol: float) -> npt.NDArray[np.bool_]:
    """Features on a hole ring, or on an island lying inside a hole, whose ring touches no
    other ring (within ``tol``): a squeeze jaw cannot reach them (see
    ``batch.Job.enclosed``)."""
    rings = [shapely.LinearRing(r.points) for r in model.rings]
    holes = [i for i, r in enumerate(model.rings) if r.kind == "hole"]
    hole_regions = [shapely.Polygon(model.rings[i].points) for i in holes]
    enclosed_ring = np.zeros(len(rings), dtype=bool)
    near, other = shapely.STRtree(rings).query(rings, predicate="dwithin", distance=tol)
    touching = np.zeros(len(rings), dtype=bool)
    touching[near[near != other]] = True
    for i, ring in enumerate(rings):
        if touching[i]:
            continue  # a pinch point could let a jaw through: decide by the full search
        if model.rings[i].kind == "hole" or any(h.contains(ring) for h in hole_regions):
            enclosed_ring[i] = True
    ring_of_feature = np.where(
        model.feat_edge >= 0,
        model.edge_ring[np.maximum(model.feat_edge, 0)],
        model.edge_ring[np.maximum(model.feat_vertex, 0)],
    )
    return np.asarray(enclosed_ring[ring_of_feature])
