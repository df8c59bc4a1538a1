"""Candidate axis directions that provably contain the optima of one contact pair.

For a fixed direction the valid offsets are a union of closed intervals whose ends are
offsets of lines through a point (a contact piece's end, a vertex, the com) or on an
opening bound. As the direction turns, the set of valid directions changes only where two
such boundaries meet. So the ends of the valid-direction set, where the least-phi grip
lies unless phi = 0 is valid, are among:

- the friction cones' edges and the balanced axis ``gamma`` (phi = 0);
- directions of lines through two of the points;
- directions of lines through one point whose chord has an opening bound as its length;
- directions where the chord at an opening bound is nearest the com (for delta).

The least-delta grip lies at the com (delta = 0) or on a boundary: at one of the
directions above, since the offset of a line through a fixed point has no interior
minimum other than zero, or at an interior minimum of an opening-bound curve (the last
item), found by bracketing and golden-section refinement to 1e-12 rad.
"""

from __future__ import annotations

import math

import numpy as np

from planner.geometry import TWO_PI, FloatArray, wrap_pi
from planner.lines import BoolArray, ContactPiece, ContactRows

__all__ = [
    "in_arcs",
    "point_pair_directions",
    "opening_directions",
    "opening_delta_directions",
    "relevant_vertices",
    "relevant_edges",
    "width_active",
    "width_bounds_matter",
]


def in_arcs(theta: FloatArray, arcs: list[tuple[float, float]], slack: float = 1e-12) -> FloatArray:
    """Mask of ``theta`` values inside any closed arc ``[lo, hi]`` (radians, no wrap)."""
    m = np.zeros(len(theta), dtype=bool)
    for lo, hi in arcs:
        m |= (theta >= lo - slack) & (theta <= hi + slack)
    return m


def point_pair_directions(points: FloatArray) -> FloatArray:
    """Both orientations of the line through every pair of distinct points ``(m, 2)``."""
    m = len(points)
    if m < 2:
        return np.zeros(0)
    i, j = np.triu_indices(m, k=1)
    d = points[j] - points[i]
    good = np.hypot(d[:, 0], d[:, 1]) > 0
    ang = np.arctan2(d[good, 1], d[good, 0])
    return np.concatenate([ang, ang + math.pi])


def _line_normal(piece: ContactPiece) -> tuple[FloatArray, FloatArray]:
    d = piece.line_end - piece.line_start
    n = np.array([-d[1], d[0]]) / math.hypot(d[0], d[1])
    return piece.line_start, n


def opening_directions(
    points: FloatArray, a: ContactPiece, b: ContactPiece, *, sign: int, width: float
) -> FloatArray:
    """Directions of lines through each point whose chord between the contacts' lines
    has length ``width`` (see ``planner.opening.chord_directions``)."""
    from planner.opening import chord_directions

    if len(points) == 0:
        return np.zeros(0)
    res = chord_directions(
        np.asarray(points, dtype=np.float64)[None, :, :],
        ContactRows.stack([a]),
        ContactRows.stack([b]),
        np.array([sign], dtype=np.int64),
        width,
    )[0]
    return np.asarray(res[np.isfinite(res)], dtype=np.float64)


def opening_delta_directions(
    arcs_psi: list[tuple[float, float]],
    a: ContactPiece,
    b: ContactPiece,
    com: FloatArray,
    *,
    sign: int,
    width: float,
    samples: int = 64,
) -> FloatArray:
    """Directions of interior minima of ``|offset|`` along an opening-bound curve."""
    from planner.opening import chord_offset_minima

    if not arcs_psi:
        return np.zeros(0)
    lo = np.array([[x for x, _ in arcs_psi]])
    hi = np.array([[y for _, y in arcs_psi]])
    res = chord_offset_minima(
        lo,
        hi,
        np.ones_like(lo, dtype=bool),
        ContactRows.stack([a]),
        ContactRows.stack([b]),
        com,
        np.array([sign], dtype=np.int64),
        width,
        samples=samples,
    )[0]
    return np.asarray(res[np.isfinite(res)], dtype=np.float64)


def width_bounds_matter(
    a: ContactPiece, b: ContactPiece, min_width: float, max_width: float
) -> bool:
    """False when every chord between the pieces satisfies the opening bounds anyway."""
    rows_a, rows_b = ContactRows.stack([a]), ContactRows.stack([b])
    return bool(width_active(rows_a, rows_b, min_width, max_width)[0])


def width_active(
    a: ContactRows, b: ContactRows, min_width: float, max_width: float
) -> BoolArray:
    """Rows whose opening bounds can bind: some chord is longer than the stroke (the
    farthest ends), or the pieces come closer than the minimum opening."""
    ends_a = np.stack([a.start, a.end], axis=1)
    ends_b = np.stack([b.start, b.end], axis=1)
    d = ends_a[:, :, None, :] - ends_b[:, None, :, :]
    far = np.hypot(d[..., 0], d[..., 1]).reshape(len(a.start), -1).max(axis=1)
    # pieces of a simple slice never cross, so their distance is an end-to-piece distance
    near = np.minimum.reduce(
        [
            _point_segment(a.start, b.start, b.end),
            _point_segment(a.end, b.start, b.end),
            _point_segment(b.start, a.start, a.end),
            _point_segment(b.end, a.start, a.end),
        ]
    )
    return np.asarray((far > max_width) | (near < min_width))


def _point_segment(x: FloatArray, s0: FloatArray, s1: FloatArray) -> FloatArray:
    """Distance from each point ``(R, 2)`` to each row's segment."""
    d = s1 - s0
    dd = np.einsum("ij,ij->i", d, d)
    t = np.where(dd > 0, np.einsum("ij,ij->i", x - s0, d) / np.where(dd > 0, dd, 1.0), 0.0)
    foot = s0 + np.clip(t, 0.0, 1.0)[:, None] * d
    return np.asarray(np.hypot(*(x - foot).T))


def _ray_arc(points: FloatArray, s0: FloatArray, s1: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Arc (mod 2 pi) of ray directions from each point that meet segment [s0, s1]."""
    g0 = np.arctan2(s0[1] - points[:, 1], s0[0] - points[:, 0])
    g1 = np.arctan2(s1[1] - points[:, 1], s1[0] - points[:, 0])
    span = wrap_pi(g1 - g0)
    start = np.where(span >= 0, g0, g1) % TWO_PI
    return start, np.abs(span)


def _arcs_meet(arcs: list[tuple[FloatArray, FloatArray]]) -> BoolArray:
    """Whether closed arcs on the circle (mod 2 pi), given per point, share a direction.

    The intersection, when not empty, has a component starting at some arc's start, so
    it suffices to test every start against all the other arcs.
    """
    slack = 1e-9

    def member(x: FloatArray, s: FloatArray, w: FloatArray) -> BoolArray:
        r = (x - s) % TWO_PI
        return np.asarray((r <= w + slack) | (r >= TWO_PI - slack))

    hit = np.zeros(len(arcs[0][0]), dtype=bool)
    for i, (si, _) in enumerate(arcs):
        ok = np.ones(len(si), dtype=bool)
        for j, (sj, wj) in enumerate(arcs):
            if i != j:
                ok &= member(si, sj, wj)
        hit |= ok
    return hit


def relevant_vertices(
    vertices: FloatArray,
    a: ContactPiece,
    b: ContactPiece,
    arcs_psi: list[tuple[float, float]],
    *,
    sign: int = 1,
) -> BoolArray:
    """Mask of vertices that can lie on the jaw path of some unconstrained grip.

    Only such a vertex can bound the set of valid grips. In squeeze mode the vertex lies
    beyond a contact, so one ray from it meets both pieces; in expand mode it lies between
    them, so opposite rays do; either way the ray's line must be a friction direction.
    Exact on the circle of directions.
    """
    n = len(vertices)
    if n == 0:
        return np.zeros(0, dtype=bool)
    sa, wa = _ray_arc(vertices, a.start, a.end)
    sb, wb = _ray_arc(vertices, b.start, b.end)
    if sign < 0:
        sb = (sb + math.pi) % TWO_PI
    mask = np.zeros(n, dtype=bool)
    for lo, hi in arcs_psi:
        width = hi - lo
        for shift in (0.0, math.pi):
            if width >= TWO_PI:
                mask |= _arcs_meet([(sa, wa), (sb, wb)])
                break
            sf = np.full(n, (lo + shift) % TWO_PI)
            mask |= _arcs_meet([(sa, wa), (sb, wb), (sf, np.full(n, width))])
    return mask


def relevant_edges(
    starts: FloatArray,
    ends: FloatArray,
    a: ContactPiece,
    b: ContactPiece,
    arcs_psi: list[tuple[float, float]],
) -> BoolArray:
    """Mask of edges that some line of the pair's unconstrained grips meets.

    For a direction, the lines meeting a segment are an interval of offsets whose ends
    are the offsets of its ends; three such intervals overlap on a set of directions whose
    ends are directions of lines through two of the six ends, or the cones' edges. Testing
    those directions is therefore exact. Edges no such line meets can never block.
    """
    n = len(starts)
    if n == 0:
        return np.zeros(0, dtype=bool)
    fixed = np.stack([a.start, a.end, b.start, b.end])  # (4, 2)
    pts = np.concatenate(
        [np.broadcast_to(fixed, (n, 4, 2)), starts[:, None, :], ends[:, None, :]], axis=1
    )  # (n, 6, 2)
    i, j = np.triu_indices(6, k=1)
    d = pts[:, j] - pts[:, i]
    ang = np.arctan2(d[..., 1], d[..., 0])  # (n, 15)
    lows = np.array([lo for lo, _ in arcs_psi])
    highs = np.array([hi for _, hi in arcs_psi])
    cand = [np.broadcast_to(np.concatenate([lows, highs]), (n, 2 * len(arcs_psi)))]
    for shift in (0.0, math.pi):
        t = ang + shift
        inside = np.zeros(t.shape, dtype=bool)
        snapped = np.full(t.shape, np.nan)
        for lo, hi in arcs_psi:
            u = lo + (t - lo) % TWO_PI  # the representative at or above lo
            ok = u <= hi + 1e-12
            snapped = np.where(ok & ~inside, np.minimum(u, hi), snapped)
            inside |= ok
        cand.append(snapped)
    psi = np.concatenate(cand, axis=1)  # (n, K)
    s, c = np.sin(psi), np.cos(psi)

    def offsets(x: FloatArray) -> FloatArray:  # x (n, 2) or (2,)
        x = np.asarray(x)
        if x.ndim == 1:
            return np.asarray(-s * x[0] + c * x[1])
        return np.asarray(-s * x[:, 0:1] + c * x[:, 1:2])

    oa0, oa1 = offsets(a.start), offsets(a.end)
    ob0, ob1 = offsets(b.start), offsets(b.end)
    oe0, oe1 = offsets(starts), offsets(ends)
    lo = np.maximum.reduce([np.minimum(oa0, oa1), np.minimum(ob0, ob1), np.minimum(oe0, oe1)])
    hi = np.minimum.reduce([np.maximum(oa0, oa1), np.maximum(ob0, ob1), np.maximum(oe0, oe1)])
    scale = float(np.max(np.abs(pts))) + 1.0
    meet = np.isfinite(psi) & (hi >= lo - 1e-9 * scale)
    return np.asarray(meet.any(axis=1))
