"""The planner's fast array helpers give numpy's own results, bit for bit: the angle
modulus against ``np.remainder``, the gathers against fancy indexing; and the best row
of each group is the one a hand-written minimum finds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner.geometry import TWO_PI, mod_two_pi, take_cells, take_rows, wrap_pi
from planner.ranked_rows import first_per_group


def _angles() -> np.ndarray:
    rng = np.random.default_rng(7)
    base = np.concatenate([
        rng.normal(size=20_000) * 10.0,
        rng.normal(size=2_000) * 1e6,
        np.arange(-200, 200) * TWO_PI,
        np.arange(-200, 200) * TWO_PI - math.pi,
        np.arange(-200, 200) * math.pi,
        [0.0, -0.0, math.pi, -math.pi, 1e-300, -1e-300, -5e-324, 1e300, -1e300],
    ])
    return np.concatenate([base, np.nextafter(base, np.inf), np.nextafter(base, -np.inf)])


@pytest.mark.parametrize(("fast", "plain"), [
    (mod_two_pi, lambda a: a % TWO_PI),
    (wrap_pi, lambda a: (a + math.pi) % TWO_PI - math.pi),
])
def test_the_angle_modulus_is_numpys_bit_for_bit(fast, plain) -> None:  # type: ignore[no-untyped-def]
    a = _angles()
    want, got = plain(a), fast(a)
    assert np.array_equal(want, got)
    assert np.array_equal(np.signbit(want), np.signbit(got))  # +0 where numpy gives +0
    with np.errstate(invalid="ignore"):
        odd = np.array([np.nan, np.inf, -np.inf])
        assert np.isnan(fast(odd)).all() and np.isnan(plain(odd)).all()
    # the input is not changed, and a 0-d input gives a 0-d array
    copy = a.copy()
    fast(a)
    assert np.array_equal(a, copy)
    assert np.asarray(fast(7.0)).shape == ()


def test_the_gathers_are_fancy_indexing() -> None:
    rng = np.random.default_rng(3)
    for shape in [(50,), (50, 2), (50, 3, 4)]:
        values = rng.normal(size=shape)
        rows = rng.integers(-50, 50, size=(7, 9))
        assert np.array_equal(take_rows(values, rows), values[rows])
        mask = rng.random(50) < 0.4
        assert np.array_equal(take_rows(values, mask), values[mask])
        assert np.array_equal(take_rows(values, slice(3, 11)), values[3:11])
    with pytest.raises(IndexError):
        take_rows(np.zeros((4, 2)), np.array([4]))
    with pytest.raises(IndexError):
        take_rows(np.zeros((4, 2)), np.array([True, False]))  # a mask of another length
    matrix = rng.normal(size=(6, 5, 2))
    r, c = rng.integers(0, 6, 40), rng.integers(0, 5, 40)
    assert np.array_equal(take_cells(matrix, r, c), matrix[r, c])
    strided = matrix[:, ::2]  # not contiguous: plain indexing
    r2 = rng.integers(0, 3, 40)
    assert np.array_equal(take_cells(strided, r, r2), strided[r, r2])
    assert np.array_equal(take_cells(matrix[..., 0].copy(), r, c), matrix[r, c, 0])


def _least_rows_by_hand(group: np.ndarray, ok: np.ndarray, keys: tuple) -> dict[int, int]:
    """Per group the valid row with the least key tuple (most significant key last, as
    for ``np.lexsort``), the first such row on ties: Python's own tuple order."""
    best: dict[int, tuple] = {}
    for r in np.flatnonzero(ok).tolist():
        key = (*(float(k[r]) for k in reversed(keys)), r)
        g = int(group[r])
        if g not in best or key < best[g]:
            best[g] = key
    return {g: best[g][-1] for g in sorted(best)}


def test_the_best_row_of_each_group_is_the_least_key_tuple() -> None:
    """Groups in runs take passes over the runs; groups out of order, or keys with NaN or
    inf, are sorted. Keys from a few values, so that ties at every level are common."""
    rng = np.random.default_rng(3)
    for trial in range(300):
        n = int(rng.integers(0, 200))
        group = np.sort(rng.integers(0, max(1, n // 4), n))
        if trial % 4 == 3:
            group = rng.permutation(group)
        ok = rng.random(n) < 0.7
        keys = tuple(rng.integers(0, 3, n).astype(np.float64) * 0.5 for _ in range(trial % 3 + 1))
        if trial % 5 == 4 and n:
            keys[0][rng.integers(0, n)] = np.inf
        got = first_per_group(group, ok, keys)
        want = _least_rows_by_hand(group, ok, keys)
        assert got == want and list(got) == list(want), trial
