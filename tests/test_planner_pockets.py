"""The pockets of the hull and the squeeze contact pairs they rule out (planner.pockets).

A squeeze jaw at a contact inside a pocket must leave through the pocket's lid, so the
planner drops contact pairs that no axis could join through their lids before it
searches them. A wrong "no" would hide a valid grip, so on random slices, stars and
gears every contact pair the test rules out is sampled densely along its friction arcs
and evaluated exactly against all edges and vertices: no direction may hold an
accessible axis. Hand-made slices check that the pockets and lids are the right ones.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, note, settings
from oracle_shapes import Case, cases
from shapely.geometry import Polygon
from test_planner_batched import _problems
from test_planner_lines_meet import _rows

import planner
from gripwatch.bench import shapes
from planner.lines import ContactRows, evaluate_rows
from planner.plan_context import plan_context
from planner.pockets import can_leave_pockets, lines_meet_all
from planner.slice_model import build_slice_model

SETTINGS = settings(max_examples=80, deadline=None, derandomize=True,
                    phases=(Phase.explicit, Phase.reuse, Phase.generate),
                    suppress_health_check=[HealthCheck.too_slow])


def _check_ruled_out_pairs_are_blocked(case: Case) -> int:
    probs, tol = _problems(case)
    probs = [p for p in probs if p.sign > 0]
    if not probs:
        return 0
    a, b, sign, lo, hi, ok = _rows(probs)
    can = can_leave_pockets(probs[0].pockets, a, b, lo, hi, ok, 10.0 * tol)
    out = np.flatnonzero(~can)
    samples = np.linspace(0.0, 1.0, 1001)
    for k in range(lo.shape[1]):
        rows = out[ok[out, k]]
        if not len(rows):
            continue
        psi = (lo[rows, k][:, None] + (hi[rows, k] - lo[rows, k])[:, None] * samples).ravel()
        rep = np.repeat(rows, len(samples))
        found = evaluate_rows(psi, a.take(rep), b.take(rep), sign=sign[rep], min_width=0.0,
                              max_width=math.inf, com=probs[0].com, tol=tol,
                              blockers=probs[0].blockers)
        assert not found.ok.any(), rows[found.ok.reshape(len(rows), -1).any(axis=1)]
    return len(out)


@SETTINGS
@given(cases(modes=("squeeze",)))
def test_ruled_out_pairs_have_no_accessible_axis(case: Case) -> None:
    note(case.describe())
    note(f"{_check_ruled_out_pairs_are_blocked(case)} contact pairs ruled out")


@pytest.mark.parametrize("shape", [shapes.star(23), shapes.gear(48), shapes.random_polygon(40)])
def test_ruled_out_pairs_of_larger_shapes_have_no_accessible_axis(shape: Polygon) -> None:
    case = Case(shape, None, {"mu": 0.5, "epsilon": 0.5, "max_opening": 150.0,
                              "min_opening": 0.0, "corner_angle_deg": 20.0,
                              "mode": "squeeze", "rank_by": "friction"})
    assert _check_ruled_out_pairs_are_blocked(case) > 0  # the test rules some out


def _feature(model, x0: float, y0: float, x1: float, y1: float) -> str:  # noqa: ANN001
    for f, fid in enumerate(model.feat_ids):
        ends = {tuple(map(float, model.feat_start[f])), tuple(map(float, model.feat_end[f]))}
        if ends == {(x0, y0), (x1, y1)}:
            return str(fid)
    raise AssertionError(f"no edge from {(x0, y0)} to {(x1, y1)}")


def test_a_notch_is_one_pocket_and_a_tooth_inside_it_cannot_be_squeezed() -> None:
    """A 60 x 30 block with a notch from x = 10 to 50 down to y = 10, and a tooth
    (x = 25 to 35) rising in it to y = 25, below the notch's mouth. The notch is one
    pocket; its lid is the mouth. The tooth's sides can be squeezed with an unblocked
    friction-optimal axis only if both jaws leave through the mouth, on one line: never.
    The block's outer sides are hull edges and squeeze well."""
    notch = Polygon([(0, 0), (60, 0), (60, 30), (50, 30), (50, 10), (35, 10), (35, 25),
                     (25, 25), (25, 10), (10, 10), (10, 30), (0, 30)])
    params = planner.PlanParams(mu=0.5, epsilon=0.0, mode="squeeze")
    model = build_slice_model(notch, com=None, corner_angle_rad=math.radians(20.0),
                              collinear_tol=params.collinear_tol)
    ctx = plan_context(model, params, None)
    pockets = ctx.pockets
    assert len(pockets.lid_start) == 1
    lid = sorted([tuple(pockets.lid_start[0]), tuple(pockets.lid_end[0])])
    margin = 1e-5 * model.diag  # lids are lengthened by this, for grazing jaws
    assert np.allclose(lid, [(10.0 - margin, 30.0), (50.0 + margin, 30.0)], atol=1e-12)
    in_pocket = {tuple(map(float, model.edge_start[e]))
                 for e in np.flatnonzero(pockets.edge_pocket >= 0)}
    assert in_pocket == {(50.0, 30.0), (50.0, 10.0), (35.0, 10.0), (35.0, 25.0),
                         (25.0, 25.0), (25.0, 10.0), (10.0, 10.0)}  # the notch's 7 sides
    left, right = _feature(model, 25, 10, 25, 25), _feature(model, 35, 10, 35, 25)
    outer_l, outer_r = _feature(model, 0, 0, 0, 30), _feature(model, 60, 0, 60, 30)

    def can_leave(fa: str, fb: str) -> bool:
        a, b = (ctx.pieces[model.feat_ids.index(f)][0] for f in (fa, fb))
        rows_a, rows_b = ContactRows.stack([a]), ContactRows.stack([b])
        wide = np.array([[-math.pi]]), np.array([[math.pi]]), np.array([[True]])
        return bool(can_leave_pockets(pockets, rows_a, rows_b, *wide, 1e-9)[0])

    # even with every direction allowed, no line leaves the one mouth on both sides
    assert not can_leave(left, right) and can_leave(outer_l, outer_r)
    res = planner.plan(notch, params=params)
    by_features = {frozenset(p.features): p for p in res.pairs}
    tooth = by_features[frozenset({left, right})]
    assert tooth.reason == "accessibility" and not tooth.grips
    sides = by_features[frozenset({outer_l, outer_r})]
    assert sides.grips and not any(g.perturbed for g in sides.grips)


def test_lines_meet_all_agrees_with_a_dense_search_over_directions() -> None:
    """On random segments (3 or 4, some of them points) and random friction arcs, every
    direction grid point where the segments' offset intervals overlap means "yes"; and
    where the exact test says "yes", a fine grid near some direction finds an overlap."""
    rng = np.random.default_rng(11)
    n = 1500
    for k in (3, 4):
        segs = []
        for j in range(k):
            s = rng.uniform(-10, 10, (n, 2))
            e = np.where(rng.random((n, 1)) < 0.15 * (j < 2), s, s + rng.uniform(-6, 6, (n, 2)))
            segs.append((s, e))
        centre = rng.uniform(-math.pi, math.pi, n)
        half = rng.uniform(0.0, 0.6, n)
        lo, hi, ok = (centre - half)[:, None], (centre + half)[:, None], np.ones((n, 1), bool)
        fast = lines_meet_all(segs, lo, hi, ok, 1e-9)
        grid = lo + (hi - lo) * np.linspace(0.0, 1.0, 2001)[None, :]
        s_, c_ = np.sin(grid)[..., None], np.cos(grid)[..., None]
        pts = np.stack([x for seg in segs for x in seg], axis=1)  # (n, 2k, 2)
        off = -s_ * pts[:, None, :, 0] + c_ * pts[:, None, :, 1]
        lo_all = np.minimum(off[..., 0::2], off[..., 1::2]).max(axis=-1)
        hi_all = np.maximum(off[..., 0::2], off[..., 1::2]).min(axis=-1)
        dense = (hi_all >= lo_all).any(axis=1)
        assert not (dense & ~fast).any()  # never a "no" where lines exist
        near = (hi_all >= lo_all - 1e-3).any(axis=1)
        assert not (fast & ~near).any()  # a "yes" is a real overlap, up to the grid
        assert 0.01 < fast.mean() < 0.99  # both answers occur
