"""Which grips of a ranked list survive the removal of near-duplicates (SPEC section 5).

Going down the list, a grip is dropped when both its contacts lie within the radius of a
kept grip's two contacts, in either order. Contacts are hashed by cells of twice the
radius: a contact's radius-disk touches at most 2 x 2 cells, and only grips filed under
those cells are compared.

The near pairs are found as arrays, and the greedy pass decides most grips in a few array
rounds. When grips crowd one spot, the pairs among all of them would outnumber the
comparisons with kept grips only, which the sequential pass makes instead: both passes
give the same answer (tests/test_planner_ranking.py).
"""

from __future__ import annotations

import math
from collections import defaultdict

import numpy as np
import numpy.typing as npt

from planner.geometry import FloatArray

__all__ = ["kept_in_order"]

BoolArray = npt.NDArray[np.bool_]
IntArray = npt.NDArray[np.int64]

# near-pair candidates past which grips crowd: the sequential pass is cheaper
MAX_CANDIDATES = 1_000_000
# cells (or cell pairs) past which they are searched rather than tabled
_GRID_CELLS = 4_000_000
# array rounds of the greedy pass; the grips they leave undecided follow one by one
_ROUNDS = 12


def kept_in_order(p: FloatArray, q: FloatArray, radius: float) -> BoolArray:
    """Per grip of a list in rank order (contacts ``(G, 2)``): whether it is kept."""
    radius = max(radius, 0.0)
    cell = 2.0 * radius if radius > 0 else 1.0
    pairs = _near_pairs(p, q, radius, cell)
    if pairs is None:
        return _kept_sequential(p, q, radius, cell)
    return _kept_greedy(len(p), *pairs)


class _Cells:
    """The occupied cells of a plane, numbered densely, with a lookup from any cell of the
    box around them to its number (-1 when no contact lies in it)."""

    def __init__(self, kx: IntArray, ky: IntArray, lo_x: IntArray, lo_y: IntArray) -> None:
        # the box holds every own cell and every cell a disk touches (at most lo + 1)
        self.x0, self.y0 = int(min(kx.min(), lo_x.min())), int(min(ky.min(), lo_y.min()))
        self.span_y = int(max(ky.max(), lo_y.max() + 1)) - self.y0 + 1
        span_x = int(max(kx.max(), lo_x.max() + 1)) - self.x0 + 1
        self.fits = span_x * self.span_y <= _GRID_CELLS
        self.grid = np.full(span_x * self.span_y if self.fits else 0, -1, dtype=np.int64)
        self.count = 0
        if self.fits:
            self.grid[self._code(kx, ky)] = 0
            occupied = np.flatnonzero(self.grid == 0)
            self.grid[occupied] = np.arange(len(occupied))
            self.count = len(occupied)

    def _code(self, x: IntArray, y: IntArray) -> IntArray:
        return (x - self.x0) * self.span_y + (y - self.y0)

    def number(self, x: IntArray, y: IntArray) -> IntArray:
        out: IntArray = self.grid[self._code(x, y)]
        return out


_CELL_INDEX_LIMIT = 2.0**62  # cell numbers, and sums of two, stay within int64


def _near_pairs(
    p: FloatArray, q: FloatArray, radius: float, cell: float
) -> tuple[IntArray, IntArray] | None:
    """Index pairs ``(later, earlier)`` of grips whose contacts are near in some order,
    found in the cells the sequential pass looks in; None when there are too many."""
    n = len(p)
    if n < 2:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    pq = np.concatenate([p, q], axis=1)  # (G, 4): px, py, qx, qy
    if not float(np.abs(pq).max()) + radius < _CELL_INDEX_LIMIT * cell:
        return None  # cell numbers past int64 (coordinates ~1e19 cells out): not seen
    own = np.floor(pq / cell).astype(np.int64)
    lo = np.floor((pq - radius) / cell).astype(np.int64)
    hi = np.floor((pq + radius) / cell).astype(np.int64)
    if bool(np.any(hi - lo > 1)):
        return None  # not seen: the cells are twice the radius
    cells = _Cells(
        np.concatenate([own[:, 0], own[:, 2]]),
        np.concatenate([own[:, 1], own[:, 3]]),
        np.concatenate([lo[:, 0], lo[:, 2]]),
        np.concatenate([lo[:, 1], lo[:, 3]]),
    )
    found = _candidates(cells, own, lo, hi) if cells.fits else None
    if found is None:
        return None
    later, entry = found
    # entry e < n holds grip e's (p, q); entry n + e the crossed (q, p)
    filed_pq = np.concatenate([pq, pq[:, [2, 3, 0, 1]]])
    d = pq.take(later, axis=0) - filed_pq.take(entry, axis=0)
    d *= d
    r2 = radius * radius
    near = (d[:, 0] + d[:, 1] <= r2) & (d[:, 2] + d[:, 3] <= r2)
    return later[near], entry[near] % n


def _candidates(
    cells: _Cells, own: IntArray, lo: IntArray, hi: IntArray
) -> tuple[IntArray, IntArray] | None:
    """``(later, entry)``: for each grip, every entry of an earlier grip filed under a
    cell pair its contacts' disks touch (``own``, ``lo``, ``hi``: ``(G, 4)`` cells of the
    contacts and of their disks' extent). None when there are more than
    ``MAX_CANDIDATES``."""
    n, m = len(own), cells.count
    own_p, own_q = cells.number(own[:, 0], own[:, 1]), cells.number(own[:, 2], own[:, 3])
    # every grip filed twice: under (cell of p, cell of q), and crossed
    filed = np.concatenate([own_p * m + own_q, own_q * m + own_p])
    by_key = np.argsort(filed, kind="stable")
    dense = m * m <= _GRID_CELLS
    if dense:
        per_key = np.bincount(filed, minlength=m * m)
        first_of = np.cumsum(per_key) - per_key
    else:
        sorted_keys = filed[by_key]
    # the cells each contact's disk touches (2 x 2; -1 where it stays in one column or
    # row of cells)
    touched = [
        [np.where((lo[:, cx] + dx <= hi[:, cx]) & (lo[:, cx + 1] + dy <= hi[:, cx + 1]),
                  cells.number(lo[:, cx] + dx, lo[:, cx + 1] + dy), -1)
         for dx in (0, 1) for dy in (0, 1)]
        for cx in (0, 2)
    ]
    starts, counts = [], []
    for at_p in touched[0]:
        for at_q in touched[1]:
            real = (at_p >= 0) & (at_q >= 0)
            key = np.where(real, at_p * m + at_q, 0)
            if dense:
                start, count = first_of[key], per_key[key]
            else:
                start = np.searchsorted(sorted_keys, key, side="left")
                count = np.searchsorted(sorted_keys, key, side="right") - start
            starts.append(start)
            counts.append(np.where(real, count, 0))
    count = np.concatenate(counts)
    total = int(count.sum())
    if total > MAX_CANDIDATES:
        return None
    # candidate k: the grip whose query it answers, and its place in the bucket
    shift = np.concatenate(starts) - (np.cumsum(count) - count)
    entry = by_key.take(np.arange(total) + np.repeat(shift, count))
    later = np.repeat(np.tile(np.arange(n), 16), count)
    ahead = entry % n < later
    return later[ahead], entry[ahead]


def _kept_greedy(n: int, later: IntArray, earlier: IntArray) -> BoolArray:
    """The sequential pass's answer from the near pairs: a grip is kept when no earlier
    near grip is kept.

    A round drops every undecided grip with a kept earlier neighbour and keeps every one
    whose earlier neighbours are all dropped, so the first undecided grip is always
    decided; the few that a long chain of near grips leaves undecided are decided one by
    one.
    """
    state = np.zeros(n, dtype=np.int8)  # 0 undecided, 1 kept, -1 dropped
    for _ in range(_ROUNDS):
        hit = np.zeros(n, dtype=bool)
        hit[later[state[earlier] == 1]] = True
        waiting = np.zeros(n, dtype=bool)
        waiting[later[state[earlier] == 0]] = True
        undecided = state == 0
        state[undecided & hit] = -1
        state[undecided & ~hit & ~waiting] = 1
        still = state[later] == 0
        later, earlier = later[still], earlier[still]
        if not len(later):
            break
    else:
        _decide_one_by_one(state, later, earlier)
    kept: BoolArray = state == 1
    return kept


def _decide_one_by_one(state: npt.NDArray[np.int8], later: IntArray, earlier: IntArray) -> None:
    """Decide the undecided grips in order, given each one's pairs with earlier grips."""
    order = np.argsort(later, kind="stable")  # grouped by grip; within a group any order
    later, earlier = later[order], earlier[order]
    cuts = (np.flatnonzero(np.diff(later)) + 1).tolist()
    marks, earlier_of = state.tolist(), earlier.tolist()
    for s, t in zip([0, *cuts], [*cuts, len(later)], strict=True):
        i = int(later[s])
        marks[i] = -1 if any(marks[j] == 1 for j in earlier_of[s:t]) else 1
    state[:] = marks


def _kept_sequential(p: FloatArray, q: FloatArray, radius: float, cell: float) -> BoolArray:
    """The pass one grip at a time: each is compared with the kept grips filed under the
    cells its contacts touch."""
    pxs, pys, qxs, qys = p[:, 0].tolist(), p[:, 1].tolist(), q[:, 0].tolist(), q[:, 1].tolist()
    r2 = radius * radius
    buckets: dict[tuple[int, int, int, int], list[tuple[float, float, float, float]]] = defaultdict(
        list
    )
    kept = [False] * len(pxs)
    for i, (px, py, qx, qy) in enumerate(zip(pxs, pys, qxs, qys, strict=True)):
        if _near_kept(buckets, cell, radius, px, py, qx, qy, r2):
            continue
        kept[i] = True
        pk = (math.floor(px / cell), math.floor(py / cell))
        qk = (math.floor(qx / cell), math.floor(qy / cell))
        # filed under (cell of p, cell of q) and the crossed order, so that a duplicate
        # with its contacts swapped is found by the same lookups
        buckets[(*pk, *qk)].append((px, py, qx, qy))
        buckets[(*qk, *pk)].append((qx, qy, px, py))
    return np.array(kept, dtype=bool)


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
                for hx, hy, jx, jy in buckets.get((kx, ky, cx, cy), ()):
                    dpx, dpy, dqx, dqy = px - hx, py - hy, qx - jx, qy - jy
                    if dpx * dpx + dpy * dpy <= r2 and dqx * dqx + dqy * dqy <= r2:
                        return True
    return False
