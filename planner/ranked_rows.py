"""Picking the best row of each group of rows, with lexicographic keys."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from planner.geometry import FloatArray

__all__ = ["first_per_group"]


def first_per_group(
    group: npt.NDArray[np.int64], ok: npt.NDArray[np.bool_], keys: tuple[FloatArray, ...]
) -> dict[int, int]:
    """Row index of the lexicographically least valid row of each group (ties: the
    first such row).

    ``keys`` run from the least significant to the most, as for ``np.lexsort``.
    """
    rows = np.flatnonzero(ok)
    if not len(rows):
        return {}
    groups = group[rows]
    values = [k[rows] for k in keys]
    if np.all(groups[1:] >= groups[:-1]) and all(np.isfinite(v).all() for v in values):
        picked = _first_in_runs(groups, values)
    else:
        picked = _first_by_sorting(groups, values)
    return dict(zip(groups[picked].tolist(), rows[picked].tolist(), strict=True))


def _first_in_runs(
    groups: npt.NDArray[np.int64], values: list[FloatArray]
) -> npt.NDArray[np.int64]:
    """For groups in runs (ascending) and finite keys: one pass per key, most significant
    first, keeps the rows equal to their run's least; the first row left in each run
    wins. The same rows as sorting, in a few passes instead of a three-key sort."""
    starts = np.flatnonzero(np.concatenate([[True], groups[1:] != groups[:-1]]))
    length = np.diff(np.append(starts, len(groups)))
    left = np.ones(len(groups), dtype=bool)
    for value in reversed(values):
        masked = np.where(left, value, np.inf)
        left &= masked == np.repeat(np.minimum.reduceat(masked, starts), length)
    # the first row left in each run: runs are contiguous, so the least index
    index = np.where(left, np.arange(len(groups)), len(groups))
    picked: npt.NDArray[np.int64] = np.minimum.reduceat(index, starts)
    return picked


def _first_by_sorting(
    groups: npt.NDArray[np.int64], values: list[FloatArray]
) -> npt.NDArray[np.int64]:
    order = np.lexsort((*values, groups))
    sorted_groups = groups[order]
    first = np.concatenate([[True], sorted_groups[1:] != sorted_groups[:-1]])
    picked: npt.NDArray[np.int64] = order[first]
    return picked
