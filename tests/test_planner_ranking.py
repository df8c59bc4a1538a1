"""Ranking and the removal of near-duplicates (SPEC section 5), on hand-made grips.

A grip is dropped when both its contacts lie within epsilon of a better-ranked kept
grip's two contacts, in either order; one near contact is not enough.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import gripwatch
from planner import near_duplicates
from planner.near_duplicates import kept_in_order
from planner.ranking import rank_grips, rank_indices
from planner.result import Grip


def _grip(p: tuple[float, float], q: tuple[float, float], friction_use: float) -> Grip:
    return Grip(features=("r0e0", "r0e1"), mode="squeeze", p=np.array(p), q=np.array(q),
                theta_rad=0.0, objective="both", perturbed=False, phi_rad=0.0,
                friction_use=friction_use, mu_required=0.0, delta=0.0, torque_nm=None,
                width=float(np.hypot(q[0] - p[0], q[1] - p[1])))


def test_near_duplicates_are_dropped_in_either_order() -> None:
    grips = [
        _grip((0.0, 0.0), (10.0, 0.0), 0.1),    # best: kept, rank 1
        _grip((10.0, 0.3), (0.3, 0.0), 0.2),    # both contacts near #0's, crossed: dropped
        _grip((0.2, 0.2), (10.0, 3.0), 0.3),    # only p near: kept, rank 2
        _grip((0.0, 5.0), (0.2, 5.0), 0.4),     # both contacts in one cell: kept, rank 4
        _grip((0.21, 5.0), (0.01, 5.0), 0.5),   # #3 crossed, within one cell: dropped
        _grip((0.0, 5.0), (0.2, 5.6), 0.05),    # best of all; its q is 0.6 from #3's: rank 1
    ]
    ranks = rank_indices(grips, rank_by="friction", epsilon=0.5, delta_tie=1e-9)
    assert ranks == [2, None, 3, 4, None, 1]


def test_a_crossed_duplicate_within_one_cell_is_dropped() -> None:
    """Both grips' contacts lie in one epsilon-cell, 0.62 apart: in the same order the
    contacts are too far apart, crossed they coincide."""
    kept = _grip((0.0, 0.0), (0.44, 0.44), 0.1)
    crossed = _grip((0.43, 0.44), (0.01, 0.0), 0.2)
    ranks = rank_indices([kept, crossed], rank_by="friction", epsilon=0.5, delta_tie=1e-9)
    assert ranks == [1, None]


def test_ranking_follows_the_objective_and_lists_kept_grips_in_order() -> None:
    grips = [_grip((0.0, 0.0), (10.0, 0.0), 0.3), _grip((0.0, 9.0), (10.0, 9.0), 0.1)]
    grips[0] = Grip(**{**{f: getattr(grips[0], f) for f in Grip.__slots__}, "delta": 0.5})
    grips[1] = Grip(**{**{f: getattr(grips[1], f) for f in Grip.__slots__}, "delta": 4.0})
    assert rank_indices(grips, rank_by="friction", epsilon=0.5, delta_tie=1e-9) == [2, 1]
    assert rank_indices(grips, rank_by="torque", epsilon=0.5, delta_tie=1e-9) == [1, 2]
    ranked = rank_grips(grips, rank_by="torque", epsilon=0.5, delta_tie=1e-9)
    assert [g.rank for g in ranked] == [1, 2] and ranked[0].delta == 0.5


def _with(grip: Grip, **changes: float) -> Grip:
    return Grip(**{**{f: getattr(grip, f) for f in Grip.__slots__}, **changes})


@pytest.mark.parametrize("rank_by", ["friction", "torque"])
def test_measures_within_their_rounding_tie_and_p_decides(rank_by: str) -> None:
    """A delta of 1.7e-16 where symmetry makes it 0, or a friction use of 1e-17, is the
    same value: the tie goes to the lesser p, whichever grip the rounding favoured."""
    right = _grip((60.0, 9.6), (0.0, 9.6), 0.0)
    left = _grip((31.0, 0.0), (31.0, 30.0), 0.0)
    for noisy in (_with(left, delta=1.7e-16), _with(left, friction_use=1e-17)):
        assert rank_indices([right, noisy], rank_by=rank_by, epsilon=0.5,
                            delta_tie=1e-9) == [2, 1]
    # measures apart by more than their tie are not tied
    for worse in (_with(left, delta=3e-9), _with(left, friction_use=3e-12)):
        ranks = rank_indices([right, worse], rank_by=rank_by, epsilon=0.5, delta_tie=1e-9)
        assert ranks == [1, 2]


def test_the_brackets_two_grips_through_its_com_tie() -> None:
    """The bracket example: both grips need no friction and pass through the com (one
    with a delta of 1.7e-16); the one with the lesser p comes first."""
    doc = gripwatch.plan_file(Path(__file__).parents[1] / "examples" / "bracket.geojson")
    top = doc["grips"][:2]
    assert [g["friction_use"] for g in top] == [0.0, 0.0]
    assert all(abs(g["delta"]) < 1e-9 * 100 for g in top)
    assert sorted(g["p"] for g in top) == [g["p"] for g in top]
    assert {tuple(g["features"]) for g in top} == {("r0e0", "r0e4"), ("r0e1", "r0e7")}


# The near-duplicate pass on many grips, against a brute-force greedy written here: going
# down the ranked list, keep a grip unless some kept grip has both contacts within epsilon
# of its two, in the same or the crossed order.


def _brute_kept(p: np.ndarray, q: np.ndarray, eps: float) -> list[bool]:
    kept_p, kept_q = np.zeros((len(p), 2)), np.zeros((len(p), 2))
    n_kept, out = 0, []
    for i in range(len(p)):
        hp, hq = kept_p[:n_kept], kept_q[:n_kept]

        def near(a: np.ndarray, b: np.ndarray) -> np.ndarray:
            d = a - b
            return np.asarray(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] <= eps * eps)

        same = near(p[i], hp) & near(q[i], hq)
        crossed = near(p[i], hq) & near(q[i], hp)
        dup = bool((same | crossed).any())
        out.append(not dup)
        if not dup:
            kept_p[n_kept], kept_q[n_kept] = p[i], q[i]
            n_kept += 1
    return out


def _clustered(rng: np.random.Generator, n: int, spread: float) -> tuple[np.ndarray, np.ndarray]:
    """Grips around a few spots, some on a half-unit grid (exact distances of epsilon),
    some the crossed copies of others."""
    centres = rng.normal(size=(max(1, n // 20), 4)) * spread
    pq = centres[rng.integers(0, len(centres), n)] + rng.normal(size=(n, 4))
    pq[: n // 3] = np.round(pq[: n // 3] * 2.0) / 2.0
    swap = rng.random(n) < 0.2
    pq[swap] = pq[swap][:, [2, 3, 0, 1]]
    return pq[:, :2].copy(), pq[:, 2:].copy()


def test_near_duplicates_agree_with_a_brute_force_greedy() -> None:
    rng = np.random.default_rng(7)
    for trial in range(60):
        eps = [0.0, 0.25, 0.5, 1.0, 2.0][trial % 5]
        p, q = _clustered(rng, int(rng.integers(0, 400)), spread=[2.0, 6.0, 30.0][trial % 3])
        expected = _brute_kept(p, q, eps)
        assert kept_in_order(p, q, eps).tolist() == expected, (trial, eps)


def test_the_sequential_pass_and_the_searched_buckets_give_the_same_answer(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Grips crowding one spot are passed one at a time; grips spread over more occupied
    cells than a table of cell pairs holds have their buckets searched."""
    rng = np.random.default_rng(11)
    # 2,500 occupied cells: 6.25 million cell pairs, past the table
    p, q = rng.random((5000, 2)) * 50.0, rng.random((5000, 2)) * 50.0
    assert kept_in_order(p, q, 0.5).tolist() == _brute_kept(p, q, 0.5)
    p, q = _clustered(rng, 300, spread=3.0)
    expected = _brute_kept(p, q, 0.5)
    monkeypatch.setattr(near_duplicates, "MAX_CANDIDATES", 0)
    assert kept_in_order(p, q, 0.5).tolist() == expected


def test_a_crowd_at_one_spot_keeps_its_best_grip() -> None:
    """2,000 grips within 0.1 of one another (4 million near pairs): only the first is
    kept, passed one at a time since the pairs among all of them would be too many."""
    rng = np.random.default_rng(3)
    p = 10.0 + rng.random((2000, 2)) * 0.1
    q = 40.0 + rng.random((2000, 2)) * 0.1
    kept = kept_in_order(p, q, 0.5)
    assert kept[0] and not kept[1:].any()


def test_a_long_chain_of_near_grips_keeps_every_other_one() -> None:
    """Grips 0.4 apart along two parallel lines, ranked along them, epsilon 0.5: each is
    near the one before (0.4) and not the one before that (0.8). The first is kept, the
    second dropped, the third kept... 300 links, far more than the array rounds decide."""
    x = np.arange(300) * 0.4
    p = np.stack([x, np.zeros(300)], axis=1)
    q = np.stack([x, np.full(300, 25.0)], axis=1)
    kept = kept_in_order(p, q, 0.5)
    assert kept.tolist() == [i % 2 == 0 for i in range(300)]


def test_no_grip_one_grip_and_cells_too_fine_for_a_table() -> None:
    none = np.zeros((0, 2))
    assert kept_in_order(none, none, 0.5).tolist() == []
    assert kept_in_order(np.ones((1, 2)), np.zeros((1, 2)), 0.5).tolist() == [True]
    rng = np.random.default_rng(5)
    p, q = _clustered(rng, 300, spread=30.0)
    q[::7] = p[::7] + 1e-4  # crossed twins within the finest epsilon
    p[1::7] = p[::7][: len(p[1::7])] + 4e-16
    for eps in (1e-3, 3e-4, 1.5e-16):  # cells of 2 epsilon: billions in the box
        assert kept_in_order(p, q, eps).tolist() == _brute_kept(p, q, eps), eps
