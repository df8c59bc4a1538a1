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
item). Along such a curve the offset is a trigonometric polynomial of degree two, so its
stationary directions are the roots of a quartic, found exactly
(``planner.opening.chord_offset_extrema``).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from planner.geometry import FloatArray, difference_arc, segment_distance, wrap_pi
from planner.lines import BoolArray, ContactPiece, ContactRows
from planner.relevance import edge_rows, vertex_rows

__all__ = [
    "onto_arcs",
    "point_pair_directions",
    "opening_directions",
    "opening_delta_directions",
    "relevant_vertices",
    "relevant_edges",
    "bounds_active",
    "lines_can_meet",
    "width_bounds_matter",
]


def onto_arcs(theta: FloatArray, lo: FloatArray, hi: FloatArray, ok: BoolArray) -> FloatArray:
    """Directions ``theta`` ``(R, K)`` inside one of their row's arcs ``lo, hi, ok``
    ``(R, A)`` (closed, with 1e-12 rad slack), clamped onto it so that friction holds
    exactly; NaN for the others."""
    inside = np.zeros(theta.shape, dtype=bool)
    clamped = theta.copy()
    for k in range(lo.shape[1]):
        lo_k, hi_k = lo[:, k : k + 1], hi[:, k : k + 1]
        within = ok[:, k : k + 1] & (theta >= lo_k - 1e-12) & (theta <= hi_k + 1e-12)
        clamped = np.where(within, np.clip(theta, lo_k, hi_k), clamped)
        inside |= within
    return np.where(inside, clamped, np.nan)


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
) -> FloatArray:
    """Directions where the offset along an opening-bound curve is stationary (its
    interior minima of ``|offset|`` among them)."""
    from planner.opening import chord_offset_extrema

    if not arcs_psi:
        return np.zeros(0)
    lo = np.array([[x for x, _ in arcs_psi]])
    hi = np.array([[y for _, y in arcs_psi]])
    res = chord_offset_extrema(
        lo,
        hi,
        np.ones_like(lo, dtype=bool),
        ContactRows.stack([a]),
        ContactRows.stack([b]),
        com,
        np.array([sign], dtype=np.int64),
        width,
    )[0]
    return np.asarray(res[np.isfinite(res)], dtype=np.float64)


def lines_can_meet(
    a: ContactRows,
    b: ContactRows,
    sign: npt.NDArray[np.int64],
    arc_lo: FloatArray,
    arc_hi: FloatArray,
    arc_ok: BoolArray,
    tol: float,
) -> BoolArray:
    """Rows where some axis with its force direction in the arcs ``(R, A)`` (absolute,
    radians) meets both pieces in the right order; opening bounds and blockers ignored.

    The axis runs from p to q along ``sign * u``, so ``u`` is the direction of some
    ``sign * (q - p)``: of a point of the parallelogram of differences of the pieces'
    points. When the pieces are apart that set of directions is the arc spanned by the
    four corner differences, narrower than pi; a row is ruled out only when that arc
    misses every friction arc by more than a margin that covers the touching slack.
    """
    # the directions of sign * (q - p), and the nearest the pieces come: below it, any
    # direction may work
    mid, half = difference_arc(b.start, b.end, a.start, a.end, sign)
    near = segment_distance(a.start, a.end, b.start, b.end)
    with np.errstate(divide="ignore"):
        margin = 1e-9 + 10.0 * tol / near  # rad: a tol-wide slack seen from the other piece
    can = (near <= 10.0 * tol) | (half + margin >= 0.5 * math.pi)
    for k in range(arc_lo.shape[1]):
        a_mid = 0.5 * (arc_lo[:, k] + arc_hi[:, k])
        a_half = 0.5 * (arc_hi[:, k] - arc_lo[:, k])
        gap = np.abs(wrap_pi(mid - a_mid)) - half - a_half
        can |= arc_ok[:, k] & (gap <= margin)
    return np.asarray(can)


def width_bounds_matter(
    a: ContactPiece, b: ContactPiece, min_width: float, max_width: float
) -> bool:
    """False when every chord between the pieces satisfies the opening bounds anyway."""
    rows_a, rows_b = ContactRows.stack([a]), ContactRows.stack([b])
    binds_max, binds_min = bounds_active(rows_a, rows_b, min_width, max_width)
    return bool(binds_max[0] or binds_min[0])


def bounds_active(
    a: ContactRows,
    b: ContactRows,
    min_width: float,
    max_width: float,
    unmet_slack: float | None = None,
) -> tuple[BoolArray, BoolArray]:
    """Rows whose maximum opening can bind (some chord is longer than the stroke: the
    farthest ends are), and rows whose minimum can (the pieces come closer than it).
    A bound that cannot bind adds no candidate directions.

    With ``unmet_slack`` (a length, beyond the evaluation's rounding slack), rows where no
    chord meets the bounds by more than that (the pieces lie farther apart than the
    stroke, or closer together everywhere than the minimum) count as binding neither:
    they hold no grip whatever the bounds' events.
    """
    near, far = _chord_range(a, b)
    binds_max, binds_min = far > max_width, near < min_width
    if unmet_slack is not None:
        unmet = (near > max_width + unmet_slack) | (far < min_width - unmet_slack)
        binds_max, binds_min = binds_max & ~unmet, binds_min & ~unmet
    return np.asarray(binds_max), np.asarray(binds_min)


def _chord_range(a: ContactRows, b: ContactRows) -> tuple[FloatArray, FloatArray]:
    """The shortest and the longest chord between the pieces of each row."""
    ends_a = np.stack([a.start, a.end], axis=1)
    ends_b = np.stack([b.start, b.end], axis=1)
    d = ends_a[:, :, None, :] - ends_b[:, None, :, :]
    far = np.hypot(d[..., 0], d[..., 1]).reshape(len(a.start), -1).max(axis=1)
    # pieces of a simple slice never cross, so their distance is an end-to-piece distance
    near = segment_distance(a.start, a.end, b.start, b.end)
    return near, far


def _arc_rows(
    arcs_psi: list[tuple[float, float]], n: int
) -> tuple[FloatArray, FloatArray, BoolArray]:
    lo = np.broadcast_to(np.array([[x for x, _ in arcs_psi]], dtype=np.float64), (n, len(arcs_psi)))
    hi = np.broadcast_to(np.array([[y for _, y in arcs_psi]], dtype=np.float64), (n, len(arcs_psi)))
    return lo, hi, np.ones(lo.shape, dtype=bool)


def relevant_vertices(
    vertices: FloatArray,
    a: ContactPiece,
    b: ContactPiece,
    arcs_psi: list[tuple[float, float]],
    *,
    sign: int = 1,
) -> BoolArray:
    """Mask of vertices that can lie on the jaw path of some unconstrained grip
    (``planner.relevance.vertex_rows`` for one pair)."""
    n = len(vertices)
    if n == 0 or not arcs_psi:
        return np.zeros(n, dtype=bool)
    lo, hi, ok = _arc_rows(arcs_psi, n)
    return vertex_rows(
        vertices, a.start, a.end, b.start, b.end, lo, hi, ok, np.full(n, float(sign))
    )


def relevant_edges(
    starts: FloatArray,
    ends: FloatArray,
    a: ContactPiece,
    b: ContactPiece,
    arcs_psi: list[tuple[float, float]],
) -> BoolArray:
    """Mask of edges that some line of the pair's unconstrained grips meets
    (``planner.relevance.edge_rows`` for one pair)."""
    n = len(starts)
    if n == 0 or not arcs_psi:
        return np.zeros(n, dtype=bool)
    lo, hi, ok = _arc_rows(arcs_psi, n)

    def rows(x: FloatArray) -> FloatArray:
        return np.broadcast_to(x, (n, 2))

    return edge_rows(
        starts, ends, rows(a.start), rows(a.end), rows(b.start), rows(b.end), lo, hi, ok
    )
