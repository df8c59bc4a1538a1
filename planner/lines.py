"""Exact feasibility of grip axes for one contact pair at given axis directions.

For a direction ``psi`` of the force at p, every candidate axis is a line with that
direction, identified by its signed offset ``c`` from the com (``c = (X - com) . n`` with
``n`` the left normal). For fixed ``psi`` the valid offsets form a closed set that is
computed exactly: the offsets where the line meets both contact pieces, minus the
opening bounds, minus the offsets where an edge crosses the part of the line the jaws
travel through (an open interval per edge, since edges never cross each other), minus
the offsets where the line passes through a vertex into the material.

The jaw path: in squeeze mode the open rays before p and beyond q; in expand mode the
open segment between them. Touching the boundary there is allowed; ``tol`` (a length)
is the slack for touching.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from planner.contact_rows import ContactPiece, ContactRows
from planner.geometry import FloatArray, take_rows
from planner.intervals import covered, nearest_free
from planner.jaw_blocking import blocked_intervals

__all__ = [
    "ContactPiece",
    "ContactRows",
    "Blockers",
    "Evaluation",
    "evaluate_directions",
    "evaluate_rows",
    "free_offsets",
]

BoolArray = npt.NDArray[np.bool_]

# how far outside the valid range, in units of tol, a query still counts as on its end:
# well above the ulps of two offset formulas, far below the blocked intervals' margin
_QUERY_SLACK_TOLS = 1e-4
# the rounding of an offset computed along two code paths, in units of tol: well above
# the ulps of offsets up to the slice's size, far below the touching slack
_ROUNDING_TOLS = 1e-3


@dataclass(frozen=True, slots=True)
class Blockers:
    """Everything that can block a jaw: all edges and all vertices with their wedges.

    Vertex ``i`` is the start of edge ``i``.
    """

    edge_start: FloatArray  # (E, 2)
    edge_end: FloatArray  # (E, 2)
    vertex: FloatArray  # (V, 2)
    wedge_start_rad: FloatArray  # (V,)
    wedge_width_rad: FloatArray  # (V,)
    # the slice's indices of these edges and vertices (None: all of them, in order)
    edge_id: npt.NDArray[np.int64] | None = None
    vertex_id: npt.NDArray[np.int64] | None = None
    # the next edge along its ring (of the full set; None: not known)
    edge_next: npt.NDArray[np.int64] | None = None
    # the point the coordinates are measured from (None: the plane's origin)
    origin: FloatArray | None = None

    def for_rows(
        self,
        edge_rows: npt.NDArray[np.int64],
        vertex_rows: npt.NDArray[np.int64],
        *,
        origin: FloatArray | None = None,
    ) -> Blockers:
        """A different blocker set per row: indices ``(R, Me)`` and ``(R, Mv)`` into this set,
        -1 for none. Coordinates become ``(R, M, 2)`` (NaN where none, which never blocks),
        measured from ``origin`` if given: shifting the few distinct points before the
        gather spares the jaw test shifting every (row, blocker) cell after it."""
        e_id = np.arange(len(self.edge_start)) if self.edge_id is None else self.edge_id
        v_id = np.arange(len(self.vertex)) if self.vertex_id is None else self.vertex_id
        if self.origin is not None and origin is not None:
            raise ValueError("for_rows shifts blockers measured from the plane's origin only")

        def gather(values: FloatArray, idx: npt.NDArray[np.int64]) -> FloatArray:
            pad = np.full((1, *values.shape[1:]), np.nan)
            return take_rows(np.concatenate([values, pad]), idx)

        def points(values: FloatArray, idx: npt.NDArray[np.int64]) -> FloatArray:
            return gather(values if origin is None else values - origin, idx)

        return Blockers(
            points(self.edge_start, edge_rows),
            points(self.edge_end, edge_rows),
            points(self.vertex, vertex_rows),
            gather(self.wedge_start_rad, vertex_rows),
            gather(self.wedge_width_rad, vertex_rows),
            np.where(edge_rows >= 0, e_id[edge_rows], -1),
            np.where(vertex_rows >= 0, v_id[vertex_rows], -1),
            origin=self.origin if origin is None else origin,
        )

    def measured_from(self, point: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Edge starts, edge ends and vertices as vectors from ``point``."""
        if self.origin is not None and np.array_equal(self.origin, point):
            return self.edge_start, self.edge_end, self.vertex
        shift = point if self.origin is None else point - self.origin
        return self.edge_start - shift, self.edge_end - shift, self.vertex - shift

    def subset(self, edges: BoolArray, vertices: BoolArray) -> Blockers:
        """Only the given edges and vertices (masks over this set), keeping their ids."""
        e_id = np.arange(len(self.edge_start)) if self.edge_id is None else self.edge_id
        v_id = np.arange(len(self.vertex)) if self.vertex_id is None else self.vertex_id
        return Blockers(
            self.edge_start[edges],
            self.edge_end[edges],
            self.vertex[vertices],
            self.wedge_start_rad[vertices],
            self.wedge_width_rad[vertices],
            e_id[edges],
            v_id[vertices],
            origin=self.origin,
        )


@dataclass(frozen=True, slots=True)
class Evaluation:
    """Per row: is any offset valid, the valid offset nearest the com, extra queries."""

    ok: BoolArray  # (R,)
    c_best: FloatArray  # (R,), NaN where not ok
    query_free: BoolArray  # (R, Q)


def _project_rows(
    points: FloatArray, com: FloatArray, u: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Axial ``t`` and offset ``c`` of one point per row ``(R, 2)`` for directions ``(R, 2)``
    (or any shapes that broadcast, such as ``(P, 1, 2)`` against ``(P, K, 2)``)."""
    rel = points - com
    t = rel[..., 0] * u[..., 0] + rel[..., 1] * u[..., 1]
    c = u[..., 0] * rel[..., 1] - u[..., 1] * rel[..., 0]
    return t, c


def _contact_line(
    rows: ContactRows, com: FloatArray, u: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Offset range ``[lo, hi]`` of each row's piece and ``t(c) = t0 + slope * c``."""
    _, c_s = _project_rows(rows.start, com, u)
    _, c_e = _project_rows(rows.end, com, u)
    t_ls, c_ls = _project_rows(rows.line_start, com, u)
    t_le, c_le = _project_rows(rows.line_end, com, u)
    lo = np.minimum(c_s, c_e)
    hi = np.maximum(c_s, c_e)
    # within the friction cone the axis is never parallel to the edge: dc is bounded away
    dc = np.where(rows.is_point, 1.0, c_le - c_ls)
    slope = np.where(rows.is_point, 0.0, (t_le - t_ls) / dc)
    t0 = np.where(rows.is_point, t_ls, t_ls - c_ls * slope)
    return lo, hi, t0, slope


def evaluate_directions(
    psi_rad: FloatArray,
    a: ContactPiece,
    b: ContactPiece,
    *,
    sign: int,
    min_width: float,
    max_width: float,
    com: FloatArray,
    tol: float,
    blockers: Blockers | None,
    queries: FloatArray | None = None,
    ang_tol: float = 1e-9,
    queries_only: bool = False,
) -> Evaluation:
    """Valid offsets of axes with force direction ``psi_rad`` ``(K,)`` on one pair (a, b).

    ``sign`` is +1 for squeeze (q = p + w * f) and -1 for expand (q = p - w * f).
    """
    k = len(psi_rad)
    idx = np.zeros(k, dtype=np.int64)
    return evaluate_rows(
        np.asarray(psi_rad, dtype=np.float64),
        ContactRows.stack([a]).take(idx),
        ContactRows.stack([b]).take(idx),
        sign=np.full(k, sign, dtype=np.int64),
        min_width=min_width,
        max_width=max_width,
        com=com,
        tol=tol,
        blockers=blockers,
        queries=queries,
        ang_tol=ang_tol,
        queries_only=queries_only,
    )


def _collapsed(lo: FloatArray, hi: FloatArray, band: float) -> tuple[FloatArray, FloatArray]:
    """Offset ranges with each one reversed by at most ``band`` collapsed to its middle.

    The line meets two pieces at one offset only where it runs through two points (or a
    point and an edge's end); computed along a direction that passes through them only up
    to rounding, that single offset comes out as a range reversed by up to ``tol``."""
    near = (hi < lo) & (hi >= lo - band)
    with np.errstate(invalid="ignore"):
        mid = 0.5 * (lo + hi)
    return np.where(near, mid, lo), np.where(near, mid, hi)


def _valid_range(
    psi: FloatArray,
    u: FloatArray,
    a: ContactRows,
    b: ContactRows,
    sign: npt.NDArray[np.int64],
    min_width: float,
    max_width: float,
    com: FloatArray,
    tol: float,
) -> tuple[FloatArray, FloatArray, BoolArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """The offsets ``[lo, hi]`` where the line meets both pieces within the opening bounds
    (``ok_d``: not empty), and each contact's ``t(c) = t0 + slope * c``."""
    a_lo, a_hi, a_t0, a_slope = _contact_line(a, com, u)
    b_lo, b_hi, b_t0, b_slope = _contact_line(b, com, u)
    lo, hi = _collapsed(np.maximum(a_lo, b_lo), np.minimum(a_hi, b_hi), tol)
    # opening: w(c) = sign * (t_q(c) - t_p(c)) = w0 + w1 * c
    w0 = sign * (b_t0 - a_t0)
    w1 = sign * (b_slope - a_slope)
    w_lo = max(min_width, tol)
    # rounding slack on each opening bound, relative to that bound
    slack_hi = 1e-12 * max(1.0, abs(max_width) if np.isfinite(max_width) else 1.0)
    slack_lo = 1e-9 * w_lo
    with np.errstate(divide="ignore", invalid="ignore"):
        c1 = (w_lo - slack_lo - w0) / w1
        c2 = (max_width + slack_hi - w0) / w1
    steep = np.abs(w1) > 1e-15
    flat_ok = (w0 >= w_lo - slack_lo) & (w0 <= max_width + slack_hi)
    with np.errstate(invalid="ignore"):
        lo = np.where(steep, np.maximum(lo, np.minimum(c1, c2)), np.where(flat_ok, lo, np.inf))
        hi = np.where(steep, np.minimum(hi, np.maximum(c1, c2)), np.where(flat_ok, hi, -np.inf))
    # an opening bound through a piece's end can miss it by rounding only: the touching
    # slack is the pieces', not the opening's (else a grip just too wide would pass)
    lo, hi = _collapsed(lo, hi, _ROUNDING_TOLS * tol)
    ok_d = (hi >= lo) & np.isfinite(psi)
    return lo, hi, ok_d, a_t0, a_slope, b_t0, b_slope


def free_offsets(
    psi_rad: FloatArray,
    a: ContactRows,
    b: ContactRows,
    *,
    sign: npt.NDArray[np.int64],
    min_width: float,
    max_width: float,
    com: FloatArray,
    tol: float,
) -> tuple[BoolArray, FloatArray]:
    """Accessibility ignored, for directions ``psi_rad`` ``(P, K)`` on pairs ``(a[p], b[p])``:
    is any offset valid, and the valid offset nearest the com (NaN where none)."""
    psi = np.asarray(psi_rad, dtype=np.float64)
    u = np.stack([np.cos(psi), np.sin(psi)], axis=-1)
    lo, hi, ok_d, *_ = _valid_range(
        psi, u, a.expand(), b.expand(), sign[:, None], min_width, max_width, com, tol
    )
    with np.errstate(invalid="ignore"):
        return ok_d, np.where(ok_d, np.clip(0.0, lo, hi), np.nan)


def evaluate_rows(
    psi_rad: FloatArray,
    a: ContactRows,
    b: ContactRows,
    *,
    sign: npt.NDArray[np.int64],
    min_width: float,
    max_width: float,
    com: FloatArray,
    tol: float,
    blockers: Blockers | None,
    queries: FloatArray | None = None,
    ang_tol: float = 1e-9,
    queries_only: bool = False,
) -> Evaluation:
    """Valid offsets for each row: force direction ``psi_rad[r]`` on pair ``(a[r], b[r])``.

    ``blockers`` None ignores accessibility (the unconstrained problem).
    ``queries`` ``(R, Q)`` are extra offsets whose validity is returned; with
    ``queries_only`` nothing else is computed (``ok`` and ``c_best`` are then not set).
    """
    psi = np.asarray(psi_rad, dtype=np.float64)
    k = len(psi)
    u = np.stack([np.cos(psi), np.sin(psi)], axis=-1)
    rng = _valid_range(psi, u, a, b, sign, min_width, max_width, com, tol)
    lo, hi, ok_d, a_t0, a_slope, b_t0, b_slope = rng
    if queries is None:
        queries = np.zeros((k, 0))
    # a query through a piece's end (a cone's apex, say) sits on the range's end, which
    # its own offset formula can miss by a few ulps: the ends are closed, so take it in
    slack = _QUERY_SLACK_TOLS * tol
    inside_d = ok_d[:, None] & (queries >= lo[:, None] - slack) & (queries <= hi[:, None] + slack)
    if blockers is None:
        c_best = np.where(ok_d, np.clip(0.0, lo, hi), np.nan)
        return Evaluation(ok_d, c_best, inside_d)

    blo, bhi = blocked_intervals(
        u,
        psi,
        a,
        b,
        a_t0,
        a_slope,
        b_t0,
        b_slope,
        lo,
        hi,
        ok_d,
        sign=sign,
        com=com,
        tol=tol,
        blockers=blockers,
        ang_tol=ang_tol,
    )
    if queries_only:
        nan = np.full(k, np.nan)
        return Evaluation(np.zeros(k, dtype=bool), nan, inside_d & ~covered(queries, blo, bhi))
    q_free = inside_d & ~covered(queries, blo, bhi)
    ok, c_best = nearest_free(lo, hi, ok_d, blo, bhi)
    return Evaluation(ok, c_best, q_free)
