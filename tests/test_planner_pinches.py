"""Jaw paths through a point where rings of one polygon touch (a pinch), docs/grip-model.md.

A squeeze ray from a hole may pass to the outside through a point where the hole touches
its outer ring: it only touches the material there. These tests put a hole's corner on
the middle of an outer edge (and two holes' corners at one point, and a hole's corner on
another hole's edge), with grips worked out by hand and the exhaustive oracle.

Conventions as in test_planner_cases: an edge's inward normal is its direction turned
+90 degrees, beta is the angle from a's normal to b's reversed normal, gamma = beta *
alpha_a / (alpha_a + alpha_b); directions are degrees counter-clockwise from +x.
"""

from __future__ import annotations

import math
from typing import Any

import pytest
from hypothesis import HealthCheck, Phase, given, note, settings
from oracle import build_model
from oracle_compare import disagreements
from oracle_pinch_shapes import pinch_cases
from oracle_shapes import Case
from shapely import affinity
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry
from test_planner_batched import _problems, _same
from test_planner_blocked_arcs import _valid_in_certified
from test_planner_cases import check, edge, grip_with, pair, reflex

import planner
from planner.access_batch import search_accessible
from planner.contact_rows import ContactPiece
from planner.geometry import TWO_PI
from planner.pair_solver import _search, arcs_psi
from planner.plan_context import plan_context
from planner.slice_model import build_slice_model

SQUARE = [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)]
# a triangular hole whose corner X = (5, 0) touches the middle of the bottom edge; its
# cone at X spans 53.13 to 126.87 degrees (atan(4/3) either side of straight up)
TRI = Polygon(SQUARE, [[(5.0, 0.0), (8.0, 4.0), (2.0, 4.0)]])
TOP, HOLE_TOP = edge((10, 10), (0, 10)), edge((2, 4), (8, 4))
# a pentagonal hole with its corner at X, whose edges there (to (3, 2) and (7, 2)) are
# not next to its top edge, and X inside its ring's list of vertices: a run of the hole's
# edges through X would say the jaw paths through X enter the material
PENTAGON = Polygon(SQUARE, [[(7.0, 2.0), (5.0, 0.0), (3.0, 2.0), (3.5, 4.0), (6.5, 4.0)]])
# two triangular holes with corners at X: three rings meet there
TWO = Polygon(SQUARE, [[(5.0, 0.0), (8.0, 4.0), (6.0, 4.0)], [(5.0, 0.0), (4.0, 4.0), (2.0, 4.0)]])
# an arm below the square leaves an outside gap under X: expand jaws in the hole and in
# the gap push apart through X
C_SHAPE = Polygon([(-3, -6), (10, -6), (10, -4), (0, -4), (0, 0), (10, 0), (10, 10), (-3, 10)],
                  [[(5.0, 0.0), (8.0, 4.0), (2.0, 4.0)]])
ARM_TOP = edge((10, -4), (0, -4))


def _plan(geom: BaseGeometry, com: tuple[float, float] | None = None, **kw: Any) -> dict[str, Any]:
    return planner.plan(geom, params=planner.PlanParams(**kw), com=com).to_json()


def _agrees(geom: BaseGeometry, com: tuple[float, float] | None, **kw: Any) -> dict[str, Any]:
    params = planner.PlanParams(**kw)
    doc = planner.plan(geom, params=params, com=com).to_json()
    model = build_model(geom, com=com, corner_angle_deg=params.corner_angle_deg)
    problems = disagreements(model, doc, params)
    assert not problems, "\n".join(problems)
    return doc


def test_a_jaw_path_from_a_hole_through_its_corner_on_an_outer_edge_is_clear() -> None:
    # com: the square (area 100 at (5, 5)) minus the hole (12 at (5, 8/3)): (5, 468/88).
    # Top edge / hole's top edge: normals down and up, beta = 0 = gamma. A squeeze ray
    # from the hole's top edge downwards leaves the hole only through X = (5, 0), so the
    # accessible axes are the lines through X; the one with theta = 0 is x = 5, through
    # the com: phi = delta = 0, the unconstrained optimum itself. It used to be refused
    # (the pair reported "accessibility"), X being inside the bottom edge.
    doc = _agrees(TRI, None, mu=0.3, epsilon=0.5)
    assert doc["slice"]["com"] == pytest.approx([5.0, 468.0 / 88.0])
    pr = pair(doc, TOP, HOLE_TOP)
    assert pr["reason"] is None and pr["cones"] == []
    (g,) = pr["grips"]
    check(grip_with(pr, (5, 10), (5, 4)), phi_deg=0, delta=0, width=6, objective="both",
          perturbed=False, friction_use=0)
    # ties on friction use and delta rank by p: (5, 0), then (5, 10), then (10, 5.32)
    assert [x["p"] for x in doc["grips"]][1] == pytest.approx([5.0, 10.0])
    assert g["rank"] == 2


def test_features_and_pair_counts_stay_those_of_the_rings() -> None:
    """The split at the pinch is the blockers' alone: features, ids and counts are the
    rings' own (4 outer edges, 3 hole edges, 3 reflex hole corners)."""
    doc = _plan(TRI, mu=0.3)
    ids = [f["id"] for f in doc["features"]]
    assert ids == ["r0e0", "r0e1", "r0e2", "r0e3", "r1e0", "r1e1", "r1e2", "r1v0", "r1v1", "r1v2"]
    assert doc["features"][0]["start"] == [0.0, 0.0] and doc["features"][0]["end"] == [10.0, 0.0]
    assert doc["counts"]["pairs_total"] == 45


@pytest.mark.parametrize(("hole", "hole_top"), [(TRI, HOLE_TOP),
                                               (PENTAGON, edge((3.5, 4), (6.5, 4)))])
def test_an_off_centre_com_gets_perturbed_grips_and_a_cone_at_the_pinch(
        hole: Polygon, hole_top: Any) -> None:
    # com (6, 5): x = 6 is the unconstrained optimum, but its ray from (6, 4) meets the
    # hole's edge at X's right and enters the material. Through X the axes with |theta|
    # <= alpha = atan(0.3) = 16.70 deg are valid (p at x = 5 +- 3 on the top edge, clear
    # of the corners' 0.5; q at 5 +- 1.2 on the hole's top edge, the path from it to X
    # inside the hole, whose cone at X is wider: 36.87 or 45 deg):
    # - least phi: theta = 0, x = 5: phi 0, delta 1;
    # - least delta: the line through X and the com, direction (1, 5) from X: theta =
    #   atan(1/5), delta 0, p = X + 2 (1, 5) = (7, 10), q = X + 0.8 (1, 5) = (5.8, 4).
    doc = _agrees(hole, (6.0, 5.0), mu=0.3, epsilon=0.5)
    pr = pair(doc, TOP, hole_top)
    assert len(pr["grips"]) == 2
    check(grip_with(pr, (5, 10), (5, 4), tol=1e-9), phi_deg=0, delta=1, width=6,
          objective="friction", perturbed=True)
    check(grip_with(pr, (7, 10), (5.8, 4)), phi_deg=math.degrees(math.atan(0.2)), delta=0,
          width=math.hypot(1.2, 6.0), objective="torque", perturbed=True)
    alpha = math.degrees(math.atan(0.3))
    assert pr["cones"], "a perturbed pair lists its cones"
    for cone in pr["cones"]:
        assert cone["apex"] == pytest.approx([5.0, 0.0])
        # d = (q - p)/|q - p| points down, alpha either side of -90 degrees
        assert cone["theta_min_deg"] == pytest.approx(-90.0 - alpha, abs=1e-6)
        assert cone["theta_max_deg"] == pytest.approx(-90.0 + alpha, abs=1e-6)


@pytest.mark.parametrize("turn_deg", [90.0, 37.0])
def test_the_pinch_grips_mirror_and_turn_with_the_part(turn_deg: float) -> None:
    """The same part mirrored (x -> -x) and turned: the same phi and delta, contacts and
    the cone's apex carried along, axis directions turned."""
    def move(x: float, y: float) -> tuple[float, float]:
        c, s = math.cos(math.radians(turn_deg)), math.sin(math.radians(turn_deg))
        return (c * -x - s * y, s * -x + c * y)

    moved = affinity.rotate(affinity.scale(TRI, -1.0, 1.0, origin=(0, 0)), turn_deg, origin=(0, 0))
    doc = planner.plan(moved, params=planner.PlanParams(mu=0.3, epsilon=0.5),
                       com=move(6.0, 5.0)).to_json()
    pr = pair(doc, edge(move(10, 10), move(0, 10)), edge(move(2, 4), move(8, 4)))
    check(grip_with(pr, move(5, 10), move(5, 4), tol=1e-8), phi_deg=0, delta=1, width=6,
          perturbed=True)
    check(grip_with(pr, move(7, 10), move(5.8, 4), tol=1e-8), phi_deg=math.degrees(math.atan(0.2)),
          delta=0, width=math.hypot(1.2, 6.0), perturbed=True)
    assert all(c["apex"] == pytest.approx(list(move(5, 0)), abs=1e-9) for c in pr["cones"])
    # mirrored, the axis d = -90 deg becomes 270 - 180 = -90 deg again, then turns
    alpha = math.degrees(math.atan(0.3))
    for cone in pr["cones"]:
        width = cone["theta_max_deg"] - cone["theta_min_deg"]
        assert width == pytest.approx(2 * alpha, abs=1e-6)
        middle = 0.5 * (cone["theta_max_deg"] + cone["theta_min_deg"])
        assert math.remainder(middle - (-90.0 + turn_deg), 360.0) == pytest.approx(0, abs=1e-6)


def test_an_expand_path_through_the_pinch_crosses_the_gap_under_it() -> None:
    # Hole's top edge (normal up) / the arm's top edge y = -4 (normal down): expand
    # forces up at the hole, down at the arm, beta = 0. The open segment between the
    # jaws leaves the hole only through X, then crosses the gap -4 < y < 0. com (6, 2):
    # - least phi: x = 5, p = (5, -4) on the arm, q = (5, 4): phi 0, delta 1;
    # - least delta: through X and the com, direction (1, 2): theta = atan(1/2) = 26.57
    #   deg <= alpha = atan(0.6) = 30.96 deg, p = (3, -4), q = (7, 4), delta 0.
    # The cone: every line through X within alpha of vertical (q within 2.4 of x = 5 on
    # the hole's edge [2, 8], p on the arm's edge clear of its corner (0, -4)).
    doc = _agrees(C_SHAPE, (6.0, 2.0), mu=0.6, epsilon=0.2, mode="expand")
    pr = pair(doc, ARM_TOP, HOLE_TOP, mode="expand")
    check(grip_with(pr, (5, -4), (5, 4), tol=1e-9), phi_deg=0, delta=1, width=8,
          objective="friction", perturbed=True)
    check(grip_with(pr, (3, -4), (7, 4)), phi_deg=math.degrees(math.atan(0.5)), delta=0,
          width=math.hypot(4, 8), objective="torque", perturbed=True)
    alpha = math.degrees(math.atan(0.6))
    (cone,) = pr["cones"]
    assert cone["apex"] == pytest.approx([5.0, 0.0])
    assert cone["theta_min_deg"] == pytest.approx(90.0 - alpha, abs=1e-6)
    assert cone["theta_max_deg"] == pytest.approx(90.0 + alpha, abs=1e-6)


def test_three_rings_at_one_point_share_its_material() -> None:
    # Two holes' corners at X: the material there is the half-plane minus both cones,
    # three pieces, and the line x = 5 between the holes runs into the middle one. com:
    # the square minus two triangles of area 4 at (19/3, 8/3) and (11/3, 8/3), that is
    # (5, (500 - 64/3) / 92). Top edge / right hole's top edge y = 4, 6 <= x <= 8:
    # beta = 0, and a ray from it reaches X within the hole's cone, theta from atan(1/4)
    # (along its left edge to (6, 4)) to atan(2/4) (stopped sooner, at atan(0.45), by
    # the stay-out of 0.5 round the corner (10, 10)). Least phi is theta = atan(1/4),
    # which is also the least delta there (delta = |X - com| sin theta): one grip,
    # p = (7.5, 10), q = (6, 4). The left hole mirrors it.
    com_y = (500.0 - 64.0 / 3.0) / 92.0
    doc = _agrees(TWO, None, mu=0.5, epsilon=0.5)
    assert doc["slice"]["com"] == pytest.approx([5.0, com_y])
    theta = math.atan(0.25)
    for p, q, hole_top in (((7.5, 10), (6, 4), edge((6, 4), (8, 4))),
                           ((2.5, 10), (4, 4), edge((2, 4), (4, 4)))):
        pr = pair(doc, TOP, hole_top)
        (g,) = pr["grips"]
        check(grip_with(pr, p, q), phi_deg=math.degrees(theta), delta=com_y * math.sin(theta),
              width=6 / math.cos(theta), objective="both", perturbed=True)
        spans = [c for c in pr["cones"] if c["apex"] == pytest.approx([5.0, 0.0])]
        assert len(spans) == 1
        assert spans[0]["theta_max_deg"] - spans[0]["theta_min_deg"] == pytest.approx(
            math.degrees(math.atan(0.45) - theta), abs=1e-6)
    # squeeze contacts at the pinch itself: a hole's corner X as q, its ray leaving X out
    # of the square's bottom (one pair per hole, with the left and the right edge)
    feats = {f["id"]: f for f in doc["features"]}
    at_x = [pr for pr in doc["pairs"] if any(
        feats[x]["kind"] == "reflex" and feats[x]["start"] == [5.0, 0.0] for x in pr["features"])]
    assert sum(bool(pr["grips"]) for pr in at_x) >= 2


# -- the oracle on more pinches ------------------------------------------------------------

HAND_SHAPES = {
    "corner at the middle": TRI,
    "pentagon's corner at the middle": PENTAGON,
    "corner at three tenths": Polygon(SQUARE, [[(3.0, 0.0), (5.0, 5.0), (1.0, 3.0)]]),
    "quadrilateral on the right edge": Polygon(SQUARE, [[(10.0, 6.0), (7.0, 8.0), (5.0, 6.0),
                                                         (7.0, 4.0)]]),
    "pentagon on a slanted edge": Polygon([(0, 0), (12, 2), (9, 11), (-1, 8)],
                                          [[(6.0, 1.0), (7.5, 4.0), (6.0, 6.0), (4.0, 5.0),
                                            (3.5, 3.0)]]),
    "two holes at one point": TWO,
    "a hole's corner on another hole's edge": Polygon(
        SQUARE, [[(5.0, 0.0), (7.0, 3.0), (3.0, 3.0)], [(5.0, 3.0), (7.0, 6.0), (3.0, 6.0)]]),
    "an arm under the pinch": C_SHAPE,
}
HAND_PARAMS = [{"mu": 0.3, "epsilon": 0.2}, {"mu": 1.0, "epsilon": 0.0},
               {"mu": 0.6, "epsilon": 0.2, "corner_angle_deg": 0.0, "rank_by": "torque"},
               {"mu": 0.6, "epsilon": 0.0, "mode": "expand"},
               {"mu": 1.0, "epsilon": 0.1, "mode": "both"}]


@pytest.mark.parametrize("kw", HAND_PARAMS)
@pytest.mark.parametrize("name", sorted(HAND_SHAPES))
def test_grips_at_pinches_agree_with_the_oracle(name: str, kw: dict[str, Any]) -> None:
    _agrees(HAND_SHAPES[name], None, **kw)


NO_SHRINK = (Phase.explicit, Phase.reuse, Phase.generate)
PINCHES = settings(max_examples=120, deadline=None, derandomize=True, phases=NO_SHRINK,
                   suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


@PINCHES
@given(pinch_cases())
def test_planner_agrees_with_the_oracle_on_holes_touching_an_outer_edge(case: Case) -> None:
    note(case.describe())
    _agrees(case.geometry, case.com, **case.params)


@settings(PINCHES, max_examples=40)
@given(pinch_cases(modes=("expand", "both")))
def test_expand_grips_at_pinches_agree_with_the_oracle(case: Case) -> None:
    """A contact at a pinch judges the material by the pieces of the rings' intersection
    there, so an expand segment may leave it through the pinch into another ring's side:
    the per-pair optima are the exhaustive search's, and every grip and every sampled axis
    of every cone is valid."""
    note(case.describe())
    _agrees(case.geometry, case.com, **case.params)


@settings(PINCHES, max_examples=60)
@given(pinch_cases(modes=("squeeze", "expand")))
def test_batched_search_and_certificate_agree_with_the_exact_test_at_pinches(
        case: Case) -> None:
    """The accessible search of all pairs at once finds the per-pair search's optima, and
    no piece of directions the certificate rules out holds an axis the exact test
    (against every blocker, the split edges and shared wedges included) finds valid."""
    note(case.describe())
    probs, tol = _problems(case)
    for prob, (acc_phi, acc_delta) in zip(probs, search_accessible(probs), strict=True):
        ref = _search(prob, arcs_psi(prob.angles), accessible=True, with_width=True)
        assert _same(acc_phi, ref[0], tol), (acc_phi, ref[0])
        assert _same(acc_delta, ref[1], tol), (acc_delta, ref[1])
    _, missed = _valid_in_certified(probs)
    assert missed == 0


def test_an_island_touching_a_pinch_adds_only_its_own_material_there() -> None:
    """A triangle below the square touching X from outside: a jaw path through X must
    not enter it, but the contacts at X carry only its wedge, not the bottom edge's
    half-plane too (which hid the hole from an expand jaw at the hole's corner X)."""
    island = Polygon([(5.0, 0.0), (6.0, -3.0), (4.0, -3.0)])
    geom = MultiPolygon([TRI, island])
    _agrees(geom, None, mu=1.0, epsilon=0.0)
    doc = _agrees(geom, None, mu=0.6, epsilon=0.0, mode="expand")
    # the hole's corners X and (2, 4): the jaws push apart along the hole's edge between
    pr = pair(doc, reflex((5, 0)), reflex((2, 4)), mode="expand")
    assert pr["grips"], pr["reason"]


# an island below the square touching X with a corner, its top edges nearly flat
ISLAND = Polygon([(5.0, 0.0), (1.0, -1.0), (1.0, -3.0), (9.0, -3.0), (9.0, -1.0)])


def test_an_expand_segment_leaves_an_island_s_contact_at_the_pinch_up_into_the_hole() -> None:
    """The island's edge (5, 0)-(1, -1) and the hole's corner (2, 4), in expand mode: the
    segment between the jaws leaves the island's contact at X up through the pinch into
    the hole. The material at X is the square's half-plane minus the hole's cone, so the
    segment only touches it. It used to be refused: the island's contact carried the
    bottom edge's half-plane and the hole's wedge one by one, which cover every
    direction."""
    doc = _agrees(MultiPolygon([TRI, ISLAND]), None, mu=0.6, epsilon=0.0, mode="expand")
    # com: the square (100 at (5, 5)) minus the hole (12 at (5, 8/3)) plus the island (a
    # 8 x 2 rectangle at (5, -2) and a triangle of 4 at (5, -2/3)): (5, 325/81)
    com_y = 325.0 / 81.0
    assert doc["slice"]["com"] == pytest.approx([5.0, com_y])
    pr = pair(doc, edge((5, 0), (1, -1)), reflex((2, 4)), mode="expand")
    # q is the corner (2, 4), so the only axis through the pinch is the line X-(2, 4),
    # direction (-3, 4)/5 from X. The island edge's normal is (1, -4)/sqrt(17); the force
    # at X, (3, -4)/5, is theta = 22.83 deg from it (tan = 8/19). The corner's normal fan
    # runs from 90 deg (the hole's top edge) to 216.87 deg, middle 153.43 deg, half-fan
    # 63.43 deg: beta = 49.40 deg, gamma = beta * alpha / (alpha + alpha + 63.43 deg)
    alpha = math.degrees(math.atan(0.6))
    theta = math.degrees(math.atan(8.0 / 19.0))
    fan_lo, fan_hi = 90.0, math.degrees(math.atan2(-3.0, -4.0)) % 360.0
    middle, half_fan = 0.5 * (fan_lo + fan_hi), 0.5 * (fan_hi - fan_lo)
    beta = (middle - 180.0) - math.degrees(math.atan2(-4.0, 1.0))
    gamma = beta * alpha / (2.0 * alpha + half_fan)
    assert pr["beta_deg"] == pytest.approx(beta, abs=1e-6)
    (g,) = pr["grips"]
    # delta: the com's distance from the line, 0.6 * com_y
    check(grip_with(pr, (5, 0), (2, 4)), phi_deg=theta - gamma, delta=0.6 * com_y, width=5,
          objective="both", perturbed=True, friction_use=theta / alpha, mu_required=8 / 19)


def test_a_contact_with_more_wedges_than_it_holds_keeps_each_ring_s_own_wedge() -> None:
    """TWO with the island below X: the hole edge from X to (6, 4) would carry the three
    pieces of the material at X, its corner (6, 4) and the island's wedge, five in all,
    more than a contact holds. It falls back to each ring's own wedge at X, which holds
    the material there and more: the plan goes on, and every grip it reports is valid
    (grips through X from that edge may be missed, docs/grip-model.md)."""
    geom = MultiPolygon([TWO, Polygon([(5.0, 0.0), (6.0, -3.0), (4.0, -3.0)])])
    params = planner.PlanParams(mu=0.6, epsilon=0.0, mode="both")
    model = build_slice_model(geom, com=None, corner_angle_rad=0.0, collinear_tol=1e-9)
    ctx = plan_context(model, params, None)
    pieces = dict(zip(model.feat_ids, ctx.pieces, strict=True))
    x = [v for v in range(len(model.edge_start)) if model.edge_start[v].tolist() == [5.0, 0.0]]
    own = {(round(float(model.wedge_start_rad[v]) % TWO_PI, 9),
            round(float(model.wedge_width_rad[v]), 9)) for v in x}

    def at_x(piece: ContactPiece) -> list[tuple[float, float]]:
        return [(round(w[2] % TWO_PI, 9), round(w[3], 9)) for w in piece.wedges
                if (w[0], w[1]) == (5.0, 0.0)]

    # the hole's corner X as a contact: the three pieces of the material at X (the
    # half-plane less the holes' cones, atan(4) - atan(4/3) wide each), and the island's
    (corner,) = pieces["r1v0"]
    assert len(corner.wedges) == 4
    holes_cone = math.atan2(4, 1) - math.atan2(4, 3)
    assert sum(w[3] for w in corner.wedges[:3]) == pytest.approx(math.pi - 2 * holes_cone)
    # the hole's edge from X: its own corner's wedge at X, not the pieces
    (side,) = pieces["r1e0"]
    assert len(side.wedges) == 3
    assert set(at_x(side)) & own
    doc = planner.plan(geom, params=params).to_json()
    oracle_model = build_model(geom, com=None, corner_angle_deg=params.corner_angle_deg)
    invalid = ("breaks", "misses a feature", "q behind p", "is empty", "recomputed")
    problems = [p for p in disagreements(oracle_model, doc, params)
                if any(w in p for w in invalid)]
    assert not problems, "\n".join(problems)
