"""The pre-filter that drops contact pairs no axis within the cones can join.

``directions.lines_can_meet`` rules a contact pair out before any candidate direction is
evaluated, so a wrong "no" turns a grippable pair into a friction failure. On random slices
every ruled-out pair is sampled densely along its arcs and evaluated exactly (opening
bounds and blockers ignored): no direction may hold an axis. A hand-made pair checks that
the filter does rule out what it should.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, Phase, given, note, settings
from oracle_shapes import Case, cases
from shapely.geometry import Polygon
from test_planner_batched import _problems

from planner.directions import lines_can_meet
from planner.lines import ContactRows, free_offsets
from planner.pair_solver import PairProblem, arcs_psi

SETTINGS = settings(max_examples=80, deadline=None, derandomize=True,
                    phases=(Phase.explicit, Phase.reuse, Phase.generate),
                    suppress_health_check=[HealthCheck.too_slow])


def _rows(probs: list[PairProblem]) -> tuple[ContactRows, ContactRows, np.ndarray, np.ndarray,
                                             np.ndarray, np.ndarray]:
    pa, pb, sign, arcs = [], [], [], []
    for prob in probs:
        for a in prob.pieces_a:
            for b in prob.pieces_b:
                pa.append(a)
                pb.append(b)
                sign.append(prob.sign)
                arcs.append(arcs_psi(prob.angles))
    width = max((len(x) for x in arcs), default=1)
    lo, hi = np.zeros((len(pa), width)), np.zeros((len(pa), width))
    ok = np.zeros((len(pa), width), dtype=bool)
    for r, row in enumerate(arcs):
        for k, (x, y) in enumerate(row):
            lo[r, k], hi[r, k], ok[r, k] = x, y, True
    return (ContactRows.stack(pa), ContactRows.stack(pb), np.array(sign, dtype=np.int64),
            lo, hi, ok)


@SETTINGS
@given(cases())
def test_ruled_out_pairs_have_no_axis(case: Case) -> None:
    note(case.describe())
    probs, tol = _problems(case)
    if not probs:
        return
    a, b, sign, lo, hi, ok = _rows(probs)
    can = lines_can_meet(a, b, sign, lo, hi, ok, tol)
    out = np.flatnonzero(~can)
    note(f"{len(out)} of {len(can)} contact pairs ruled out")
    if not len(out):
        return
    samples = np.linspace(0.0, 1.0, 2001)
    for k in range(lo.shape[1]):
        rows = out[ok[out, k]]
        psi = lo[rows, k][:, None] + (hi[rows, k] - lo[rows, k])[:, None] * samples
        found, _ = free_offsets(psi, a.take(rows), b.take(rows), sign=sign[rows],
                                min_width=0.0, max_width=math.inf, com=probs[0].com, tol=tol)
        assert not found.any()


def test_a_pair_out_of_reach_is_ruled_out_and_one_in_reach_is_not() -> None:
    """A bar with two slots and a tooth between them. The tooth's two sides (x = 35
    and 45) are joined by nearly horizontal axes; the slots' outer walls (x = 30, whose
    material lies at x < 30, and x = 50, at x > 50) pass the pair friction test (their
    normals are opposite), but every axis within their cones points from one wall away
    from the other, so no squeeze axis joins them."""
    ring = [(0, 0), (60, 0), (60, 10), (50, 10), (50, 2), (45, 2), (45, 10), (35, 10),
            (35, 2), (30, 2), (30, 10), (0, 10)]
    case = Case(Polygon(ring), None, {"mu": 0.3, "epsilon": 0.0, "max_opening": 100.0,
                                      "min_opening": 0.0, "corner_angle_deg": 0.0,
                                      "mode": "squeeze", "rank_by": "friction"})
    probs, tol = _problems(case)

    def x_of(prob: PairProblem, side: str) -> float | None:
        piece = (prob.pieces_a if side == "a" else prob.pieces_b)[0]
        if piece.is_point or piece.line_start[0] != piece.line_end[0]:
            return None
        return float(piece.line_start[0])

    verdict = {}
    for prob in probs:
        xs = (x_of(prob, "a"), x_of(prob, "b"))
        a, b, sign, lo, hi, ok = _rows([prob])
        verdict[xs] = bool(lines_can_meet(a, b, sign, lo, hi, ok, tol)[0])
    # the slots' walls at x = 30, 35, 45, 50: 35 faces 45 across the middle tooth's slot
    across = [v for xs, v in verdict.items() if set(xs) == {35.0, 45.0}]
    assert across == [True]
    far = [v for xs, v in verdict.items() if set(xs) == {30.0, 50.0}]
    assert far and not any(far)
