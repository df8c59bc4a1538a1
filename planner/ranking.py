"""Ranking of the pairs' grips and removal of near-duplicates (docs/grip-model.md)."""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence

import numpy as np

from planner.geometry import FloatArray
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

    The order is ``rank_key``'s (a stable sort: exact ties keep their given order).
    Kept grips are hashed by the cells (of size ``2 * epsilon``) of both their contacts,
    in both orders; a grip looks only in the cells its contacts' epsilon-disks touch (at
    most 2 x 2 each), so it meets only kept grips whose two contacts are both close:
    near-linear even when thousands of grips crowd one spot.
    """
    first, second = (delta, friction_use) if rank_by == "torque" else (friction_use, delta)
    order = np.lexsort((p[:, 1], p[:, 0], second, first)).tolist()
    pxs, pys, qxs, qys = p[:, 0].tolist(), p[:, 1].tolist(), q[:, 0].tolist(), q[:, 1].tolist()
    radius = max(epsilon, 0.0)
    r2 = radius * radius
    cell = 2.0 * radius if radius > 0 else 1.0
    buckets: dict[tuple[int, int, int, int], list[tuple[float, float, float, float]]] = defaultdict(
        list
    )
    ranks: list[int | None] = [None] * len(pxs)
    n_kept = 0
    for i in order:
        px, py, qx, qy = pxs[i], pys[i], qxs[i], qys[i]
        if not _near_kept(buckets, cell, radius, px, py, qx, qy, r2):
            n_kept += 1
            ranks[i] = n_kept
            pk = (math.floor(px / cell), math.floor(py / cell))
            qk = (math.floor(qx / cell), math.floor(qy / cell))
            # filed under (cell of p, cell of q) and the crossed order, so that a
            # duplicate with its contacts swapped is found by the same lookups
            buckets[(*pk, *qk)].append((px, py, qx, qy))
            buckets[(*qk, *pk)].append((qx, qy, px, py))
    return ranks


def _cells(x: float, radius: float, cell: float) -> range:
    """The cells along one axis that the interval ``x +- radius`` touches."""
    return range(math.floor((x - radius) / cell), math.floor((x + radius) / cell) + 1)


def _near_kept(
    buckets: dict[tuple[int, int, int, int], list[tuple[float, float, float, float]]],
    cell: float,
    radius: float,
    px: float,
    py: float,
    qx: float,
    qy: float,
    r2: float,
) -> bool:
    """Whether a kept grip has both contacts within the radius of (p, q), in either order
    (each kept grip is filed in both orders)."""
    q_cells = [(cx, cy) for cx in _cells(qx, radius, cell) for cy in _cells(qy, radius, cell)]
    for kx in _cells(px, radius, cell):
        for ky in _cells(py, radius, cell):
            for cx, cy in q_cells:
                entries = buckets.get((kx, ky, cx, cy))
                if not entries:
                    continue
                for hx, hy, jx, jy in entries:
                    if (px - hx) ** 2 + (py - hy) ** 2 <= r2 and (qx - jx) ** 2 + (
                        qy - jy
                    ) ** 2 <= r2:
                        return True
    return False
