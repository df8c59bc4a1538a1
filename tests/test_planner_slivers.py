"""Spikes and slits of no width: a hair of material hanging into a notch, a crack into a
square. Both are valid polygons to shapely; neither has a width a jaw could hold or enter.

The needle was found by a random search against the oracle: a notch in the left side of a
square, whose upper wall ends 6.7e-16 right of the side, from where the ring runs back
down along the side to (0, 5.87) and up again. The difference of the two edges' angles
there is pi - 4e-16, which the wrap into [-pi, pi) rounded to -pi: the needle's convex tip
became a reflex contact with a 180-degree fan, and grips were reported on it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from oracle import build_model
from oracle_compare import disagreements
from shapely.geometry import Polygon

import planner
from planner.slice_model import build_slice_model

TIP = (0.0, 5.866025403784439)
NEEDLE = Polygon([(0.0, 10.0), (10.0, 10.0), (10.0, 0.0), (0.0, 0.0), (0.0, 2.4019237886466858),
                  (4.5, 5.0), (6.661338147750939e-16, 7.598076211353316), TIP, (0.0, 10.0)])
SLIT_TIP = (5.0, 4.0)
# a square with a crack from its top edge down to (5, 4), 6.7e-16 wide at the top
SLIT = Polygon([(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (5.0 + 6.661338147750939e-16, 10.0),
                SLIT_TIP, (5.0, 10.0), (0.0, 10.0)])


def _model(geom: Polygon, collinear_tol: float) -> planner.SliceModel:
    return build_slice_model(geom, com=None, corner_angle_rad=math.radians(20.0),
                             collinear_tol=collinear_tol)


def _vertex(model: planner.SliceModel, xy: tuple[float, float]) -> int | None:
    at = np.flatnonzero(np.all(model.edge_start == xy, axis=1))
    return int(at[0]) if len(at) else None


def test_both_slivers_are_valid_polygons_of_no_width() -> None:
    for geom, tip in ((NEEDLE, TIP), (SLIT, SLIT_TIP)):
        assert geom.is_valid
        ring = list(geom.exterior.coords)[:-1]
        assert tip in ring
        without = Polygon([xy for xy in ring if xy != tip])
        assert without.is_valid
        assert abs(geom.area - without.area) < 1e-14


def test_without_a_tolerance_the_needle_tip_is_convex_and_no_contact() -> None:
    model = _model(NEEDLE, 0.0)
    tip = _vertex(model, TIP)
    assert tip is not None
    # the material turns left by nearly pi there: interior angle ~4e-16, a corner
    assert math.pi - 1e-12 < model.turn_rad[tip] <= math.pi
    assert any(np.array_equal(c, TIP) for c in model.corners)
    reflex_at = [tuple(s) for s, e in zip(model.feat_start, model.feat_end, strict=True)
                 if np.array_equal(s, e)]
    assert TIP not in reflex_at
    # the notch's upper wall still ends in a reflex vertex
    assert (6.661338147750939e-16, 7.598076211353316) in reflex_at


def test_without_a_tolerance_the_slit_tip_is_reflex() -> None:
    model = _model(SLIT, 0.0)
    tip = _vertex(model, SLIT_TIP)
    assert tip is not None
    assert -math.pi <= model.turn_rad[tip] < -math.pi + 1e-12
    reflex_at = [tuple(s) for s, e in zip(model.feat_start, model.feat_end, strict=True)
                 if np.array_equal(s, e)]
    assert SLIT_TIP in reflex_at


def test_the_tolerance_drops_both_tips() -> None:
    needle = _model(NEEDLE, 1e-9)
    assert _vertex(needle, TIP) is None
    assert len(needle.edge_start) == 7  # the notched square: the needle's sides are one edge
    slit = _model(SLIT, 1e-9)
    # the slit's sides close up, and what is left of the top edge merges into one
    assert sorted(map(tuple, slit.edge_start)) == [(0, 0), (0, 10), (10, 0), (10, 10)]


@pytest.mark.parametrize("mode", ["squeeze", "expand", "both"])
@pytest.mark.parametrize("mu", [0.0, 0.3, 1.0])
@pytest.mark.parametrize("com", [None, (0.0, 0.0)])
def test_the_needle_part_agrees_with_the_oracle(
        mode: str, mu: float, com: tuple[float, float] | None) -> None:
    params = planner.PlanParams(mu=mu, epsilon=0.0, corner_angle_deg=0.0, mode=mode)
    doc = planner.plan(NEEDLE, params=params, com=com).to_json()
    assert not [f for f in doc["features"] if f["kind"] == "reflex" and f["start"] == list(TIP)]
    model = build_model(NEEDLE, com=com, corner_angle_deg=0.0)
    problems = disagreements(model, doc, params)
    assert not problems, "\n".join(problems)
