"""The certificate that whole pieces of a pair's arcs hold no accessible axis, and the
bound it gives on the delta of the accessible axes in the other pieces.

The accessible search skips every candidate direction inside a certified piece and uses
the bound to stop its delta search, so a certificate or bound that is wrong even once
loses an optimum. These tests sample every piece densely and evaluate the sampled
directions exactly against all of the slice's edges and vertices (not only the ones the
search thinks relevant): in a certified piece none may be valid, in the others none may
be nearer the com than the bound.
"""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, Phase, given, note, settings
from oracle_shapes import Case, cases
from test_planner_batched import _problems

import planner
from gripwatch.bench import shapes
from planner.blocked_arcs import (
    FINEST,
    FIRST,
    PairGeometry,
    _runs,
    bound_at,
    piece_bounds,
    wanted_pieces,
)
from planner.contact_pairs import padded, relevance
from planner.lines import evaluate_rows
from planner.pair_solver import PairProblem

SETTINGS = settings(max_examples=80, deadline=None, derandomize=True,
                    phases=(Phase.explicit, Phase.reuse, Phase.generate),
                    suppress_health_check=[HealthCheck.too_slow])
SAMPLES = 9  # directions per certified piece, its two ends included


def _certified(probs: list[PairProblem], wanted: np.ndarray | None = None
               ) -> tuple[planner.contact_pairs.PiecePairs, PairGeometry, np.ndarray]:
    rel = relevance(probs)
    pp = rel.pp
    rows = np.arange(len(pp))
    geo = PairGeometry(pp.a.start, pp.a.end, pp.b.start, pp.b.end, pp.sign, pp.arc_lo,
                       pp.arc_hi, pp.arc_ok, padded(rel.edges, rows), pp.a.edge, pp.b.edge)
    b = probs[0].blockers
    bounds = piece_bounds(geo, b.edge_start, b.edge_end, b.edge_next, probs[0].com,
                          probs[0].tol, wanted=wanted)
    return pp, geo, bounds


def _valid_in_certified(probs: list[PairProblem], wanted: np.ndarray | None = None
                        ) -> tuple[int, int]:
    """(certified pieces, sampled directions whose valid axis the bound misses).

    Directions are sampled in every piece (every wanted one), its ends included, and
    evaluated exactly against all edges and vertices; the bound the search would use at
    each direction (``bound_at``; inf: skipped) must not exceed the valid offset nearest
    the com."""
    if not probs:
        return 0, 0
    pp, geo, bounds = _certified(probs, wanted)
    g, k, j = np.nonzero(np.ones(bounds.shape, dtype=bool) if wanted is None else wanted > 0)
    g, k, j = g[geo.arc_ok[g, k]], k[geo.arc_ok[g, k]], j[geo.arc_ok[g, k]]
    frac = (j[:, None] + np.linspace(0.0, 1.0, SAMPLES)) / FINEST
    lo, hi = geo.arc_lo[g, k][:, None], geo.arc_hi[g, k][:, None]
    psi = (lo + frac * (hi - lo)).ravel()
    rows = np.repeat(g, SAMPLES)
    bound = bound_at(psi, rows, geo, bounds)
    prob = probs[0]
    ev = evaluate_rows(psi, pp.a.take(rows), pp.b.take(rows), sign=pp.sign[rows],
                       min_width=prob.min_width, max_width=prob.max_width, com=prob.com,
                       tol=prob.tol, blockers=prob.blockers)
    missed = ev.ok & (np.abs(ev.c_best) < bound - 10 * prob.tol)
    return int(np.isinf(bounds[g, k, j]).sum()), int(missed.sum())


@SETTINGS
@given(cases())
def test_certified_pieces_hold_no_valid_axis(case: Case) -> None:
    note(case.describe())
    probs, _ = _problems(case)
    n_pieces, n_valid = _valid_in_certified(probs)
    note(f"{n_pieces} certified pieces")
    assert n_valid == 0


def _bench_problems(poly: object, mode: str, mu: float = 0.5) -> list[PairProblem]:
    case = Case(poly, None, {"mu": mu, "epsilon": 0.5, "max_opening": 150.0,
                             "min_opening": 0.0, "corner_angle_deg": 0.0, "mode": mode,
                             "rank_by": "friction"})
    return _problems(case)[0]


def test_certificate_is_sound_and_useful_on_spiky_parts() -> None:
    """On stars and gears (many pairs blocked by other teeth) not one sampled direction
    of a certified piece is valid, and on a star most of the arcs of the pairs that the
    exact search finds inaccessible are certified (so the search skips them)."""
    cases = [(shapes.star(24), "squeeze", 0.95), (shapes.star(24), "expand", 0.5),
             (shapes.gear(24), "squeeze", None), (shapes.gear(16), "expand", None)]
    for poly, mode, least_share in cases:
        probs = _bench_problems(poly, mode)
        n_pieces, n_valid = _valid_in_certified(probs)
        assert n_valid == 0
        assert n_pieces > 0
        if least_share is None:
            continue
        pp, geo, bounds = _certified(probs)
        dead = np.array([planner.pair_solver.solve_pair(probs[i]).best_phi is None
                         for i in pp.owner.tolist()])
        share = np.isinf(bounds[dead]).sum() / (FINEST * geo.arc_ok[dead].sum())
        assert share >= least_share, (mode, share)


def test_pieces_certified_only_where_candidates_are_stay_sound_and_no_tighter() -> None:
    """The search asks only for the pieces holding a candidate, and settles a piece that
    holds one without halving it again. At every candidate (random directions here, a
    few per arc, evaluated exactly) the bound must still hold, and it can only be looser
    than the finest pieces' bound (a larger piece of directions certifies less); the
    pieces nobody asked for are not looked at."""
    rng = np.random.default_rng(7)
    loosened = valid = skipped = 0
    for poly, mode in ((shapes.star(24), "squeeze"), (shapes.gear(24), "squeeze"),
                       (shapes.gear(16), "expand")):
        probs = _bench_problems(poly, mode)
        pp, geo, full = _certified(probs)
        g, k = np.nonzero(geo.arc_ok)
        g, k = np.repeat(g, 3), np.repeat(k, 3)
        lo, hi = geo.arc_lo[g, k], geo.arc_hi[g, k]
        psi = lo + rng.random(len(g)) * (hi - lo)
        wanted = wanted_pieces(psi, g, geo)
        _, _, some = _certified(probs, wanted)
        first = (wanted > 0).reshape(*wanted.shape[:2], FIRST, -1).any(axis=3)
        idle = np.repeat(~first, FINEST // FIRST, axis=2) & geo.arc_ok[:, :, None]
        assert idle.any() and np.isinf(some[idle]).all()
        bound, finest = bound_at(psi, g, geo, some), bound_at(psi, g, geo, full)
        slack = 10 * probs[0].tol
        assert (bound <= finest + slack).all()
        loosened += int((bound < finest - slack).sum())
        prob = probs[0]
        ev = evaluate_rows(psi, pp.a.take(g), pp.b.take(g), sign=pp.sign[g],
                           min_width=prob.min_width, max_width=prob.max_width, com=prob.com,
                           tol=prob.tol, blockers=prob.blockers)
        assert not (ev.ok & (np.abs(ev.c_best) < bound - slack)).any()
        valid += int(ev.ok.sum())
        skipped += int(np.isinf(bound).sum())
    # valid axes, certified pieces and loosened bounds all occur: the test has teeth
    assert valid > 0 and skipped > 0 and loosened > 0


def test_runs_follow_the_ring() -> None:
    """Runs are maximal stretches of flagged edges that follow each other along a ring;
    a flagged edge whose predecessor in the list is not its ring neighbour starts a run."""
    flagged = np.array([[True, True, False, True, True, True],
                        [True, True, True, True, False, False]])
    linked = np.array([[True, True, True, True, False],
                       [True, False, True, True, True]])
    s_lo = np.array([[5.0, 3.0, 0.0, 9.0, 7.0, 8.0], [1.0, 2.0, 3.0, 4.0, 0.0, 0.0]])
    s_hi = np.array([[1.0, 2.0, 0.0, 4.0, 6.0, 5.0], [9.0, 8.0, 7.0, 6.0, 0.0, 0.0]])
    row, lo, hi = _runs(flagged, linked, s_lo, s_hi)
    assert row.tolist() == [0, 0, 0, 1, 1]
    assert lo.tolist() == [3.0, 7.0, 8.0, 1.0, 3.0]
    assert hi.tolist() == [2.0, 6.0, 5.0, 9.0, 7.0]


def test_a_pair_under_an_overhang_is_certified_everywhere() -> None:
    """A plate under an overhanging bar, gripped across the plate (its top face at y = 3
    against its underside): the jaw at the top face must come down through the bar, which
    reaches past the plate on the right, so no axis is accessible (mu = 0.3 tilts an axis
    at most 0.6 in x between y = 3 and the bar at y = 5). The bar and the step up to it
    are runs of edges above the top face; their offsets cover every axis of the pair.
    """
    from shapely.geometry import Polygon
    ring = [(0, 0), (40, 0), (40, 3), (10, 3), (10, 4), (2, 4), (2, 5), (45, 5), (45, 9),
            (0, 9)]
    probs = _bench_problems(Polygon(ring), "squeeze", mu=0.3)
    pair = [p for p in probs if {_edge_y(p.pieces_a[0]), _edge_y(p.pieces_b[0])} == {0.0, 3.0}]
    assert len(pair) == 1
    assert planner.pair_solver.solve_pair(pair[0]).best_phi is None  # the exact search agrees
    pp, geo, bounds = _certified(pair)
    assert np.isinf(bounds[geo.arc_ok]).all()


def _edge_y(piece: planner.lines.ContactPiece) -> float | None:
    if piece.is_point or piece.line_start[1] != piece.line_end[1]:
        return None
    return float(piece.line_start[1])
