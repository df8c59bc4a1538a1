"""The opening-bound events against dense searches written here: chords of a given length
through a point (``chord_directions``) and the stationary offsets along the curve of such
chords (``chord_offset_extrema``), on random pairs of edges in both modes."""

from __future__ import annotations

import math

import numpy as np

from planner.contact_rows import ContactPiece, ContactRows
from planner.opening import chord_directions, chord_offset, chord_offset_extrema

WIDTH = 40.0
COM = np.array([3.0, -4.0])


def _pairs(n: int, seed: int) -> tuple[ContactRows, ContactRows, np.ndarray]:
    rng = np.random.default_rng(seed)
    pieces_a, pieces_b = [], []
    for _ in range(n):
        s, s2 = rng.uniform(-50, 50, 2), rng.uniform(-50, 50, 2)
        e, e2 = s + rng.uniform(-30, 30, 2), s2 + rng.uniform(-30, 30, 2)
        pieces_a.append(ContactPiece(0, s, e, s, e, 1, (1, 2)))
        pieces_b.append(ContactPiece(1, s2, e2, s2, e2, 3, (3, 4)))
    sign = np.where(rng.random(n) < 0.5, 1, -1).astype(np.int64)
    return ContactRows.stack(pieces_a), ContactRows.stack(pieces_b), sign


def _offset(psi: np.ndarray, a: ContactRows, b: ContactRows, sign: np.ndarray) -> np.ndarray:
    return chord_offset(psi, a, b, COM, sign, WIDTH)


def test_every_dense_minimum_of_the_offset_is_a_stationary_direction_found() -> None:
    a, b, sign = _pairs(300, 5)
    lo = np.full((300, 1), -math.pi)
    hi = np.full((300, 1), math.pi)
    found = chord_offset_extrema(lo, hi, np.ones((300, 1), dtype=bool), a, b, COM, sign, WIDTH)
    grid = np.linspace(-math.pi, math.pi, 20001)
    signed = _offset(np.broadcast_to(grid, (300, len(grid))), a, b, sign)
    vals = np.abs(signed)
    checked = 0
    for r in range(300):
        v = vals[r]
        interior = (v[1:-1] < v[:-2]) & (v[1:-1] < v[2:]) & np.isfinite(v[:-2] + v[2:])
        for i in np.flatnonzero(interior) + 1:
            if np.sign(signed[r, i - 1]) != np.sign(signed[r, i + 1]):
                continue  # a zero: a line through the com, chord_directions' event
            gap = np.abs(np.angle(np.exp(1j * (found[r] - grid[i]))))
            assert np.nanmin(gap) <= 2 * (grid[1] - grid[0]), (r, grid[i], found[r])
            checked += 1
    assert checked > 50


def test_each_stationary_direction_is_flat_and_inside_its_arc() -> None:
    a, b, sign = _pairs(300, 9)
    rng = np.random.default_rng(1)
    lo = rng.uniform(-math.pi, math.pi, (300, 2))
    hi = lo + rng.uniform(0.1, 2.5, (300, 2))
    found = chord_offset_extrema(lo, hi, np.ones((300, 2), dtype=bool), a, b, COM, sign, WIDTH)
    rows, cols = np.nonzero(np.isfinite(found))
    assert len(rows) > 100
    arc = cols // 4
    psi = found[rows, cols]
    assert np.all((psi >= lo[rows, arc]) & (psi <= hi[rows, arc]))
    h = 1e-5
    sub_a, sub_b = a.take(rows), b.take(rows)
    around = _offset(psi[:, None] + np.array([-h, 0.0, h]), sub_a, sub_b, sign[rows])
    slope = (around[:, 2] - around[:, 0]) / (2 * h)
    curvature = np.abs(around[:, 2] - 2 * around[:, 1] + around[:, 0]) / h**2
    assert np.all(np.abs(slope) <= 1e-6 * (1 + curvature + np.abs(around[:, 1])))


def test_chords_through_a_point_have_the_width() -> None:
    a, b, sign = _pairs(200, 3)
    rng = np.random.default_rng(4)
    points = rng.uniform(-40, 40, (200, 1, 2))
    psi = chord_directions(points, a, b, sign, WIDTH)
    rows, cols = np.nonzero(np.isfinite(psi))
    assert len(rows) > 50
    u = np.stack([np.cos(psi[rows, cols]), np.sin(psi[rows, cols])], axis=1)
    n = np.stack([-u[:, 1], u[:, 0]], axis=1)
    x = points[rows, 0]

    def hit(rows_c: ContactRows) -> np.ndarray:
        d = rows_c.line_end[rows] - rows_c.line_start[rows]
        # the line through x along u meets the contact's line where n . (y - x) = 0
        t = np.einsum("ij,ij->i", n, x - rows_c.line_start[rows]) / np.einsum("ij,ij->i", n, d)
        return rows_c.line_start[rows] + t[:, None] * d

    p, q = hit(a), hit(b)
    width = sign[rows] * np.einsum("ij,ij->i", q - p, u)
    assert np.allclose(width, WIDTH, rtol=1e-9, atol=1e-9)
