"""The accessible search of many pair problems at once.

This is ``pair_solver``'s search with accessibility, done for every blocked pair of a plan
together: the same candidate directions (see ``planner.directions`` for why they contain
the optima), the same exact evaluation of ``planner.lines``, the same choice. Only the
bookkeeping differs: contact pairs are rows of arrays, each evaluated against its own
relevant edges and vertices, so the cost is a handful of array operations per plan rather
than per pair.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from planner.directions import width_active
from planner.geometry import FloatArray, wrap_pi
from planner.lines import Blockers, ContactPiece, ContactRows, evaluate_rows
from planner.opening import chord_directions, chord_offset_minima
from planner.pair_solver import (
    AxisChoice,
    PairProblem,
    arcs_psi,
    better_delta,
    better_phi,
    leaving_vertex_contacts,
)
from planner.ranked_rows import first_per_group
from planner.relevance import edge_rows, near_matrix, vertex_rows

__all__ = ["search_accessible", "PiecePairs", "piece_pairs", "relevant_blockers"]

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
    return PiecePairs(owner, pa, pb, arcs_of, sign, nu, gamma)


def relevant_blockers(
    pp: PiecePairs, blockers: Blockers, slack: float
) -> tuple[list[IntArray], list[IntArray]]:
    """Per row, the vertices that can bound its grips (exact) and the edges that can block
    them (those some line of its grips meets), as index arrays into ``blockers``."""
    verts: list[IntArray] = [np.zeros(0, dtype=np.int64)] * len(pp)
    edges: list[IntArray] = [np.zeros(0, dtype=np.int64)] * len(pp)
    n_v, n_e = len(blockers.vertex), len(blockers.edge_start)
    step = max(1, _CELLS // max(n_v, n_e, 1))
    for s in range(0, len(pp), step):
        rows = np.arange(s, min(len(pp), s + step))
        ends = (pp.a.start[rows], pp.a.end[rows], pp.b.start[rows], pp.b.end[rows])
        arcs = (pp.arc_lo[rows], pp.arc_hi[rows], pp.arc_ok[rows])
        for kind, out in (("vertex", verts), ("edge", edges)):
            x0 = blockers.vertex if kind == "vertex" else blockers.edge_start
            x1 = blockers.vertex if kind == "vertex" else blockers.edge_end
            gi, k = np.nonzero(near_matrix(x0, x1, *ends, *arcs, slack=slack))
            r = rows[gi]
            args = (pp.a.start[r], pp.a.end[r], pp.b.start[r], pp.b.end[r])
            r_arcs = (pp.arc_lo[r], pp.arc_hi[r], pp.arc_ok[r])
            if kind == "vertex":
                keep = vertex_rows(x0[k], *args, *r_arcs, pp.sign[r].astype(np.float64))
            else:
                keep = edge_rows(x0[k], x1[k], *args, *r_arcs)
            r, k = r[keep], k[keep]
            split = np.searchsorted(r, rows, side="left")
            for row, part in zip(rows.tolist(), np.split(k, split[1:]), strict=True):
                out[row] = part
    return verts, edges


def padded(lists: list[IntArray], rows: IntArray) -> IntArray:
    """``lists[rows]`` as a matrix, -1 where a list is shorter than the longest."""
    width = max((len(lists[r]) for r in rows.tolist()), default=0)
    out = np.full((len(rows), width), -1, dtype=np.int64)
    for i, r in enumerate(rows.tolist()):
        out[i, : len(lists[r])] = lists[r]
    return out


def _candidates(
    pp: PiecePairs,
    rows: IntArray,
    vert_idx: IntArray,
    vertices: FloatArray,
    com: FloatArray,
    min_width: float,
    max_width: float,
) -> FloatArray:
    """Candidate force directions ``(G, K)`` of ``rows`` (NaN: none), as in
    ``pair_solver._candidates`` with the relevant vertices ``vert_idx`` as extra points."""
    g = len(rows)
    a, b = pp.a.take(rows), pp.b.take(rows)
    extra = np.where((vert_idx >= 0)[..., None], vertices[np.maximum(vert_idx, 0)], np.nan)
    fixed = np.stack([a.start, b.start, np.broadcast_to(com, (g, 2)), a.end, b.end], axis=1)
    points = np.concatenate([fixed, extra], axis=1)  # (G, m, 2)
    nu = pp.nu[rows][:, None]
    lo, hi, ok = pp.arc_lo[rows], pp.arc_hi[rows], pp.arc_ok[rows]
    cols = [np.where(ok, lo, np.nan), np.where(ok, hi, np.nan), nu + pp.gamma[rows][:, None]]
    i, j = np.triu_indices(points.shape[1], k=1)
    d = points[:, j] - points[:, i]
    with np.errstate(invalid="ignore"):
        ang = np.where(np.hypot(d[..., 0], d[..., 1]) > 0, np.arctan2(d[..., 1], d[..., 0]), np.nan)
    cols += [ang, ang + math.pi]
    active = np.flatnonzero(width_active(a, b, min_width, max_width))
    if len(active):
        sub_a, sub_b = a.take(active), b.take(active)
        sign = pp.sign[rows][active]
        # padding points stand at the com for the root finder; their roots are dropped
        pts = np.where(np.isnan(points[active]), com, points[active])
        pad = np.repeat(np.isnan(points[active, :, 0]), 4, axis=1)
        for w in (max_width, min_width):
            full = np.full((g, 4 * points.shape[1] + 4 * lo.shape[1]), np.nan)
            found = chord_directions(pts, sub_a, sub_b, sign, w)
            minima = chord_offset_minima(
                lo[active], hi[active], ok[active], sub_a, sub_b, com, sign, w
            )
            full[active] = np.concatenate([np.where(pad, np.nan, found), minima], axis=1)
            cols.append(full)
    theta = wrap_pi(np.concatenate(cols, axis=1) - nu)
    rel_lo, rel_hi = lo - nu, hi - nu
    keep = np.zeros(theta.shape, dtype=bool)
    for k in range(lo.shape[1]):
        keep |= (
            ok[:, k : k + 1]
            & (theta >= rel_lo[:, k : k + 1] - 1e-12)
            & (theta <= rel_hi[:, k : k + 1] + 1e-12)
        )
    # clamp the slack-admitted directions onto the arcs so friction holds exactly
    for k in range(lo.shape[1]):
        lo_t, hi_t = rel_lo[:, k : k + 1], rel_hi[:, k : k + 1]
        near = ok[:, k : k + 1] & (theta >= lo_t - 1e-12) & (theta <= hi_t + 1e-12)
        theta = np.where(near, np.clip(theta, lo_t, hi_t), theta)
    return np.where(keep, theta, np.nan)


def search_accessible(
    probs: list[PairProblem],
) -> list[tuple[AxisChoice | None, AxisChoice | None]]:
    """``pair_solver``'s accessible search (least phi, least delta) for every problem.

    All problems must share their blockers, com, tolerance and opening bounds.
    """
    out: list[tuple[AxisChoice | None, AxisChoice | None]] = [(None, None)] * len(probs)
    if not probs:
        return out
    first = probs[0]
    blockers, com, tol = first.blockers, first.com, first.tol
    pp = piece_pairs(probs)
    if not len(pp):
        return out
    verts, edges = relevant_blockers(pp, blockers, slack=10.0 * tol)
    rows_psi, rows_c, rows_phi, rows_pp = [], [], [], []
    # group rows by their count of relevant vertices, so padding stays small
    size = np.array([len(v) for v in verts])
    bucket = np.where(size == 0, 0, 2 ** np.ceil(np.log2(np.maximum(size, 1))).astype(np.int64))
    for bsize in np.unique(bucket).tolist():
        group = np.flatnonzero(bucket == bsize)
        n_cand = 3 + 2 * pp.arc_lo.shape[1] + (5 + bsize) * (4 + bsize) + 8 * (5 + bsize + 4)
        width = 1 + max(1, bsize) + int(max((len(edges[r]) for r in group), default=0))
        step = max(1, _CELLS // (n_cand * width))
        for s in range(0, len(group), step):
            rows = group[s : s + step]
            v_idx = padded(verts, rows)
            theta = _candidates(
                pp, rows, v_idx, blockers.vertex, com, first.min_width, first.max_width
            )
            gi, ci = np.nonzero(np.isfinite(theta))
            r = rows[gi]
            th = theta[gi, ci]
            psi = th + pp.nu[r]
            e_idx = padded(edges, rows)
            ev = evaluate_rows(
                psi,
                pp.a.take(r),
                pp.b.take(r),
                sign=pp.sign[r],
                min_width=first.min_width,
                max_width=first.max_width,
                com=com,
                tol=tol,
                blockers=blockers.for_rows(e_idx[gi], v_idx[gi]),
            )
            phi = np.abs(th - pp.gamma[r])
            rows_psi.append(psi[ev.ok])
            rows_c.append(ev.c_best[ev.ok])
            rows_phi.append(phi[ev.ok])
            rows_pp.append(r[ev.ok])
    psi = np.concatenate(rows_psi)
    c = np.concatenate(rows_c)
    phi = np.concatenate(rows_phi)
    row_pp = np.concatenate(rows_pp)
    theta = wrap_pi(psi - pp.nu[row_pp])
    delta = np.abs(c)
    ok = np.ones(len(psi), dtype=bool)
    by_phi = first_per_group(row_pp, ok, (theta, delta, np.round(phi / 1e-12)))
    by_delta = first_per_group(row_pp, ok, (theta, phi, np.round(delta / max(tol, 1e-300))))

    def choice(row: int) -> AxisChoice:
        k = int(row_pp[row])
        return AxisChoice(
            float(psi[row]), float(c[row]), float(phi[row]), pp.pieces_a[k], pp.pieces_b[k]
        )

    acc_phi: list[AxisChoice | None] = [None] * len(probs)
    acc_delta: list[AxisChoice | None] = [None] * len(probs)
    for k in range(len(pp)):
        i = int(pp.owner[k])
        if k in by_phi:
            acc_phi[i] = better_phi(acc_phi[i], choice(by_phi[k]))
        if k in by_delta:
            acc_delta[i] = better_delta(acc_delta[i], choice(by_delta[k]), tol)
    return [(acc_phi[i], acc_delta[i]) for i in range(len(probs))]
