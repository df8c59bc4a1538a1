"""``plan``: every feature pair's best grips on a slice, ranked (the paper, end to end)."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import shapely
from shapely.geometry import MultiPolygon, Polygon

from planner.access_batch import Relevance, relevance, search_accessible
from planner.batch import Job, solve_batch
from planner.cones import Cone, cones_of
from planner.early import PieceTable, early_reasons
from planner.errors import InvalidParameterError
from planner.friction import PairAngles, friction_ok, pair_angles
from planner.geometry import FloatArray, wrap_pi
from planner.grip_rows import Solved, grip_rows
from planner.jaw_paths import EdgeIndex
from planner.lines import Blockers, ContactPiece
from planner.pair_results import AngleTable, distinct_cones
from planner.pair_solver import (
    PairProblem,
    PairSolution,
    Unconstrained,
    arcs_psi,
    blocked_solution,
)
from planner.params import PlanParams
from planner.ranking import rank_rows
from planner.result import Grip, PairResult, PlanResult
from planner.slice_model import SliceModel, build_slice_model
from planner.stayout import contact_pieces
from planner.units import STANDARD_GRAVITY, metres_per_unit

__all__ = ["plan"]

# Length slack for "touching", relative to the slice's bounding-box diagonal.
REL_TOL = 1e-9
# Contacts closer than this (relative to the diagonal) are one point, not a grip: without
# it, a corner with epsilon = 0 or a hole's corner in expand mode would have "grips" of
# vanishing width whose measures only approach their best values.
MIN_WIDTH_REL = 1e-6


@dataclass(frozen=True, slots=True)
class _Context:
    model: SliceModel
    params: PlanParams
    alpha: float
    pieces: list[tuple[ContactPiece, ...]]
    blockers: Blockers
    tol: float
    min_width: float
    torque_per_delta: float | None


def _next_edge(model: SliceModel) -> npt.NDArray[np.int64]:
    next_edge = np.empty_like(model.prev_edge)
    next_edge[model.prev_edge] = np.arange(len(model.prev_edge))
    return next_edge


def _contact_pieces(model: SliceModel, epsilon: float) -> list[tuple[ContactPiece, ...]]:
    next_edge = _next_edge(model)
    out: list[tuple[ContactPiece, ...]] = []
    for f, spans in enumerate(contact_pieces(model, epsilon)):
        e = int(model.feat_edge[f])
        owned: tuple[int, ...]
        if e >= 0:
            owned = (e, int(next_edge[e]))
            line = (model.edge_start[e], model.edge_end[e])
        else:
            v = int(model.feat_vertex[f])
            owned = (v,)
            line = (model.edge_start[v], model.edge_start[v])
        out.append(tuple(ContactPiece(f, s, t, line[0], line[1], e, owned) for s, t in spans))
    return out


def _angles(ctx: _Context, fa: int, fb: int) -> PairAngles:
    m = ctx.model
    alpha_a = ctx.alpha + float(m.feat_half_fan_rad[fa])
    alpha_b = ctx.alpha + float(m.feat_half_fan_rad[fb])
    return pair_angles(
        float(m.feat_normal_rad[fa]),
        float(m.feat_normal_rad[fb]),
        alpha_a,
        alpha_b,
        float(m.feat_half_fan_rad[fa]),
        float(m.feat_half_fan_rad[fb]),
    )


def _problem(ctx: _Context, fa: int, fb: int, mode: str, angles: PairAngles) -> PairProblem:
    return PairProblem(
        pieces_a=ctx.pieces[fa],
        pieces_b=ctx.pieces[fb],
        angles=angles,
        sign=1 if mode == "squeeze" else -1,
        min_width=ctx.min_width,
        max_width=ctx.params.max_opening,
        com=ctx.model.com,
        tol=ctx.tol,
        blockers=ctx.blockers,
    )


def _perturbed_cones(
    solutions: dict[int, PairSolution], probs: dict[int, PairProblem], rel: Relevance
) -> dict[int, list[Cone]]:
    """The accessibility cones of every perturbed optimum, all at once, by pair; ``rel``
    is the accessible search's relevance of ``probs`` (in their order)."""
    items = []
    owners = []
    positions = []
    for position, (i, prob) in enumerate(probs.items()):
        sol = solutions[i]
        for choice, flag in (
            (sol.best_phi, sol.phi_perturbed),
            (sol.best_delta, sol.delta_perturbed),
        ):
            if flag and choice is not None:
                items.append((prob, choice, sol.arcs_psi))
                owners.append(i)
                positions.append(position)
    out: dict[int, list[Cone]] = {}
    for i, found in zip(owners, cones_of(items, (rel, positions)), strict=True):
        out.setdefault(i, []).extend(found)
    return out


def _context(model: SliceModel, params: PlanParams, torque_per_delta: float | None) -> _Context:
    return _Context(
        model=model,
        params=params,
        alpha=params.alpha_rad,
        pieces=_contact_pieces(model, params.epsilon),
        blockers=Blockers(
            model.edge_start,
            model.edge_end,
            model.edge_start,
            model.wedge_start_rad,
            model.wedge_width_rad,
            edge_next=_next_edge(model),
        ),
        tol=max(REL_TOL * model.diag, 1e-12),
        min_width=max(params.min_opening, MIN_WIDTH_REL * model.diag),
        torque_per_delta=torque_per_delta,
    )


def _features_on_hull(model: SliceModel, tol: float) -> npt.NDArray[np.bool_]:
    """Edge features lying on the convex hull of the whole slice (ends and middle on it)."""
    hull = shapely.MultiPoint(model.edge_start).convex_hull.boundary
    is_edge = model.feat_edge >= 0
    pts = np.concatenate(
        [model.feat_start, model.feat_end, 0.5 * (model.feat_start + model.feat_end)]
    )
    dist = shapely.distance(shapely.points(pts), hull).reshape(3, -1)
    return np.asarray(is_edge & (dist <= tol).all(axis=0))


def _features_enclosed(model: SliceModel) -> npt.NDArray[np.bool_]:
    """Features on a hole ring, or on an island lying inside a hole, whose ring touches no
    other ring: a squeeze jaw cannot reach them (see ``batch.Job.enclosed``)."""
    rings = [shapely.LinearRing(r.points) for r in model.rings]
    holes = [i for i, r in enumerate(model.rings) if r.kind == "hole"]
    hole_regions = [shapely.Polygon(model.rings[i].points) for i in holes]
    enclosed_ring = np.zeros(len(rings), dtype=bool)
    for i, ring in enumerate(rings):
        touches = any(j != i and ring.intersects(other) for j, other in enumerate(rings))
        if touches:
            continue  # a pinch point could let a jaw through: decide by the full search
        if model.rings[i].kind == "hole" or any(h.contains(ring) for h in hole_regions):
            enclosed_ring[i] = True
    ring_of_feature = np.where(
        model.feat_edge >= 0,
        model.edge_ring[np.maximum(model.feat_edge, 0)],
        model.edge_ring[np.maximum(model.feat_vertex, 0)],
    )
    return np.asarray(enclosed_ring[ring_of_feature])


def _early(
    ctx: _Context,
    table: AngleTable,
    fa: npt.NDArray[np.int64],
    fb: npt.NDArray[np.int64],
    modes: list[str],
) -> list[str | None]:
    """``early.early_reasons`` of every key (mode by mode, pairs in table order)."""
    n_modes = len(modes)
    k = np.tile(np.arange(len(fa)), n_modes)
    sign = np.repeat([1 if mode == "squeeze" else -1 for mode in modes], len(fa))
    lo, hi, arc_ok = table.arcs
    return early_reasons(
        PieceTable.of(ctx.pieces),
        np.tile(fa, n_modes),
        np.tile(fb, n_modes),
        sign.astype(np.int64),
        table.columns.nu_a[k],
        (lo[k], hi[k], arc_ok[k]),
        ctx.tol,
    )


def _solve(
    ctx: _Context, keys: list[tuple[int, int, str]], table: AngleTable, todo: list[int]
) -> dict[int, PairSolution | Unconstrained]:
    """``batch.solve_batch`` of the keys ``todo``, by key."""
    model, pieces, n_pairs = ctx.model, ctx.pieces, len(table.beta)
    on_hull = _features_on_hull(model, ctx.tol).tolist()
    enclosed = _features_enclosed(model).tolist()
    jobs = []
    for i in todo:
        fa, fb, mode = keys[i]
        k = i % n_pairs
        jobs.append(
            Job(
                pieces[fa],
                pieces[fb],
                1 if mode == "squeeze" else -1,
                table.nu_a[k],
                table.alpha_a[k],
                table.alpha_b[k],
                table.beta[k],
                table.gamma[k],
                on_hull[fa] and on_hull[fb],
                enclosed[fa] or enclosed[fb],
            )
        )
    known = solve_batch(
        jobs,
        min_width=ctx.min_width,
        max_width=ctx.params.max_opening,
        com=model.com,
        tol=ctx.tol,
        blockers=ctx.blockers,
        index=EdgeIndex(model.edge_start, model.edge_end, model.diag),
    )
    return dict(zip(todo, known, strict=True))


def _results(
    ctx: _Context,
    keys: list[tuple[int, int, str]],
    table: AngleTable,
    early: list[str | None],
    solutions: dict[int, PairSolution],
    cones: dict[int, list[Cone]],
) -> tuple[tuple[PairResult, ...], tuple[Grip, ...]]:
    """Every key's result entry, and the ranked list: the grips of all pairs are made and
    ranked as columns, then each becomes one Grip with its rank."""
    n_pairs = len(table.beta)
    solved = [
        Solved(i, i % n_pairs, sol.best_phi, sol.best_delta, sol.phi_perturbed, sol.delta_perturbed)
        for i, sol in sorted(solutions.items())
        if sol.best_phi is not None and sol.best_delta is not None
    ]
    rows = grip_rows(solved, table.columns, ctx.model.com, ctx.tol)
    ranks = rank_rows(
        rows.p,
        rows.q,
        rows.friction_use,
        rows.delta,
        rank_by=ctx.params.rank_by,
        epsilon=ctx.params.epsilon,
    )
    names = ctx.model.feat_ids
    made: list[Grip] = []  # in row order
    grips_of: dict[int, list[Grip]] = {}
    for g, (owner, rank) in enumerate(zip(rows.owner, ranks, strict=True)):
        fa, fb, mode = keys[owner]
        made.append(rows.grip(g, (names[fa], names[fb]), mode, ctx.torque_per_delta, rank))
        grips_of.setdefault(owner, []).append(made[-1])
    pairs = []
    for i, (fa, fb, mode) in enumerate(keys):
        k = i % n_pairs
        grips = grips_of.get(i)
        reason = early[i] if early[i] is not None else solutions[i].reason
        pairs.append(
            PairResult(
                (names[fa], names[fb]),
                mode,
                table.beta[k],
                table.gamma[k],
                () if grips is None else tuple(grips),
                reason,
                () if grips is None else distinct_cones(cones.get(i, [])),
            )
        )
    kept = sorted((rank, g) for g, rank in enumerate(ranks) if rank is not None)
    return tuple(pairs), tuple(made[g] for _, g in kept)


def plan(
    slice_: Polygon | MultiPolygon | Iterable[Polygon],
    /,
    *,
    params: PlanParams | None = None,
    com: tuple[float, float] | FloatArray | None = None,
    mass_kg: float | None = None,
    units: str = "mm",
) -> PlanResult:
    """Plan every parallel-jaw grip of a slice.

    Parameters
    ----------
    slice_ : shapely Polygon, MultiPolygon or iterable of Polygons, in plane coordinates.
    params : planner parameters (defaults: ``PlanParams()``).
    com : the projected center of mass ``(x, y)``; None uses the area centroid.
    mass_kg : the part's mass; with it every grip carries ``torque = m * g * delta`` (N·m).
    units : the length unit of the coordinates (for the torque), e.g. "mm".

    Returns
    -------
    PlanResult
        per pair passing the friction test its best grips (0 to 2) or the reason it has
        none, and the ranked, de-duplicated list of grips.

    Raises
    ------
    InvalidGeometryError, InvalidParameterError
    """
    params = params if params is not None else PlanParams()
    torque_per_delta = None
    if mass_kg is not None:
        if not (isinstance(mass_kg, int | float) and math.isfinite(mass_kg) and mass_kg >= 0):
            raise InvalidParameterError("mass_kg", mass_kg, "must be a finite number >= 0")
        torque_per_delta = float(mass_kg) * STANDARD_GRAVITY * metres_per_unit(units)
    model = build_slice_model(
        slice_,
        com=com,
        corner_angle_rad=math.radians(params.corner_angle_deg),
        collinear_tol=params.collinear_tol,
    )
    ctx = _context(model, params, torque_per_delta)
    n_f = model.n_features
    ia, ib = np.triu_indices(n_f, k=1)
    half = ctx.alpha + model.feat_half_fan_rad
    beta = wrap_pi(model.feat_normal_rad[ib] + math.pi - model.feat_normal_rad[ia])
    ok = friction_ok(beta, half[ia], half[ib])
    modes: list[str] = ["squeeze", "expand"] if params.mode == "both" else [params.mode]
    pair_a, pair_b = ia[ok].tolist(), ib[ok].tolist()
    keys = [(fa, fb, mode) for mode in modes for fa, fb in zip(pair_a, pair_b, strict=True)]
    # key i is pair i % n_pairs of the angle table
    n_pairs = len(pair_a)
    table = AngleTable(model, ctx.alpha, ia[ok], ib[ok], beta[ok])
    early = _early(ctx, table, ia[ok], ib[ok], modes)
    known = _solve(ctx, keys, table, [i for i, reason in enumerate(early) if reason is None])
    # pairs whose unconstrained optimum is blocked: the accessible search, all at once
    probs = {
        i: _problem(ctx, *keys[i][:2], keys[i][2], table.at(i % n_pairs))
        for i, sol in known.items()
        if isinstance(sol, Unconstrained)
    }
    rel = relevance(list(probs.values()))
    searched = dict(zip(probs, search_accessible(list(probs.values()), rel), strict=True))
    solutions = {
        i: blocked_solution(sol, *searched[i], tuple(arcs_psi(probs[i].angles)))
        if isinstance(sol, Unconstrained)
        else sol
        for i, sol in known.items()
    }
    cones = _perturbed_cones(solutions, probs, rel)
    pairs, ranked_grips = _results(ctx, keys, table, early, solutions, cones)
    return PlanResult(
        params=params,
        model=model,
        units=units,
        mass_kg=mass_kg,
        pairs_total=len(ia) * len(modes),
        pairs=pairs,
        grips=ranked_grips,
        alpha_rad=ctx.alpha,
    )
