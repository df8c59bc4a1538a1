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
from shapely.geometry.polygon import orient

import planner
from planner.geometry import angle_of, wrap_pi
from planner.slice_model import _turns, build_slice_model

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


def _tip_turn(geom: Polygon, tip: tuple[float, float]) -> float:
    """The planner's signed turn at ``tip`` of the counter-clockwise ring, before any
    merging (which drops such a tip)."""
    ring = np.array(orient(geom).exterior.coords)[:-1]
    direction = np.roll(ring, -1, axis=0) - ring
    prev_edge = (np.arange(len(ring)) - 1) % len(ring)
    turn = _turns(direction, prev_edge, angle_of(direction))
    (at,) = np.flatnonzero(np.all(ring == tip, axis=1))
    return float(turn[at])


def test_the_needle_tip_turns_left_and_the_slit_tip_right() -> None:
    """The angles' difference rounds both to -pi; the cross product tells them apart."""
    assert math.pi - 1e-12 < _tip_turn(NEEDLE, TIP) <= math.pi
    assert -math.pi <= _tip_turn(SLIT, SLIT_TIP) < -math.pi + 1e-12
    # what the difference of angles alone gives at the needle's tip
    ring = np.array(orient(NEEDLE).exterior.coords)[:-1]
    (at,) = np.flatnonzero(np.all(ring == TIP, axis=1))
    d_in, d_out = ring[at] - ring[at - 1], ring[(at + 1) % len(ring)] - ring[at]
    assert wrap_pi(angle_of(d_out) - angle_of(d_in)) == -math.pi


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


def _hair(angle_rad: float, length: float) -> Polygon:
    """The notched square with a needle of ``length`` hanging from the end of the notch's
    upper wall, its two sides meeting at ``angle_rad`` at the tip."""
    top_y = 7.598076211353316
    return Polygon([(0.0, 10.0), (10.0, 10.0), (10.0, 0.0), (0.0, 0.0),
                    (0.0, 2.4019237886466858), (4.5, 5.0),
                    (length * math.tan(angle_rad), top_y), (0.0, top_y - length), (0.0, 10.0)])


@pytest.mark.parametrize(("angle_rad", "length", "dropped"), [
    (5e-9, 1.0, True),     # 5e-9 wide at most: under the slack of 1.4e-8, though the
    (2e-8, 0.05, True),    # sides meet at more than collinear_tol
    (2e-8, 1.0, False),    # 2e-8 wide at its root: material a jaw must not cross
    (1e-5, 1.732, False),
])
def test_a_hair_goes_when_it_is_no_wider_than_the_touching_slack(
        angle_rad: float, length: float, dropped: bool) -> None:
    geom = _hair(angle_rad, length)
    model = _model(geom, 1e-9)
    tip = (0.0, 7.598076211353316 - length)
    assert (_vertex(model, tip) is None) == dropped
    if not dropped:
        return
    for mode in ("squeeze", "expand"):
        params = planner.PlanParams(mu=1.0, epsilon=0.0, corner_angle_deg=0.0, mode=mode)
        for com in (None, (0.0, 0.0)):
            doc = planner.plan(geom, params=params, com=com).to_json()
            problems = disagreements(build_model(geom, com=com, corner_angle_deg=0.0), doc,
                                     params)
            assert not problems, "\n".join(problems)
