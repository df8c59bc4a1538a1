"""Pieces of a pair's arcs of force directions that hold no accessible axis, and a lower
bound on the delta of the accessible axes of the other pieces.

A cheap, sound certificate that lets the accessible search skip candidate directions
without evaluating them. It rests on one fact: take a run of consecutive ring edges each of
which, on every line of the pair with a direction in the piece, is crossed behind p or
ahead of q (in expand mode: between them). A line whose offset lies strictly between the
run's least and greatest offset has run points on both of its sides, so the run crosses it
(through an edge, through a vertex or along a stretch of the line), and at that crossing
the line enters the material, on the jaw path: it is blocked.

An edge's order against a contact piece along the lines meeting both cannot change while
the direction stays off the arc of directions of the differences of their points (see
``_Order``). Over a closed piece of directions the offsets are bounded with sinusoid
bounds, so the runs' open offset intervals hold for every direction in it; where they cover
every offset at which a line of the piece meets both contact pieces, the piece holds no
accessible axis, and otherwise the free offset nearest the com bounds the delta of those
it holds. Margins of a few ``tol`` keep both on the safe side of the exact evaluation's
touching rules.

The arcs are split in a few rounds: pieces that are not certified are halved, down to
``FINEST`` pieces per arc (docs/grip-model.md). The search asks only for the pieces that
hold a candidate direction, and a piece holding one is settled without halving it again.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from planner.geometry import FloatArray, difference_arc, segment_distance, take_rows
from planner.intervals import intervals_by_row, nearest_free
from planner.lines import BoolArray

__all__ = ["FINEST", "PairGeometry", "bound_at", "piece_bounds", "wanted_pieces"]

IntArray = npt.NDArray[np.int64]

FIRST = 4  # pieces per arc in the first round
FINEST = 64  # pieces per arc in the last round
_MARGIN_TOLS = 4.0  # safety margin, in units of the touching slack
_CELLS = 500_000  # (piece x edge) cells per array operation
_ANGLE_MARGIN_RAD = 1e-7  # well above the rounding of the cosine test below


class PairGeometry:
    """The rows' contact pieces, arcs and relevant edges, as arrays.

    ``a_start``.. ``(G, 2)`` piece ends; ``sign`` ``(G,)`` +1 squeeze, -1 expand;
    ``arc_lo``, ``arc_hi``, ``arc_ok`` ``(G, A)`` force-direction arcs (radians);
    ``edges`` ``(G, M)`` relevant edge indices (-1 pads, ascending) with the pieces' own
    edges ``own_a``, ``own_b`` ``(G,)`` (-1 for a vertex contact).
    """

    def __init__(
        self,
        a_start: FloatArray,
        a_end: FloatArray,
        b_start: FloatArray,
        b_end: FloatArray,
        sign: IntArray,
        arc_lo: FloatArray,
        arc_hi: FloatArray,
        arc_ok: BoolArray,
        edges: IntArray,
        own_a: IntArray,
        own_b: IntArray,
    ) -> None:
        self.a = np.stack([a_start, a_end], axis=1)  # (G, 2, 2)
        self.b = np.stack([b_start, b_end], axis=1)
        self.sign = sign
        self.arc_lo, self.arc_hi, self.arc_ok = arc_lo, arc_hi, arc_ok
        self.edges = np.where((edges == own_a[:, None]) | (edges == own_b[:, None]), -1, edges)

    def take(self, rows: slice | IntArray) -> PairGeometry:
        """The geometry of some rows (own edges already masked)."""
        out = object.__new__(PairGeometry)
        out.a, out.b, out.sign = self.a[rows], self.b[rows], self.sign[rows]
        out.arc_lo, out.arc_hi = self.arc_lo[rows], self.arc_hi[rows]
        out.arc_ok, out.edges = self.arc_ok[rows], self.edges[rows]
        return out


def _offset_bounds(
    pts: FloatArray, u: FloatArray, n: FloatArray, ch: FloatArray, sh: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Bounds of the offset of points ``(..., 2)`` (relative to the com) over a piece of
    directions with middle frame ``u``, ``n`` and half-width h (``ch``, ``sh``: its cosine
    and sine)."""
    t = pts[..., 0] * u[..., 0] + pts[..., 1] * u[..., 1]
    c = pts[..., 0] * n[..., 0] + pts[..., 1] * n[..., 1]
    # c(mid + d) = c cos d - t sin d for |d| <= h
    c_hi = np.maximum(c, c * ch) + np.abs(t) * sh
    c_lo = np.minimum(c, c * ch) - np.abs(t) * sh
    return c_lo, c_hi


def _runs(
    flagged: BoolArray,
    linked: BoolArray,
    s_lo: FloatArray,
    s_hi: FloatArray,
) -> tuple[IntArray, FloatArray, FloatArray]:
    """Maximal runs of flagged, linked edges per row of ``(N, M)`` matrices: the row and
    the least upper / greatest lower offset bound of each run."""
    n, m = flagged.shape
    cont = flagged[:, :-1] & flagged[:, 1:] & linked
    starts = flagged.copy()
    starts[:, 1:] &= ~cont
    flat = np.flatnonzero(flagged.ravel())
    if not len(flat):
        return np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0)
    first = np.flatnonzero(starts.ravel()[flat])
    run_lo = np.minimum.reduceat(s_lo.ravel()[flat], first)
    run_hi = np.maximum.reduceat(s_hi.ravel()[flat], first)
    return flat[first] // m, run_lo, run_hi


@dataclass(frozen=True, slots=True)
class _Arc:
    """Per (row, edge): farther from the piece than the margin; the wrong-order arc's
    middle and half-width (with their cosines and sines)."""

    far: BoolArray
    cos_mid: FloatArray
    sin_mid: FloatArray
    cos_half: FloatArray
    sin_half: FloatArray
    half: FloatArray


class _Order:
    """For each row's relevant edges, against each contact piece: is the edge farther
    from the piece than the margin, and the arc ``mid +- half`` of axis directions along
    which a line meeting both would cross the edge on the wrong side of the contact.

    The differences ``x - y`` of edge points and piece points form a parallelogram that
    misses the origin when the two are apart; a line with direction u meets both with the
    edge ahead of the piece exactly when u points along one of them, so the edge is ahead
    (behind) on every line meeting both for every direction outside the arc of
    ``y - x`` (``x - y``), and the order cannot flip inside a piece of directions that
    misses that arc.
    """

    def __init__(self, geo: PairGeometry, walls: _Walls) -> None:
        e = geo.edges
        valid = e >= 0
        x = [
            np.where(valid[..., None], w[np.maximum(e, 0)], np.nan)
            for w in (walls.start, walls.end)
        ]
        margin = _MARGIN_TOLS * walls.tol
        # before a: wrong when the edge comes after a, along x - y
        self.arc_a = self._arc(x, geo.a, +1.0, margin)
        # after b: wrong when the edge comes before b, along y - x
        self.arc_b = self._arc(x, geo.b, -1.0, margin)

    @staticmethod
    def _arc(x: list[FloatArray], piece: FloatArray, sign: float, margin: float) -> _Arc:
        y0, y1 = piece[:, None, 0, :], piece[:, None, 1, :]
        far = np.asarray(segment_distance(x[0], x[1], y0, y1) > margin)
        mid, half = difference_arc(x[0], x[1], y0, y1, sign)
        return _Arc(far, np.cos(mid), np.sin(mid), np.cos(half), np.sin(half), half)


def _certify(
    geo: PairGeometry,
    order: _Order,
    g: IntArray,
    psi0: FloatArray,
    psi1: FloatArray,
    walls: _Walls,
) -> FloatArray:
    """For each piece (row ``g``, directions ``[psi0, psi1]``): the least ``|c|`` of an
    offset that no run certifies blocked (a lower bound on the delta of its accessible
    axes), inf when there is none (the piece is certified blocked)."""
    mid = 0.5 * (psi0 + psi1)
    h = 0.5 * (psi1 - psi0)
    u = np.stack([np.cos(mid), np.sin(mid)], axis=-1)[:, None, :]  # (N, 1, 2)
    nrm = np.stack([-u[..., 1], u[..., 0]], axis=-1)
    ch, sh = np.cos(h)[:, None], np.sin(h)[:, None]
    margin = _MARGIN_TOLS * walls.tol
    a, b = take_rows(geo.a, g) - walls.com, take_rows(geo.b, g) - walls.com
    a_lo, a_hi = _offset_bounds(a, u, nrm, ch, sh)
    b_lo, b_hi = _offset_bounds(b, u, nrm, ch, sh)
    # every offset where some line of the piece meets both contact pieces
    lo = np.maximum(a_lo.min(axis=1), b_lo.min(axis=1)) - margin
    hi = np.minimum(a_hi.max(axis=1), b_hi.max(axis=1)) + margin

    e = take_rows(geo.edges, g)  # (N, M)
    valid = e >= 0
    e_any = np.maximum(e, 0)
    e0 = np.where(valid[..., None], take_rows(walls.start, e_any), np.nan) - walls.com
    e1 = np.where(valid[..., None], take_rows(walls.end, e_any), np.nan) - walls.com
    lo0, hi0 = _offset_bounds(e0, u, nrm, ch, sh)
    lo1, hi1 = _offset_bounds(e1, u, nrm, ch, sh)
    # a run's blocked offsets: above every point's greatest, below every point's least
    s_lo = np.minimum(hi0, hi1) + margin
    s_hi = np.maximum(lo0, lo1) - margin
    # the edge's order against each piece holds on every line of the piece of directions
    # when the piece stays off the wrong-order arc: |mid - arc mid| > h + arc half-width,
    # compared through cosines (the margin keeps rounding below it)
    hh = h[:, None] + _ANGLE_MARGIN_RAD
    c_hh, s_hh = np.cos(hh), np.sin(hh)
    c_mid, s_mid = np.cos(mid)[:, None], np.sin(mid)[:, None]
    before, after = valid.copy(), valid.copy()
    for ok, arc in ((before, order.arc_a), (after, order.arc_b)):
        cos_off = c_mid * take_rows(arc.cos_mid, g) + s_mid * take_rows(arc.sin_mid, g)
        cos_reach = c_hh * take_rows(arc.cos_half, g) - s_hh * take_rows(arc.sin_half, g)
        ok &= take_rows(arc.far, g) & (take_rows(arc.half, g) + hh < np.pi) & (cos_off < cos_reach)
    n_cells, m = e.shape
    if walls.next_edge is None:
        linked = np.zeros((n_cells, max(m - 1, 0)), dtype=bool)
    else:
        linked = (e[:, 1:] >= 0) & (e[:, 1:] == walls.next_edge[np.maximum(e[:, :-1], 0)])
    squeeze = (geo.sign[g] > 0)[:, None]
    # squeeze: a run may mix edges behind p and ahead of q; expand: between them
    flagged = np.where(squeeze, before | after, before & after)
    r, run_lo, run_hi = _runs(flagged, linked, s_lo, s_hi)
    keep = run_lo < run_hi
    ilo, ihi = intervals_by_row(n_cells, r[keep], run_lo[keep], run_hi[keep])
    free, c_near = nearest_free(lo, hi, hi >= lo, ilo, ihi)
    return np.where(free, np.abs(c_near), np.inf)


class _Walls:
    """The slice's edges (ends, next edge along the ring or None), com and tolerance."""

    def __init__(
        self,
        start: FloatArray,
        end: FloatArray,
        next_edge: IntArray | None,
        com: FloatArray,
        tol: float,
    ) -> None:
        self.start, self.end, self.next_edge = start, end, next_edge
        self.com, self.tol = com, tol


def piece_bounds(
    geo: PairGeometry,
    edge_start: FloatArray,
    edge_end: FloatArray,
    edge_next: IntArray | None,
    com: FloatArray,
    tol: float,
    wanted: IntArray | None = None,
) -> FloatArray:
    """``(G, A, FINEST)``: for piece j of arc k of row g (each arc cut into ``FINEST``
    equal closed pieces), a lower bound on the delta of every accessible axis whose force
    direction lies in it; inf where the piece is certified to hold none.

    ``wanted`` ``(G, A, FINEST)``: the candidates each piece holds (``wanted_pieces``).
    Only pieces holding one are certified, and a piece holding just one is not halved
    further: its bound goes to all its finest pieces. Pieces never looked at are inf.
    """
    walls = _Walls(edge_start, edge_end, edge_next, com, tol)
    # the edge orders hold some tens of numbers per (row, edge): rows in pieces
    step = max(1, _CELLS // (16 * max(1, geo.edges.shape[1])))
    if len(geo.arc_lo) > step:
        return np.concatenate(
            [
                _bounds(geo.take(slice(s, s + step)), walls,
                        None if wanted is None else wanted[s : s + step])
                for s in range(0, len(geo.arc_lo), step)
            ]
        )
    return _bounds(geo, walls, wanted)


def _bounds(geo: PairGeometry, walls: _Walls, wanted: IntArray | None) -> FloatArray:
    order = _Order(geo, walls)
    n_rows, n_arcs = geo.arc_lo.shape
    out = np.zeros((n_rows, n_arcs, FINEST))
    g, k = np.nonzero(geo.arc_ok)
    span = FINEST // FIRST
    g, k = np.repeat(g, FIRST), np.repeat(k, FIRST)
    j = np.tile(np.arange(FIRST) * span, len(g) // FIRST)
    width = (geo.arc_hi - geo.arc_lo) / FINEST
    # wanted pieces counted up to each place, so that a run of pieces is tested at once
    upto = None
    if wanted is not None:
        out[:] = np.inf
        upto = np.concatenate(
            [np.zeros((n_rows, n_arcs, 1), dtype=np.int64), np.cumsum(wanted, axis=2)], axis=2
        )
    while len(g):
        if upto is not None:
            needed = upto[g, k, j + span] > upto[g, k, j]
            g, k, j = g[needed], k[needed], j[needed]
        bound = np.zeros(len(g))
        step = max(1, _CELLS // max(1, geo.edges.shape[1]))
        for s in range(0, len(g), step):
            part = slice(s, s + step)
            w = width[g[part], k[part]]
            psi0 = geo.arc_lo[g[part], k[part]] + j[part] * w
            bound[part] = _certify(geo, order, g[part], psi0, psi0 + span * w, walls)
        # certified pieces are settled, and so are those holding a single candidate
        # (halving it again costs about what testing that candidate does); the others
        # are halved until the finest round
        done = np.isinf(bound) | (span == 1)
        if upto is not None:
            done |= upto[g, k, j + span] - upto[g, k, j] <= 1
        cols = j[done][:, None] + np.arange(span)
        out[g[done][:, None], k[done][:, None], cols] = bound[done][:, None]
        if span == 1:
            break
        span //= 2
        g, k, j = np.repeat(g[~done], 2), np.repeat(k[~done], 2), np.repeat(j[~done], 2)
        j[1::2] += span
    return out


def pieces_of(
    psi: FloatArray, rows: IntArray, geo: PairGeometry
) -> list[tuple[BoolArray, IntArray]]:
    """Per arc k: whether force direction ``psi[i]`` of row ``rows[i]`` lies in it, and
    the piece j it falls in there (a direction on the border of two takes one of them)."""
    out = []
    for k in range(geo.arc_lo.shape[1]):
        lo, hi = geo.arc_lo[rows, k], geo.arc_hi[rows, k]
        within = geo.arc_ok[rows, k] & (psi >= lo - 1e-12) & (psi <= hi + 1e-12)
        with np.errstate(divide="ignore", invalid="ignore"):
            pos = np.where(hi > lo, (psi - lo) / (hi - lo) * FINEST, 0.0)
        j = np.clip(np.floor(np.nan_to_num(pos)), 0, FINEST - 1).astype(np.int64)
        out.append((within, j))
    return out


def wanted_pieces(psi: FloatArray, rows: IntArray, geo: PairGeometry) -> IntArray:
    """``(G, A, FINEST)``: how many of the directions ``psi`` (of ``rows``) each piece
    holds, as ``bound_at`` finds them."""
    n_rows, n_arcs = geo.arc_lo.shape
    cells = [
        (rows[within] * n_arcs + k) * FINEST + j[within]
        for k, (within, j) in enumerate(pieces_of(psi, rows, geo))
    ]
    counts = np.bincount(np.concatenate(cells), minlength=n_rows * n_arcs * FINEST)
    return counts.reshape(n_rows, n_arcs, FINEST)


def bound_at(psi: FloatArray, rows: IntArray, geo: PairGeometry, bounds: FloatArray) -> FloatArray:
    """``piece_bounds`` at force direction ``psi[i]`` of row ``rows[i]`` (0 outside the
    arcs). A direction on the border of two pieces takes one of them: both bounds hold."""
    out = np.zeros(len(psi))
    for k, (within, j) in enumerate(pieces_of(psi, rows, geo)):
        out = np.where(within, np.maximum(out, bounds[rows, k, j]), out)
    return out
