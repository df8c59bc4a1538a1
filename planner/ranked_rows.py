"""Picking the best row of each group of rows, with lexicographic keys."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from planner.geometry import FloatArray

__all__ = ["first_per_group"]


def first_per_group(
    group: npt.NDArray[np.int64], ok: npt.NDArray[np.bool_], keys: tuple[FloatArray, ...]
) -> dict[int, int]:
    """Row index of the lexicographically least valid row of each group.

    ``keys`` run from the least significant to the most, as for ``np.lexsort``.
    """
    rows = np.flatnonzero(ok)
    if not len(rows):
        return {}
    order = np.lexsort((*(k[rows] for k in keys), group[rows]))
    sorted_rows = rows[order]
    groups_sorted = group[sorted_rows]
    first = np.concatenate([[True], groups_sorted[1:] != groups_sorted[:-1]])
    return {int(g): int(r) for g, r in zip(groups_sorted[first], sorted_rows[first], strict=True)}
