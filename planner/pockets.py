"""The pockets of a slice's outer rings, and the squeeze grips they rule out.

Between two consecutive vertices of an outer ring that lie on the ring's convex hull, the
ring's chain of edges and the hull edge joining them (the pocket's **lid**) enclose a
pocket. A squeeze jaw at a contact inside a pocket travels along the open ray from the
contact away from the other contact; the ray starts into the pocket (away from the
material), and it cannot leave the pocket through the chain without entering the
material, so it must cross the lid. Hence:

- two contacts in the same pocket have no accessible squeeze axis: their two rays lie on
  one line and would have to cross the one lid twice (a line meets a segment once, unless
  it runs along it, which the guard below excludes);
- otherwise an accessible axis meets both contact pieces and the lid of every contact
  that is in a pocket, at a direction within the friction arcs. Which directions let
  lines meet three or four segments is decided exactly from finitely many directions
  (lines through two of their ends, and the arcs' ends), as in ``relevance.edge_rows``.

Both are necessary conditions, so a contact pair failing them can be dropped from the
accessible search: none of its grips is accessible. The jaw may touch the boundary, so
lids are lengthened by ``LID_MARGIN_REL`` of the slice's diagonal, and a contact that comes
within ``GUARD_REL`` of its lid's line is treated as if it were on the hull (no
constraint): the lengthening covers a ray that grazes a lid's end at an angle of at least
``GUARD_REL``, which is the least angle from such a contact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import shapely

from planner.geometry import FloatArray, take_rows
from planner.lines import BoolArray, ContactRows

__all__ = ["Pockets", "pockets_of", "can_leave_pockets"]

IntArray = npt.NDArray[np.int64]

LID_MARGIN_REL = 1e-5
GUARD_REL = 1e-3


@dataclass(frozen=True, slots=True)
class Pockets:
    """Per edge the pocket its chain belongs to (-1: a hull edge, a hole's or none), and
    per pocket its lid ``(P, 2)`` (lengthened by the margin). Vertex i, the start of edge
    i, lies in edge i's pocket when it is not itself on the hull (reflex vertices never
    are)."""

    edge_pocket: IntArray
    lid_start: FloatArray
    lid_end: FloatArray
    guard: float  # length: contacts nearer their lid's line than this are not constrained


def pockets_of(
    edge_start: FloatArray,
    edge_ring: IntArray,
    next_edge: IntArray,
    outer_rings: list[int],
    diag: float,
    tol: float,
) -> Pockets:
    """The pockets of the given outer rings (edges numbered over all rings; ``next_edge``
    walks each ring in order)."""
    edge_pocket = np.full(len(edge_start), -1, dtype=np.int64)
    lids: list[tuple[FloatArray, FloatArray]] = []
    for ring in outer_rings:
        first = int(np.flatnonzero(edge_ring == ring)[0])
        order = [first]
        while (nxt := int(next_edge[order[-1]])) != first:
            order.append(nxt)
        points = edge_start[order]
        hull = shapely.MultiPoint(points).convex_hull.boundary
        on_hull = np.flatnonzero(shapely.distance(shapely.points(points), hull) <= tol)
        if len(on_hull) < 2:
            continue
        for i, h0 in enumerate(on_hull.tolist()):
            h1 = int(on_hull[(i + 1) % len(on_hull)])
            chain = [order[j % len(order)] for j in range(h0, h1 if h1 > h0 else h1 + len(order))]
            if len(chain) < 2:
                continue  # a hull edge: no pocket
            edge_pocket[chain] = len(lids)
            lids.append((points[h0], points[h1]))
    if not lids:
        empty = np.zeros((0, 2))
        return Pockets(edge_pocket, empty, empty, GUARD_REL * diag)
    s = np.array([a for a, _ in lids])
    e = np.array([b for _, b in lids])
    d = e - s
    length = np.hypot(d[:, 0], d[:, 1])[:, None]
    grow = LID_MARGIN_REL * diag * d / np.where(length > 0, length, 1.0)
    return Pockets(edge_pocket, s - grow, e + grow, GUARD_REL * diag)


def _pocket_of(pockets: Pockets, rows: ContactRows) -> IntArray:
    """Each row's pocket (-1: none), with contacts near their lid's line let off."""
    at = np.where(rows.edge >= 0, rows.edge, rows.vertices[:, 0])
    pocket = pockets.edge_pocket[np.maximum(at, 0)]
    pocket = np.where(at >= 0, pocket, -1)
    inside = np.flatnonzero(pocket >= 0)
    if len(inside):
        s, e = pockets.lid_start[pocket[inside]], pockets.lid_end[pocket[inside]]
        d = e - s
        length = np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-300)
        near = np.zeros(len(inside), dtype=bool)
        for x in (rows.start[inside], rows.end[inside]):
            rel = x - s
            near |= np.abs(d[:, 0] * rel[:, 1] - d[:, 1] * rel[:, 0]) / length < pockets.guard
        pocket[inside[near]] = -1
    return pocket


def can_leave_pockets(
    pockets: Pockets,
    a: ContactRows,
    b: ContactRows,
    arc_lo: FloatArray,
    arc_hi: FloatArray,
    arc_ok: BoolArray,
    slack: float,
) -> BoolArray:
    """Squeeze contact pairs ``(a[r], b[r])`` that the pocket conditions of the module
    docstring leave possible, with force directions in the arcs ``(R, A)`` (radians)."""
    pa, pb = _pocket_of(pockets, a), _pocket_of(pockets, b)
    out = np.ones(len(pa), dtype=bool)
    out[(pa >= 0) & (pa == pb)] = False
    for with_a, with_b in ((True, False), (False, True), (True, True)):
        sel = np.flatnonzero(((pa >= 0) == with_a) & ((pb >= 0) == with_b) & (pa != pb))
        if not len(sel):
            continue
        segments = [
            (take_rows(a.start, sel), take_rows(a.end, sel)),
            (take_rows(b.start, sel), take_rows(b.end, sel)),
        ]
        if with_a:
            segments.append((pockets.lid_start[pa[sel]], pockets.lid_end[pa[sel]]))
        if with_b:
            segments.append((pockets.lid_start[pb[sel]], pockets.lid_end[pb[sel]]))
        arcs = (take_rows(arc_lo, sel), take_rows(arc_hi, sel), take_rows(arc_ok, sel))
        out[sel] = lines_meet_all(segments, *arcs, slack)
    return out


def lines_meet_all(
    segments: list[tuple[FloatArray, FloatArray]],
    arc_lo: FloatArray,
    arc_hi: FloatArray,
    arc_ok: BoolArray,
    slack: float,
) -> BoolArray:
    """Rows where some line with its direction in the arcs meets every segment (closed;
    offsets compared with ``slack``). Exact: for a direction the lines meeting a segment
    are an interval of offsets between its ends' offsets, and the directions where all
    the intervals overlap form closed sets whose ends are directions of lines through
    ends of two different segments, or the arcs' ends; those are the directions tested."""
    # ends first (2k, n, 2), and below (pair of ends, n) and one segment at a time: whole
    # contiguous planes, several times faster than strided views of (n, ...) arrays
    pts = np.stack([x for seg in segments for x in seg])
    i, j = np.triu_indices(len(pts), k=1)
    # an overlap can only begin or end where one segment's end meets another's bound
    i, j = i[i // 2 != j // 2], j[i // 2 != j // 2]
    d = pts[j] - pts[i]
    ang = np.arctan2(d[..., 1], d[..., 0])
    cand = [np.where(arc_ok, arc_lo, np.nan), np.where(arc_ok, arc_hi, np.nan)]
    # directions psi and psi + pi give the same lines (offsets change sign), so each line
    # through two ends is tested at its one direction, modulo pi, at or above the arc's
    # start
    found = np.full(ang.shape, np.nan)
    for k in range(arc_lo.shape[1]):
        sel = np.flatnonzero(arc_ok[:, k])  # (a float modulo is costly: only where used)
        lo, hi = arc_lo[sel, k], arc_hi[sel, k]
        u = lo + (ang[:, sel] - lo) % math.pi
        inside = (u <= hi + 1e-12) & np.isnan(found[:, sel])
        found[:, sel] = np.where(inside, np.minimum(u, hi), found[:, sel])
    cand.append(found.T)
    psi = np.concatenate(cand, axis=1)  # (n, K)
    s, c = np.sin(psi), np.cos(psi)
    lo_all = hi_all = None
    for m in range(len(segments)):
        start, end = pts[2 * m], pts[2 * m + 1]
        o0 = -s * start[:, 0:1] + c * start[:, 1:2]
        o1 = -s * end[:, 0:1] + c * end[:, 1:2]
        seg_lo, seg_hi = np.minimum(o0, o1), np.maximum(o0, o1)
        lo_all = seg_lo if lo_all is None else np.maximum(lo_all, seg_lo)
        hi_all = seg_hi if hi_all is None else np.minimum(hi_all, seg_hi)
    assert lo_all is not None and hi_all is not None
    return np.asarray((np.isfinite(psi) & (hi_all >= lo_all - slack)).any(axis=1))
