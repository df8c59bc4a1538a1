"""The checks the paper itself gives (docs/grip-model.md)."""

from __future__ import annotations

import math

import pytest
from oracle import build_model
from oracle_compare import disagreements
from shapely.geometry import Polygon, box

import planner

RECT = box(0.0, 0.0, 40.0, 20.0)
# Equilateral triangle of side 10: edge normals 120 degrees apart, so every pair of edges
# has beta = 60 degrees and passes the friction test exactly when 2 * alpha >= 60 degrees.
H = 5.0 * math.sqrt(3.0)
TRIANGLE = Polygon([(0.0, 0.0), (10.0, 0.0), (5.0, H)])


@pytest.mark.parametrize("mu", [0.0, 0.3, 0.99])
def test_rectangle_has_six_pairs_and_two_pass_with_mu_below_one(mu: float) -> None:
    # Figure 9: n = 4 gives 6 edge pairs; adjacent edges meet at 90 degrees, which needs
    # alpha >= 45 degrees (mu >= 1), so only the 2 pairs of opposite edges remain.
    params = planner.PlanParams(mu=mu, epsilon=0.5)
    doc = planner.plan(RECT, params=params).to_json()
    assert doc["counts"]["pairs_total"] == 6
    assert doc["counts"]["pairs_friction_ok"] == 2
    ids = {f["id"]: f for f in doc["features"]}
    for pr in doc["pairs"]:
        a, b = (ids[x] for x in pr["features"])
        assert abs(math.remainder(a["normal_deg"] - b["normal_deg"], 360.0)) == pytest.approx(180)
        assert pr["beta_deg"] == pytest.approx(0.0, abs=1e-12)
    assert not disagreements(build_model(RECT, corner_angle_deg=20.0), doc, params)


def test_rectangle_adjacent_pairs_pass_once_mu_exceeds_one() -> None:
    doc = planner.plan(RECT, params=planner.PlanParams(mu=1.5, epsilon=0.5)).to_json()
    assert doc["counts"]["pairs_total"] == 6
    assert doc["counts"]["pairs_friction_ok"] == 6


def test_equilateral_triangle_cannot_be_gripped_below_30_degrees() -> None:
    params = planner.PlanParams(mu=math.tan(math.radians(29.0)), epsilon=0.01)
    doc = planner.plan(TRIANGLE, params=params).to_json()
    assert doc["counts"]["pairs_total"] == 3
    assert doc["counts"]["pairs_friction_ok"] == 0
    assert doc["grips"] == []
    assert doc["grippable"] is False


def test_equilateral_triangle_can_be_gripped_above_30_degrees() -> None:
    params = planner.PlanParams(mu=math.tan(math.radians(31.0)), epsilon=0.01)
    doc = planner.plan(TRIANGLE, params=params).to_json()
    assert doc["counts"]["pairs_friction_ok"] == 3
    assert doc["grippable"] is True
    # Each pair is a 60-degree wedge; its balanced axis is perpendicular to the wedge's
    # bisector, i.e. parallel to the third edge. Through the centroid (5, H/3) that axis
    # cuts both edges of the wedge at one third of the way from the third edge: the
    # contacts are the trisection points, the width is 10 * 2/3, phi = delta = 0, and
    # the axis is 30 degrees off each edge normal (friction_use 30/31).
    assert len(doc["grips"]) == 3
    for g in doc["grips"]:
        assert g["phi_deg"] == pytest.approx(0.0, abs=1e-9)
        assert g["delta"] == pytest.approx(0.0, abs=1e-9)
        assert g["width"] == pytest.approx(20.0 / 3.0, rel=1e-12)
        assert g["friction_use"] == pytest.approx(30.0 / 31.0, rel=1e-9)
        assert g["mu_required"] == pytest.approx(math.tan(math.radians(30.0)), rel=1e-9)
    horizontal = [g for g in doc["grips"] if abs(g["p"][1] - g["q"][1]) < 1e-9]
    assert len(horizontal) == 1
    xs = sorted([horizontal[0]["p"][0], horizontal[0]["q"][0]])
    assert xs == pytest.approx([5.0 / 3.0, 10.0 - 5.0 / 3.0], rel=1e-12)
    assert horizontal[0]["p"][1] == pytest.approx(H / 3.0, rel=1e-12)
    assert not disagreements(build_model(TRIANGLE, corner_angle_deg=20.0), doc, params)
