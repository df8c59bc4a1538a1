"""Hand-computed cases with exact expected grips, and bad input.

Conventions of the derivations: an edge runs from `start` to `end` with the material on its
left, so its inward normal is its direction turned +90 degrees. For a pair (a, b),
beta is the angle from a's normal to b's reversed normal, gamma = beta * alpha_a /
(alpha_a + alpha_b), and the balanced axis makes the angle gamma with a's normal.
alpha = atan(mu); a reflex vertex's half-angle is alpha plus half the angle between its
two edges' normals. Directions are degrees counter-clockwise from +x.
"""

from __future__ import annotations

import json
import math
import warnings
from typing import Any

import numpy as np
import pytest
from oracle import build_model
from oracle_compare import (
    cone_problems,
    disagreements,
    index_features,
)
from shapely.geometry import Polygon, box

import planner
from planner.errors import GripwatchError, InvalidGeometryError, InvalidParameterError
from planner.slice_model import MAX_COORDINATE

Seg = tuple[str, tuple[float, float], tuple[float, float]]


def plan(geom: Any, com: tuple[float, float] | None = None, **kw: Any) -> dict[str, Any]:
    return planner.plan(geom, params=planner.PlanParams(**kw), com=com).to_json()


def edge(a: tuple[float, float], b: tuple[float, float]) -> Seg:
    return ("edge", a, b)


def reflex(v: tuple[float, float]) -> Seg:
    return ("reflex", v, v)


def _is(f: dict[str, Any], s: Seg) -> bool:
    if f["kind"] != s[0]:
        return False
    ends = (np.asarray(f["start"]), np.asarray(f["end"]))
    return any(np.allclose(ends[0], x, atol=1e-9) and np.allclose(ends[1], y, atol=1e-9)
               for x, y in ((s[1], s[2]), (s[2], s[1])))


def pair(doc: dict[str, Any], a: Seg, b: Seg, mode: str = "squeeze") -> dict[str, Any]:
    """The pair entry on features a and b (either order)."""
    feats = {f["id"]: f for f in doc["features"]}
    found = [pr for pr in doc["pairs"] if pr["mode"] == mode and (
        (_is(feats[pr["features"][0]], a) and _is(feats[pr["features"][1]], b))
        or (_is(feats[pr["features"][0]], b) and _is(feats[pr["features"][1]], a)))]
    assert len(found) == 1, f"pair {a} / {b} ({mode}) listed {len(found)} times"
    return found[0]


def first_is(doc: dict[str, Any], pr: dict[str, Any], s: Seg) -> bool:
    feats = {f["id"]: f for f in doc["features"]}
    return _is(feats[pr["features"][0]], s)


def grip_with(pr: dict[str, Any], u: tuple[float, float], v: tuple[float, float],
              tol: float = 1e-9) -> dict[str, Any]:
    """The pair's grip whose contacts are {u, v} (in either order)."""
    for g in pr["grips"]:
        p, q = np.asarray(g["p"]), np.asarray(g["q"])
        if (np.allclose(p, u, atol=tol) and np.allclose(q, v, atol=tol)) or (
                np.allclose(p, v, atol=tol) and np.allclose(q, u, atol=tol)):
            return g
    raise AssertionError(f"no grip with contacts {u}, {v}: "
                         f"{[(g['p'], g['q'], g['objective']) for g in pr['grips']]}")


def check(g: dict[str, Any], *, phi_deg: float, delta: float, width: float,
          objective: str | None = None, perturbed: bool | None = None,
          friction_use: float | None = None, mu_required: float | None = None) -> None:
    assert g["phi_deg"] == pytest.approx(phi_deg, abs=1e-9)
    assert g["delta"] == pytest.approx(delta, abs=1e-9)
    assert g["width"] == pytest.approx(width, abs=1e-9)
    if objective is not None:
        assert g["objective"] == objective
    if perturbed is not None:
        assert g["perturbed"] is perturbed
    if friction_use is not None:
        assert g["friction_use"] == pytest.approx(friction_use, abs=1e-9)
    if mu_required is not None:
        assert g["mu_required"] == pytest.approx(mu_required, abs=1e-9)


def atan_deg(x: float) -> float:
    return math.degrees(math.atan(x))


# -- rectangle -----------------------------------------------------------------------------
RECT = box(0.0, 0.0, 40.0, 20.0)
BOTTOM, RIGHT = edge((0, 0), (40, 0)), edge((40, 0), (40, 20))
TOP, LEFT = edge((40, 20), (0, 20)), edge((0, 20), (0, 0))


def test_rectangle_grips_through_the_centroid() -> None:
    # Area centroid (20, 10). Opposite edges: beta = 0 = gamma, so the balanced axis is
    # the common normal, and the one through the com hits both edges: phi = delta = 0.
    doc = plan(RECT, mu=0.5, epsilon=0.5)
    assert doc["slice"]["com"] == pytest.approx([20.0, 10.0])
    assert doc["slice"]["com_in_material"] is True
    g = grip_with(pair(doc, BOTTOM, TOP), (20, 0), (20, 20))
    check(g, phi_deg=0, delta=0, width=20, objective="both", perturbed=False, friction_use=0,
          mu_required=0)
    assert len(pair(doc, BOTTOM, TOP)["grips"]) == 1
    g = grip_with(pair(doc, LEFT, RIGHT), (0, 10), (40, 10))
    check(g, phi_deg=0, delta=0, width=40, objective="both", perturbed=False)
    assert len(doc["grips"]) == 2
    assert [g["rank"] for g in doc["grips"]] == [1, 2]


def test_rectangle_with_a_given_com_and_openings() -> None:
    # com (10, 5): the vertical axis x = 10 and the horizontal axis y = 5.
    doc = plan(RECT, com=(10.0, 5.0), mu=0.5, epsilon=0.5)
    check(grip_with(pair(doc, BOTTOM, TOP), (10, 0), (10, 20)), phi_deg=0, delta=0, width=20)
    check(grip_with(pair(doc, LEFT, RIGHT), (0, 5), (40, 5)), phi_deg=0, delta=0, width=40)
    # A 30 mm stroke cannot span the 40 mm: no grip, for the reason "opening".
    doc = plan(RECT, mu=0.5, epsilon=0.5, max_opening=30.0)
    lr = pair(doc, LEFT, RIGHT)
    assert lr["grips"] == [] and lr["reason"] == "opening"
    assert len(doc["grips"]) == 1
    # Jaws that cannot close below 25 mm cannot hold the 20 mm side (tilting within
    # alpha = 26.6 deg stretches it to at most 20 / cos(alpha) = 22.4 mm).
    doc = plan(RECT, mu=0.5, epsilon=0.5, min_opening=25.0)
    bt = pair(doc, BOTTOM, TOP)
    assert bt["grips"] == [] and bt["reason"] == "opening"


def test_mu_0_edges_parallel_within_the_slack_need_no_friction() -> None:
    # A 100 x 20 plate whose top edge turns 4e-10 rad off the bottom's direction, as an
    # exporter leaves it: within the 1e-9 rad slack, so with mu = 0 the pair passes. Its
    # grip along the common normal needs no friction: friction_use 0 and mu_required 0
    # alike (a check with max_mu_required = 0 must accept it).
    plate = Polygon([(0, 0), (100, 0), (100, 20), (0, 20 + 100 * 4e-10)])
    doc = plan(plate, mu=0.0, epsilon=0.5, max_opening=150.0)
    (g,) = [g for g in doc["grips"] if g["width"] < 50]
    assert g["phi_deg"] == pytest.approx(0.0, abs=1e-7)
    assert (g["friction_use"], g["mu_required"]) == (0.0, 0.0)
    # A deviation past the slack is reported: mu = 0.01 and a tilt of 2e-3 rad.
    plate = Polygon([(0, 0), (100, 0), (100, 20), (0, 20 + 100 * 2e-3)])
    doc = plan(plate, mu=0.01, epsilon=0.5, max_opening=150.0)
    (g,) = [g for g in doc["grips"] if g["width"] < 50]
    # the balanced axis splits the atan(2e-3) rad between the normals equally
    dev = math.atan(2e-3) / 2
    assert g["mu_required"] == pytest.approx(math.tan(dev), rel=1e-6)
    assert g["friction_use"] == pytest.approx(dev / math.atan(0.01), rel=1e-6)


@pytest.mark.parametrize(("short_deg", "corner"), [(0.0, True), (0.04, True), (0.06, False)])
def test_a_turn_within_005_degrees_below_the_corner_angle_is_a_corner(
    short_deg: float, corner: bool
) -> None:
    # (20, 0) turns by 45 - short_deg degrees; a mesh exported in single precision rounds
    # a 45-degree chamfer's turn by up to about 0.01 degrees (docs/grip-model.md)
    t = math.radians(45.0 - short_deg)
    c = (20.0 + 5.0 * math.cos(t), 5.0 * math.sin(t))
    poly = Polygon([(0, 0), (20, 0), c, (0, c[1])])
    res = planner.plan(poly, params=planner.PlanParams(corner_angle_deg=45.0))
    corners = {(round(x, 9), round(y, 9)) for x, y in res.model.corners.tolist()}
    assert ((20.0, 0.0) in corners) is corner
    assert (0.0, 0.0) in corners and (0.0, round(c[1], 9)) in corners  # the 90s, always


def test_geojson_feature_gives_the_same_slice_com_and_units() -> None:
    feature = {"type": "Feature", "properties": {"com": [10.0, 5.0], "units": "mm"},
               "geometry": {"type": "Polygon",
                            "coordinates": [[[0, 0], [40, 0], [40, 20], [0, 20], [0, 0]]]}}
    geom, com, units = planner.slice_from_geojson(feature)
    assert com == pytest.approx((10.0, 5.0)) and units == "mm"
    assert geom.equals(RECT)
    doc = planner.plan(geom, params=planner.PlanParams(mu=0.5, epsilon=0.5), com=com).to_json()
    check(grip_with(pair(doc, BOTTOM, TOP), (10, 0), (10, 20)), phi_deg=0, delta=0, width=20)


# -- trapezoid -----------------------------------------------------------------------------
TRAPEZOID = Polygon([(0, 0), (40, 0), (30, 20), (10, 20)])


def test_trapezoid_critical_point_grips() -> None:
    # mu = 0.6: alpha = 30.964 deg. com given at (32, 10), right of the top edge.
    # Bottom (normal 90) / top (30,20)->(10,20) (normal -90): beta = gamma = 0.
    #   Top contact region, 0.5 from its corners: x in [10.5, 29.5].
    #   Least phi: vertical axes x in [10.5, 29.5] all have phi = 0; least delta among them
    #   is x = 29.5 (the critical point): p = (29.5, 0), q = (29.5, 20), delta = 2.5.
    #   Least delta: axes through the com and the top region; the one nearest the normal
    #   goes through (29.5, 20) and (32, 10), so meets y = 0 at x = 34.5: delta = 0,
    #   phi = atan(2.5 / 10) = 14.036 deg, mu_required = tan(phi) = 0.25.
    # Left (10,20)->(0,0) (normal -26.565) / right (40,0)->(30,20) (normal 206.565):
    #   beta = 53.13 deg <= 2 alpha, gamma = 26.565: the axis is horizontal; through the
    #   com it meets x = y/2 and x = 40 - y/2 at (5, 10) and (35, 10): phi = delta = 0,
    #   friction_use = 26.565 / 30.964.
    # Bottom/left, bottom/right: beta = 63.43 > 2 alpha; top/left, top/right: 116.57.
    doc = plan(TRAPEZOID, com=(32.0, 10.0), mu=0.6, epsilon=0.5)
    assert doc["counts"]["pairs_total"] == 6
    assert doc["counts"]["pairs_friction_ok"] == 2
    bt = pair(doc, edge((0, 0), (40, 0)), edge((30, 20), (10, 20)))
    assert len(bt["grips"]) == 2
    check(grip_with(bt, (29.5, 0), (29.5, 20)), phi_deg=0, delta=2.5, width=20,
          objective="friction", perturbed=False, mu_required=0)
    alpha = atan_deg(0.6)
    check(grip_with(bt, (34.5, 0), (29.5, 20)), phi_deg=atan_deg(0.25), delta=0,
          width=math.hypot(5, 20), objective="torque", perturbed=False, mu_required=0.25,
          friction_use=atan_deg(0.25) / alpha)
    lr = pair(doc, edge((10, 20), (0, 0)), edge((40, 0), (30, 20)))
    check(grip_with(lr, (5, 10), (35, 10)), phi_deg=0, delta=0, width=30, objective="both",
          friction_use=atan_deg(0.5) / alpha, mu_required=0.5)


# -- V-notch: a reflex vertex as a contact -------------------------------------------------
V = (20.0, 30.0)
VNOTCH = Polygon([(0, 0), (42, 14), (42, 40), (25, 40), V, (15, 40), (0, 40)])
SLANT = edge((0, 0), (42, 14))


def test_v_notch_reflex_contact_and_its_fan() -> None:
    # The notch (25,40)->V->(15,40) has edge normals -26.565 and -153.435 deg: V is reflex,
    # its normal is the bisector -90 and its half-angle alpha + 63.435 deg (half of the
    # 126.87 deg between the normals). mu = 0.4: alpha = 21.801, half-angle 85.236.
    # The slanted bottom (0,0)->(42,14) has direction (3, 1), normal (-1, 3) at 108.435.
    # Pair (slant, V): beta = 90 - 108.435 = -18.435 deg;
    #   gamma = beta * 21.801 / (21.801 + 85.236) = -3.7548 deg.
    # com (23, 21) lies on the line through V along the slant's normal, which meets the
    # slant at (27, 9): that grip has delta = 0, phi = |0 - gamma|, and needs no friction
    # at all: along the slant's normal, and inside V's fan (the force at V points to
    # -71.57 deg, between -153.435 and -26.565), so mu_required = 0 while
    # friction_use = 18.435 / 85.236. Leaving V at 108.435 deg the jaw goes up through the
    # notch's mouth (between 63.43 and 116.57 deg): accessible.
    # The least-phi grip is the axis through V at 108.435 + gamma = 104.680 deg.
    mu = 0.4
    alpha = atan_deg(mu)
    doc = plan(VNOTCH, com=(23.0, 21.0), mu=mu, epsilon=0.5)
    feat = [f for f in doc["features"] if f["kind"] == "reflex"]
    assert len(feat) == 1 and feat[0]["start"] == pytest.approx(list(V))
    assert feat[0]["normal_deg"] == pytest.approx(-90.0, abs=1e-9)
    assert feat[0]["half_angle_deg"] == pytest.approx(alpha + atan_deg(2.0), abs=1e-9)
    pr = pair(doc, SLANT, reflex(V))
    beta = -atan_deg(1 / 3)
    gamma = beta * alpha / (2 * alpha + atan_deg(2.0))
    sign = 1 if first_is(doc, pr, SLANT) else -1
    assert pr["beta_deg"] == pytest.approx(sign * beta, abs=1e-9)
    torque = grip_with(pr, (27, 9), V)
    check(torque, phi_deg=abs(gamma), delta=0, width=math.hypot(7, 21), objective="torque",
          perturbed=False, mu_required=0.0,
          friction_use=-beta / (alpha + atan_deg(2.0)))
    ang = math.radians(108.43494882292201 + gamma)
    t = (V[1] - V[0] / 3) / (math.sin(ang) - math.cos(ang) / 3)  # V - t u meets y = x/3
    p = (V[0] - t * math.cos(ang), V[1] - t * math.sin(ang))
    com_v = np.array([23.0, 21.0]) - V
    delta = abs(math.cos(ang) * com_v[1] - math.sin(ang) * com_v[0])
    check(grip_with(pr, p, V), phi_deg=0, delta=delta, width=t, objective="friction",
          perturbed=False, mu_required=math.tan(math.radians(abs(gamma))))


# -- a tab blocking the direct grip --------------------------------------------------------
TAB = Polygon([(0, 0), (40, 0), (40, 20), (30, 20), (30, 10), (10, 10), (10, 15), (20, 15),
               (18, 20), (0, 20)])
FLOOR = edge((30, 10), (10, 10))


def test_tab_blocks_the_direct_grip() -> None:
    # A pocket (floor y = 10, x in [10, 30]) under a lip (underside y = 15 for x in
    # [10, 20], end (20,15)->(18,20)); the pocket opens upward for x in [18, 30].
    # Pair bottom (normal 90) / floor (normal -90): beta = gamma = 0; mu = 0.6 gives
    # alpha = 30.964. The floor's ends are reflex, so its contact region is all of it.
    # com (15, 5): the unconstrained optimum, x = 15, phi = delta = 0, hits the lip.
    # Least phi: vertical axes must pass right of the lip corner (20, 15): x in [20, 30];
    #   least delta among them x = 20: p = (20, 0), q = (20, 10), delta 5, perturbed.
    # Least delta: axes through the com must clear (20, 15): tan(tilt) >= 5/10, friction
    #   allows up to 0.6; tilt = atan(0.5) through (20, 15) meets y = 10 at 17.5 and y = 0
    #   at 12.5, and leaves through the mouth at (22.5, 20): delta 0, phi 26.565, perturbed.
    # Accessibility cone at the critical vertex (20, 15): an axis through it at direction
    #   psi (from the bottom contact up) clears the lip while psi <= the lip end's
    #   direction atan2(5, -2) = 111.80 deg, and friction allows psi in 90 -+ 30.964: so
    #   [59.036, 111.801] deg (opposite directions if the floor is the pair's first
    #   feature). It meets the floor at x = 20 - 5 cot(psi), in [18, 22] and the bottom
    #   at x = 20 - 15 cot(psi), in [11, 26], and leaves the mouth left of x = 30.
    doc = plan(TAB, com=(15.0, 5.0), mu=0.6, epsilon=0.5, max_opening=100.0)
    pr = pair(doc, edge((0, 0), (40, 0)), FLOOR)
    assert pr["reason"] is None and len(pr["grips"]) == 2
    check(grip_with(pr, (20, 0), (20, 10)), phi_deg=0, delta=5, width=10,
          objective="friction", perturbed=True)
    check(grip_with(pr, (12.5, 0), (17.5, 10)), phi_deg=atan_deg(0.5), delta=0,
          width=math.hypot(5, 10), objective="torque", perturbed=True, mu_required=0.5)
    lo, hi = 90.0 - atan_deg(0.6), math.degrees(math.atan2(5.0, -2.0))
    if not first_is(doc, pr, edge((0, 0), (40, 0))):
        lo, hi = lo - 180.0, hi - 180.0
    at_apex = [c for c in pr["cones"] if np.allclose(c["apex"], [20, 15], atol=1e-9)]
    assert at_apex, f"no cone with apex (20, 15): {pr['cones']}"
    covered = sorted((c["theta_min_deg"], c["theta_max_deg"]) for c in at_apex)
    reach = lo
    for a, b in covered:  # the cones at the apex must cover the whole accessible range
        if a <= reach + 1e-6:
            reach = max(reach, b)
    assert reach >= hi - 1e-6, f"cones at (20, 15) cover {covered}, want [{lo}, {hi}]"
    for c in at_apex:
        assert c["theta_min_deg"] >= lo - 1e-6 and c["theta_max_deg"] <= hi + 1e-6
    model = build_model(TAB, com=(15.0, 5.0), corner_angle_deg=20.0)
    ids, problems = index_features(model, doc)
    ia, ib = (ids[x] for x in pr["features"])
    params = planner.PlanParams(mu=0.6, epsilon=0.5, max_opening=100.0)
    for c in pr["cones"]:
        problems += cone_problems(model, c, ia, ib, params, "squeeze", "cone", samples=25)
    assert not problems


# -- a U whose com lies in the gap ---------------------------------------------------------
U = Polygon([(0, 0), (30, 0), (30, 30), (20, 30), (20, 10), (10, 10), (10, 30), (0, 30)])
COM_U = (15.0, 95.0 / 7.0)  # base 300 mm^2 at y = 5, arms 400 at y = 20: y = 9500 / 700


def test_u_with_com_outside_the_material() -> None:
    # Outer sides (0,30)->(0,0) and (30,0)->(30,30): beta = 0; the horizontal axis through
    # the com crosses the gap, which squeeze grips allow: phi = delta = 0, width 30.
    doc = plan(U, mu=0.6, epsilon=0.5)
    assert doc["slice"]["com"] == pytest.approx(list(COM_U), abs=1e-12)
    assert doc["slice"]["com_in_material"] is False
    pr = pair(doc, edge((0, 30), (0, 0)), edge((30, 0), (30, 30)))
    check(grip_with(pr, (0, COM_U[1]), (30, COM_U[1])), phi_deg=0, delta=0, width=30,
          objective="both", perturbed=False)
    # Inner walls (20,30)->(20,10) (normal 0) and (10,10)->(10,30) (normal 180) pass the
    # friction test, but squeezing would push each jaw out of the material: no grip.
    inner = pair(doc, edge((20, 30), (20, 10)), edge((10, 10), (10, 30)))
    assert inner["grips"] == [] and inner["reason"] is not None
    # Expand: jaws in the gap push on the inner walls along the horizontal through the com.
    doc = plan(U, mu=0.6, epsilon=0.5, mode="expand")
    inner = pair(doc, edge((20, 30), (20, 10)), edge((10, 10), (10, 30)), mode="expand")
    check(grip_with(inner, (10, COM_U[1]), (20, COM_U[1])), phi_deg=0, delta=0, width=10,
          objective="both")


def test_u_reflex_contact_must_clear_the_other_arm() -> None:
    # Bottom (normal 90) / reflex vertex (10,10) (edge normals -90 and 180: bisector -135,
    # half-angle alpha + 45). mu = 0.6, alpha = 30.964: beta = 45 - 90 = -45 deg,
    # gamma = -45 * 30.964 / 106.928 = -13.031. Every axis passes through (10, 10); going
    # on upward at direction psi it must leave the gap before x = 20, i.e. pass left of
    # the arm corner (20, 30): psi >= atan2(20, 10) = 63.435 deg. Friction allows
    # psi in [59.036, 120.964].
    # Least phi: psi = 90 + gamma = 76.969 (accessible): p = (10 - 10 cot psi, 0).
    # Least delta: the com is seen from (10, 10) at 35.54 deg, outside the range, so delta
    #   = |com - V| sin(psi - 35.54) is least at psi = 63.435: p = (5, 0), an axis that
    #   touches the corner (20, 30); blocked below it, hence perturbed.
    doc = plan(U, mu=0.6, epsilon=0.5)
    pr = pair(doc, edge((0, 0), (30, 0)), reflex((10, 10)))
    psi = math.radians(90 + -45 * atan_deg(0.6) / (2 * atan_deg(0.6) + 45))
    p_phi = (10 - 10 / math.tan(psi), 0.0)
    rel = np.array(COM_U) - (10, 10)
    d_phi = abs(math.cos(psi) * rel[1] - math.sin(psi) * rel[0])
    check(grip_with(pr, p_phi, (10, 10)), phi_deg=0, delta=d_phi,
          width=10 / math.sin(psi), objective="friction", perturbed=False)
    d_min = abs(rel @ np.array([2, -1])) / math.sqrt(5)  # distance to the line y = 2x - 10
    phi_t = abs((atan_deg(2) - 90) - (math.degrees(psi) - 90))
    check(grip_with(pr, (5, 0), (10, 10)), phi_deg=phi_t, delta=d_min, width=math.hypot(5, 10),
          objective="torque", perturbed=True)


# -- a hole, gripped from inside -----------------------------------------------------------
FRAME = Polygon([(0, 0), (40, 0), (40, 40), (0, 40)], [[(10, 10), (30, 10), (30, 30), (10, 30)]])


def test_hole_in_expand_mode() -> None:
    # The hole's walls face each other: (10,10)->(10,30) has normal 180 (into the material
    # on its left), (30,30)->(30,10) normal 0: beta = 0. Expanding jaws in the hole push
    # them apart along the horizontal through the com (20, 20): phi = delta = 0, width 20.
    # Same for the floor and ceiling of the hole. The hole's corners are reflex vertices
    # (bisectors at 45 deg steps); opposite corners pair along the diagonals (phi = delta
    # = 0) but 28.28 > max_opening 25, so those pairs fail for "opening".
    doc = plan(FRAME, mu=0.5, epsilon=0.5, max_opening=25.0, mode="expand")
    assert doc["slice"]["com_in_material"] is False
    n = len(doc["features"])
    assert n == 12 and doc["counts"]["pairs_total"] == 66
    walls = pair(doc, edge((10, 30), (10, 10)), edge((30, 10), (30, 30)), mode="expand")
    check(grip_with(walls, (10, 20), (30, 20)), phi_deg=0, delta=0, width=20, objective="both",
          friction_use=0, mu_required=0)
    floor = pair(doc, edge((10, 10), (30, 10)), edge((30, 30), (10, 30)), mode="expand")
    check(grip_with(floor, (20, 10), (20, 30)), phi_deg=0, delta=0, width=20)
    for a, b in (((10, 10), (30, 30)), ((30, 10), (10, 30))):
        diag = pair(doc, reflex(a), reflex(b), mode="expand")
        assert diag["grips"] == [] and diag["reason"] == "opening"
    for g in doc["grips"]:
        assert g["mode"] == "expand"
    # Squeezing the outer sides is not an expand grip: the outer pairs have none.
    outer = pair(doc, edge((0, 40), (0, 0)), edge((40, 0), (40, 40)), mode="expand")
    assert outer["grips"] == [] and outer["reason"] is not None


HAND_CASES = {
    "rectangle": (RECT, None, {"mu": 0.5, "epsilon": 0.5}),
    "trapezoid": (TRAPEZOID, (32.0, 10.0), {"mu": 0.6, "epsilon": 0.5}),
    "v-notch": (VNOTCH, (23.0, 21.0), {"mu": 0.4, "epsilon": 0.5}),
    "tab": (TAB, (15.0, 5.0), {"mu": 0.6, "epsilon": 0.5, "max_opening": 100.0}),
    "u": (U, None, {"mu": 0.6, "epsilon": 0.5}),
    "u expand": (U, None, {"mu": 0.6, "epsilon": 0.5, "mode": "expand"}),
    "frame expand": (FRAME, None, {"mu": 0.5, "epsilon": 0.5, "max_opening": 25.0,
                                   "mode": "expand"}),
    "frame both": (FRAME, None, {"mu": 1.2, "epsilon": 0.5, "mode": "both"}),
}


@pytest.mark.parametrize("name", sorted(HAND_CASES))
def test_hand_cases_agree_with_the_oracle_everywhere(name: str) -> None:
    geom, com, kw = HAND_CASES[name]
    params = planner.PlanParams(**kw)
    doc = planner.plan(geom, params=params, com=com).to_json()
    model = build_model(geom, com=com, corner_angle_deg=params.corner_angle_deg)
    problems = disagreements(model, doc, params)
    assert not problems, "\n".join(problems)


# -- bad input -----------------------------------------------------------------------------
NAN, INF = float("nan"), float("inf")
GOOD = planner.PlanParams()


BAD_RINGS = {
    "self-intersecting": ([(0, 0), (10, 10), (10, 0), (0, 20)], [], r"(?i)self.?intersect"),
    "symmetric bow-tie": ([(0, 0), (10, 10), (10, 0), (0, 10)], [], r"(?i)self.?intersect"),
    "hole crossing the outline": ([(0, 0), (10, 0), (10, 10), (0, 10)],
                                  [[(5, 5), (15, 5), (15, 6), (5, 6)]], r"(?i)self.?intersect"),
    "zero area": ([(0, 0), (10, 0), (20, 0)], [], r"(?i)zero.?area"),
    "two distinct vertices": ([(0, 0), (1, 0), (1, 0)], [], r"(?i)3 distinct vertices"),
    "NaN coordinate": ([(0, 0), (NAN, 0), (1, 1)], [], r"(?i)nan|finite"),
    "infinite coordinate": ([(0, 0), (INF, 0), (1, 1)], [], r"(?i)inf|finite"),
    # planned, it gave a NaN com and a result that JSON could not carry
    "coordinates of 1e308": ([(0, 0), (1e308, 0), (1e308, 1e308), (0, 1e308)], [],
                             r"beyond ±1e\+100"),
}


def test_coordinates_of_1e20_cells_rank_without_an_overflowing_cell_number() -> None:
    # the near-duplicate grid's int64 cell numbers overflowed ("invalid value in cast")
    params = planner.PlanParams(mu=0.5, epsilon=0.5, max_opening=float("inf"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = planner.plan(box(0, 0, 1e20, 1e20), params=params).to_json()
    assert sorted(g["width"] for g in result["grips"]) == [1e20, 1e20]


def test_the_largest_coordinates_planned_give_finite_grips() -> None:
    side = MAX_COORDINATE
    params = planner.PlanParams(mu=0.5, epsilon=0.01 * side, max_opening=float("inf"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # not one overflow on the way
        result = planner.plan(box(0, 0, side, side), params=params).to_json()
    assert result["slice"]["com"] == [side / 2, side / 2]
    assert sorted(g["width"] for g in result["grips"]) == [side, side]


@pytest.mark.parametrize("name", sorted(BAD_RINGS))
def test_bad_geometry_is_refused(name: str) -> None:
    outer, holes, match = BAD_RINGS[name]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # shapely warns on NaN coordinates
        geom = Polygon(outer, holes)
    with pytest.raises(InvalidGeometryError, match=match):
        planner.plan(geom, params=GOOD)


def test_fewer_than_three_vertices_is_refused() -> None:
    feature = {"type": "Feature", "properties": {},
               "geometry": {"type": "Polygon", "coordinates": [[[0, 0], [1, 0], [0, 0]]]}}
    with pytest.raises(InvalidGeometryError, match=r"(?i)3 distinct vertices"):
        planner.plan(planner.slice_from_geojson(feature)[0], params=GOOD)


@pytest.mark.parametrize("com", [(NAN, 1.0), (1.0, INF)])
def test_non_finite_com_is_refused(com: tuple[float, float]) -> None:
    with pytest.raises(GripwatchError, match=r"(?i)com"):
        planner.plan(box(0, 0, 1, 1), params=GOOD, com=com)


def test_geojson_com_nan_is_refused() -> None:
    feature = {"type": "Feature", "properties": {"com": [NAN, 0.5]},
               "geometry": {"type": "Polygon", "coordinates": [[[0, 0], [1, 0], [1, 1], [0, 0]]]}}
    with pytest.raises(GripwatchError, match=r"(?i)com"):
        geom, com, _ = planner.slice_from_geojson(feature)
        planner.plan(geom, params=GOOD, com=com)


@pytest.mark.parametrize(("kw", "match"), [
    ({"mu": -0.1}, r"\bmu\b"),
    ({"mu": NAN}, r"\bmu\b"),
    ({"epsilon": -1.0}, r"epsilon"),
    ({"min_opening": 5.0, "max_opening": 1.0}, r"min_opening"),
])
def test_bad_parameters_are_refused(kw: dict[str, float], match: str) -> None:
    with pytest.raises(InvalidParameterError, match=match):
        planner.PlanParams(**kw)


def test_a_huge_mu_gives_the_grips_of_mu_100_and_no_sliding_grip() -> None:
    # atan(1e20) rounds to pi/2: the friction cone held the edges' own direction, and a
    # "grip" sliding along two collinear edges (phi 180 degrees) was listed
    notch = Polygon([(0, 0), (60, 0), (60, 12), (38, 12), (38, 30), (26, 30), (26, 12),
                     (0, 12)])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no division by zero on the way
        huge = planner.plan(notch, params=planner.PlanParams(mu=1e20)).to_json()
    capped = planner.plan(notch, params=planner.PlanParams(mu=100)).to_json()
    assert [(g["p"], g["q"]) for g in huge["grips"]] == [(g["p"], g["q"]) for g in capped["grips"]]
    assert max(g["phi_deg"] for g in huge["grips"]) < 90.0
    assert capped["warnings"] == []
    assert huge["warnings"] == ["mu = 1e+20 is planned with the friction cone of mu = 100 "
                                "(89.43 degrees): a grip needing more friction slides along "
                                "the surface"]
    assert huge["params"]["mu"] == 1e20  # as given


@pytest.mark.parametrize("mu", [1e3, 1e5, 1e6, 1e9])
def test_a_cone_next_to_a_half_plane_finds_no_grip_of_no_width(mu: float) -> None:
    # a box has no expand grip: a chord between two edges at a convex corner runs through
    # the material. From mu ~ 1e6 each corner was an expand "grip" with p = q, delta NaN,
    # and the result was not JSON
    params = planner.PlanParams(mu=mu, epsilon=0.0, mode="expand")
    doc = planner.plan(box(0, 0, 2, 1), params=params).to_json()
    assert doc["grips"] == []
    json.dumps(doc, allow_nan=False)
    # a U's wall and the slot's floor beside it: p on the wall (x = 4, y >= 1) and q on the
    # floor (y = 1, x <= 4) make q - p point away from the wall's normal +x, outside its
    # cone for every mu; the reason is friction, not the stroke or accessibility
    u = Polygon([(0, 0), (6, 0), (6, 4), (4, 4), (4, 1), (2, 1), (2, 4), (0, 4)])
    doc = planner.plan(u, params=planner.PlanParams(mu=mu, epsilon=0.2)).to_json()
    (pair,) = [e for e in doc["pairs"] if e["features"] == ["r0e3", "r0e4"]]
    assert pair["reason"] == "friction" and pair["grips"] == []
