"""The common case for many pairs at once: unconstrained optima and their accessibility.

For every (feature pair, mode) job the unconstrained optimum's candidate directions are
few and fixed (the friction cones' edges, the balanced axis, the lines through two of the
pieces' ends and the com, and the opening-bound events where those can bind), so all jobs
are evaluated together as rows of one array. When both optima of a job turn out
accessible they are the job's answer; the others go on to the accessible search of
``planner.access_batch``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from planner.directions import bounds_active, onto_arcs
from planner.early import PieceTable
from planner.frozen_fill import from_columns
from planner.geometry import FloatArray, take_rows, wrap_pi
from planner.jaw_paths import EdgeIndex, contact_points, surely_clear
from planner.lines import Blockers, ContactPiece, ContactRows, evaluate_rows, free_offsets
from planner.pair_solver import AxisChoice, PairSolution, Unconstrained
from planner.pockets import Pockets, can_leave_pockets
from planner.ranked_rows import first_per_group

__all__ = ["Jobs", "solve_batch"]

IntArray = npt.NDArray[np.int64]
BoolArray = npt.NDArray[np.bool_]

# rows x (edges + vertices) per accessibility chunk: bounds memory to ~50 MB
_CELLS_PER_CHUNK = 1_000_000


@dataclass(frozen=True, slots=True)
class Jobs:
    """Feature pairs, each in one mode, as columns (one row per job). (Columns: a plan has
    up to some 10^5 jobs, and an object per job cost a tenth of the batch's time.)"""

    # each job's two features; their contact pieces are the plan's (``pieces[f]``, and as
    # rows its ``PieceTable``)
    fa: IntArray
    fb: IntArray
    pieces: list[tuple[ContactPiece, ...]]
    sign: IntArray  # +1 squeeze, -1 expand
    nu_a: FloatArray  # feature a's normal (radians)
    gamma: FloatArray  # the balanced axis, relative to nu_a
    # friction arcs in theta (relative to nu_a), (J, 3) lo/hi and validity (early.arc_rows)
    arcs: tuple[FloatArray, FloatArray, BoolArray]
    # both features lie on the convex hull of the whole slice: a squeeze jaw leaving
    # a hull edge outward never meets material again, so accessibility holds
    on_hull: BoolArray
    # a feature of a hole (or of an island inside a hole): in squeeze mode a jaw can never
    # reach it, since any ray into a bounded hole leaves it into the material
    enclosed: BoolArray

    def __len__(self) -> int:
        return len(self.fa)

    def take(self, rows: slice) -> Jobs:
        return Jobs(
            self.fa[rows],
            self.fb[rows],
            self.pieces,
            self.sign[rows],
            self.nu_a[rows],
            self.gamma[rows],
            (self.arcs[0][rows], self.arcs[1][rows], self.arcs[2][rows]),
            self.on_hull[rows],
            self.enclosed[rows],
        )


# the answer of every job without a grip, one per reason: frozen, so shared (most jobs of
# a finely tessellated slice end so, and building 100k equal objects costs 0.2 s)
_NO_GRIP = {
    reason: PairSolution(None, None, False, False, reason, ())
    for reason in ("epsilon", "friction", "opening", "accessibility")
}

# jobs per batch: bounds the memory of the (jobs x candidates) arrays to ~100 MB
_JOBS_PER_BATCH = 4096


def solve_batch(
    jobs: Jobs,
    *,
    min_width: float,
    max_width: float,
    com: FloatArray,
    tol: float,
    blockers: Blockers,
    piece_table: PieceTable,
    index: EdgeIndex | None = None,
    pockets: Pockets | None = None,
) -> list[PairSolution | Unconstrained]:
    """Per job its solution, or its unconstrained optima when one of them is blocked.

    ``piece_table`` holds the jobs' pieces as rows;
    ``index`` (the edges in a spatial index) lets clear jaw paths skip the exact test;
    ``pockets`` settles squeeze jobs whose contacts cannot leave their pockets.
    """
    out: list[PairSolution | Unconstrained | None] = []
    for start in range(0, len(jobs), _JOBS_PER_BATCH):
        out += _solve_some(
            jobs.take(slice(start, start + _JOBS_PER_BATCH)),
            min_width=min_width,
            max_width=max_width,
            com=com,
            tol=tol,
            blockers=blockers,
            piece_table=piece_table,
            index=index,
            pockets=pockets,
        )
    solved = [x for x in out if x is not None]
    if len(solved) != len(out):  # never: every job is settled or handed over
        raise AssertionError("a job was left unsolved")
    return solved


def _solve_some(
    jobs: Jobs,
    *,
    min_width: float,
    max_width: float,
    com: FloatArray,
    tol: float,
    blockers: Blockers,
    piece_table: PieceTable,
    index: EdgeIndex | None,
    pockets: Pockets | None,
) -> list[PairSolution | Unconstrained | None]:
    out: list[PairSolution | Unconstrained | None] = [None] * len(jobs)
    if not jobs:
        return out
    arc_lo, arc_hi, arc_ok = jobs.arcs
    # every job's piece pairs, job by job: (piece of a, piece of b) in row-major order
    no_piece = (piece_table.count[jobs.fa] == 0) | (piece_table.count[jobs.fb] == 0)
    for j in np.flatnonzero(no_piece).tolist():
        out[j] = _NO_GRIP["epsilon"]
    job_idx, row_a, row_b = piece_table.pairs(jobs.fa, jobs.fb)
    if not len(job_idx):
        return out
    pp_job = job_idx.tolist()
    # each piece pair's pieces within their features, for the axes it is chosen for
    local_a = row_a - piece_table.first[jobs.fa][job_idx]
    local_b = row_b - piece_table.first[jobs.fb][job_idx]
    rows_a = piece_table.rows.take(row_a)
    rows_b = piece_table.rows.take(row_b)
    nu = jobs.nu_a[job_idx]
    gamma = jobs.gamma[job_idx]
    sign = jobs.sign[job_idx]

    # rows no chord of which meets the opening bounds hold no grip: the bounds' events,
    # the costliest candidates, cannot change that (nor, with the pieces' ends' lines and
    # the cones' edges still tried, whether the reason is "opening" or "friction")
    stroke = max_width if math.isfinite(max_width) else 1.0
    active = bounds_active(rows_a, rows_b, min_width, max_width, 1e-6 * stroke + 1e3 * tol)
    psi = _candidate_psi(
        rows_a,
        rows_b,
        com,
        nu,
        gamma,
        take_rows(arc_lo, job_idx),
        take_rows(arc_hi, job_idx),
        take_rows(arc_ok, job_idx),
        sign=sign,
        active=active,
        min_width=min_width,
        max_width=max_width,
    )
    # most candidates fall outside the friction arcs (NaN): keep only the finite ones,
    # in their order, so that the evaluation grid stays narrow
    finite = np.isfinite(psi)
    order = np.argsort(~finite, axis=1, kind="stable")[:, : max(1, int(finite.sum(axis=1).max()))]
    psi = np.take_along_axis(psi, order, axis=1)
    n_pp, k = psi.shape
    flat_pp = np.repeat(np.arange(n_pp), k)
    ok_grid, c_grid = free_offsets(
        psi, rows_a, rows_b, sign=sign, min_width=min_width, max_width=max_width, com=com, tol=tol
    )
    ok, c_best = ok_grid.ravel(), c_grid.ravel()
    phi = np.abs(wrap_pi(psi - nu[:, None]) - gamma[:, None]).ravel()
    delta = np.abs(c_best)
    row_job = job_idx[flat_pp]
    best_phi = first_per_group(row_job, ok, (delta, np.round(phi / 1e-12)))
    best_delta = first_per_group(row_job, ok, (phi, np.round(delta / max(tol, 1e-300))))

    settled = [j for j in best_phi if j in best_delta]
    unsettled = sorted(set(pp_job) - set(settled))
    if unsettled:
        # no unconstrained grip: "opening" if one exists without the opening bounds
        # (lines through two pieces' ends or the cones' edges suffice to find one)
        lost = np.flatnonzero(np.isin(job_idx, unsettled))
        ok_free, _ = free_offsets(
            psi[lost],
            rows_a.take(lost),
            rows_b.take(lost),
            sign=sign[lost],
            min_width=0.0,
            max_width=math.inf,
            com=com,
            tol=tol,
        )
        opening = set(job_idx[lost][ok_free.any(axis=1)].tolist())
        for j in unsettled:
            reason = "opening" if j in opening else "friction"
            out[j] = _NO_GRIP[reason]
    if not settled:
        return out
    squeezes = (jobs.sign > 0).tolist()
    enclosed = jobs.enclosed.tolist()
    blocked_for_sure = {j for j in settled if enclosed[j] and squeezes[j]}
    if pockets is not None:
        # squeeze jobs none of whose contact pairs the pockets let out (planner.pockets)
        squeeze = [j for j in settled if squeezes[j] and j not in blocked_for_sure]
        rows = np.flatnonzero(np.isin(job_idx, squeeze))
        if len(rows):
            shift = nu[rows][:, None]
            free_rows = can_leave_pockets(
                pockets,
                rows_a.take(rows),
                rows_b.take(rows),
                take_rows(arc_lo, job_idx[rows]) + shift,
                take_rows(arc_hi, job_idx[rows]) + shift,
                take_rows(arc_ok, job_idx[rows]),
                10.0 * tol,
            )
            can_leave = set(job_idx[rows[free_rows]].tolist())
            blocked_for_sure |= {j for j in squeeze if j not in can_leave}
    for j in blocked_for_sure:
        out[j] = _NO_GRIP["accessibility"]
    settled = [j for j in settled if j not in blocked_for_sure]
    if not settled:
        return out
    # accessibility of both optima of every settled job, in chunks
    check_rows = np.array([best_phi[j] for j in settled] + [best_delta[j] for j in settled])
    pp_of_row = flat_pp[check_rows]
    hull = (jobs.on_hull & (jobs.sign > 0))[job_idx[pp_of_row]]
    free = hull.copy()
    rest = np.flatnonzero(~hull)
    if len(rest) and index is not None:
        # paths that meet no edge at all are clear; only the others need the exact test
        r, pr = check_rows[rest], pp_of_row[rest]
        psi_r, c_r = psi.ravel()[r], c_best[r]
        p = contact_points(psi_r, c_r, rows_a.take(pr), com)
        q = contact_points(psi_r, c_r, rows_b.take(pr), com)
        # an expand path can also lie in the material from end to end, leaving both
        # contacts at corner wedges and meeting no edge: such axes take the exact test (a
        # squeeze ray that enters the material must leave it again, through an edge)
        inner = _at_wedge(p, rows_a, pr, tol) & _at_wedge(q, rows_b, pr, tol)
        inner &= sign[pr] < 0
        free[rest] = surely_clear(index, p, q, psi_r, sign[pr]) & ~inner
    to_check = np.flatnonzero(~free)
    width = len(blockers.edge_start) + len(blockers.vertex)
    step = max(1, _CELLS_PER_CHUNK // max(width, 1))
    for s in range(0, len(to_check), step):
        sel = to_check[s : s + step]
        r = check_rows[sel]
        pr = pp_of_row[sel]
        e2 = evaluate_rows(
            psi.ravel()[r],
            rows_a.take(pr),
            rows_b.take(pr),
            sign=sign[pr],
            min_width=min_width,
            max_width=max_width,
            com=com,
            tol=tol,
            blockers=blockers,
            queries=c_best[r][:, None],
            queries_only=True,
        )
        free[sel] = e2.query_free[:, 0]
    # both optima of every settled job, as columns (check_rows: best phi, then best delta)
    n = len(settled)
    pp = flat_pp[check_rows]
    jobs_twice = settled + settled
    fa, fb = jobs.fa.take(jobs_twice).tolist(), jobs.fb.take(jobs_twice).tolist()
    piece_a = [jobs.pieces[f][k] for f, k in zip(fa, local_a.take(pp).tolist(), strict=True)]
    piece_b = [jobs.pieces[f][k] for f, k in zip(fb, local_b.take(pp).tolist(), strict=True)]
    choices = from_columns(
        AxisChoice,
        zip(
            psi.ravel().take(check_rows).tolist(),
            c_best.take(check_rows).tolist(),
            phi.take(check_rows).tolist(),
            piece_a,
            piece_b,
            strict=True,
        ),
    )
    free_of = free.tolist()
    for i, j in enumerate(settled):
        if free_of[i] and free_of[n + i]:
            # no cones without a perturbation, so no arcs are needed
            out[j] = PairSolution(choices[i], choices[n + i], False, False, None, ())
        else:  # a blocked optimum: the full search decides, starting from these
            out[j] = Unconstrained(choices[i], choices[n + i], free_of[i], free_of[n + i])
    return out


def _at_wedge(
    point: FloatArray, rows: ContactRows, idx: IntArray, tol: float
) -> npt.NDArray[np.bool_]:
    """Whether each contact ``point[i]`` lies at a corner wedge of piece ``idx[i]``."""
    ends = take_rows(rows.wedge, idx)  # (n, MAX_WEDGES, 4), NaN where none
    gap = np.hypot(ends[..., 0] - point[:, None, 0], ends[..., 1] - point[:, None, 1])
    with np.errstate(invalid="ignore"):
        return np.asarray((gap <= 10.0 * tol).any(axis=1))


def _candidate_psi(
    a: ContactRows,
    b: ContactRows,
    com: FloatArray,
    nu: FloatArray,
    gamma: FloatArray,
    arc_lo: FloatArray,
    arc_hi: FloatArray,
    arc_ok: npt.NDArray[np.bool_],
    *,
    sign: IntArray,
    active: tuple[npt.NDArray[np.bool_], npt.NDArray[np.bool_]],
    min_width: float,
    max_width: float,
) -> FloatArray:
    """Candidate force directions per piece pair ``(P, K)``; NaN outside the cones.

    Rows whose maximum or minimum opening can bind (``active``, as ``bounds_active``
    gives them) also get that bound's events.
    """
    n = len(nu)
    pts = np.stack([a.start, a.end, b.start, b.end, np.broadcast_to(com, (n, 2))], axis=1)
    i, j = np.triu_indices(5, k=1)
    d = pts[:, j] - pts[:, i]
    ang = np.arctan2(d[..., 1], d[..., 0])
    ang = np.where(np.hypot(d[..., 0], d[..., 1]) > 0, ang, np.nan)
    theta = np.concatenate(
        [
            np.where(arc_ok, arc_lo, np.nan),
            np.where(arc_ok, arc_hi, np.nan),
            gamma[:, None],
            wrap_pi(ang - nu[:, None]),
            wrap_pi(ang + math.pi - nu[:, None]),
        ],
        axis=1,
    )
    if active[0].any() or active[1].any():
        from planner.opening import chord_directions, chord_offset_extrema

        extra = []
        for w, binds in zip((max_width, min_width), active, strict=True):
            sub = np.flatnonzero(binds)
            if not (math.isfinite(w) and w > 0 and len(sub)):
                continue
            ra, rb = a.take(sub), b.take(sub)
            cols = np.concatenate(
                [
                    chord_directions(take_rows(pts, sub), ra, rb, sign[sub], w),
                    chord_offset_extrema(
                        take_rows(arc_lo, sub) + nu[sub, None],
                        take_rows(arc_hi, sub) + nu[sub, None],
                        take_rows(arc_ok, sub),
                        ra,
                        rb,
                        com,
                        sign[sub],
                        w,
                    ),
                ],
                axis=1,
            )
            full = np.full((n, cols.shape[1]), np.nan)
            full[sub] = wrap_pi(cols - nu[sub, None])
            extra.append(full)
        if extra:
            theta = np.concatenate([theta, *extra], axis=1)
    return onto_arcs(theta, arc_lo, arc_hi, arc_ok) + nu[:, None]
