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

from planner.blocked_arcs import PairGeometry, bound_at, piece_bounds, wanted_pieces
from planner.contact_pairs import PiecePairs, Relevance, padded, relevance
from planner.contact_rows import MAX_WEDGES, wedge_side_directions
from planner.directions import bounds_active, onto_arcs
from planner.geometry import FloatArray, take_rows, wrap_pi
from planner.lines import (
    Blockers,
    BoolArray,
    Evaluation,
    evaluate_rows,
)
from planner.opening import EXTREMA_PER_ARC, chord_directions, chord_offset_extrema
from planner.pair_solver import (
    AxisChoice,
    PairProblem,
    better_delta,
    better_phi,
)
from planner.ranked_rows import first_per_group

__all__ = ["Shared", "evaluate_pairs", "search_accessible"]

IntArray = npt.NDArray[np.int64]

# (row x blocker) cells per array operation. The jaw test holds some 130 bytes of
# temporaries per cell: about 100 MB per planning thread. (1.5 million cells let two
# threads' peaks add up past 1 GB on a 4096-vertex slice, at no gain in speed)
_CELLS = 750_000
# a batch of the accessible search costs about as much in fixed numpy calls as this many
# padded candidates do in arithmetic (measured on stars and gears of 35 to 1024 vertices)
_BATCH_CANDIDATES = 50_000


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
    cols += [ang, ang + math.pi, wedge_side_directions(a, b)]
    binds_both = bounds_active(a, b, min_width, max_width)
    for w, binds in zip((max_width, min_width), binds_both, strict=True):
        active = np.flatnonzero(binds)
        if not len(active):
            continue
        sub_a, sub_b = a.take(active), b.take(active)
        sign = pp.sign[rows][active]
        # padding points stand at the com for the root finder; their roots are dropped
        pts = np.where(np.isnan(points[active]), com, points[active])
        pad = np.repeat(np.isnan(points[active, :, 0]), 4, axis=1)
        full = np.full((g, 4 * points.shape[1] + EXTREMA_PER_ARC * lo.shape[1]), np.nan)
        found = chord_directions(pts, sub_a, sub_b, sign, w)
        stationary = chord_offset_extrema(
            lo[active], hi[active], ok[active], sub_a, sub_b, com, sign, w
        )
        full[active] = np.concatenate([np.where(pad, np.nan, found), stationary], axis=1)
        cols.append(full)
    theta = wrap_pi(np.concatenate(cols, axis=1) - nu)
    return onto_arcs(theta, lo - nu, hi - nu, ok)


class Shared:
    """What every problem of one search (or one set of cones) shares."""

    def __init__(self, prob: PairProblem) -> None:
        self.blockers = prob.blockers
        self.com = prob.com
        self.tol = prob.tol
        self.min_width = prob.min_width
        self.max_width = prob.max_width


def evaluate_pairs(
    sh: Shared,
    pp: PiecePairs,
    r: IntArray,
    psi: FloatArray,
    blockers: Blockers | None,
    queries: FloatArray | None = None,
) -> Evaluation:
    """``lines.evaluate_rows`` of force direction ``psi[i]`` on contact pair ``r[i]``;
    with ``queries`` only their validity is worked out."""
    return evaluate_rows(
        psi,
        pp.a.take(r),
        pp.b.take(r),
        sign=pp.sign[r],
        min_width=sh.min_width,
        max_width=sh.max_width,
        com=sh.com,
        tol=sh.tol,
        blockers=blockers,
        queries=queries,
        queries_only=queries is not None,
    )


def _evaluate(
    sh: Shared,
    pp: PiecePairs,
    rows: IntArray,
    psi: FloatArray,
    e_idx: IntArray,
    v_idx: IntArray,
    gi: IntArray,
    accessible: bool,
) -> tuple[BoolArray, FloatArray]:
    """``(ok, c_best)`` of force direction ``psi[i]`` on pair ``rows[gi[i]]``, in pieces
    that bound memory; ``e_idx``/``v_idx`` are the padded blockers of ``rows``."""
    ok = np.zeros(len(psi), dtype=bool)
    c_best = np.full(len(psi), np.nan)
    width = 1 + e_idx.shape[1] + v_idx.shape[1] if accessible else 1
    step = max(1, _CELLS // width)
    for s in range(0, len(psi), step):
        part = slice(s, s + step)
        r = rows[gi[part]]
        blockers = (
            sh.blockers.for_rows(
                take_rows(e_idx, gi[part]), take_rows(v_idx, gi[part]), origin=sh.com
            )
            if accessible
            else None
        )
        ev = evaluate_pairs(sh, pp, r, psi[part], blockers)
        ok[part], c_best[part] = ev.ok, ev.c_best
    return ok, c_best


def _search_rows(
    sh: Shared, pp: PiecePairs, rows: IntArray, v_idx: IntArray, e_idx: IntArray
) -> tuple[IntArray, FloatArray, FloatArray]:
    """The valid candidates ``(row, theta, c)`` of ``rows`` that can be optimal.

    Candidates are visited best-first, as in ``pair_solver._best``: by phi for the friction
    optimum and by a lower bound on delta (the unconstrained offset nearest the com) for
    the torque optimum; a row stops once its next candidate cannot beat its best.
    """
    # candidates in pieces of the arcs certified to hold no accessible axis need no test
    geo = PairGeometry(
        take_rows(pp.a.start, rows),
        take_rows(pp.a.end, rows),
        take_rows(pp.b.start, rows),
        take_rows(pp.b.end, rows),
        pp.sign[rows],
        take_rows(pp.arc_lo, rows),
        take_rows(pp.arc_hi, rows),
        take_rows(pp.arc_ok, rows),
        e_idx,
        pp.a.edge[rows],
        pp.b.edge[rows],
    )
    theta = _candidates(pp, rows, v_idx, sh.blockers.vertex, sh.com, sh.min_width, sh.max_width)
    psi = theta + pp.nu[rows][:, None]
    gi, ci = np.nonzero(np.isfinite(theta))
    # only the pieces holding a candidate are certified: at 1024 vertices a row has some
    # ten candidates against 128 finest pieces
    psi_c = psi[gi, ci]
    b = sh.blockers
    bounds = piece_bounds(
        geo, b.edge_start, b.edge_end, b.edge_next, sh.com, sh.tol,
        wanted=wanted_pieces(psi_c, gi, geo),
    )
    bound = bound_at(psi_c, gi, geo, bounds)
    skip = np.isinf(bound)
    gi, ci, bound = gi[~skip], ci[~skip], bound[~skip]
    ok0, c0 = _evaluate(sh, pp, rows, psi_c[~skip], e_idx, v_idx, gi, False)
    free = np.zeros(theta.shape, dtype=bool)
    free[gi, ci] = ok0
    phi = np.where(free, np.abs(theta - pp.gamma[rows][:, None]), np.inf)
    # a lower bound on the delta of an accessible axis at each candidate: the unconstrained
    # offset nearest the com, or the piece's bound when that is higher
    lower = np.full(theta.shape, np.inf)
    lower[gi, ci] = np.where(ok0, np.maximum(np.abs(c0), bound), np.inf)
    n_free = free.sum(axis=1)
    by_phi = np.argsort(phi, axis=1, kind="stable")
    by_low = np.argsort(lower, axis=1, kind="stable")
    seen = ~free  # directions invalid without blockers are invalid with them
    ok = np.zeros(theta.shape, dtype=bool)
    c_acc = np.full(theta.shape, np.nan)
    g_all = np.arange(len(rows))
    ptr = 0
    # candidates are taken in batches of 2, 4, 8, ...: a row's optimum is most often among
    # its first few, and a row stops as soon as its next candidate cannot beat its best
    size = 2
    want_phi = n_free > 0
    want_low = n_free > 0
    while want_phi.any() or want_low.any():
        cols = np.arange(ptr, min(ptr + size, theta.shape[1]))
        picks = [by_phi[want_phi][:, cols], by_low[want_low][:, cols]]
        gs = [np.repeat(g_all[want_phi], len(cols)), np.repeat(g_all[want_low], len(cols))]
        g = np.concatenate(gs)
        k = np.concatenate([picks[0].ravel(), picks[1].ravel()])
        new = ~seen[g, k]
        g, k = g[new], k[new]
        flat = np.unique(g * theta.shape[1] + k)
        g, k = flat // theta.shape[1], flat % theta.shape[1]
        o, c = _evaluate(sh, pp, rows, psi[g, k], e_idx, v_idx, g, True)
        seen[g, k], ok[g, k], c_acc[g, k] = True, o, c
        ptr += len(cols)
        size *= 2
        if ptr >= theta.shape[1]:
            break
        # the candidate at ptr bounds every unvisited one in that order
        best_phi = np.where(ok, phi, np.inf).min(axis=1)
        best_delta = np.where(ok, np.abs(c_acc), np.inf).min(axis=1)
        want_phi &= (ptr < n_free) & (phi[g_all, by_phi[:, ptr]] <= best_phi + 1e-12)
        want_low &= (ptr < n_free) & (lower[g_all, by_low[:, ptr]] <= best_delta + sh.tol)
    g, k = np.nonzero(ok)
    return rows[g], theta[g, k], c_acc[g, k]


def _candidate_count(n_vertices: int, n_arcs: int) -> int:
    """The candidate directions of a row with ``n_vertices`` relevant vertices (padded)."""
    m = 5 + n_vertices
    return 3 + 2 * n_arcs + m * (m - 1) + 4 * MAX_WEDGES + 2 * (4 * m + EXTREMA_PER_ARC * n_arcs)


def search_accessible(
    probs: list[PairProblem], known: Relevance | None = None
) -> list[tuple[AxisChoice | None, AxisChoice | None]]:
    """``pair_solver``'s accessible search (least phi, least delta) for every problem.

    All problems must share their blockers, com, tolerance and opening bounds.
    ``known`` is ``relevance(probs)`` when the caller has it already.
    """
    out: list[tuple[AxisChoice | None, AxisChoice | None]] = [(None, None)] * len(probs)
    if not probs:
        return out
    sh = Shared(probs[0])
    rel = known if known is not None else relevance(probs)
    pp, verts, edges = rel.pp, rel.verts, rel.edges
    if not len(pp):
        return out
    found_pp, found_theta, found_c = [], [], []
    # rows grouped by their count of relevant vertices and ordered by their count of
    # edges, so that padding stays small
    n_vert = np.array([len(v) for v in verts])
    n_edge = np.array([len(e) for e in edges])
    bucket = np.where(n_vert == 0, 0, 2 ** np.ceil(np.log2(np.maximum(n_vert, 1))))
    n_arcs = pp.arc_lo.shape[1]
    # the buckets only keep the padding down: where padding every row to the largest one
    # costs less than the batches it spares (7 were 15 % of the 71-vertex star's plan),
    # the search runs as one batch
    sizes, counts = np.unique(bucket, return_counts=True)
    padded_all = len(pp) * _candidate_count(int(sizes[-1]), n_arcs)
    apart = sum(c * _candidate_count(int(b), n_arcs) for b, c in zip(sizes, counts, strict=True))
    if padded_all - apart <= _BATCH_CANDIDATES * (len(sizes) - 1):
        bucket = np.full(len(bucket), sizes[-1])
    for bsize in np.unique(bucket).tolist():
        group = np.flatnonzero(bucket == bsize)
        group = group[np.argsort(n_edge[group], kind="stable")]
        step = max(1, _CELLS // _candidate_count(int(bsize), n_arcs))
        for s in range(0, len(group), step):
            rows = group[s : s + step]
            r, th, c = _search_rows(sh, pp, rows, padded(verts, rows), padded(edges, rows))
            found_pp.append(r)
            found_theta.append(th)
            found_c.append(c)
    row_pp = np.concatenate(found_pp)
    theta = np.concatenate(found_theta)
    c = np.concatenate(found_c)
    psi = theta + pp.nu[row_pp]
    phi = np.abs(theta - pp.gamma[row_pp])
    delta = np.abs(c)
    ok = np.ones(len(psi), dtype=bool)
    # ties in the first key are broken by the second, then by the least theta
    by_phi = first_per_group(row_pp, ok, (theta, delta, np.round(phi / 1e-12)))
    by_delta = first_per_group(row_pp, ok, (theta, phi, np.round(delta / max(sh.tol, 1e-300))))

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
            acc_delta[i] = better_delta(acc_delta[i], choice(by_delta[k]), sh.tol)
    return [(acc_phi[i], acc_delta[i]) for i in range(len(probs))]
