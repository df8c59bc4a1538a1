"""Ranking of the pairs' grips and removal of near-duplicates (docs/grip-model.md)."""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence

from planner.result import Grip

__all__ = ["rank_grips", "rank_indices", "rank_key"]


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
    near-duplicate), as ``rank_grips`` ranks them. A spatial hash of cell ``epsilon``
    keeps this near-linear for thousands of grips."""
    order = sorted(range(len(grips)), key=lambda i: rank_key(grips[i], rank_by))
    radius = max(epsilon, 0.0)
    r2 = radius * radius
    cell = radius if radius > 0 else 1.0
    # kept grips by the cell of each contact: (px, py, qx, qy) of the kept grip
    buckets: dict[tuple[int, int], list[tuple[float, float, float, float]]] = defaultdict(list)
    ranks: list[int | None] = [None] * len(grips)
    n_kept = 0
    for i in order:
        g = grips[i]
        px, py, qx, qy = float(g.p[0]), float(g.p[1]), float(g.q[0]), float(g.q[1])
        kx, ky = math.floor(px / cell), math.floor(py / cell)
        if not _near_kept(buckets, kx, ky, px, py, qx, qy, r2):
            n_kept += 1
            ranks[i] = n_kept
            entry = (px, py, qx, qy)
            # index by both contacts so a crossed duplicate is found from either end
            buckets[(kx, ky)].append(entry)
            qk = (math.floor(qx / cell), math.floor(qy / cell))
            if qk != (kx, ky):
                buckets[qk].append(entry)
    return ranks


def _near_kept(
    buckets: dict[tuple[int, int], list[tuple[float, float, float, float]]],
    kx: int,
    ky: int,
    px: float,
    py: float,
    qx: float,
    qy: float,
    r2: float,
) -> bool:
    """Whether a kept grip has both contacts within the radius of (p, q), in either order."""
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            for hx, hy, jx, jy in buckets.get((kx + dx, ky + dy), ()):
                if (px - hx) ** 2 + (py - hy) ** 2 <= r2 and (qx - jx) ** 2 + (qy - jy) ** 2 <= r2:
                    return True
                if (px - jx) ** 2 + (py - jy) ** 2 <= r2 and (qx - hx) ** 2 + (qy - hy) ** 2 <= r2:
                    return True
    return False
