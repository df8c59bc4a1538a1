"""The oracle checked on itself: known truths, known-invalid grips, and its two independent
accessibility tests (shapely rays in check_grip, chord midpoints in the search) agreeing."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from oracle import OracleParams, build_model, check_grip, search
from oracle_lines import LineEvaluator
from oracle_shapes import Case, cases
from shapely.geometry import Polygon, box

RECT = box(0.0, 0.0, 40.0, 20.0)
U = Polygon([(0, 0), (30, 0), (30, 30), (20, 30), (20, 10), (10, 10), (10, 30), (0, 30)])
TAB = Polygon([(0, 0), (40, 0), (40, 20), (30, 20), (30, 10), (10, 10), (10, 15), (20, 15),
               (18, 20), (0, 20)])
VNOTCH = Polygon([(0, 0), (42, 14), (42, 40), (25, 40), (20, 30), (15, 40), (0, 40)])
TWO_HOLES = Polygon([(0, 0), (40, 0), (40, 40), (0, 40)],
                    [[(5, 5), (5, 35), (15, 35), (15, 5)], [(25, 5), (25, 35), (35, 35), (35, 5)]])
# a triangular hole whose corner touches the middle of the bottom edge at (5, 0)
PINCHED = Polygon([(0, 0), (10, 0), (10, 10), (0, 10)], [[(5, 0), (8, 4), (2, 4)]])


# Examples are small already and every failure prints its full input; shrinking would only
# spend the suite's time budget.
NO_SHRINK = (Phase.explicit, Phase.reuse, Phase.generate)


def edge(model, a, b):  # type: ignore[no-untyped-def]
    return model.match_feature("edge", a, b)


def test_rectangle_truth() -> None:
    model = build_model(RECT, corner_angle_deg=20.0)
    assert len(model.features) == 4 and len(model.corners) == 4
    assert model.com == pytest.approx([20.0, 10.0])
    truth = search(model, OracleParams(mu=0.5, epsilon=0.5), "squeeze")
    assert len(truth) == 2
    for t in truth.values():
        g = t.best_phi
        assert g is not None and t.best_delta is not None
        assert g.m.phi_rad == pytest.approx(0, abs=1e-12)
        assert g.m.delta == pytest.approx(0, abs=1e-12)
        got = np.array(sorted([g.p, g.q]))
        assert any(np.allclose(got, want, atol=1e-12) for want in
                   ([(0.0, 10.0), (40.0, 10.0)], [(20.0, 0.0), (20.0, 20.0)])), got


def test_area_and_centroid_are_exact_far_from_the_origin() -> None:
    """Moments about the origin cancel for a part drawn at 1e6: the oracle's com was off by
    1e-7 of a 25-unit part there, more than the planner's exact one."""
    from fractions import Fraction

    shift = (1e6, -5e5)
    ring = [(x + shift[0], y + shift[1])
            for x, y in [(6.0, 0.75), (-9.1, 3.7), (4.06, -8.03), (0.5, 0.1)]]
    poly = Polygon(ring)
    exact = [(Fraction(x), Fraction(y)) for x, y in ring]
    edges = list(zip(exact, exact[1:] + exact[:1], strict=True))
    area = sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in edges) / 2
    cx = sum((x0 + x1) * (x0 * y1 - x1 * y0) for (x0, y0), (x1, y1) in edges) / (6 * area)
    cy = sum((y0 + y1) * (x0 * y1 - x1 * y0) for (x0, y0), (x1, y1) in edges) / (6 * area)
    model = build_model(poly, corner_angle_deg=20.0)
    assert abs(model.area - abs(float(area))) <= 1e-12 * abs(float(area))
    assert abs(model.com[0] - float(cx)) <= 1e-9 and abs(model.com[1] - float(cy)) <= 1e-9


def test_collinear_points_merge_and_orientation_is_fixed() -> None:
    clockwise = Polygon([(0, 0), (0, 20), (20, 20), (40, 20), (40, 0), (20, 0)])
    model = build_model(clockwise)
    assert len(model.features) == 4
    bottom = model.match_feature("edge", (0, 0), (40, 0))
    assert bottom.start == (0.0, 0.0) and math.degrees(bottom.normal_rad) == pytest.approx(90)


def test_reflex_feature_of_the_v_notch() -> None:
    model = build_model(VNOTCH)
    (v,) = [f for f in model.features if f.kind == "reflex"]
    assert v.start == (20.0, 30.0)
    assert math.degrees(v.normal_rad) == pytest.approx(-90.0)
    assert math.degrees(v.fan_half_rad) == pytest.approx(math.degrees(math.atan(2.0)))


PRM = OracleParams(mu=0.5, epsilon=0.5, max_opening=100.0)


@pytest.mark.parametrize(("shape", "fa", "fb", "p", "q", "mode", "prm", "rule"), [
    # p is not on the bottom edge
    (RECT, ((0, 0), (40, 0)), ((40, 20), (0, 20)), (20, 1), (20, 20), "squeeze", PRM, "feature"),
    # both contacts at the shared corner: no axis at all
    (RECT, ((0, 0), (40, 0)), ((40, 0), (40, 20)), (40, 0), (40, 0), "squeeze",
     OracleParams(mu=2.0, epsilon=0.0), "degenerate"),
    # 45 deg tilt with alpha = 26.6 deg
    (RECT, ((0, 0), (40, 0)), ((40, 20), (0, 20)), (10, 0), (30, 20), "squeeze", PRM,
     "friction"),
    # pushing outwards is not a squeeze grip
    (RECT, ((0, 0), (40, 0)), ((40, 20), (0, 20)), (20, 0), (20, 20), "expand", PRM,
     "friction"),
    (RECT, ((0, 20), (0, 0)), ((40, 0), (40, 20)), (0, 10), (40, 10), "squeeze",
     OracleParams(mu=0.5, epsilon=0.5, max_opening=30.0), "opening"),
    (RECT, ((0, 0), (40, 0)), ((40, 20), (0, 20)), (0.2, 0), (0.2, 20), "squeeze", PRM,
     "stay-out"),
    (RECT, ((0, 0), (40, 0)), ((40, 20), (0, 20)), (0.5, 0), (0.5, 20), "squeeze", PRM, None),
    # the jaw at (10, 15) would come through the other arm of the U
    (U, ((0, 30), (0, 0)), ((10, 10), (10, 30)), (0, 15), (10, 15), "squeeze", PRM,
     "accessibility"),
    (U, ((0, 30), (0, 0)), ((30, 0), (30, 30)), (0, 15), (30, 15), "squeeze", PRM, None),
    # touching the lip's corner (20, 15) is allowed ...
    (TAB, ((0, 0), (40, 0)), ((30, 10), (10, 10)), (20, 0), (20, 10), "squeeze", PRM, None),
    (TAB, ((0, 0), (40, 0)), ((30, 10), (10, 10)), (12.5, 0), (17.5, 10), "squeeze", PRM, None),
    # ... passing just left of it is not
    (TAB, ((0, 0), (40, 0)), ((30, 10), (10, 10)), (19.99, 0), (19.99, 10), "squeeze", PRM,
     "accessibility"),
    # running along the pocket wall (30,20)-(30,10) is allowed
    (TAB, ((0, 0), (40, 0)), ((30, 10), (10, 10)), (30, 0), (30, 10), "squeeze", PRM, None),
    # expanding across the web between two holes goes through material
    (TWO_HOLES, ((5, 5), (5, 35)), ((35, 35), (35, 5)), (5, 20), (35, 20), "expand", PRM,
     "accessibility"),
    (TWO_HOLES, ((5, 5), (5, 35)), ((15, 35), (15, 5)), (5, 20), (15, 20), "expand", PRM, None),
    # a jaw leaving the hole through the point where its corner touches the bottom edge
    # only touches the material; a hundredth beside that point it runs into it
    (PINCHED, ((10, 10), (0, 10)), ((2, 4), (8, 4)), (5, 10), (5, 4), "squeeze", PRM, None),
    (PINCHED, ((10, 10), (0, 10)), ((2, 4), (8, 4)), (5.01, 10), (5.01, 4), "squeeze", PRM,
     "accessibility"),
    (PINCHED, ((10, 10), (0, 10)), ((2, 4), (8, 4)), (7, 10), (5.8, 4), "squeeze", PRM, None),
])
def test_check_grip_names_the_broken_rule(shape, fa, fb, p, q, mode, prm, rule):  # type: ignore[no-untyped-def]
    model = build_model(shape, corner_angle_deg=20.0)
    assert check_grip(model, (p, q), edge(model, *fa), edge(model, *fb), prm, mode) == rule


def test_both_accessibility_tests_let_a_path_through_a_hole_corner_on_an_edge() -> None:
    """The search's chord midpoints agree with check_grip's shapely rays where a hole's
    corner touches the middle of an outer edge: through that point, and beside it."""
    model = build_model(PINCHED, corner_angle_deg=20.0)
    top, hole_top = edge(model, (10, 10), (0, 10)), edge(model, (2, 4), (8, 4))
    ev = LineEvaluator(model, PRM)
    # force at p on the top edge: down, or tilted through the com-side point (7, 10)
    f = np.array([[0.0, -1.0], [0.0, -1.0], [-1.2, -6.0]])
    f /= np.linalg.norm(f, axis=1)[:, None]
    through = np.array([[5.0, 0.0], [5.01, 0.0], [5.0, 0.0]])
    c = -f[:, 1] * through[:, 0] + f[:, 0] * through[:, 1]
    ia, ib = np.full(3, top.index), np.full(3, hole_top.index)
    ok, free, p, q = ev.evaluate(ia, ib, f, c, "squeeze")
    assert free.all() and ok.tolist() == [True, False, True]
    for k in range(3):
        rule = check_grip(model, (p[k], q[k]), top, hole_top, PRM, "squeeze")
        assert (rule is None) == ok[k], (k, rule)


def test_reflex_cone_is_the_minkowski_sum() -> None:
    model = build_model(VNOTCH, com=(23.0, 21.0))
    slant = edge(model, (0, 0), (42, 14))
    (v,) = [f for f in model.features if f.kind == "reflex"]
    prm = OracleParams(mu=0.4, epsilon=0.5)
    # Along the slant's normal (-1, 3) up into V: force at V inside the fan, accessible.
    assert check_grip(model, ((27, 9), (20, 30)), slant, v, prm, "squeeze") is None
    # The same axis, but V taken as a plain edge of the notch: outside that edge's cone.
    notch = edge(model, (25, 40), (20, 30))
    assert check_grip(model, ((27, 9), (20, 30)), slant, notch, prm, "squeeze") == "friction"
    # Leaving V sideways (towards the right wall) runs into the material at once.
    right = edge(model, (42, 14), (42, 40))
    assert check_grip(model, ((42, 30), (20, 30)), right, v, OracleParams(mu=2.0, epsilon=0.5),
                      "squeeze") == "accessibility"


@settings(max_examples=30, deadline=None, derandomize=True, phases=NO_SHRINK,
          suppress_health_check=[HealthCheck.too_slow])
@given(cases(modes=("squeeze", "expand")))
def test_line_evaluator_agrees_with_check_grip(case: Case) -> None:
    prm = OracleParams(**{k: v for k, v in case.params.items()
                          if k in ("mu", "epsilon", "max_opening", "min_opening",
                                   "corner_angle_deg")})
    model = build_model(case.geometry, com=case.com, corner_angle_deg=prm.corner_angle_deg)
    ev = LineEvaluator(model, prm)
    rng = np.random.default_rng(7)
    n = len(model.features)
    ia, ib = rng.integers(0, n, 3000), rng.integers(0, n, 3000)
    keep = ia != ib
    ia, ib = ia[keep], ib[keep]
    # Axes through a random point of a's feature, in random directions near its normal.
    fs = np.array([f.start for f in model.features])[ia]
    fe = np.array([f.end for f in model.features])[ia]
    base = fs + rng.uniform(0, 1, len(ia))[:, None] * (fe - fs)
    ang = np.array([f.normal_rad for f in model.features])[ia] + rng.uniform(-1.4, 1.4, len(ia))
    f = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    c = -f[:, 1] * base[:, 0] + f[:, 0] * base[:, 1]
    mode = case.params["mode"]
    ok, _, p, q = ev.evaluate(ia, ib, f, c, mode)
    n_f = np.stack([-f[:, 1], f[:, 0]], axis=1)
    meets = ev.contact(ia, n_f, c)[1] & ev.contact(ib, n_f, c)[1]
    feats = model.features
    checked = 0
    for k in np.nonzero(meets)[0]:
        rule = check_grip(model, (p[k], q[k]), feats[ia[k]], feats[ib[k]], prm, mode)
        checked += rule is None
        assert ok[k] == (rule is None), (case.describe(), k, list(p[k]), list(q[k]), rule)


@settings(max_examples=25, deadline=None, derandomize=True, phases=NO_SHRINK,
          suppress_health_check=[HealthCheck.too_slow])
@given(cases(modes=("squeeze", "expand")))
def test_search_is_no_worse_than_random_axes(case: Case) -> None:
    prm = OracleParams(**{k: v for k, v in case.params.items()
                          if k in ("mu", "epsilon", "max_opening", "min_opening",
                                   "corner_angle_deg")})
    model = build_model(case.geometry, com=case.com, corner_angle_deg=prm.corner_angle_deg)
    mode = case.params["mode"]
    truth = search(model, prm, mode)
    ev = LineEvaluator(model, prm)
    rng = np.random.default_rng(11)
    for (a, b), t in truth.items():
        fa = model.features[a]
        ang = fa.normal_rad + rng.uniform(-fa.half_angle(prm.alpha_rad),
                                          fa.half_angle(prm.alpha_rad), 4000)
        f = np.stack([np.cos(ang), np.sin(ang)], axis=1)
        n_f = np.stack([-f[:, 1], f[:, 0]], axis=1)
        ends = np.array([fa.start, fa.end, model.features[b].start, model.features[b].end])
        proj = n_f @ ends.T
        c = rng.uniform(proj.min(axis=1), proj.max(axis=1))
        ia, ib = np.full(len(c), a), np.full(len(c), b)
        ok, _, p, q = ev.evaluate(ia, ib, f, c, mode)
        if not ok.any():
            continue
        assert t.best_phi is not None and t.best_delta is not None, (case.describe(), a, b)
        d = np.where(mode == "squeeze", 1, -1)[()] * f
        com = model.com
        delta = np.abs(d[:, 0] * (com[1] - p[:, 1]) - d[:, 1] * (com[0] - p[:, 0]))
        rel = np.remainder(ang - fa.normal_rad + math.pi, 2 * math.pi) - math.pi
        phi = np.abs(rel - t.gamma_rad)
        assert t.best_phi.m.phi_rad <= phi[ok].min() + 1e-12, (case.describe(), a, b)
        assert t.best_delta.m.delta <= delta[ok].min() + 1e-12 * model.diag, (case.describe(),
                                                                               a, b)
