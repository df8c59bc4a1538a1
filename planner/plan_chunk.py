"""One chunk of a plan's (pair, mode) entries, from their angles to their grips as columns.

A plan takes its entries in chunks of a bounded size, so that its memory stays bounded
however many pairs pass the friction test; every entry's answer depends on its own pair
alone. In a chunk: the entries settled without a search (``early``), the unconstrained
optima of the others (``batch``), the accessible search of those whose optimum is blocked
(``access_batch``), the cones of every perturbed optimum (``cones``), and the grips'
points and measures (``grip_rows``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from planner.access_batch import search_accessible
from planner.batch import Jobs, solve_batch
from planner.cones import Cone, cones_of
from planner.contact_pairs import Relevance, relevance
from planner.early import early_reasons
from planner.geometry import FloatArray
from planner.grip_rows import GripRows, Solved, grip_rows
from planner.pair_results import AngleTable
from planner.pair_solver import (
    AxisChoice,
    PairProblem,
    PairSolution,
    Unconstrained,
    arcs_psi,
    blocked_solution,
)
from planner.pair_table import REASONS
from planner.plan_context import PlanContext, pair_problem

__all__ = ["FrictionPairs", "ChunkResult", "solve_chunk"]

IntArray = npt.NDArray[np.int64]


@dataclass(frozen=True, slots=True)
class FrictionPairs:
    """The feature pairs that pass the friction test (``a < b``), with their ``beta``."""

    a: npt.NDArray[np.int32]
    b: npt.NDArray[np.int32]
    beta: FloatArray


@dataclass(frozen=True, slots=True)
class ChunkResult:
    """Per entry of the chunk its reason code (-1: none); the grips of its entries with
    grips (owners are entry indices of the whole plan); the cones of perturbed optima."""

    reason: npt.NDArray[np.int8]
    rows: GripRows
    cones: dict[int, list[Cone]]


def solve_chunk(
    ctx: PlanContext, pairs: FrictionPairs, modes: list[str], start: int, stop: int
) -> ChunkResult:
    """Entries ``start:stop`` of the plan: entry i is pair ``i % n`` in mode ``i // n``."""
    n_pairs = len(pairs.a)
    entry = np.arange(start, stop)
    k = entry % n_pairs
    mode_idx = entry // n_pairs
    fa, fb = pairs.a[k].astype(np.int64), pairs.b[k].astype(np.int64)
    # row j of the table is entry start + j
    table = AngleTable(ctx.model, ctx.alpha, fa, fb, pairs.beta[k])
    squeeze = np.array([m == "squeeze" for m in modes])
    sign = np.where(squeeze[mode_idx], 1, -1).astype(np.int64)
    # arrays throughout: most of a chunk's entries end here, and a plan may have millions
    reason = early_reasons(ctx.piece_table, fa, fb, sign, table.columns.nu_a, table.arcs, ctx.tol)
    code = {reason: c for c, reason in enumerate(REASONS)}
    todo = np.flatnonzero(reason < 0).tolist()
    known = _solve(ctx, table, fa, fb, sign, todo)
    # rows whose unconstrained optimum is blocked: the accessible search, all at once
    probs = {
        j: pair_problem(ctx, int(fa[j]), int(fb[j]), modes[int(mode_idx[j])], table.at(j))
        for j, sol in known.items()
        if isinstance(sol, Unconstrained)
    }
    rel = relevance(list(probs.values()))
    searched = dict(zip(probs, search_accessible(list(probs.values()), rel), strict=True))
    solutions = {
        j: blocked_solution(sol, *searched[j], tuple(arcs_psi(probs[j].angles)))
        if isinstance(sol, Unconstrained)
        else sol
        for j, sol in known.items()
    }
    for j, sol in solutions.items():
        if sol.reason is not None:
            reason[j] = code[sol.reason]
    solved = [
        Solved(start + j, j, s.best_phi, s.best_delta, s.phi_perturbed, s.delta_perturbed)
        for j, s in sorted(solutions.items())
        if s.best_phi is not None and s.best_delta is not None
    ]
    cones = _perturbed_cones(solutions, probs, rel)
    return ChunkResult(
        reason,
        grip_rows(solved, table.columns, ctx.model.com, ctx.tol),
        {start + j: found for j, found in cones.items()},
    )


def _solve(
    ctx: PlanContext,
    table: AngleTable,
    fa: IntArray,
    fb: IntArray,
    sign: IntArray,
    todo: list[int],
) -> dict[int, PairSolution | Unconstrained]:
    """``batch.solve_batch`` of the table's rows ``todo``, by row."""
    rows = np.asarray(todo, dtype=np.int64)
    ta, tb = fa[rows], fb[rows]
    on_hull, enclosed = np.asarray(ctx.on_hull), np.asarray(ctx.enclosed)
    arc_lo, arc_hi, arc_ok = table.arcs
    jobs = Jobs(
        ta,
        tb,
        ctx.pieces,
        sign[rows],
        table.columns.nu_a[rows],
        table.columns.gamma[rows],
        (arc_lo[rows], arc_hi[rows], arc_ok[rows]),
        on_hull[ta] & on_hull[tb],
        enclosed[ta] | enclosed[tb],
    )
    known = solve_batch(
        jobs,
        min_width=ctx.min_width,
        max_width=ctx.params.max_opening,
        com=ctx.model.com,
        tol=ctx.tol,
        blockers=ctx.blockers,
        piece_table=ctx.piece_table,
        index=ctx.edge_index,
        pockets=ctx.pockets,
    )
    return dict(zip(todo, known, strict=True))


def _perturbed_cones(
    solutions: dict[int, PairSolution], probs: dict[int, PairProblem], rel: Relevance
) -> dict[int, list[Cone]]:
    """The accessibility cones of every perturbed optimum, all at once, by row; ``rel``
    is the accessible search's relevance of ``probs`` (in their order)."""
    items = []
    owners = []
    positions = []
    for position, (i, prob) in enumerate(probs.items()):
        sol = solutions[i]
        perturbed = [
            choice
            for choice, flag in (
                (sol.best_phi, sol.phi_perturbed),
                (sol.best_delta, sol.delta_perturbed),
            )
            if flag and choice is not None
        ]
        if len(perturbed) == 2 and _same_choice(*perturbed):
            perturbed = perturbed[:1]  # both optima on one axis: its cones once
        for choice in perturbed:
            items.append((prob, choice, sol.arcs_psi))
            owners.append(i)
            positions.append(position)
    out: dict[int, list[Cone]] = {}
    for i, found in zip(owners, cones_of(items, (rel, positions)), strict=True):
        out.setdefault(i, []).extend(found)
    return out


def _same_choice(x: AxisChoice, y: AxisChoice) -> bool:
    return x.psi_rad == y.psi_rad and x.c == y.c and x.a is y.a and x.b is y.b
