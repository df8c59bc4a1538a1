"""Ranking of the pairs' grips and removal of near-duplicates (SPEC section 5)."""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence

from planner.geometry import FloatArray
from planner.result import Grip

__all__ = ["rank_grips", "rank_key"]


def rank_key(grip: Grip, rank_by: str) -> tuple[float, float, float, float]:
    """Sort key: friction_use then delta (``friction``), or delta then friction_use."""
    tie = (float(grip.p[0]), float(grip.p[1]))  # deterministic order for exact ties
    if rank_by == "torque":
        return (grip.delta, grip.friction_use, *tie)
    return (grip.friction_use, grip.delta, *tie)


def rank_grips(grips: Sequence[Grip], *, rank_by: str, epsilon: float) -> list[Grip]:
    """Sort by ``rank_by`` and drop every grip whose two contacts both lie within
    ``epsilon`` of a better-ranked kept grip's two contacts (in either order).

    Returns the kept grips with ranks 1, 2, ... A spatial hash of cell ``epsilon`` keeps
    this near-linear for thousands of grips.
    """
    ordered = sorted(grips, key=lambda g: rank_key(g, rank_by))
    radius = max(epsilon, 0.0)
    cell = radius if radius > 0 else 1.0
    buckets: dict[tuple[int, int], list[Grip]] = defaultdict(list)
    kept: list[Grip] = []

    def key(x: float, y: float) -> tuple[int, int]:
        return (math.floor(x / cell), math.floor(y / cell))

    def close(u: FloatArray, v: FloatArray) -> bool:
        return math.hypot(u[0] - v[0], u[1] - v[1]) <= radius

    for g in ordered:
        kx, ky = key(float(g.p[0]), float(g.p[1]))
        dup = False
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for h in buckets.get((kx + dx, ky + dy), ()):
                    if (close(g.p, h.p) and close(g.q, h.q)) or (
                        close(g.p, h.q) and close(g.q, h.p)
                    ):
                        dup = True
                        break
                if dup:
                    break
            if dup:
                break
        if dup:
            continue
        ranked = g.with_rank(len(kept) + 1)
        kept.append(ranked)
        # index by both contacts so a crossed duplicate is found from either end
        buckets[key(float(g.p[0]), float(g.p[1]))].append(ranked)
        qk = key(float(g.q[0]), float(g.q[1]))
        if qk != (kx, ky):
            buckets[qk].append(ranked)
    return kept
