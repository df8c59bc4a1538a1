"""Ranking of the pairs' grips and removal of near-duplicates (docs/grip-model.md)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from planner.geometry import FloatArray
from planner.near_duplicates import kept_in_order
from planner.result import Grip

__all__ = ["FRICTION_TIE", "rank_grips", "rank_indices", "rank_rows"]

# Measures that differ by less than their rounding are ties, broken by p: ``friction_use``
# (a ratio of at most 1) to this, ``delta`` to the touching slack. Compared exactly, the
# 1e-16 of rounding in a delta that is zero by symmetry decided between two equally good
# grips (which of a bracket's two grips through its com came first).
FRICTION_TIE = 1e-12


def rank_grips(
    grips: Sequence[Grip], *, rank_by: str, epsilon: float, delta_tie: float
) -> list[Grip]:
    """Sort by ``rank_by`` and drop every grip whose two contacts both lie within
    ``epsilon`` of a better-ranked kept grip's two contacts (in either order).

    ``delta_tie``: deltas closer than this are equal (the plan's touching slack).
    Returns the kept grips with ranks 1, 2, ...
    """
    ranks = rank_indices(grips, rank_by=rank_by, epsilon=epsilon, delta_tie=delta_tie)
    kept = sorted((r, i) for i, r in enumerate(ranks) if r is not None)
    return [grips[i].with_rank(r) for r, i in kept]


def rank_indices(
    grips: Sequence[Grip], *, rank_by: str, epsilon: float, delta_tie: float
) -> list[int | None]:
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
        delta_tie=delta_tie,
    )


def rank_rows(
    p: FloatArray,
    q: FloatArray,
    friction_use: FloatArray,
    delta: FloatArray,
    *,
    rank_by: str,
    epsilon: float,
    delta_tie: float,
) -> list[int | None]:
    """``rank_indices`` of grips given as columns: contacts ``(G, 2)`` and measures.

    The order: ``friction_use`` then ``delta`` (``friction``), or ``delta`` then
    ``friction_use`` (``torque``), each in steps of its tie (``FRICTION_TIE``,
    ``delta_tie``), then ``p``'s x and y; a stable sort, so exact ties keep their given
    order. The near-duplicates are removed in that order (``planner.near_duplicates``).
    """
    use = np.round(friction_use / FRICTION_TIE)
    lean = np.round(delta / max(delta_tie, 1e-300))
    first, second = (lean, use) if rank_by == "torque" else (use, lean)
    order = np.lexsort((p[:, 1], p[:, 0], second, first))
    kept = kept_in_order(p[order], q[order], epsilon)
    ranks = np.zeros(len(order), dtype=np.int64)
    ranks[order[kept]] = np.arange(1, int(kept.sum()) + 1)
    return [r if r else None for r in ranks.tolist()]
