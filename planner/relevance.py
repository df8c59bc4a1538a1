"""Which vertices and edges can matter to a contact pair, for many pairs at once.

Row ``r`` is one question: can blocker ``r`` (a vertex, or an edge) matter to the contact
pair ``(a[r], b[r])`` whose allowed force directions are the arcs ``arc_lo[r, k] ..
arc_hi[r, k]`` (radians, absolute, ``arc_ok`` marks the arcs that exist)? Only a vertex on
the jaw path of some unconstrained grip can bound the valid grips, and only an edge that
some line of those grips meets can block one; the exact tests are ``vertex_rows`` and
``edge_rows``. ``near_matrix`` is a cheap necessary condition that picks the rows worth the
exact tests.
"""

from __future__ import annotations

import math

import numpy as np

from planner.geometry import TWO_PI, FloatArray, wrap_pi
from planner.lines import BoolArray

__all__ = ["vertex_rows", "edge_rows", "near_matrix"]


def _ray_arc(points: FloatArray, s0: FloatArray, s1: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Arc (mod 2 pi) of ray directions from each point that meet its segment [s0, s1]."""
    g0 = np.arctan2(s0[..., 1] - points[:, 1], s0[..., 0] - points[:, 0])
    g1 = np.arctan2(s1[..., 1] - points[:, 1], s1[..., 0] - points[:, 0])
    span = wrap_pi(g1 - g0)
    start = np.where(span >= 0, g0, g1) % TWO_PI
    return start, np.abs(span)


def _arcs_meet(arcs: list[tuple[FloatArray, FloatArray]]) -> BoolArray:
    """Whether closed arcs on the circle (mod 2 pi), given per row, share a direction.

    The intersection, when not empty, has a component starting at some arc's start, so
    it suffices to test every start against all the other arcs.
    """
    slack = 1e-9

    def member(x: FloatArray, s: FloatArray, w: FloatArray) -> BoolArray:
        r = (x - s) % TWO_PI
        return np.asarray((r <= w + slack) | (r >= TWO_PI - slack))

    hit = np.zeros(np.shape(arcs[0][0]), dtype=bool)
    for i, (si, _) in enumerate(arcs):
        ok = np.ones(np.shape(si), dtype=bool)
        for j, (sj, wj) in enumerate(arcs):
            if i != j:
                ok &= member(si, sj, wj)
        hit |= ok
    return hit


def vertex_rows(
    vertex: FloatArray,
    a_start: FloatArray,
    a_end: FloatArray,
    b_start: FloatArray,
    b_end: FloatArray,
    arc_lo: FloatArray,
    arc_hi: FloatArray,
    arc_ok: BoolArray,
    sign: FloatArray,
) -> BoolArray:
    """Rows whose vertex ``(N, 2)`` can lie on the jaw path of an unconstrained grip.

    In squeeze mode the vertex lies beyond a contact, so one ray from it meets both
    pieces; in expand mode it lies between them, so opposite rays do; either way the
    ray's line must be a friction direction. Exact on the circle of directions.
    """
    n = len(vertex)
    sa, wa = _ray_arc(vertex, a_start, a_end)
    sb, wb = _ray_arc(vertex, b_start, b_end)
    sb = np.where(sign < 0, (sb + math.pi) % TWO_PI, sb)
    both = _arcs_meet([(sa, wa), (sb, wb)])
    mask = np.zeros(n, dtype=bool)
    for k in range(arc_lo.shape[1]):
        lo, width = arc_lo[:, k], arc_hi[:, k] - arc_lo[:, k]
        ok = arc_ok[:, k]
        full = ok & (width >= TWO_PI)
        mask |= full & both
        for shift in (0.0, math.pi):
            sf = (lo + shift) % TWO_PI
            mask |= ok & ~full & _arcs_meet([(sa, wa), (sb, wb), (sf, width)])
    return mask


def edge_rows(
    e_start: FloatArray,
    e_end: FloatArray,
    a_start: FloatArray,
    a_end: FloatArray,
    b_start: FloatArray,
    b_end: FloatArray,
    arc_lo: FloatArray,
    arc_hi: FloatArray,
    arc_ok: BoolArray,
) -> BoolArray:
    """Rows whose edge some line of the pair's unconstrained grips meets.

    For a direction, the lines meeting a segment are an interval of offsets whose ends
    are the offsets of its ends; three such intervals overlap on a set of directions whose
    ends are directions of lines through two of the six ends, or the cones' edges. Testing
    those directions is therefore exact. Edges no such line meets can never block.
    """
    pts = np.stack([a_start, a_end, b_start, b_end, e_start, e_end], axis=1)  # (n, 6, 2)
    i, j = np.triu_indices(6, k=1)
    d = pts[:, j] - pts[:, i]
    ang = np.arctan2(d[..., 1], d[..., 0])  # (n, 15)
    lows = np.where(arc_ok, arc_lo, np.nan)
    highs = np.where(arc_ok, arc_hi, np.nan)
    cand = [lows, highs]
    for shift in (0.0, math.pi):
        t = ang + shift
        inside = np.zeros(t.shape, dtype=bool)
        snapped = np.full(t.shape, np.nan)
        for k in range(arc_lo.shape[1]):
            lo, hi = arc_lo[:, k : k + 1], arc_hi[:, k : k + 1]
            u = lo + (t - lo) % TWO_PI  # the representative at or above lo
            ok = (u <= hi + 1e-12) & arc_ok[:, k : k + 1]
            snapped = np.where(ok & ~inside, np.minimum(u, hi), snapped)
            inside |= ok
        cand.append(snapped)
    psi = np.concatenate(cand, axis=1)  # (n, K)
    s, c = np.sin(psi), np.cos(psi)

    def offsets(x: FloatArray) -> FloatArray:  # x (n, 2)
        return np.asarray(-s * x[:, 0:1] + c * x[:, 1:2])

    off = [offsets(pts[:, m]) for m in range(6)]
    lo = np.maximum.reduce([np.minimum(off[0], off[1]), np.minimum(off[2], off[3])])
    lo = np.maximum(lo, np.minimum(off[4], off[5]))
    hi = np.minimum.reduce([np.maximum(off[0], off[1]), np.maximum(off[2], off[3])])
    hi = np.minimum(hi, np.maximum(off[4], off[5]))
    scale = float(np.max(np.abs(pts))) + 1.0 if len(pts) else 1.0
    meet = np.isfinite(psi) & (hi >= lo - 1e-9 * scale)
    return np.asarray(meet.any(axis=1))


def near_matrix(
    x_start: FloatArray,
    x_end: FloatArray,
    a_start: FloatArray,
    a_end: FloatArray,
    b_start: FloatArray,
    b_end: FloatArray,
    arc_lo: FloatArray,
    arc_hi: FloatArray,
    arc_ok: BoolArray,
    *,
    slack: float,
) -> BoolArray:
    """``(P, M)``: a necessary condition for ``edge_rows`` (and, with ``x_start is x_end``,
    for ``vertex_rows``) between each pair ``p`` and each segment ``m``: at some friction
    direction the offset intervals of the three segments overlap.

    Each arc is cut into pieces; over a piece of half-width h around psi_m, the offset of a
    point x moves by at most ``|x| * h`` from its value at psi_m (coordinates relative to
    any fixed origin), so intervals widened by that much at psi_m overlap wherever the
    true ones do anywhere in the piece (any origin will do; each pair's middle keeps the
    widening small near the pair). ``slack`` (a length) covers rounding.
    """
    n_p, n_m = len(a_start), len(x_start)
    hit = np.zeros((n_p, n_m), dtype=bool)
    if n_p == 0 or n_m == 0:
        return hit
    ends = np.stack([a_start, a_end, b_start, b_end], axis=1)  # (P, 4, 2)
    # offsets are measured from each pair's own middle: the widening of the segments
    # near the pair, the ones that matter, is then small
    origin = 0.5 * (ends.min(axis=1) + ends.max(axis=1))  # (P, 2)
    rel = ends - origin[:, None, :]
    rad = np.hypot(rel[..., 0], rel[..., 1])  # (P, 4)
    xs = [x_start] if x_start is x_end else [x_start, x_end]
    x_rad = [np.hypot(x[:, 0] - origin[:, 0:1], x[:, 1] - origin[:, 1:2]) for x in xs]
    for k in range(arc_lo.shape[1]):
        width = np.where(arc_ok[:, k], arc_hi[:, k] - arc_lo[:, k], 0.0)
        # pieces of 1/4 rad: measured from each pair's middle, the widening of the segments
        # near the pair stays small; finer pieces cost more than the extra blockers they drop
        pieces = int(min(64, max(1, math.ceil(float(width.max(initial=0.0)) * 4.0))))
        h = width / (2.0 * pieces)
        h2 = h[:, None]
        grow_x = [xr * h2 + slack for xr in x_rad]  # (P, M): the same for every piece
        for m in range(pieces):
            psi = arc_lo[:, k] + (2 * m + 1) * h
            s, c = np.sin(psi), np.cos(psi)
            off = -s[:, None] * rel[..., 0] + c[:, None] * rel[..., 1]  # (P, 4)
            grow = rad * h2 + slack
            lo_ab = np.maximum(
                np.minimum(off[:, 0] - grow[:, 0], off[:, 1] - grow[:, 1]),
                np.minimum(off[:, 2] - grow[:, 2], off[:, 3] - grow[:, 3]),
            )
            hi_ab = np.minimum(
                np.maximum(off[:, 0] + grow[:, 0], off[:, 1] + grow[:, 1]),
                np.maximum(off[:, 2] + grow[:, 2], off[:, 3] + grow[:, 3]),
            )
            s2, c2 = s[:, None], c[:, None]
            # the pair's interval in offsets from the coordinates' origin, as the segments'
            o_off = -s2 * origin[:, 0:1] + c2 * origin[:, 1:2]  # (P, 1)
            lo_g, hi_g = lo_ab[:, None] + o_off, hi_ab[:, None] + o_off
            lo_x: FloatArray | None = None
            hi_x: FloatArray | None = None
            for x, g_x in zip(xs, grow_x, strict=True):
                x_off = -s2 * x[:, 0] + c2 * x[:, 1]  # (P, M)
                lo_i, hi_i = x_off - g_x, x_off + g_x
                lo_x = lo_i if lo_x is None else np.minimum(lo_x, lo_i)
                hi_x = hi_i if hi_x is None else np.maximum(hi_x, hi_i)
            meet = (lo_x <= hi_g) & (hi_x >= lo_g)
            hit |= (arc_ok[:, k] & (hi_ab >= lo_ab))[:, None] & meet
    return hit
