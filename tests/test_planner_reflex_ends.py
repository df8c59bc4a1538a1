"""Squeeze paths that leave a contact at a reflex vertex, on an L, by hand.

A path that leaves a contact at a reflex vertex into the material crosses no edge where
it enters (it starts inside). An expand path can stay inside to its other end, which only
the rule on the contacts' own reflex ends sees (test_planner_cases has such a hole); a
squeeze ray must leave the part again, and is blocked where it does. These cases pin that
down at the corner itself, where the contact's own vertex is not a blocker: into the
vertical leg is blocked, along its side or away from it is not.

The inner corner V = (40, 40) is reflex, the top of the horizontal leg,
(100, 40) -> (40, 40), ends there, and the vertical leg's material fills x < 40 above it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import Polygon

import planner
from planner.contact_rows import MAX_WEDGES, ContactPiece, ContactRows
from planner.errors import InvalidGeometryError
from planner.lines import evaluate_rows
from planner.plan_context import plan_context
from planner.slice_model import build_slice_model

L_SHAPE = Polygon([(0, 0), (100, 0), (100, 40), (40, 40), (40, 100), (0, 100)])
V = np.array([40.0, 40.0])


def _edge_from(model: planner.SliceModel, start: tuple[float, float]) -> int:
    (e,) = np.flatnonzero(np.all(model.edge_start == start, axis=1))
    return int(e)


def _evaluate(psi_deg: float, offsets: list[float], *, mode: str = "squeeze") -> list[bool]:
    """Validity of the lines with force direction ``psi_deg`` at the bottom edge (p) and
    the given offsets, for the pair (bottom edge, top of the horizontal leg)."""
    params = planner.PlanParams(mu=1.0, epsilon=0.0, corner_angle_deg=0.0, max_opening=500.0)
    model = build_slice_model(L_SHAPE, com=None, corner_angle_rad=0.0, collinear_tol=1e-9)
    ctx = plan_context(model, params, None)
    bottom, top = _edge_from(model, (0.0, 0.0)), _edge_from(model, (100.0, 40.0))
    (a,), (b,) = ctx.pieces[bottom], ctx.pieces[top]
    k = len(offsets)
    ev = evaluate_rows(
        np.full(k, math.radians(psi_deg)),
        ContactRows.stack([a] * k),
        ContactRows.stack([b] * k),
        sign=np.full(k, 1 if mode == "squeeze" else -1),
        min_width=0.0,
        max_width=500.0,
        com=model.com,
        tol=ctx.tol,
        blockers=ctx.blockers,
        queries=np.array(offsets)[:, None],
        queries_only=True,
    )
    return ev.query_free[:, 0].tolist()


def _offset(point: np.ndarray, psi_deg: float) -> float:
    model = build_slice_model(L_SHAPE, com=None, corner_angle_rad=0.0, collinear_tol=1e-9)
    rel = point - model.com
    psi = math.radians(psi_deg)
    return float(-math.sin(psi) * rel[0] + math.cos(psi) * rel[1])


def test_the_top_edge_reaches_the_reflex_corner() -> None:
    model = build_slice_model(L_SHAPE, com=None, corner_angle_rad=0.0, collinear_tol=1e-9)
    ctx = plan_context(model, planner.PlanParams(epsilon=0.0), None)
    (piece,) = ctx.pieces[_edge_from(model, (100.0, 40.0))]
    assert len(piece.wedges) == 1
    assert piece.wedges[0][:2] == (40.0, 40.0)
    (bottom,) = ctx.pieces[_edge_from(model, (0.0, 0.0))]
    assert bottom.wedges == ()  # both its ends are convex


@pytest.mark.parametrize("psi_deg", [95.0, 100.0, 120.0])
def test_leaving_the_corner_up_and_to_the_left_enters_the_vertical_leg(psi_deg: float) -> None:
    # through V, and 0.5 mm to the right of it along the top edge (where the path crosses
    # the vertical leg's edge just above V): blocked at both
    beside = V + np.array([0.5, 0.0])
    assert _evaluate(psi_deg, [_offset(V, psi_deg), _offset(beside, psi_deg)]) == [False, False]


@pytest.mark.parametrize("psi_deg", [60.0, 80.0, 90.0])
def test_leaving_the_corner_up_or_to_the_right_is_clear(psi_deg: float) -> None:
    # at 90 degrees the path runs along the vertical leg's edge: touching is allowed
    beside = V + np.array([0.5, 0.0])
    assert _evaluate(psi_deg, [_offset(V, psi_deg), _offset(beside, psi_deg)]) == [True, True]


def test_a_piece_with_too_many_corner_wedges_is_refused_clearly() -> None:
    wedge = (1.0, 2.0, 0.0, 4.0)
    start, end = np.array([0.0, 0.0]), np.array([1.0, 0.0])
    with pytest.raises(InvalidGeometryError, match=r"rings touch at one point"):
        ContactPiece(0, start, end, start, end, 0, (0, 1), (wedge,) * (MAX_WEDGES + 1))
