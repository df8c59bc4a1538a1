"""Closing the gaps a hole in an open mesh leaves in its section.

Where the plane crosses a hole of the mesh, a loop of the section breaks into a chain
with two free ends. The gap is bridged by a straight segment between free ends, which is
what a flat patch over the hole would give. Free ends are paired greedily, nearest first,
and a pair is accepted only when the gap is short next to the chains it joins: at most
:data:`MAX_GAP_RATIO` of the chain's length when it closes a chain on itself, of the
shorter chain when it joins two. Bits of a triangle soup, whose gaps are as long as the
bits, are therefore left open (and then dropped by the slice).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

__all__ = ["Gaps", "close_gaps", "MAX_GAP_RATIO"]

MAX_GAP_RATIO = 0.5
_NEIGHBOURS = 8  # candidate partners per free end
_MAX_ENDS = 20_000  # beyond this many free ends the section is noise: close nothing


@dataclass(frozen=True, slots=True)
class Gaps:
    """Segments that bridge gaps.

    Attributes
    ----------
    segments : (g, 2) int64, point indices of the bridging segments
    longest : length of the longest bridge, plane units (0 when none)
    """

    segments: NDArray[np.int64]
    longest: float


def _find(parent: NDArray[np.int64], k: int) -> int:
    while parent[k] != k:
        parent[k] = parent[parent[k]]
        k = int(parent[k])
    return k


def close_gaps(points_xy: NDArray[np.float64], segments: NDArray[np.int64]) -> Gaps:
    """Bridge the gaps between free ends of a section's chains (see the module docstring).

    Parameters
    ----------
    points_xy : (p, 2) float64, plane coordinates
    segments : (s, 2) int64 point indices

    Returns
    -------
    Gaps (empty when every point is used by an even number of segments)

    Examples
    --------
    >>> square = np.array([[0, 0], [10, 0], [10, 10], [0, 10], [0, 1]], float)
    >>> close_gaps(square, np.array([[0, 1], [1, 2], [2, 3], [3, 4]])).segments.tolist()
    [[0, 4]]
    """
    n = len(points_xy)
    degree = np.bincount(segments.reshape(-1), minlength=n)
    ends = np.flatnonzero(degree % 2 == 1)
    none = Gaps(np.zeros((0, 2), np.int64), 0.0)
    if len(ends) < 2 or len(ends) > _MAX_ENDS:
        return none
    graph = coo_matrix((np.ones(len(segments)), (segments[:, 0], segments[:, 1])), shape=(n, n))
    _, chain = connected_components(graph, directed=False)
    seg_len = np.linalg.norm(points_xy[segments[:, 1]] - points_xy[segments[:, 0]], axis=1)
    length = np.bincount(chain[segments[:, 0]], weights=seg_len, minlength=chain.max() + 1)
    parent = np.arange(len(length))
    k = min(_NEIGHBOURS + 1, len(ends))
    dist, idx = cKDTree(points_xy[ends]).query(points_xy[ends], k=k)
    rows = np.repeat(np.arange(len(ends)), k)
    cols, gap = idx.reshape(-1), dist.reshape(-1)
    other = cols != rows  # (an end's nearest neighbour is itself, unless two coincide)
    lo, hi = np.minimum(rows, cols)[other], np.maximum(rows, cols)[other]
    _, first = np.unique(lo * len(ends) + hi, return_index=True)
    pairs = sorted(
        zip(gap[other][first].tolist(), lo[first].tolist(), hi[first].tolist(), strict=True)
    )
    used = np.zeros(len(ends), dtype=bool)
    bridges: list[tuple[int, int]] = []
    longest = 0.0
    for d, i, j in pairs:
        if used[i] or used[j]:
            continue
        a, b = _find(parent, int(chain[ends[i]])), _find(parent, int(chain[ends[j]]))
        limit = MAX_GAP_RATIO * (length[a] if a == b else min(length[a], length[b]))
        if d > limit:
            continue
        used[i] = used[j] = True
        bridges.append((int(ends[i]), int(ends[j])))
        longest = max(longest, float(d))
        if a != b:
            parent[b] = a
            length[a] += length[b] + d
    if not bridges:
        return none
    return Gaps(np.array(bridges, dtype=np.int64), longest)
