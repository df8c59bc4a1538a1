"""``plan``: every feature pair's best grips on a slice, ranked (the paper, end to end)."""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
from shapely.geometry import MultiPolygon, Polygon

from planner.chunks import chunk_bounds, map_chunks, resolve_threads
from planner.cones import Cone
from planner.errors import InvalidParameterError
from planner.friction import friction_ok
from planner.gc_pause import collector_paused
from planner.geometry import FloatArray, signed_angle
from planner.grip_rows import GripRows
from planner.pair_results import cone_angles, distinct_cones
from planner.pair_table import PairTable
from planner.params import MAX_ALPHA_RAD, MU_CAP, PlanParams
from planner.plan_chunk import ChunkResult, FrictionPairs, solve_chunk
from planner.plan_context import PlanContext, plan_context
from planner.ranking import rank_rows
from planner.result import ConeResult, Grip, PlanResult
from planner.slice_model import SliceModel, build_slice_model
from planner.units import STANDARD_GRAVITY, metres_per_unit

__all__ = ["plan"]

# (pair, mode) entries planned together on one thread: bounds a plan's working memory,
# while a chunk stays large enough for the array work to pay off
ENTRIES_PER_CHUNK = 50_000
# feature pairs tested for friction at once
_PAIRS_PER_BLOCK = 2_000_000


def _friction_pairs(model: SliceModel, alpha: float) -> FrictionPairs:
    """The pairs ``a < b`` (in ``numpy.triu_indices`` order) passing the friction test,
    found a block of rows at a time so that the n^2 / 2 candidates never sit in memory."""
    n_f = model.n_features
    half = alpha + model.feat_half_fan_rad
    normal = model.feat_normal_rad
    found_a, found_b, found_beta = [], [], []
    rows_per_block = max(1, _PAIRS_PER_BLOCK // max(n_f, 1))
    for s in range(0, n_f, rows_per_block):
        rows = np.arange(s, min(n_f, s + rows_per_block))
        ia, ib = np.nonzero(np.arange(n_f)[None, :] > rows[:, None])
        ia = ia + s
        beta = signed_angle(normal[ib] + math.pi - normal[ia])
        ok = friction_ok(beta, half[ia], half[ib])
        found_a.append(ia[ok].astype(np.int32))
        found_b.append(ib[ok].astype(np.int32))
        found_beta.append(beta[ok])
    if not found_a:
        empty = np.zeros(0, dtype=np.int32)
        return FrictionPairs(empty, empty, np.zeros(0))
    return FrictionPairs(
        np.concatenate(found_a), np.concatenate(found_b), np.concatenate(found_beta)
    )


def _ranked(
    ctx: PlanContext,
    pairs: FrictionPairs,
    modes: list[str],
    rows: GripRows,
    cones: dict[int, list[Cone]],
) -> tuple[dict[int, tuple[Grip, ...]], dict[int, tuple[ConeResult, ...]], tuple[Grip, ...]]:
    """The grips of all entries ranked as columns, then made once each with their rank:
    per entry its grips and distinct cones, and the ranked list."""
    ranks = rank_rows(
        rows.p,
        rows.q,
        rows.friction_use,
        rows.delta,
        rank_by=ctx.params.rank_by,
        epsilon=ctx.params.epsilon,
        delta_tie=ctx.tol,
    )
    names, n_pairs = ctx.model.feat_ids, len(pairs.a)
    owners = np.asarray(rows.owner, dtype=np.int64)
    k = owners % n_pairs
    features = list(
        zip(
            [names[i] for i in pairs.a[k].tolist()],
            [names[i] for i in pairs.b[k].tolist()],
            strict=True,
        )
    )
    made = rows.grips(
        features, [modes[m] for m in (owners // n_pairs).tolist()], ctx.torque_per_delta, ranks
    )  # in row order
    grips_of: dict[int, list[Grip]] = {}
    for owner, grip in zip(rows.owner, made, strict=True):
        grips_of.setdefault(owner, []).append(grip)
    kept = sorted((rank, g) for g, rank in enumerate(ranks) if rank is not None)
    return (
        {i: tuple(grips) for i, grips in grips_of.items()},
        {i: distinct_cones(cones.get(i, [])) for i in grips_of},
        tuple(made[g] for _, g in kept),
    )


@collector_paused()
def plan(
    slice_: Polygon | MultiPolygon | Iterable[Polygon],
    /,
    *,
    params: PlanParams | None = None,
    com: tuple[float, float] | FloatArray | None = None,
    mass_kg: float | None = None,
    units: str = "mm",
    threads: int | None = None,
) -> PlanResult:
    """Plan every parallel-jaw grip of a slice.

    Parameters
    ----------
    slice_ : shapely Polygon, MultiPolygon or iterable of Polygons, in plane coordinates.
    params : planner parameters (defaults: ``PlanParams()``).
    com : the projected center of mass ``(x, y)``; None uses the area centroid.
    mass_kg : the part's mass; with it every grip carries ``torque = m * g * delta`` (N·m).
    units : the length unit of the coordinates (for the torque), e.g. "mm".
    threads : threads solving the pairs (None: one per usable CPU core, at most 2; see
        ``planner.chunks``). The result is the same, bit for bit, for every count; only
        large slices get faster.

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
    n_threads = resolve_threads(threads)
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
    ctx = plan_context(model, params, torque_per_delta)
    pairs = _friction_pairs(model, ctx.alpha)
    modes: list[str] = ["squeeze", "expand"] if params.mode == "both" else [params.mode]
    n_entries = len(pairs.a) * len(modes)
    reason = np.empty(n_entries, dtype=np.int8)
    chunks: list[GripRows] = []
    cones: dict[int, list[Cone]] = {}
    bounds = chunk_bounds(n_entries, n_threads, ENTRIES_PER_CHUNK)

    def solve(start: int, stop: int) -> ChunkResult:
        return solve_chunk(ctx, pairs, modes, start, stop)

    for (start, stop), done in zip(bounds, map_chunks(solve, bounds, n_threads), strict=True):
        reason[start:stop] = done.reason
        chunks.append(done.rows)
        cones.update(done.cones)
    grips_of, cones_of, ranked = _ranked(ctx, pairs, modes, GripRows.concat(chunks), cones)
    n_f = model.n_features
    table = PairTable(
        model.feat_ids,
        pairs.a,
        pairs.b,
        pairs.beta,
        cone_angles(model, ctx.alpha, pairs.a, pairs.b, pairs.beta)[2],
        tuple(modes),
        reason,
        grips_of,
        cones_of,
    )
    return PlanResult(
        params=params,
        model=model,
        units=units,
        mass_kg=mass_kg,
        pairs_total=n_f * (n_f - 1) // 2 * len(modes),
        pairs=table,
        grips=ranked,
        alpha_rad=ctx.alpha,
        warnings=_capped(params),
    )


def _capped(params: PlanParams) -> tuple[str, ...]:
    if params.mu <= MU_CAP:
        return ()
    return (
        f"mu = {params.mu:g} is planned with the friction cone of mu = {MU_CAP:g} "
        f"({math.degrees(MAX_ALPHA_RAD):.2f} degrees): a grip needing more friction "
        "slides along the surface",
    )
