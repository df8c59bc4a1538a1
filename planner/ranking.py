"""Ranking of the pairs' grips and removal of near-duplicates (docs/grip-model.md)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from planner.geometry import FloatArray
from planner.near_duplicates import kept_in_order
from planner.result import Grip

__all__ = ["rank_grips", "rank_indices", "rank_key", "rank_rows"]


def rank_key(grip: Grip, rank_by: str) -> tuple[float, float, float, float]:
    """Sort key: friction_use then delta (``friction``), or delta then friction_use."""
    tie = (float(grip.p[0]), float(grip.p[1]))  # deterministic order for exact ties
    if rank_by == "torque":
        return (grip.delta, grip.friction_use, *tie)
    return (grip.friction_use, grip.delta, *tie)


def rank_grips(grips: Sequence[Grip], *, rank_by: str, epsilon: float) -> list[Grip]:
    """Sort by ``rank_by`` and drop every grip whose two contacts both lie within
    ``epsilon`` of a better-ranked kept grip's two contacts (in either order).

    Returns the kept grips with ranks 1, 2, ...
    """
    ranks = rank_indices(grips, rank_by=rank_by, epsilon=epsilon)
    kept = sorted((r, i) for i, r in enumerate(ranks) if r is not None)
    return [grips[i].with_rank(r) for r, i in kept]


def rank_indices(grips: Sequence[Grip], *, rank_by: str, epsilon: float) -> list[int | None]:
    """The rank of each grip of ``grips`` in the ranked list (None: dropped as a
    near-duplicate), as ``rank_grips`` ranks them."""
    empty = np.zeros((0, 2))
    return rank_rows(
        np.array([g.p for g in grips]) if grips else empty,
        np.array([g.q for g in grips]) if grips else empty,
        np.array([g.friction_use for g in grips], dtype=np.float64),
        np.array([g.delta for g in grips], dtype=np.float64),
        rank_by=rank_by,
        epsilon=epsilon,
    )


def rank_rows(
    p: FloatArray,
    q: FloatArray,
    friction_use: FloatArray,
    delta: FloatArray,
    *,
    rank_by: str,
    epsilon: float,
) -> list[int | None]:
    """``rank_indices`` of grips given as columns: contacts ``(G, 2)`` and measures.

    The order is ``rank_key``'s (a stable sort: exact ties keep their given order); the
    near-duplicates are removed in that order (``planner.near_duplicates``).
    """
    first, second = (delta, friction_use) if rank_by == "torque" else (friction_use, delta)
    order = np.lexsort((p[:, 1], p[:, 0], second, first))
    kept = kept_in_order(p[order], q[order], epsilon)
    ranks = np.zeros(len(order), dtype=np.int64)
    ranks[order[kept]] = np.arange(1, int(kept.sum()) + 1)
    return [r if r else None for r in ranks.tolist()]
