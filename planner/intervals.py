"""Unions of open offset intervals, one set per row: laying them out, and the free point
nearest the com.

Row r holds open intervals ``(lo[r, k], hi[r, k])`` (inf pads); a point is free when no
interval of its row holds it, so two intervals that only touch leave their common end free.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from planner.geometry import FloatArray

__all__ = ["covered", "intervals_by_row", "nearest_free"]

BoolArray = npt.NDArray[np.bool_]


def intervals_by_row(
    n_rows: int, row: npt.NDArray[np.int64], blo: FloatArray, bhi: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Intervals given as (row, lo, hi) laid out as ``(R, K)`` matrices padded with inf."""
    order = np.argsort(row, kind="stable")
    row, blo, bhi = row[order], blo[order], bhi[order]
    counts = np.bincount(row, minlength=n_rows)
    width = max(1, int(counts.max(initial=0)))
    first = np.cumsum(counts) - counts
    pos = np.arange(len(row)) - first[row]
    out_lo = np.full((n_rows, width), np.inf)
    out_hi = np.full((n_rows, width), np.inf)
    out_lo[row, pos] = blo
    out_hi[row, pos] = bhi
    return out_lo, out_hi


def covered(x: FloatArray, blo: FloatArray, bhi: FloatArray) -> BoolArray:
    """``covered[r, i]``: ``x[r, i]`` lies inside one of the open intervals of row r."""
    out = np.zeros(x.shape, dtype=bool)
    for col in range(x.shape[1]):
        xc = x[:, col : col + 1]
        out[:, col] = ((blo < xc) & (xc < bhi)).any(axis=1)
    return out


def nearest_free(
    lo: FloatArray, hi: FloatArray, ok_d: BoolArray, blo: FloatArray, bhi: FloatArray
) -> tuple[BoolArray, FloatArray]:
    """Per row, the point of ``[lo, hi]`` outside all open intervals that is nearest 0.

    Sorting the intervals by start and taking running maxima of their ends gives the
    covered union; the free set is the closed gaps between its pieces (a gap may be a
    single point where two intervals touch), before the first and after the last.
    """
    r, m = blo.shape
    big = np.inf
    order = np.argsort(blo, axis=1)
    lo_s = np.take_along_axis(blo, order, axis=1)
    hi_s = np.take_along_axis(bhi, order, axis=1)
    finite = np.isfinite(lo_s)
    reach = np.maximum.accumulate(np.where(finite, hi_s, -big), axis=1)
    # gap k (k = 0..m) runs from the reach of intervals < k to the start of interval k
    g_start = np.concatenate([np.full((r, 1), -big), reach], axis=1)
    g_end = np.concatenate([np.where(finite, lo_s, big), np.full((r, 1), big)], axis=1)
    s = np.maximum(g_start, lo[:, None])
    e = np.minimum(g_end, hi[:, None])
    nonempty = (e >= s) & ok_d[:, None]
    with np.errstate(invalid="ignore"):
        pick = np.clip(0.0, s, e)
    dist = np.where(nonempty, np.abs(pick), np.inf)
    best = np.argmin(dist, axis=1)
    rows = np.arange(r)
    ok = np.isfinite(dist[rows, best])
    return ok, np.where(ok, pick[rows, best], np.nan)
