"""Ranking and the removal of near-duplicates (SPEC section 5), on hand-made grips.

A grip is dropped when both its contacts lie within epsilon of a better-ranked kept
grip's two contacts, in either order; one near contact is not enough.
"""

from __future__ import annotations

import numpy as np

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
    ranks = rank_indices(grips, rank_by="friction", epsilon=0.5)
    assert ranks == [2, None, 3, 4, None, 1]


def test_a_crossed_duplicate_within_one_cell_is_dropped() -> None:
    """Both grips' contacts lie in one epsilon-cell, 0.62 apart: in the same order the
    contacts are too far apart, crossed they coincide."""
    kept = _grip((0.0, 0.0), (0.44, 0.44), 0.1)
    crossed = _grip((0.43, 0.44), (0.01, 0.0), 0.2)
    assert rank_indices([kept, crossed], rank_by="friction", epsilon=0.5) == [1, None]


def test_ranking_follows_the_objective_and_lists_kept_grips_in_order() -> None:
    grips = [_grip((0.0, 0.0), (10.0, 0.0), 0.3), _grip((0.0, 9.0), (10.0, 9.0), 0.1)]
    grips[0] = Grip(**{**{f: getattr(grips[0], f) for f in Grip.__slots__}, "delta": 0.5})
    grips[1] = Grip(**{**{f: getattr(grips[1], f) for f in Grip.__slots__}, "delta": 4.0})
    assert rank_indices(grips, rank_by="friction", epsilon=0.5) == [2, 1]
    assert rank_indices(grips, rank_by="torque", epsilon=0.5) == [1, 2]
    ranked = rank_grips(grips, rank_by="torque", epsilon=0.5)
    assert [g.rank for g in ranked] == [1, 2] and ranked[0].delta == 0.5
