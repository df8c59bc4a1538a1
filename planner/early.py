"""Pairs settled before any search, as arrays over all pairs at once.

Most pairs that pass the friction test of their features' cones still cannot be gripped
for a plain reason: a feature has no contact piece left once the epsilon stay-out is
taken off ("epsilon"), or no axis with its force direction in the friction arcs can meet
both pieces in the right order ("friction", ``directions.lines_can_meet``). On a
finely tessellated slice these are most of the pairs (on a 600-vertex gear, 123k of
158k), so they are found here with a few array operations, before any per-pair object
is made. Only here: ``batch.solve_batch`` evaluates the other pairs, and given one of
these it would reach the same verdict by full evaluation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from planner.directions import lines_can_meet
from planner.friction import ANGLE_SLACK_RAD
from planner.geometry import FloatArray, take_rows
from planner.lines import ContactPiece, ContactRows
from planner.pair_table import REASONS

__all__ = ["PieceTable", "arc_rows", "early_reasons"]

IntArray = npt.NDArray[np.int64]
BoolArray = npt.NDArray[np.bool_]

def arc_rows(
    alpha_a: FloatArray, alpha_b: FloatArray, beta: FloatArray
) -> tuple[FloatArray, FloatArray, BoolArray]:
    """Friction arcs in theta (relative to feature a's normal), ``(J, 3)`` lo/hi and
    validity, elementwise as ``friction.friction_arcs`` gives them for one pair."""
    shifts = np.array([-2.0 * math.pi, 0.0, 2.0 * math.pi])
    lo = np.maximum(-alpha_a[:, None], beta[:, None] - alpha_b[:, None] + shifts)
    hi = np.minimum(alpha_a[:, None], beta[:, None] + alpha_b[:, None] + shifts)
    valid = hi >= lo - ANGLE_SLACK_RAD
    return lo, np.maximum(hi, lo), np.asarray(valid)


@dataclass(frozen=True, slots=True)
class PieceTable:
    """Every feature's contact pieces as rows: feature f owns rows
    ``first[f] : first[f] + count[f]``."""

    rows: ContactRows
    first: IntArray
    count: IntArray

    @staticmethod
    def of(pieces: list[tuple[ContactPiece, ...]]) -> PieceTable:
        count = np.array([len(p) for p in pieces], dtype=np.int64)
        first = np.concatenate([[0], np.cumsum(count)[:-1]]).astype(np.int64)
        flat = [pc for feature_pieces in pieces for pc in feature_pieces]
        return PieceTable(ContactRows.stack(flat), first, count)

    def pairs(self, fa: IntArray, fb: IntArray) -> tuple[IntArray, IntArray, IntArray]:
        """All piece pairs of the feature pairs ``(fa, fb)``: per piece pair its feature
        pair's index and its two rows, feature pair by feature pair."""
        n_a, n_b = self.count[fa], self.count[fb]
        per_pair = n_a * n_b
        owner = np.repeat(np.arange(len(fa)), per_pair)
        starts = np.concatenate([[0], np.cumsum(per_pair)[:-1]]).astype(np.int64)
        local = np.arange(len(owner)) - starts[owner]
        row_a = self.first[fa][owner] + local // n_b[owner]
        row_b = self.first[fb][owner] + local % n_b[owner]
        return owner, row_a, row_b


def early_reasons(
    table: PieceTable,
    fa: IntArray,
    fb: IntArray,
    sign: IntArray,
    nu_a: FloatArray,
    arcs: tuple[FloatArray, FloatArray, BoolArray],
    tol: float,
) -> npt.NDArray[np.int8]:
    """Per feature pair (in one mode each: ``sign``) the code in ``pair_table.REASONS`` of
    "epsilon" or "friction", or -1 when only the search can tell; ``arcs`` as ``arc_rows``
    gives them. (A plan asks for one chunk of its pairs at a time, which bounds the rows
    stacked here.)"""
    no_piece = (table.count[fa] == 0) | (table.count[fb] == 0)
    owner, row_a, row_b = table.pairs(fa, fb)
    shift = nu_a[owner][:, None]
    meets = lines_can_meet(
        table.rows.take(row_a),
        table.rows.take(row_b),
        sign[owner],
        take_rows(arcs[0], owner) + shift,
        take_rows(arcs[1], owner) + shift,
        take_rows(arcs[2], owner),
        tol,
    )
    can_meet = np.zeros(len(fa), dtype=bool)
    can_meet[owner[meets]] = True
    codes = np.where(can_meet, -1, REASONS.index("friction"))
    return np.where(no_piece, REASONS.index("epsilon"), codes).astype(np.int8)
