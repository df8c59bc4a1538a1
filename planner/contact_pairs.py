"""The contact pairs of many pair problems, and the blockers each is evaluated against.

Every contact-piece pair of every problem that a jaw can leave (and, in squeeze mode,
that the hull's pockets let out) becomes a row, with its arcs of force directions; each
row gets the vertices that can bound its grips and the edges that may block them.
``access_batch`` searches these rows and ``cones`` reuses them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from planner.geometry import FloatArray, take_rows
from planner.lines import Blockers, BoolArray, ContactPiece, ContactRows
from planner.pair_solver import AxisChoice, PairProblem, arcs_psi, leaving_vertex_contacts
from planner.pockets import can_leave_pockets
from planner.relevance import near_matrix, vertex_rows

__all__ = ["PiecePairs", "Relevance", "padded", "piece_pairs", "relevance", "relevant_blockers"]

IntArray = npt.NDArray[np.int64]

# (row x blocker) cells per array operation: bounds memory to some tens of MB
_CELLS = 1_500_000


class PiecePairs:
    """Contact-piece pairs of many problems as rows, with their arcs of force directions."""

    def __init__(
        self,
        owner: list[int],
        a: list[ContactPiece],
        b: list[ContactPiece],
        arcs: list[list[tuple[float, float]]],
        sign: list[int],
        nu: list[float],
        gamma: list[float],
    ) -> None:
        self.owner = np.asarray(owner, dtype=np.int64)
        self.pieces_a = a
        self.pieces_b = b
        self.a = ContactRows.stack(a)
        self.b = ContactRows.stack(b)
        n_arcs = max((len(x) for x in arcs), default=0)
        self.arc_lo = np.zeros((len(a), n_arcs))
        self.arc_hi = np.zeros((len(a), n_arcs))
        self.arc_ok = np.zeros((len(a), n_arcs), dtype=bool)
        for r, pair_arcs in enumerate(arcs):
            for k, (lo, hi) in enumerate(pair_arcs):
                self.arc_lo[r, k], self.arc_hi[r, k], self.arc_ok[r, k] = lo, hi, True
        self.sign = np.asarray(sign, dtype=np.int64)
        self.nu = np.asarray(nu, dtype=np.float64)
        self.gamma = np.asarray(gamma, dtype=np.float64)

    def __len__(self) -> int:
        return len(self.owner)


def piece_pairs(probs: list[PairProblem]) -> PiecePairs:
    """Every contact pair of every problem that a jaw can leave, in ``_search`` order."""
    owner: list[int] = []
    pa: list[ContactPiece] = []
    pb: list[ContactPiece] = []
    arcs_of: list[list[tuple[float, float]]] = []
    sign: list[int] = []
    nu: list[float] = []
    gamma: list[float] = []
    for i, prob in enumerate(probs):
        arcs = arcs_psi(prob.angles)
        for a in prob.pieces_a:
            for b in prob.pieces_b:
                pair_arcs = leaving_vertex_contacts(prob, a, b, arcs)
                if not pair_arcs:
                    continue
                owner.append(i)
                pa.append(a)
                pb.append(b)
                arcs_of.append(pair_arcs)
                sign.append(prob.sign)
                nu.append(prob.angles.nu_a)
                gamma.append(prob.angles.gamma)
    pp = PiecePairs(owner, pa, pb, arcs_of, sign, nu, gamma)
    pockets = probs[0].pockets if probs else None
    squeeze = np.flatnonzero(pp.sign > 0)
    if pockets is None or not len(squeeze):
        return pp
    keep = np.ones(len(pp), dtype=bool)
    keep[squeeze] = can_leave_pockets(
        pockets,
        pp.a.take(squeeze),
        pp.b.take(squeeze),
        pp.arc_lo[squeeze],
        pp.arc_hi[squeeze],
        pp.arc_ok[squeeze],
        10.0 * probs[0].tol,
    )
    if keep.all():
        return pp
    kept = np.flatnonzero(keep).tolist()
    return PiecePairs(
        [owner[k] for k in kept],
        [pa[k] for k in kept],
        [pb[k] for k in kept],
        [arcs_of[k] for k in kept],
        [sign[k] for k in kept],
        [nu[k] for k in kept],
        [gamma[k] for k in kept],
    )


def relevant_blockers(
    pp: PiecePairs, blockers: Blockers, slack: float
) -> tuple[list[IntArray], list[IntArray]]:
    """Per row, the vertices that can bound its grips (exact: each one adds candidate
    directions) and the edges that may block them (those the cheap test of
    ``near_matrix`` keeps: a superset of the edges some line of its grips meets, which
    costs less to evaluate than to narrow down), as index arrays into ``blockers``."""
    verts: list[IntArray] = [np.zeros(0, dtype=np.int64)] * len(pp)
    edges: list[IntArray] = [np.zeros(0, dtype=np.int64)] * len(pp)
    n_v, n_e = len(blockers.vertex), len(blockers.edge_start)
    step = max(1, _CELLS // max(n_v, n_e, 1))
    for s in range(0, len(pp), step):
        rows = np.arange(s, min(len(pp), s + step))
        ends = _ends(pp, rows)
        arcs = _arcs(pp, rows)
        for kind, out in (("vertex", verts), ("edge", edges)):
            x0 = blockers.vertex if kind == "vertex" else blockers.edge_start
            x1 = blockers.vertex if kind == "vertex" else blockers.edge_end
            gi, k = np.nonzero(near_matrix(x0, x1, *ends, *arcs, slack=slack))
            r = rows[gi]
            if kind == "vertex":
                keep = np.zeros(len(r), dtype=bool)
                # the exact test holds some tens of numbers per cell: smaller pieces
                for c0 in range(0, len(r), _CELLS // 32):
                    c = slice(c0, c0 + _CELLS // 32)
                    rc, kc = r[c], k[c]
                    args = _ends(pp, rc)
                    r_arcs = _arcs(pp, rc)
                    sign = pp.sign[rc].astype(np.float64)
                    keep[c] = vertex_rows(take_rows(x0, kc), *args, *r_arcs, sign)
                r, k = r[keep], k[keep]
            split = np.searchsorted(r, rows, side="left")
            for row, part in zip(rows.tolist(), np.split(k, split[1:]), strict=True):
                out[row] = part
    return verts, edges


@dataclass(frozen=True, slots=True)
class Relevance:
    """The contact pairs of some problems with their relevant blockers (see
    ``relevant_blockers``), shared by the accessible search and the cones."""

    pp: PiecePairs
    verts: list[IntArray]
    edges: list[IntArray]
    rows: dict[tuple[int, int, int], int]  # (problem, id(piece a), id(piece b)) -> row

    def row_of(self, problem: int, choice: AxisChoice) -> int | None:
        """The row of a choice found for ``problem`` (None: not one of its pairs)."""
        return self.rows.get((problem, id(choice.a), id(choice.b)))


def relevance(probs: list[PairProblem]) -> Relevance:
    """The contact pairs of ``probs`` (sharing their blockers) and their relevant blockers."""
    pp = piece_pairs(probs)
    if not len(pp):
        return Relevance(pp, [], [], {})
    verts, edges = relevant_blockers(pp, probs[0].blockers, slack=10.0 * probs[0].tol)
    rows = {(int(pp.owner[k]), id(pp.pieces_a[k]), id(pp.pieces_b[k])): k for k in range(len(pp))}
    return Relevance(pp, verts, edges, rows)


def _ends(
    pp: PiecePairs, rows: IntArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Rows ``rows`` of the contact pieces' ends: a's start and end, b's start and end."""
    a, b = pp.a, pp.b
    return (
        take_rows(a.start, rows),
        take_rows(a.end, rows),
        take_rows(b.start, rows),
        take_rows(b.end, rows),
    )


def _arcs(pp: PiecePairs, rows: IntArray) -> tuple[FloatArray, FloatArray, BoolArray]:
    """Rows ``rows`` of the friction arcs."""
    return take_rows(pp.arc_lo, rows), take_rows(pp.arc_hi, rows), take_rows(pp.arc_ok, rows)


def padded(lists: list[IntArray], rows: IntArray) -> IntArray:
    """``lists[rows]`` as a matrix, -1 where a list is shorter than the longest."""
    width = max((len(lists[r]) for r in rows.tolist()), default=0)
    out = np.full((len(rows), width), -1, dtype=np.int64)
    for i, r in enumerate(rows.tolist()):
        out[i, : len(lists[r])] = lists[r]
    return out
